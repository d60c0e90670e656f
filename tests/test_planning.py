import importlib.util
import json

import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.errors import PlannerError
from hiddenprops.planning import Planner, get_planner, list_planners, planner_info
from hiddenprops.records import Action, Plan


def test_builtins_are_registered():
    names = {i.name for i in list_planners()}
    assert {"rule-based", "prompt-tuned", "fine-tuned"} <= names
    assert planner_info("rule-based").available


def test_unknown_planner():
    with pytest.raises(PlannerError, match="unknown planner 'nope'"):
        get_planner("nope")


def test_missing_extra_is_named(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "torch" else real(name, *a))
    info = planner_info("prompt-tuned")
    assert info.missing == ("torch",) and not info.available
    with pytest.raises(PlannerError, match=r"needs torch; install it with: pip install 'hiddenprops\[llm\]'"):
        get_planner("prompt-tuned")
    r = CliRunner().invoke(main, ["planners"])
    assert "prompt-tuned" in r.stdout and "needs torch" in r.stdout


class EchoPlanner(Planner):
    """A third-party planner: stacks the boxes in input order."""

    description = "test plug-in"

    def plan(self, request):
        acts = [Action("stack", b.box) for b in request.boxes if b.box not in request.stack]
        return Plan(acts, [])


class BadPlanner(Planner):
    def plan(self, request):
        return Plan([Action("unstack", request.boxes[0].box)], [])


def test_third_party_entry_point(monkeypatch, tmp_path):
    from importlib.metadata import EntryPoint

    import hiddenprops.planning as planning

    eps = [EntryPoint("echo", "tests.test_planning:EchoPlanner", planning.GROUP),
           EntryPoint("bad", "tests.test_planning:BadPlanner", planning.GROUP)]
    monkeypatch.setattr("importlib.metadata.entry_points", lambda group=None: eps if group == planning.GROUP else [])
    assert "echo" in {i.name for i in list_planners()}
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([{"box": "a", "weight_kg": 1.0, "stability": 0.5},
                               {"box": "b", "weight_kg": 2.0, "stability": 0.5}]))
    r = CliRunner().invoke(main, ["plan", str(obs), "-p", "weight", "--planner", "echo", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert {k: out[k] for k in ("actions", "final_stack", "preference")} == {
        "actions": ["stack a", "stack b"], "final_stack": ["a", "b"], "preference": "weight"}
    assert out["load_s"] >= 0 and out["decide_s"] >= 0
    # a plug-in's illegal answer never reaches the robot
    r = CliRunner().invoke(main, ["plan", str(obs), "-p", "weight", "--planner", "bad"])
    assert r.exit_code == 1 and "cannot unstack a" in r.stderr and "Traceback" not in r.output


@pytest.fixture
def obs_file(tmp_path, samples, sample_calibration):
    r = CliRunner().invoke(main, ["measure", str(samples), "-c", str(sample_calibration), "--json"])
    path = tmp_path / "obs.json"
    path.write_text(r.stdout)
    return path


def test_plan_offline_json(obs_file):
    r = CliRunner().invoke(main, ["plan", str(obs_file), "-p", "heaviest at the bottom", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    # sample truth: box1 4.2 kg, box4 2.5, box3 1.6, box5 0.9, box2 0.35
    assert out["final_stack"] == ["box1", "box4", "box3", "box5", "box2"]
    assert out["actions"] == [f"stack {b}" for b in out["final_stack"]]


def test_plan_from_recording_folders(samples, sample_calibration):
    r = CliRunner().invoke(main, ["plan", str(samples / "box1"), str(samples / "box2"), "-c",
                                  str(sample_calibration), "-p", "lightest at the bottom", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["final_stack"] == ["box2", "box1"]


def test_plan_online_json(obs_file):
    r = CliRunner().invoke(main, ["plan", str(obs_file), "-p", "heaviest at the bottom", "--online", "--json"])
    assert r.exit_code == 0, r.output
    steps = json.loads(r.stdout)
    assert [s["revealed"] for s in steps] == ["box1", "box2", "box3", "box4", "box5"]
    assert steps[0]["actions"] == ["wait"]
    assert steps[-1]["final_stack"] == ["box1", "box4", "box3", "box5", "box2"]


def test_plan_with_current_stack(obs_file):
    r = CliRunner().invoke(main, ["plan", str(obs_file), "-p", "heaviest at the bottom", "--stack",
                                  "box1,box2", "--json"])
    assert json.loads(r.stdout)["actions"][0] == "unstack box2"


@pytest.mark.parametrize("content,msg", [
    ("{not json", "not valid JSON"),
    ("{}", "non-empty JSON list"),
    ('[{"box": "a"}, {"box": "a"}]', "appears twice"),
    ('[{"weight_kg": 1}]', "no 'box' name"),
    ('[{"box": "a", "weight_kg": "heavy"}]', "'weight_kg' must be a number"),
    ('[{"box": "a", "stability": 3}]', "in \\[0, 1\\]"),
    ('[{"box": "a", "size_m": [1, 2]}]', "three positive numbers"),
])
def test_plan_bad_measurement_json(tmp_path, content, msg):
    path = tmp_path / "obs.json"
    path.write_text(content)
    r = CliRunner().invoke(main, ["plan", str(path), "-p", "weight"])
    assert r.exit_code == 1
    assert "Traceback" not in r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "obs.json" in lines[0]
    import re

    assert re.search(msg, lines[0])


@pytest.mark.parametrize("args,msg", [
    (["-p", "make it pretty"], "cannot read preference"),
    (["-p", "weight", "--planner", "nope"], "unknown planner"),
    (["-p", "weight", "--stack", "box9"], "unknown box"),
])
def test_plan_bad_arguments(obs_file, args, msg):
    r = CliRunner().invoke(main, ["plan", str(obs_file)] + args)
    assert r.exit_code in (1, 2) and msg in r.stderr and "Traceback" not in r.output


def test_plan_needs_values_offline(tmp_path):
    path = tmp_path / "obs.json"
    path.write_text('[{"box": "a", "weight_kg": 1.0}, {"box": "b", "weight_kg": null}]')
    r = CliRunner().invoke(main, ["plan", str(path), "-p", "weight"])
    assert r.exit_code == 1 and "b (weight)" in r.stderr and "obs.json" in r.stderr
