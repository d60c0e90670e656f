"""Weight of a lifted box from a wrist force/torque stream.

Method (docs/sensing.md): resample to a uniform grid, zero-phase low-pass (4th-order Butterworth
run forwards and backwards, as scipy's ``sosfiltfilt``, applied through the FFT:
:func:`hiddenprops.filters.fft_filter`), moving-window standard deviation of the filtered force vector, static where it is
below ``static_factor`` times the recording's own noise floor (a low percentile of that standard
deviation).  The first static window is the tool hanging free before the grasp; the hold is the later
static window whose mean force differs most from it.  Weight = |F_hold - F_before| / g, so the tool's
own mass, the sensor's bias and a tilted sensor cancel.  The acceleration transient and the
oscillation after lift-off are never static, so they are ignored.
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterError, RecordingError
from .order_stats import median, percentile
from .records import WeightEstimate, WrenchSeries

#: standard gravity, m/s^2
G = 9.80665


def static_windows(t: np.ndarray, force: np.ndarray, cutoff_hz: float = 10.0, window_s: float = 0.2,
                   min_static_s: float = 0.4, static_factor: float = 2.5,
                   margin_s: float = 0.05) -> list[tuple[int, int]]:
    """Index ranges [start, stop) of a uniformly sampled force (n, 3) where the sensor is at rest."""
    n = len(t)
    fs = 1.0 / float(median(np.diff(t)))
    from .filters import fft_filter

    cutoff = float(min(cutoff_hz, 0.25 * fs))
    if n <= 15:  # sosfiltfilt's minimum for this filter: 3 x (2 x 2 sections + 1)
        raise RecordingError("too few samples to filter")
    filt = fft_filter(force, round(fs, 6), 4, cutoff, "lowpass", power=2)
    w = max(3, int(round(window_s * fs)))
    if n < 2 * w:
        raise RecordingError("recording too short for the static-window search")
    c1 = np.cumsum(np.vstack([np.zeros(3), filt]), axis=0)
    c2 = np.cumsum(np.vstack([np.zeros(3), filt ** 2]), axis=0)
    s1 = c1[w:] - c1[:-w]
    s2 = c2[w:] - c2[:-w]
    var = np.maximum(s2 / w - (s1 / w) ** 2, 0.0).sum(axis=1)
    std = np.sqrt(var)  # len n - w + 1, window starting at index i
    floor = percentile(std, 10)
    if floor <= 0:
        floor = np.max(std) * 1e-6 + 1e-12
    quiet = std <= static_factor * floor
    # a sample is static when every window that covers it is quiet
    bad = np.concatenate([[0], np.cumsum(~quiet)])
    idx = np.arange(n)
    lo = np.maximum(0, idx - w + 1)
    hi = np.minimum(idx, len(quiet) - 1)
    covered = bad[hi + 1] - bad[lo]
    static = covered == 0
    edges = np.diff(np.concatenate([[0], static.astype(int), [0]]))
    starts, stops = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    margin = int(round(margin_s * fs))
    min_len = int(round(min_static_s * fs))
    out = []
    for a, b in zip(starts, stops):
        a, b = a + margin, b - margin
        if b - a >= min_len:
            out.append((int(a), int(b)))
    return out


def _uniform(series: WrenchSeries) -> tuple[np.ndarray, np.ndarray]:
    t = series.t
    if len(t) < 10:
        raise RecordingError(f"{series.source}: only {len(t)} force samples")
    if not (np.all(np.isfinite(series.force)) and np.all(np.isfinite(t))):
        raise RecordingError(f"{series.source}: force data holds NaN or inf")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.nonzero(dt <= 0)[0][0])
        raise RecordingError(f"{series.source}: timestamps do not increase at sample {i + 1}")
    step = float(median(dt))
    grid = np.arange(t[0], t[-1] + step / 2, step)
    force = np.column_stack([np.interp(grid, t, series.force[:, k]) for k in range(3)])
    return grid, force


def estimate_weight(series: WrenchSeries, scale: float = 1.0, offset_kg: float = 0.0,
                    cutoff_hz: float = 10.0, window_s: float = 0.2, min_static_s: float = 0.4,
                    static_factor: float = 2.5) -> WeightEstimate:
    """Estimate the mass (kg) of the lifted box in ``series``.

    scale, offset_kg: the F/T calibration (``weight = scale * |dF| / g + offset_kg``), fitted by
    ``hiddenprops calibrate ft``.  The standard deviation propagates the sensor noise of both windows.
    Raises :class:`RecordingError` when no static hold is found.
    """
    if not scale > 0:
        raise ParameterError(f"F/T scale must be positive, got {scale}")
    t, force = _uniform(series)
    try:
        windows = static_windows(t, force, cutoff_hz, window_s, min_static_s, static_factor)
    except RecordingError as exc:
        raise RecordingError(f"{series.source}: {exc}") from None
    if not windows:
        raise RecordingError(f"{series.source}: no static window found (the force never settles "
                             f"for {min_static_s} s)")
    if len(windows) < 2:
        a, b = windows[0]
        raise RecordingError(f"{series.source}: no static hold after the lift found (only one "
                             f"static window, {t[a]:.2f}-{t[b - 1]:.2f} s)")
    (a0, b0), rest = windows[0], windows[1:]
    base = force[a0:b0]
    base_mean = base.mean(axis=0)
    deltas = [force[a:b].mean(axis=0) - base_mean for a, b in rest]
    k = int(np.argmax([np.linalg.norm(d) for d in deltas]))
    a1, b1 = rest[k]
    hold = force[a1:b1]
    delta = deltas[k]
    mag = float(np.linalg.norm(delta))
    var = base.var(axis=0, ddof=1) / len(base) + hold.var(axis=0, ddof=1) / len(hold)
    u = delta / mag if mag > 0 else np.zeros(3)
    sigma_n = float(np.sqrt(np.sum(u ** 2 * var)))
    if mag < 5 * max(sigma_n, 1e-9):
        raise RecordingError(f"{series.source}: no static hold after the lift found (no static "
                             f"window differs from the one before the grasp; largest change "
                             f"{mag:.3f} N)")
    return WeightEstimate(
        weight_kg=scale * mag / G + offset_kg,
        std_kg=scale * sigma_n / G,
        delta_force_n=tuple(float(v) for v in delta),
        baseline_s=(float(t[a0] - t[0]), float(t[b0 - 1] - t[0])),
        hold_s=(float(t[a1] - t[0]), float(t[b1 - 1] - t[0])),
    )
