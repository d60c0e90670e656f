"""All K! stacking orders of a scene, simulated with prefix sharing (or naively, for reference).

Prefix sharing walks the tree of partial stacks depth first: every distinct partial stack is
simulated once, its resting state is kept while its children are tried, and a stack that fell
prunes its whole subtree (every order starting with it fell at that placement).  For K boxes with
nothing falling that is ``sum_{d=1..K} K!/(K-d)!`` placements (1,956 at K = 6) instead of the naive
``K * K!`` (4,320).

The placement noise is drawn from a generator seeded by (scene seed, K, the partial stack's box
indices), so it belongs to the partial stack, not to the order of computation; together with
:func:`hiddenprops.sim.physics.World.place` being a pure function, both modes reach identical
outcomes order by order.

Work is split into tasks of (scene, first box); tasks run in worker processes
(:func:`simulate_scenes`, default one per CPU core) or on a Ray cluster (``executor="ray"``).
Finished scenes are cached as JSON under a cache folder, so an interrupted run resumes.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from .scene import Scene, SceneError, atomic_write_text, scene_from_dict

RESULT_VERSION = 1


@dataclass
class OrderResult:
    """One complete order (bottom first): whether it stood, and the index of the placement after
    which it fell (``fell_at``, 0-based) when it did not."""

    order: tuple[str, ...]
    stood: bool
    fell_at: int | None

    def to_dict(self) -> dict:
        return {"order": list(self.order), "stood": self.stood, "fell_at": self.fell_at}


@dataclass
class OrdersResult:
    """Every order of a scene, the partial stacks that stood, and what it cost."""

    scene_key: str
    naive: bool
    placements: int
    orders: list[OrderResult]
    stood: set[tuple[str, ...]] = field(default_factory=set)  # every partial stack seen to stand
    steps: int = 0
    wall_s: float = 0.0

    @property
    def stable_orders(self) -> list[tuple[str, ...]]:
        return [o.order for o in self.orders if o.stood]

    def reached(self) -> set[tuple[str, ...]]:
        """Every partial stack that was placed: each order's prefixes up to where it fell."""
        return {o.order[:j + 1] for o in self.orders
                for j in range(len(o.order) if o.stood else o.fell_at + 1)}

    def outcomes(self) -> list[tuple[tuple[str, ...], bool, int | None]]:
        return [(o.order, o.stood, o.fell_at) for o in self.orders]

    def to_dict(self) -> dict:
        return {"version": RESULT_VERSION, "scene_key": self.scene_key, "naive": self.naive,
                "placements": self.placements, "steps": self.steps, "wall_s": round(self.wall_s, 3),
                "orders": [o.to_dict() for o in self.orders],
                "stood": sorted(list(s) for s in self.stood)}

    @classmethod
    def from_dict(cls, d: dict) -> "OrdersResult":
        return cls(d["scene_key"], d["naive"], d["placements"],
                   [OrderResult(tuple(o["order"]), o["stood"], o["fell_at"]) for o in d["orders"]],
                   {tuple(s) for s in d["stood"]}, d.get("steps", 0), d.get("wall_s", 0.0))


def placement_rng(scene: Scene, partial: tuple[str, ...]) -> np.random.Generator:
    """The generator for placing ``partial[-1]`` on ``partial[:-1]`` (see module docstring)."""
    index = {n: i for i, n in enumerate(scene.names)}
    return np.random.default_rng([int(scene.seed) & 0xFFFFFFFF, len(scene.boxes), 7919]
                                 + [index[b] + 1 for b in partial])


def place_partial(world, scene: Scene, boxes: dict, snapshot, name: str):
    """Place box ``name`` on the resting stack ``snapshot`` with the noise of that partial stack
    (:func:`placement_rng`): the one placement step of data generation and evaluation."""
    from .physics import draw_placement

    partial = snapshot.stack + (name,)
    return world.place(snapshot, boxes, name, draw_placement(placement_rng(scene, partial)))


def distinct_prefixes(k: int) -> int:
    """Number of distinct non-empty partial stacks of k boxes: sum_{d=1..k} k!/(k-d)!."""
    return sum(math.perm(k, d) for d in range(1, k + 1))


# --- one task: all orders of a scene that start with ``first`` (or all) --------------------------

