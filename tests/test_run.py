"""The closed loop: a robot (executor) reveals each box as recordings, measure turns them into
numbers, the planner decides from the measured values, and the robot executes; the simulated
robot built in, another robot through the executor interface, evaluate --sensing measured."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from hiddenprops.calibration import load_calibration
from hiddenprops.cli import main
from hiddenprops.errors import HiddenPropsError
from hiddenprops.executors import Executor, Outcome, SimulatedRobot, executor_class, run_loop
from hiddenprops.planning import get_planner
from hiddenprops.records import BoxObservation
from hiddenprops.recording import load_recording, measure_recording
from hiddenprops.sim.scene import sample_scene

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_recordings"
CAL = ROOT / "calibration" / "sample.toml"


class SampleShelf(Executor):
    """A 'robot' whose boxes are the shipped sample recordings; it records what it was told."""

    name = "shelf"

    def __init__(self):
        self.names = ["box1", "box2", "box3", "box4", "box5"]
        self.done: list[str] = []
        self.stack: list[str] = []

    def boxes(self):
        return [BoxObservation(n, size_m=load_recording(SAMPLES / n).size_m) for n in self.names]

    def reveal(self, box, folder):
        shutil.copytree(SAMPLES / box, folder)
        return folder

    def execute(self, action):
        self.done.append(str(action))
        if action.kind == "stack":
            self.stack.append(action.box)
        elif action.kind == "unstack":
            self.stack.pop()
        return Outcome(list(self.stack))


def test_the_loop_plans_from_measured_values_and_executes(tmp_path):
    robot = SampleShelf()
    res = run_loop(robot, get_planner("rule-based"), "heaviest at the bottom", load_calibration(CAL),
                   tmp_path / "recs")
    assert res.end == "complete"
    measured = {n: measure_recording(load_recording(SAMPLES / n), load_calibration(CAL)).weight_kg
                for n in robot.names}
    assert {n: o.weight_kg for n, o in res.observations.items()} == measured
    assert res.final_stack == sorted(measured, key=measured.get, reverse=True) == robot.stack
    assert robot.done and all(a.startswith(("stack", "unstack")) for a in robot.done)
    assert sorted(p.name for p in (tmp_path / "recs").iterdir()) == robot.names  # recordings kept


def test_the_simulated_robot_measures_and_stacks():
    scene = sample_scene(3, 4)
    res = run_loop(SimulatedRobot(scene, seed=1), get_planner("rule-based"), "heaviest at the bottom")
    assert res.end in ("complete", "fell")
    for b in scene.boxes:
        assert res.observations[b.name].weight_kg == pytest.approx(b.weight_kg, rel=0.03)
        assert 0.0 <= res.observations[b.name].stability <= 1.0
    if res.end == "complete":
        truth = {b.name: b.weight_kg for b in scene.boxes}
        assert res.final_stack == sorted(truth, key=truth.get, reverse=True)


def test_run_command_and_its_bad_input(tmp_path):
    scene = tmp_path / "scene.json"
    r = CliRunner().invoke(main, ["sim", "scenes", "--boxes", "3", "--seed", "4", "--out", str(scene)])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["run", str(scene), "-p", "heaviest at the bottom", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["end"] == "complete" and len(out["observations"]) == 3
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("keep me")
    r = CliRunner().invoke(main, ["run", str(scene), "-p", "heaviest at the bottom", "-o", str(tmp_path / "full")])
    assert r.exit_code == 1 and "not empty" in r.stderr and (tmp_path / "full" / "x").read_text() == "keep me"
    r = CliRunner().invoke(main, ["run", str(scene), "-p", "heaviest at the bottom", "--executor", "nope"])
    assert r.exit_code == 1 and "unknown executor 'nope'" in r.stderr
    with pytest.raises(HiddenPropsError):
        executor_class("nope")


def test_evaluate_with_measured_sensing(tmp_path):
    r = CliRunner().invoke(main, ["evaluate", "--planner", "rule-based", "--scenes", "2", "--boxes", "3",
                                  "--sensing", "measured", "--out", str(tmp_path / "ev"), "-j", "1"])
    assert r.exit_code == 0, r.output
    eps = [json.loads(line) for line in (tmp_path / "ev" / "episodes.jsonl").read_text().splitlines()]
    assert all(e["sensing"] == "measured" and len(e["measured"]) == 3 for e in eps)
    assert json.loads((tmp_path / "ev" / "config.json").read_text())["sensing"] == "measured"
