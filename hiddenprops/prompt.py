"""Language-model prompt text built from measurements."""

from __future__ import annotations

from .records import BoxObservation


def box_fragment(obs: BoxObservation) -> str:
    """One line describing a box for the planner prompt, e.g.
    ``box1: weight 2.31 kg, stability 0.92, size 0.30 x 0.25 x 0.20 m``.

    Unknown properties (not measured yet) are written as ``unknown`` so the model sees what it
    does not know.
    """
    parts = []
    parts.append(f"weight {obs.weight_kg:.2f} kg" if obs.weight_kg is not None else "weight unknown")
    parts.append(f"stability {obs.stability:.2f}" if obs.stability is not None
                 else "stability unknown")
    if obs.size_m is not None:
        w, d, h = obs.size_m
        parts.append(f"size {w:.2f} x {d:.2f} x {h:.2f} m")
    return f"{obs.box}: " + ", ".join(parts)
