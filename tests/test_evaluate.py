"""Evaluation: metrics on hand-made episodes, the physics oracle against data generation, a tiny
end-to-end run with the rule-based planner, resuming, invalid answers and bad settings."""

from __future__ import annotations

import json

import pytest

from hiddenprops import planning
from hiddenprops.records import Action, Plan
from hiddenprops.sim import evaluate as ev
from hiddenprops.sim.evaluate import (Oracle, best_achievable, episode_specs, markdown_table,
                                      max_actions, run_episode, summarize)
from hiddenprops.sim.orders import simulate_orders
from hiddenprops.sim.paraphrases import PAPER_PREFERENCES, paraphrases
from hiddenprops.preferences import parse_preference, preference_score
from hiddenprops.sim.scene import sample_scene
from test_bad_input import assert_clean_error, run_cli, snapshot


def episode(pref, k, success, rel, actions=3, latency=0.01):
    return {"preference": pref, "boxes": k, "success": success, "relative_score": rel if success else None,
            "actions": actions, "latency_s": latency, "invalid_answers": 0}


def test_metrics_on_hand_made_episodes():
    eps = [episode("weight", 3, False, None),          # the stack fell
           episode("weight", 3, True, 1.0),            # perfect
           episode("weight", 3, True, 0.5, actions=6),  # half the best score
           episode("size", 4, True, 0.8)]
    s = summarize(eps)
    w = s["weight"]["3"]
    assert w["success_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert w["preference_score"] == pytest.approx(0.75)
    assert w["success_scaled"] == pytest.approx(0.5, abs=1e-4)
    assert w["episodes"] == 3 and w["mean_actions"] == pytest.approx(4.0)
    assert s["size"]["all"]["success_rate"] == 1.0
    table = markdown_table({"rule-based": s}, [3, 4])
    assert "| weight | rule-based | 0.67 / 0.75 / 0.50 | - |" in table
    # no success at all: the paper's "-" for the score
    assert summarize([episode("size", 3, False, None)])["size"]["3"]["preference_score"] is None


def test_episodes_are_spread_equally_over_preferences_and_box_counts():
    specs = episode_specs(40, [3, 4, 5, 6], seed=0)
    pairs = [(s.preference, s.boxes) for s in specs]
    assert len(set(pairs)) == 20 and all(pairs.count(p) == 2 for p in set(pairs))
    assert {s.preference for s in specs} == set(PAPER_PREFERENCES)


def test_the_oracle_reproduces_data_generation_physics():
    scene = sample_scene(3, 4)
    ref = simulate_orders(scene)
    oracle = Oracle(scene)
    for o in ref.orders:
        assert oracle.stands(o.order) is o.stood
    assert oracle.placements == ref.placements
    pref = parse_preference("weight")
    order, score = best_achievable(scene, pref, Oracle(scene))
    truth = scene.observations()
    assert score == max(preference_score(o, pref, truth) for o in ref.stable_orders)
    assert order in ref.stable_orders


def test_end_to_end_with_the_rule_based_planner(tmp_path):
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 10, "--boxes", 3, "--seed", 1,
                "--out", tmp_path / "run", "-j", 1)
    assert r.exit_code == 0, r.output
    run = tmp_path / "run"
    for name in ("episodes.jsonl", "summary.json", "table.md", "table.csv", "preferences.png", "config.json"):
        assert (run / name).is_file(), name
    eps = [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]
    assert sorted(e["episode"] for e in eps) == list(range(10))
    summary = json.loads((run / "summary.json").read_text())
    assert set(summary) == set(PAPER_PREFERENCES)
    for e in eps:
        assert e["preference_text"] in paraphrases(e["preference"], "heldout")
        assert e["best_score"] >= 0.4
        assert e["actions"] <= max_actions(3)
        if e["success"]:
            pref = parse_preference(e["preference"])
            score = preference_score(e["final_stack"], pref, sample_scene(3, e["scene_seed"]).observations())
            assert e["relative_score"] == pytest.approx(score / e["best_score"], abs=1e-5)
    assert "| weight & stability | rule-based |" in r.stdout
    # held-out generated phrasings: the rule parser refuses many (an invalid decision, nothing
    # moves); where it reads the text right the rule-based planner plans exactly
    refused = 0
    for e in eps:
        try:
            read = parse_preference(e["preference_text"]).name
        except Exception:
            read = None
        if read is None:  # every decision refused: nothing moved
            refused += 1
            assert e["invalid_answers"] == e["decisions"] and not e["success"] and e["actions"] == 0
        elif read == e["preference"] and e["success"]:
            assert e["relative_score"] == 1.0
    assert refused < len(eps)


