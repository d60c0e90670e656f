"""Simulation: scenes (paper's parameter table), placement physics, all orders with prefix sharing
against the naive replay, parallel and cached runs, Ray, and bad scene files."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from hiddenprops.sim import orders as orders_mod
from hiddenprops.sim.orders import (distinct_prefixes, placement_rng, simulate_orders,
                                    simulate_scenes)
from hiddenprops.sim.physics import Placement, StackSnapshot, World
from hiddenprops.sim.scene import (BOX_DENSITIES, HEIGHT_M, OBJECT_DENSITIES, WALL_M, WIDTH_M, Scene,
                                   SceneError, SimBox, SimObject, check_scene, load_scene,
                                   sample_scene, save_scene, scene_from_dict)
from test_bad_input import assert_clean_error, run_cli, snapshot


# --- scenes --------------------------------------------------------------------------------------

def test_sampled_scenes_follow_the_parameter_table():
    counts, shapes, densities = set(), set(), set()
    for seed in range(60):
        scene = check_scene(sample_scene(4, seed))
        for b in scene.boxes:
            assert b.density_kg_m3 in BOX_DENSITIES
            assert WIDTH_M[0] <= b.size_m[0] <= WIDTH_M[1] and WIDTH_M[0] <= b.size_m[1] <= WIDTH_M[1]
            assert HEIGHT_M[0] <= b.size_m[2] <= HEIGHT_M[1]
            assert WALL_M[0] <= b.wall_m <= WALL_M[1]
            assert 1 <= len(b.objects) <= 7
            counts.add(len(b.objects))
            for o in b.objects:
                assert o.density_kg_m3 in OBJECT_DENSITIES
                shapes.add(o.shape)
                densities.add(o.density_kg_m3)
    assert counts == set(range(1, 8))
    assert shapes == {"sphere", "box", "cylinder"}
    assert densities == set(OBJECT_DENSITIES)


def test_scenes_are_seeded_and_round_trip_through_json(tmp_path):
    a, b, c = sample_scene(5, 3), sample_scene(5, 3), sample_scene(5, 4)
    assert a.to_dict() == b.to_dict() and a.to_dict() != c.to_dict()
    path = save_scene(a, tmp_path / "scene.json")
    back = load_scene(path)
    assert back.to_dict() == a.to_dict() and back.key() == a.key()


def hand_box() -> SimBox:
    # 0.2 m cube, 1 cm walls, wood; a 4 x 6 x 2 cm steel block (score 2.0), a 4 cm x 8 cm cylinder
    # (score 0.5) and a 5 cm sphere (score 0)
    objs = [SimObject("box", (0.04, 0.06, 0.02), 7800.0, (-0.05, -0.05, -0.08)),
            SimObject("cylinder", (0.04, 0.04, 0.08), 2700.0, (0.05, -0.05, -0.05)),
            SimObject("sphere", (0.05, 0.05, 0.05), 11300.0, (0.0, 0.05, -0.065))]
    return SimBox("box1", (0.2, 0.2, 0.2), 0.01, 700.0, objs)


def test_truth_of_a_hand_made_box():
    b = hand_box()
    shell = 700.0 * (0.2 ** 3 - 0.18 ** 3)
    contents = 7800 * 0.04 * 0.06 * 0.02 + 2700 * math.pi * 0.02 ** 2 * 0.08 + 11300 * math.pi / 6 * 0.05 ** 3
    assert b.weight_kg == pytest.approx(shell + contents, rel=1e-9)
    assert b.stability_score == pytest.approx((2.0 + 0.5 + 0.0) / 3)
    assert b.stability == pytest.approx(b.stability_score / (1 + b.stability_score))
    assert b.footprint_m2 == pytest.approx(0.04) and b.volume_m3 == pytest.approx(0.008)
    check_scene(Scene([b]))


# --- physics -------------------------------------------------------------------------------------

def test_simulated_bodies_carry_the_true_mass():
    b = hand_box()
    with World() as w:
        r = w.place(StackSnapshot(), {"box1": b}, "box1", Placement(0, 0, 0, 0))
        p = w.p
        total = sum(p.getDynamicsInfo(i, -1, physicsClientId=w.cid)[0] for i in range(1, p.getNumBodies(
            physicsClientId=w.cid)))
    assert total == pytest.approx(b.weight_kg, rel=1e-6)
    assert not r.fell
    assert abs(r.snapshot.base_z[0]) < 0.005  # resting on the table


def overhang_scene() -> Scene:
    small = SimBox("small", (0.15, 0.15, 0.10), 0.005, 700.0,
                   [SimObject("box", (0.1, 0.1, 0.05), 2700.0, (0.0, 0.0, -0.02))])
    big = SimBox("big", (0.30, 0.30, 0.20), 0.005, 700.0,
                 [SimObject("box", (0.2, 0.2, 0.05), 7800.0, (0.0, 0.0, -0.07))])
    return Scene([small, big], seed=1)


@pytest.mark.parametrize("dx, falls", [(0.0, False), (0.03, False), (0.16, True), (-0.2, True)])
def test_the_stack_falls_when_the_centre_of_mass_is_beyond_the_support(dx, falls):
    # the big box's centre of mass sits above the small box's top face (half width 7.5 cm) for
    # dx = 0 and 3 cm; at 16 and 20 cm it is off the support and must topple
    scene = overhang_scene()
    boxes = {b.name: b for b in scene.boxes}
    with World() as w:
        base = w.place(StackSnapshot(), boxes, "small", Placement(0, 0, 0, 0))
        assert not base.fell
        top = w.place(base.snapshot, boxes, "big", Placement(dx, 0.0, 0.0, 0.0))
    assert top.fell is falls


def test_placement_is_a_pure_function_of_its_inputs():
    scene = sample_scene(3, 11)
    boxes = {b.name: b for b in scene.boxes}
    pl = Placement(0.01, -0.015, math.radians(10), 1.0)
    with World() as w:
        first = w.place(StackSnapshot(), boxes, "box1", pl)
        again = w.place(first.snapshot, boxes, "box2", pl)
        w.place(StackSnapshot(), boxes, "box3", pl)  # other work in between
        w.place(first.snapshot, boxes, "box3", pl)
        third = w.place(first.snapshot, boxes, "box2", pl)
    assert again.snapshot == third.snapshot and again.steps == third.steps


# --- all orders ----------------------------------------------------------------------------------

def test_noise_is_drawn_per_scene_and_partial_stack():
    s = sample_scene(3, 5)
    a = placement_rng(s, ("box1", "box2")).normal(size=3)
    assert np.array_equal(a, placement_rng(s, ("box1", "box2")).normal(size=3))
    assert not np.array_equal(a, placement_rng(s, ("box2", "box1")).normal(size=3))
    assert not np.array_equal(a, placement_rng(sample_scene(3, 6), ("box1", "box2")).normal(size=3))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_prefix_sharing_agrees_with_naive_replay_order_by_order(seed):
    scene = sample_scene(3, seed)
    shared, naive = simulate_orders(scene), simulate_orders(scene, naive=True)
    assert shared.outcomes() == naive.outcomes()
    assert [o.order for o in shared.orders] == list(itertools.permutations(scene.names))
    # naive places every box of an order until it falls; sharing places each reached prefix once
    assert naive.placements == sum(3 if o.stood else o.fell_at + 1 for o in naive.orders)
    assert shared.placements == len(shared.reached()) <= distinct_prefixes(3) == 15
    assert shared.stood == naive.stood


class FakeWorld:
    """Physics stand-in: a partial stack falls iff it contains ``falls`` as a prefix."""

    def __init__(self, falls):
        self.falls, self.calls = falls, []

    def place(self, snap, boxes, name, placement):
        stack = snap.stack + (name,)
        self.calls.append(stack)
        fell = stack[:len(self.falls)] == self.falls
        return type("R", (), {"fell": fell, "steps": 1,
                              "snapshot": StackSnapshot(stack, tuple(() for _ in stack),
                                                        tuple(0.0 for _ in stack))})()


def test_a_fallen_prefix_prunes_its_subtree(monkeypatch):
    scene = sample_scene(4, 0)
    fake = FakeWorld(("box2", "box1"))
    monkeypatch.setattr(orders_mod, "_WORLD", fake)
    shared = simulate_orders(scene)
    # ("box2", "box1") is placed once; none of its 2 completions, nor their prefixes, are simulated
    assert fake.calls.count(("box2", "box1")) == 1
    assert not any(c[:2] == ("box2", "box1") and len(c) > 2 for c in fake.calls)
    assert shared.placements == distinct_prefixes(4) - 2 - 2
    fell = [o for o in shared.orders if o.order[:2] == ("box2", "box1")]
    assert len(fell) == 2 and all(not o.stood and o.fell_at == 1 for o in fell)
    assert sum(o.stood for o in shared.orders) == 24 - 2
    fake.calls.clear()
    naive = simulate_orders(scene, naive=True)
    assert naive.outcomes() == shared.outcomes()
    assert naive.placements == 22 * 4 + 2 * 2


def test_parallel_workers_give_the_same_outcomes_and_cache_resumes(tmp_path, monkeypatch):
    scenes = [sample_scene(3, s) for s in (20, 21)]
    one = simulate_scenes(scenes, jobs=1, progress=False)
    two = simulate_scenes(scenes, jobs=2, cache_dir=tmp_path, progress=False)
    assert [r.outcomes() for r in one] == [r.outcomes() for r in two]
    assert [r.placements for r in one] == [r.placements for r in two]
    assert len(list(tmp_path.glob("*.json"))) == 2 and not list(tmp_path.glob("*.partial"))

    # a rerun with the cache simulates nothing; with one entry gone, only that scene
    def no_sim(*a, **k):
        raise AssertionError("simulated a cached scene")
    monkeypatch.setattr(orders_mod, "_task", no_sim)
    again = simulate_scenes(scenes, jobs=1, cache_dir=tmp_path, progress=False)
    assert [r.outcomes() for r in again] == [r.outcomes() for r in one]
    monkeypatch.undo()
    orders_mod.cache_path(tmp_path, scenes[1], False).unlink()
    seen = []
    real = orders_mod._task
    monkeypatch.setattr(orders_mod, "_task", lambda d, n, f: seen.append(d["seed"]) or real(d, n, f))
    resumed = simulate_scenes(scenes, jobs=1, cache_dir=tmp_path, progress=False)
    assert set(seen) == {21} and resumed[1].outcomes() == one[1].outcomes()


def test_an_interrupted_run_keeps_finished_scenes(tmp_path, monkeypatch):
    scenes = [sample_scene(3, s) for s in (30, 31)]
    real = orders_mod._task

    def dies_on_second(d, naive, first):
        if d["seed"] == 31:
            raise KeyboardInterrupt
        return real(d, naive, first)
    monkeypatch.setattr(orders_mod, "_task", dies_on_second)
    with pytest.raises(KeyboardInterrupt):
        simulate_scenes(scenes, jobs=1, cache_dir=tmp_path, progress=False)
    files = list(tmp_path.iterdir())
    assert [f.name for f in files] == [orders_mod.cache_path(tmp_path, scenes[0], False).name]


def test_ray_executor_matches_local_processes():
    import ray

    scenes = [sample_scene(3, s) for s in (40, 41)]
    local = simulate_scenes(scenes, jobs=1, progress=False)
    try:
        remote = simulate_scenes(scenes, jobs=2, executor="ray", progress=False)
    finally:
        ray.shutdown()
    assert [r.outcomes() for r in remote] == [r.outcomes() for r in local]
    assert [r.placements for r in remote] == [r.placements for r in local]


# --- CLI and bad scene files ---------------------------------------------------------------------

def test_cli_scene_then_all_orders_as_json(tmp_path):
    scene = tmp_path / "scene.json"
    r = run_cli("sim", "scenes", "--boxes", 3, "--seed", 2, "--out", scene)
    assert r.exit_code == 0, r.output
    assert load_scene(scene).to_dict() == sample_scene(3, 2).to_dict()
    r = run_cli("sim", "orders", scene, "--json", "-j", 1)
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert len(data["orders"]) == 6 and data["placements"] <= 15
    ref = simulate_orders(sample_scene(3, 2))
    assert [(tuple(o["order"]), o["stood"], o["fell_at"]) for o in data["orders"]] == ref.outcomes()
    before = snapshot(tmp_path)
    r = run_cli("sim", "scenes", "--boxes", 3, "--seed", 9, "--out", scene)
    assert_clean_error(r, str(scene), "exists", tmp_path)
    assert snapshot(tmp_path) == before


def bad_scene(tmp_path, edit):
    d = sample_scene(2, 0).to_dict()
    edit(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    return p


@pytest.mark.parametrize("edit, problem", [
    (lambda d: d["boxes"][0].__setitem__("size_m", [-0.2, 0.2, 0.2]), "positive"),
    (lambda d: d["boxes"][0]["objects"][0].__setitem__("size_m", [0.5, 0.5, 0.5]), "does not fit"),
    (lambda d: d["boxes"][0]["objects"][0].__setitem__("position_m", [1.0, 0.0, 0.0]), "does not fit"),
    (lambda d: d["boxes"][0].__setitem__("wall_m", 0.2), "wall"),
    (lambda d: d["boxes"][0]["objects"][0].__setitem__("shape", "cone"), "unknown shape"),
    (lambda d: d["boxes"][0]["objects"][0].__setitem__("density_kg_m3", 0), "density"),
    (lambda d: d["boxes"][0].__setitem__("objects", []), "no objects"),
    (lambda d: d["boxes"][1].__setitem__("name", d["boxes"][0]["name"]), "repeat"),
    (lambda d: d["boxes"][0].__setitem__("size_m", "big"), "three numbers"),
    (lambda d: d.pop("boxes"), "not a scene"),
])
def test_impossible_scene_files_fail_cleanly(tmp_path, edit, problem):
    path = bad_scene(tmp_path, edit)
    before = snapshot(tmp_path)
    assert_clean_error(run_cli("sim", "orders", path), str(path), problem, tmp_path)
    assert snapshot(tmp_path) == before


def test_overlapping_objects_are_rejected(tmp_path):
    def edit(d):
        objs = d["boxes"][0]["objects"]
        objs.append(dict(objs[0]))
    path = bad_scene(tmp_path, edit)
    assert_clean_error(run_cli("sim", "orders", path), str(path), "overlaps", tmp_path)


@pytest.mark.parametrize("content, problem", [(None, "not found"), ("{", "not valid JSON"),
                                              ("[1, 2]", "not a scene")])
def test_missing_or_malformed_scene_file(tmp_path, content, problem):
    path = tmp_path / "scene.json"
    if content is not None:
        path.write_text(content)
    assert_clean_error(run_cli("sim", "orders", path), str(path), problem, tmp_path)


def test_scene_errors_are_project_errors():
    with pytest.raises(SceneError):
        scene_from_dict({"boxes": []})