_WORLD = None


def _world():
    global _WORLD
    if _WORLD is None:
        from .physics import World

        _WORLD = World()
    return _WORLD


@dataclass
class _Partial:
    placements: int = 0
    steps: int = 0
    orders: list[OrderResult] = field(default_factory=list)
    stood: set = field(default_factory=set)


def _simulate(scene: Scene, naive: bool, first: str | None, tick: Callable[[int], None] | None) -> _Partial:
    from .physics import StackSnapshot

    world = _world()
    boxes = {b.name: b for b in scene.boxes}
    names = scene.names
    out = _Partial()
    starts = [first] if first is not None else names

    def place(snap, name):
        partial = snap.stack + (name,)
        r = place_partial(world, scene, boxes, snap, name)
        out.placements += 1
        out.steps += r.steps
        if tick:
            tick(1)
        if not r.fell:
            out.stood.add(partial)
        return r

    if naive:
        for b0 in starts:
            for rest in itertools.permutations([n for n in names if n != b0]):
                order = (b0,) + rest
                snap = StackSnapshot()
                fell_at = None
                for j, b in enumerate(order):
                    r = place(snap, b)
                    if r.fell:
                        fell_at = j
                        break
                    snap = r.snapshot
                out.orders.append(OrderResult(order, fell_at is None, fell_at))
        return out

    def dfs(snap, remaining):
        for b in remaining:
            r = place(snap, b)
            rest = [n for n in remaining if n != b]
            if r.fell:
                j = len(snap.stack)
                for tail in itertools.permutations(rest):
                    out.orders.append(OrderResult(snap.stack + (b,) + tail, False, j))
            elif not rest:
                out.orders.append(OrderResult(r.snapshot.stack, True, None))
            else:
                dfs(r.snapshot, rest)

    for b0 in starts:
        r = place(StackSnapshot(), b0)
        rest = [n for n in names if n != b0]
        if r.fell:
            out.orders.extend(OrderResult((b0,) + t, False, 0) for t in itertools.permutations(rest))
        elif not rest:
            out.orders.append(OrderResult((b0,), True, None))
        else:
            dfs(r.snapshot, rest)
    return out


def _merge(scene: Scene, naive: bool, parts: Iterable[_Partial], wall_s: float) -> OrdersResult:
    parts = list(parts)
    rank = {o: i for i, o in enumerate(itertools.permutations(scene.names))}
    orders = sorted((o for p in parts for o in p.orders), key=lambda o: rank[o.order])
    return OrdersResult(scene.key(), naive, sum(p.placements for p in parts), orders,
                        set().union(*(p.stood for p in parts)), sum(p.steps for p in parts), wall_s)


def simulate_orders(scene: Scene, naive: bool = False, progress: bool = False) -> OrdersResult:
    """Every order of ``scene`` in this process (``naive``: replay each order from scratch)."""
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        k = len(scene.boxes)
        bar = tqdm(total=k * math.factorial(k) if naive else distinct_prefixes(k), unit="placement",
                   desc="orders", leave=False, disable=None)
    try:
        part = _simulate(scene, naive, None, bar.update if bar else None)
    finally:
        if bar:
            bar.close()
    return _merge(scene, naive, [part], time.perf_counter() - t0)


# --- many scenes: processes or Ray, cached ---------------------------------------------------------

def _task(scene_dict: dict, naive: bool, first: str) -> _Partial:
    return _simulate(scene_from_dict(scene_dict), naive, first, None)


def cache_path(cache_dir: str | Path, scene: Scene, naive: bool) -> Path:
    from .physics import PHYSICS_VERSION

    return Path(cache_dir) / f"{scene.key()}-p{PHYSICS_VERSION}{'-naive' if naive else ''}.json"


def load_cached(cache_dir: str | Path | None, scene: Scene, naive: bool) -> OrdersResult | None:
    if cache_dir is None:
        return None
    path = cache_path(cache_dir, scene, naive)
    if not path.is_file():
        return None
    try:
        res = OrdersResult.from_dict(json.loads(path.read_text()))
    except (ValueError, KeyError, TypeError):
        return None  # a damaged cache entry is recomputed
    return res if res.scene_key == scene.key() else None