def test_phrasings_file(tmp_path):
    """--phrasings: episode i uses entry i mod N, scored on the entry's canonical preference."""
    entries = [{"text": "heaviest at the bottom", "preference": "weight"},
               {"text": "biggest boxes at the bottom", "preference": "size"},
               {"text": "lightest at the bottom", "preference": "weight ascending"}]
    f = tmp_path / "p.json"
    f.write_text(json.dumps(entries))
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 9, "--boxes", 3, "--seed", 1,
                "--out", tmp_path / "run", "-j", 1, "--phrasings", f)
    assert r.exit_code == 0, r.output
    eps = [json.loads(line) for line in (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()]
    for e in eps:
        assert e["preference_text"] == entries[e["episode"] % 3]["text"]
        assert e["preference"] == entries[e["episode"] % 3]["preference"]
    # the rule-based planner reads these texts and knows every value in the end
    assert sum(e["success"] for e in eps) >= 7
    assert all(e["relative_score"] == 1.0 for e in eps if e["success"])
    # a file with an unknown preference or an empty text names the entry; nothing is written
    for bad, problem in (([{"text": "x", "preference": "colour"}], "entry 0: unknown preference"),
                         ([entries[0], {"text": " ", "preference": "weight"}], "entry 1 has an empty")):
        f.write_text(json.dumps(bad))
        r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 1, "--out", tmp_path / "new",
                    "--phrasings", f)
        assert r.exit_code == 1 and problem in r.stderr and r.stderr.count("\n") == 1, r.output
        assert not (tmp_path / "new").exists()


def test_rerun_resumes_without_redoing_episodes(tmp_path, monkeypatch):
    out = tmp_path / "run"
    ev.evaluate("rule-based", out, 5, [3], seed=2, progress=False)
    first = (out / "episodes.jsonl").read_text().splitlines()
    # an interruption cut the last line short
    (out / "episodes.jsonl").write_text("\n".join(first[:4]) + "\n" + first[4][:30])
    ran = []
    real = ev.run_episode
    monkeypatch.setattr(ev, "run_episode", lambda p, s: ran.append(s.index) or real(p, s))
    ev.evaluate("rule-based", out, 8, [3], seed=2, progress=False)
    assert ran == [4, 5, 6, 7]
    lines = (out / "episodes.jsonl").read_text().splitlines()
    assert lines[:4] == first[:4] and len(lines) == 8
    redone, original = json.loads(lines[4]), json.loads(first[4])
    redone.pop("latency_s"), original.pop("latency_s")
    assert redone == original  # redone the same way (only the timing differs)


class Babbler(planning.Planner):
    """Answers something illegal first, then like the rule-based planner."""

    name = "babbler"

    def __init__(self):
        from planners.rule_based import RuleBasedPlanner
        self.inner, self.calls = RuleBasedPlanner(), 0

    def plan(self, request):
        self.calls += 1
        if self.calls == 2:
            from hiddenprops.errors import PlannerOutputError
            raise PlannerOutputError("no action in the answer")
        if self.calls == 3:
            return Plan([Action("unstack", "box9")], [])  # an illegal move
        return self.inner.plan(request)


def test_invalid_answers_are_counted_and_never_executed():
    spec = episode_specs(1, [3], seed=3)[0]
    e = run_episode(Babbler(), spec)
    assert e["invalid_answers"] == 2
    assert [s.get("invalid") is not None for s in e["log"][:3]] == [False, True, True]
    assert e["success"]  # the extra questions after the reveals let it finish


