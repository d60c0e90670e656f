#!/usr/bin/env python3
"""How long a box must be held before its weight is known to +-10 g: the running estimate
(:mod:`hiddenprops.weight_live`, Kalman filter) against the batch static-window method
(:func:`hiddenprops.weight.estimate_weight`) on the same recordings, in the same run.

    python benchmarks/weight_live.py [--seeds 5] [--first-seed 0] [--masses 0.1,0.5,2,6] [--fs 1000]
        [--noise 0.3] [--tilt 0]

(``--first-seed 200 --seeds 20 --masses 0.2,0.8,1.5,3,5`` gives lifts the estimator was not
tuned on.)

Synthetic lifts (:func:`hiddenprops.synthetic.synthesize_lift`) of 0.1, 0.5, 2 and 6 kg at 1 kHz
with 0.3 N force noise.  The hold "starts" when the box's oscillation after lift-off has decayed
below the noise.  Running estimate: hold time until its estimate is within 10 g of the truth, its
reported std is at most 10 g, and both stay so for the rest of the hold.  Batch: the shortest hold
(the recording cut there, in 0.05 s steps) from which the batch method is within 10 g.  Also the
cost per sample of the running estimate.  Target: at most 0.3 s of hold for the running estimate.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hiddenprops.errors import RecordingError  # noqa: E402
from hiddenprops.records import WrenchSeries  # noqa: E402
from hiddenprops.synthetic import synthesize_lift  # noqa: E402
from hiddenprops.weight import estimate_weight  # noqa: E402
from hiddenprops.weight_live import estimate_stream  # noqa: E402

TOL = 0.010


def settled(mass: float, noise: float = 0.3) -> float:
    """When the lift's oscillation envelope falls below the noise (s)."""
    return 2.1 + 0.3 * np.log(2 * (0.5 + mass / 4) / noise)


def live_time(series, mass, noise: float = 0.3) -> tuple[float, float, bool]:
    """(hold needed, seconds per sample, whether some hold sample was confidently wrong: off by
    more than 10 g and more than 4 reported std)."""
    t0 = time.perf_counter()
    steps = estimate_stream(series.t, series.force)
    per_sample = (time.perf_counter() - t0) / len(steps)
    wrong = any(s.phase == "hold" and abs(s.weight_kg - mass) > max(TOL, 4 * s.std_kg) for s in steps)
    holds = [s for s in steps if s.phase == "hold" and s.t < 4.8]
    ok = [abs(s.weight_kg - mass) <= TOL and s.std_kg <= TOL for s in holds]
    for i in range(len(holds)):
        if all(ok[i:]):
            return holds[i].t - settled(mass, noise), per_sample, wrong
    return float("inf"), per_sample, wrong


def batch_time(series, mass, noise: float = 0.3) -> float:
    start = settled(mass, noise)
    for hold in np.arange(0.05, 2.45, 0.05):
        keep = series.t <= start + hold
        cut = WrenchSeries(series.t[keep], series.force[keep], series.torque[keep], "cut")
        try:
            w = estimate_weight(cut)
        except RecordingError:
            continue
        if abs(w.weight_kg - mass) <= TOL:
            return float(hold)
    return float("inf")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--masses", default="0.1,0.5,2,6", help="kg, comma-separated")
    ap.add_argument("--fs", type=float, default=1000.0, help="sample rate (Hz)")
    ap.add_argument("--noise", type=float, default=0.3, help="force noise (N)")
    ap.add_argument("--tilt", type=float, default=0.0, help="sensor tilt (degrees)")
    args = ap.parse_args()
    masses = [float(m) for m in args.masses.split(",")]
    live, batch, cost, confident_wrong = [], [], [], 0
    for mass in masses:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            series, _ = synthesize_lift(mass, fs=args.fs, noise_n=args.noise, seed=seed,
                                        tilt_deg=args.tilt, put_down=True)
            t_live, c, wrong = live_time(series, mass, args.noise)
            confident_wrong += wrong
            t_batch = batch_time(series, mass, args.noise)
            live.append(t_live)
            batch.append(t_batch)
            cost.append(c)
            print(f"{mass:4.1f} kg seed {seed}: running estimate {t_live:.3f} s, batch {t_batch:.3f} s")
    med_l, med_b = statistics.median(live), statistics.median(batch)
    print(f"hold needed for +-10 g (median of {len(live)}): running estimate {med_l:.3f} s "
          f"(worst {max(live):.3f} s), batch method {med_b:.3f} s (worst {max(batch):.3f} s); "
          f"ratio batch / running {med_b / med_l:.1f}x")
    print(f"lifts with a confidently wrong hold sample (off by > 10 g and > 4 std): {confident_wrong}")
    print(f"running estimate: {statistics.median(cost) * 1e6:.0f} us per sample "
          f"({1 / statistics.median(cost):.0f} samples/s)")
    print(f"target: at most 0.3 s of hold -> {'met' if max(live) <= 0.3 else 'missed'} "
          f"(worst case {max(live):.3f} s; {sum(t > 0.3 for t in live)} of {len(live)} lifts over)")


if __name__ == "__main__":
    main()
