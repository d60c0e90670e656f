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

``--restore``: one persistent world per scene with PyBullet's saveState/restoreState against
today's rebuild of the world per placement, both prefix-shared in one process (issue 10: try it;
target prefix sharing >= 2x naive in one process at K = 6).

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


def restore_orders(scene) -> tuple[dict, int, float]:
    """Every order of ``scene`` through one persistent world: depth first, the world after each
    settled prefix is kept with PyBullet's saveState, and each next box is dropped into the
    restored world (its bodies removed again on the way back) instead of rebuilding every box
    from its saved pose.  Returns (order -> fell at index or None, placements, wall seconds)."""
    import itertools

    from hiddenprops.sim.orders import placement_rng
    from hiddenprops.sim.physics import StackSnapshot, World, draw_placement

    boxes = {b.name: b for b in scene.boxes}
    out, count = {}, 0
    t0 = time.perf_counter()
    with World() as world:
        p, c = world.p, world.cid
        world._reset()

        def dfs(snap, ids, remaining, state):
            nonlocal count
            for b in remaining:
                p.restoreState(state, physicsClientId=c)
                placement = draw_placement(placement_rng(scene, snap.stack + (b,)))
                r, new = world.drop(snap, boxes, b, placement, ids)
                count += 1
                rest = [n for n in remaining if n != b]
                if r.fell:
                    for tail in itertools.permutations(rest):
                        out[snap.stack + (b,) + tail] = len(snap.stack)
                elif not rest:
                    out[r.snapshot.stack] = None
                else:
                    child = p.saveState(physicsClientId=c)
                    dfs(r.snapshot, ids + [new], rest, child)
                    p.removeState(child, physicsClientId=c)
                for bid in reversed(new):
                    p.removeBody(bid, physicsClientId=c)

        dfs(StackSnapshot(), [], list(scene.names), p.saveState(physicsClientId=c))
    return out, count, time.perf_counter() - t0


def restore(args) -> int:
    """saveState/restoreState against rebuilding the world per placement (both prefix-shared, one
    process), and both against the naive replay (one process, the same scenes, the same run: the
    issue-10 target is prefix sharing >= 2x naive at K = 6); the outcomes need not be identical (a
    restored world keeps its contact caches, a rebuilt one starts them anew), so their agreement
    is reported, not required."""
    print(f"{'K':>2} {'mode':<22} {'placements':>10} {'wall s':>8} {'x rebuild':>9} {'x naive':>8}  orders agreeing")
    for k in (int(x) for x in args.ks.split(",")):
        scenes = [sample_scene(k, args.seed * 1000 + i) for i in range(args.scenes)]
        t_naive = None
        if k <= args.skip_naive_above:
            naive, t_naive = run(scenes, naive=True, jobs=1)
            print(f"{k:>2} {'naive replay':<22} {sum(r.placements for r in naive):>10} {t_naive:8.1f} "
                  f"{'':>9} {1.0:8.2f}")
        shared, t_shared = run(scenes, jobs=1)
        t_restore, placements, agree, total = 0.0, 0, 0, 0
        for scene, ref in zip(scenes, shared):
            got, n, t = restore_orders(scene)
            t_restore += t
            placements += n
            for o in ref.orders:
                total += 1
                agree += got.get(o.order, "missing") == o.fell_at
        def vs_naive(t):
            return f"{t_naive / t:8.2f}" if t_naive else f"{'-':>8}"
        print(f"{k:>2} {'rebuild per placement':<22} {sum(r.placements for r in shared):>10} {t_shared:8.1f} "
              f"{1.0:9.2f} {vs_naive(t_shared)}")
        print(f"{k:>2} {'saveState/restoreState':<22} {placements:>10} {t_restore:8.1f} "
              f"{t_shared / t_restore:9.2f} {vs_naive(t_restore)}  {agree} of {total}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", action="store_true", help="benchmark the dataset builder instead")
    ap.add_argument("--ks", default="3,4,5,6")
    ap.add_argument("--scenes", type=int, default=2, help="scenes per K")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-naive-above", type=int, default=99,
                    help="skip the naive baseline for K above this (it is the slow one)")
    ap.add_argument("--restore", action="store_true",
                    help="benchmark saveState/restoreState against rebuilding the world per placement")
    args = ap.parse_args()
    if args.dataset:
        return dataset(args)
    if args.restore:
        return restore(args)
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