def test_other_settings_in_the_same_folder_are_refused(tmp_path):
    out = tmp_path / "run"
    assert run_cli("evaluate", "--scenes", 2, "--boxes", 3, "--out", out, "-j", 1).exit_code == 0
    before = snapshot(tmp_path)
    r = run_cli("evaluate", "--scenes", 2, "--boxes", 4, "--out", out, "-j", 1)
    assert_clean_error(r, str(out), "other settings", tmp_path)
    assert snapshot(tmp_path) == before


def test_a_damaged_episode_file_is_reported_with_its_line(tmp_path):
    out = tmp_path / "run"
    assert run_cli("evaluate", "--scenes", 3, "--boxes", 3, "--out", out, "-j", 1).exit_code == 0
    lines = (out / "episodes.jsonl").read_text().splitlines()
    lines[1] = "{broken"
    (out / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    r = run_cli("evaluate", "--scenes", 3, "--boxes", 3, "--out", out, "-j", 1)
    assert_clean_error(r, ["episodes.jsonl", "line 2"], "not a JSON episode", tmp_path)


def test_force_starts_over_and_a_file_is_refused(tmp_path):
    out = tmp_path / "run"
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 2, "--boxes", 3, "--seed", 1,
                "--out", out, "-j", 1)
    assert r.exit_code == 0, r.output
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 2, "--boxes", 3, "--seed", 2,
                "--out", out, "-j", 1)
    assert r.exit_code == 1 and "--force to start over" in r.stderr
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 2, "--boxes", 3, "--seed", 2,
                "--out", out, "-j", 1, "--force")
    assert r.exit_code == 0, r.output
    assert json.loads((out / "config.json").read_text())["seed"] == 2
    eps = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert [e["episode"] for e in eps] == [0, 1] and all(e["scene_seed"] >= 1_002_000_000 for e in eps)
    (tmp_path / "f").write_text("x")
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 1, "--out", tmp_path / "f")
    assert r.exit_code == 1 and "is a file" in r.stderr and (tmp_path / "f").read_text() == "x"


def test_dataset_force_onto_a_folder_leaves_nothing(tmp_path):
    (tmp_path / "d").mkdir()
    r = run_cli("dataset", "build", "--scenes", 1, "--boxes", 3, "--out", tmp_path / "d", "--force")
    assert r.exit_code == 1 and "is a folder" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_progress_lines_when_stderr_is_not_a_terminal():
    import io

    from hiddenprops.progress import Progress

    log = io.StringIO()  # not a terminal: plain lines, at most one per interval, and the last
    with Progress(5, "evaluate", "episodes", interval=3600, stream=log) as p:
        for _ in range(5):
            p.update(1)
    lines = log.getvalue().splitlines()
    assert lines == [lines[0]] and lines[0].startswith("evaluate: 5/5 episodes")
    log = io.StringIO()
    with Progress(3, "dataset build", "scenes", interval=0, stream=log) as p:
        p.update(1)
    assert log.getvalue().startswith("dataset build: 1/3 scenes,") and "left" in log.getvalue()


def test_table_legend_and_coverage_note(tmp_path):
    r = run_cli("evaluate", "--planner", "rule-based", "--scenes", 2, "--boxes", "3-4", "--out",
                tmp_path / "run", "-j", 1)
    assert r.exit_code == 0, r.output
    assert "Each cell: success rate / preference score" in (tmp_path / "run" / "table.md").read_text()
    assert "note: 2 episodes cover 2 of the 5 preferences (footprint, size)" in r.stderr


def test_sim_scenes_and_orders_say_what_they_print(tmp_path):
    scene = tmp_path / "s.json"
    r = run_cli("sim", "scenes", "--boxes", 3, "--seed", 7, "--out", scene)
    assert r.exit_code == 0, r.output
    assert "geometric stability score" in r.stdout and "prompt stability" in r.stdout
    assert " 1 objects" not in r.stdout
    r = run_cli("sim", "orders", scene)
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("  ")]
    assert len(lines) == 6  # every one of the 3! orders, stood or fell
    for ln in lines:
        assert ln.startswith("  stood: ") or ("  fell:  " in ln and "at placement" in ln)