def pool_context():
    """fork where there is one: workers start at once and need no importable ``__main__``."""
    import multiprocessing as mp

    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")


def _run_tasks(tasks, jobs: int, executor: str, on_done):
    """Run (scene_dict, naive, first) tasks; call on_done(i, _Partial) as each finishes."""
    if executor == "ray":
        try:
            import ray
        except ImportError:
            raise SceneError("--executor ray needs ray: pip install 'hiddenprops[ray]'") from None
        if not ray.is_initialized():
            ray.init(address=os.environ.get("RAY_ADDRESS") or None, num_cpus=None if os.environ.get(
                "RAY_ADDRESS") else jobs, include_dashboard=False, log_to_driver=False,
                     logging_level="WARNING")
        remote = ray.remote(_task)
        refs = {remote.remote(*t): i for i, t in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_done(refs[ref], ray.get(ref))
        return
    if executor != "process":
        raise SceneError(f"unknown executor {executor!r} (use process or ray)")
    if jobs <= 1:
        for i, t in enumerate(tasks):
            on_done(i, _task(*t))
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=jobs, mp_context=pool_context()) as pool:
        futures = {pool.submit(_task, *t): i for i, t in enumerate(tasks)}
        for f in as_completed(futures):
            on_done(futures[f], f.result())


def simulate_scenes(scenes: list[Scene], naive: bool = False, jobs: int | None = None,
                    executor: str = "process", cache_dir: str | Path | None = None,
                    progress: bool = True) -> list[OrdersResult]:
    """All orders of every scene, in parallel.  ``jobs``: worker processes (default: CPU cores);
    ``executor``: ``process`` or ``ray`` (a local Ray instance, or the cluster in $RAY_ADDRESS);
    ``cache_dir``: finished scenes are stored there and reused (resume after an interruption)."""
    jobs = jobs or os.cpu_count() or 1
    results: list[OrdersResult | None] = [load_cached(cache_dir, s, naive) for s in scenes]
    todo = [i for i, r in enumerate(results) if r is None]
    if cache_dir is not None:
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
    tasks, owner = [], []
    for i in todo:
        d = scenes[i].to_dict()
        for first in scenes[i].names:
            tasks.append((d, naive, first))
            owner.append(i)
    parts: dict[int, list] = {i: [] for i in todo}
    started = {i: time.perf_counter() for i in todo}
    from ..progress import Progress

    bar = Progress(len(scenes), "simulate", "scenes", initial=len(scenes) - len(todo), enabled=progress)

    def on_done(t, part):
        i = owner[t]
        parts[i].append(part)
        # a scene is K tasks (one per bottom box): the bar moves by 1/K per task
        bar.update(1 / len(scenes[i].names))
        if len(parts[i]) == len(scenes[i].names):
            res = _merge(scenes[i], naive, parts[i], time.perf_counter() - started[i])
            results[i] = res
            if cache_dir is not None:
                atomic_write_text(cache_path(cache_dir, scenes[i], naive), json.dumps(res.to_dict()))

    try:
        _run_tasks(tasks, jobs, executor, on_done)
    finally:
        bar.close()
    return results  # type: ignore[return-value]


# --- lazily, best first: the outcome of the stacks a caller asks about -----------------------------

class Oracle:
    """The physical outcome of stacks in one scene.  Each partial stack is simulated once (its
    resting state is kept), with the placement noise of data generation."""

    def __init__(self, scene: Scene):
        from .physics import StackSnapshot

        self.scene = scene
        self.boxes = {b.name: b for b in scene.boxes}
        self.snapshots: dict[tuple, object] = {(): StackSnapshot()}
        self.fell: set[tuple] = set()
        self.placements = 0

    def stands(self, stack: tuple[str, ...]) -> bool:
        """Whether ``stack`` (bottom first), built box by box, stands."""
        stack = tuple(stack)
        if stack in self.snapshots:
            return True
        if stack in self.fell or (stack and not self.stands(stack[:-1])):
            return False
        r = place_partial(_world(), self.scene, self.boxes, self.snapshots[stack[:-1]], stack[-1])
        self.placements += 1
        if r.fell:
            self.fell.add(stack)
            return False
        self.snapshots[stack] = r.snapshot
        return True
