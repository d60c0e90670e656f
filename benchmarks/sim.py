#!/usr/bin/env python3
"""All-orders simulation: naive replay against prefix sharing, in one process and with workers.

    python benchmarks/sim.py [--ks 3,4,5,6] [--scenes 2] [--seed 0] [--workers 2]

For each K, the same seeded scenes are simulated three ways: naive (every order replayed from
scratch, one process: the baseline), prefix-shared in one process, and prefix-shared with
``--workers`` worker processes.  It prints placements simulated and wall time per mode, the ratios
against the naive baseline, whether the three agree order by order, and scenes per minute.

Targets at K = 6 (issue 4): identical outcomes; placements = the distinct partial stacks reached
(1,956 when nothing falls, against 4,320 naive); wall time >= 1.5x faster than naive in one process
and >= 2.8x with 2 workers.  A K = 6 scene takes minutes naively: ``--ks 6 --scenes 1`` is the
quick check.

``--dataset``: the dataset builder at ``--ks`` boxes, best first (orders simulated best first until
one stands, placements shared per scene, :func:`hiddenprops.sim.dataset.build_dataset_best_first`)
against the exhaustive build (all K! orders first) on the same scenes, in ``--workers`` processes;
prints scenes per minute of each.  Target (issue 10): ``dataset build --boxes 6`` at >= 10 scenes
per minute on 2 cores.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hiddenprops.sim.orders import distinct_prefixes, simulate_scenes  # noqa: E402
from hiddenprops.sim.scene import sample_scene  # noqa: E402


def run(scenes, **kw):
    t0 = time.perf_counter()
    res = simulate_scenes(scenes, progress=False, **kw)
    return res, time.perf_counter() - t0


def dataset(args) -> int:
    import tempfile

    from hiddenprops.sim.dataset import build_dataset, build_dataset_best_first
    from hiddenprops.sim.paraphrases import known_preferences

    prefs = known_preferences()
    ok = True
    for k in (int(x) for x in args.ks.split(",")):
        scenes = [sample_scene(k, args.seed * 1000 + i) for i in range(args.scenes)]
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            build_dataset_best_first(scenes, prefs, Path(tmp) / "bf.jsonl", episodes=1,
                                     jobs=args.workers, progress=False)
            t_bf = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = simulate_scenes(scenes, jobs=args.workers, progress=False)
            build_dataset(scenes, res, prefs, Path(tmp) / "all.jsonl", episodes=1)
            t_all = time.perf_counter() - t0
            same = (Path(tmp) / "bf.jsonl").read_bytes() == (Path(tmp) / "all.jsonl").read_bytes()
        ok &= same
        note = f"  (target >= 10: {'ok' if 60 * len(scenes) / t_bf >= 10 else 'MISSED'})" if k == 6 else ""
        print(f"K={k}, {len(scenes)} scenes, {len(prefs)} preferences, {args.workers} workers: best first "
              f"{60 * len(scenes) / t_bf:.1f} scenes/min ({t_bf:.1f} s), exhaustive {60 * len(scenes) / t_all:.2f} "
              f"scenes/min ({t_all:.1f} s), {t_all / t_bf:.1f}x; same samples: {same}{note}")
    return 0 if ok else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", action="store_true", help="benchmark the dataset builder instead")
    ap.add_argument("--ks", default="3,4,5,6")
    ap.add_argument("--scenes", type=int, default=2, help="scenes per K")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-naive-above", type=int, default=99,
                    help="skip the naive baseline for K above this (it is the slow one)")
    args = ap.parse_args()
    if args.dataset:
        return dataset(args)
    ok = True
    print(f"{'K':>2} {'mode':<16} {'placements':>10} {'wall s':>8} {'x naive':>8} {'scenes/min':>10}  agree")
    for k in (int(x) for x in args.ks.split(",")):
        scenes = [sample_scene(k, args.seed * 1000 + i) for i in range(args.scenes)]
        rows = []
        naive = None
        if k <= args.skip_naive_above:
            naive, t_naive = run(scenes, naive=True, jobs=1)
            rows.append(("naive, 1 proc", naive, t_naive))
        shared, t_shared = run(scenes, jobs=1)
        rows.append(("shared, 1 proc", shared, t_shared))
        par, t_par = run(scenes, jobs=args.workers)
        rows.append((f"shared, {args.workers} procs", par, t_par))
        ref = naive or shared
        for name, res, t in rows:
            agree = all(a.outcomes() == b.outcomes() for a, b in zip(res, ref))
            ok &= agree
            ratio = f"{t_naive / t:8.2f}" if naive else "       -"
            print(f"{k:>2} {name:<16} {sum(r.placements for r in res):>10} {t:8.1f} {ratio} "
                  f"{60 * len(scenes) / t:10.2f}  {agree}")
        stood = sum(len(r.stable_orders) for r in shared)
        print(f"   {stood} of {len(scenes) * math.factorial(k)} orders stood; minimum placements when "
              f"nothing falls: {len(scenes) * distinct_prefixes(k)} shared vs "
              f"{len(scenes) * k * math.factorial(k)} naive")
        reached = sum(len(r.reached()) for r in shared)
        same = reached == sum(r.placements for r in shared)
        ok &= same
        print(f"   placements == distinct partial stacks reached ({reached}): {same}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
