#!/usr/bin/env python3
"""`hiddenprops measure` against physics ground truth on synthetic recordings of simulated boxes.

    python benchmarks/sim_record.py [--scenes 10] [--boxes 4] [--seed 0]

Samples --scenes scenes of --boxes boxes (hiddenprops.sim.scene.sample_scene, seeds seed..seed+N-1),
writes a recording folder per box (hiddenprops.sim.record: lift of the true mass, PyBullet tilt
audio), measures them with the default calibration and prints, over all boxes: the weight error
(max and median, grams and percent), the Spearman rank correlation of the measured stability with
the paper's geometric stability score (and, as a check of the audio chain, with minus the simulated
contact impulse), and the wall time per recording.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hiddenprops.sim.record import compare, spearman, write_recording  # noqa: E402
from hiddenprops.sim.scene import sample_scene  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--boxes", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows, impulses, seconds = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.scenes):
            scene = sample_scene(args.boxes, args.seed + i)
            folders = []
            for k, box in enumerate(scene.boxes):
                t0 = time.perf_counter()
                folders.append(write_recording(box, Path(tmp) / f"scene{i}" / box.name, seed=1000 * i + k))
                seconds.append(time.perf_counter() - t0)
                impulses.append(json.loads((folders[-1] / "truth.json").read_text())["impulse_Ns"])
            rows += compare(scene, folders)[0]  # measured per scene: box names repeat
    err_g = np.array([abs(r["weight_kg"] - r["true_weight_kg"]) * 1000 for r in rows])
    err_pct = np.array([abs(r["weight_kg"] / r["true_weight_kg"] - 1) * 100 for r in rows])
    measured = [r["stability"] for r in rows]
    rho = spearman(measured, [r["stability_score"] for r in rows])
    rho_imp = spearman(measured, [-j for j in impulses])
    print(f"{len(rows)} boxes ({args.scenes} scenes x {args.boxes}, seed {args.seed}); true weight "
          f"{min(r['true_weight_kg'] for r in rows):.2f}-{max(r['true_weight_kg'] for r in rows):.2f} kg")
    print(f"weight error: max {err_g.max():.1f} g ({err_pct.max():.2f} %), "
          f"median {np.median(err_g):.1f} g ({np.median(err_pct):.2f} %)")
    print(f"measured stability {min(measured):.3f}-{max(measured):.3f}; Spearman vs geometric "
          f"stability score: {rho:+.3f}; vs minus simulated impulse: {rho_imp:+.3f}")
    print(f"time per recording: median {statistics.median(seconds):.2f} s, max {max(seconds):.2f} s, "
          f"total {sum(seconds):.1f} s")


if __name__ == "__main__":
    main()
