"""Dataset: targets, online episodes, paraphrase split, JSONL + card, and failing writes."""

from __future__ import annotations

import errno
import itertools
import json

import numpy as np
import pytest

from hiddenprops.preferences import parse_preference, phi
from hiddenprops.prompt import parse_actions
from hiddenprops.records import BoxObservation
from hiddenprops.sim import dataset as dataset_mod
from hiddenprops.sim.dataset import (MIN_BEST_SCORE, best_stable, build_dataset, online_episode,
                                     scene_samples)
from hiddenprops.sim.orders import OrderResult, OrdersResult, simulate_orders
from hiddenprops.sim.paraphrases import HELD_OUT, TEMPLATES, canonical, paraphrases
from hiddenprops.sim.scene import SceneError, sample_scene
from hiddenprops.stacking import apply_all, new_state
from test_bad_input import assert_clean_error, run_cli, snapshot

BOXES = {  # weights 3 > 2 > 1 kg; stability 0.9 / 0.1 / 0.5; sizes make size order c > a > b
    "a": BoxObservation("a", 3.0, None, 0.9, (0.30, 0.30, 0.20)),
    "b": BoxObservation("b", 2.0, None, 0.1, (0.20, 0.20, 0.20)),
    "c": BoxObservation("c", 1.0, None, 0.5, (0.40, 0.40, 0.20)),
}


def fake_orders(fallen=()) -> OrdersResult:
    """All 6 orders of a, b, c; those starting with a prefix in ``fallen`` fell there."""
    orders, stood = [], set()
    for o in itertools.permutations("abc"):
        at = next((len(f) - 1 for f in fallen if o[:len(f)] == f), None)
        orders.append(OrderResult(o, at is None, at))
        stood.update(o[:j + 1] for j in range(3 if at is None else at))
    return OrdersResult("fake", False, 0, orders, stood)


def test_target_is_the_best_scoring_stack_that_stood():
    pref = parse_preference("heaviest at the bottom")
    assert best_stable(fake_orders(), pref, BOXES) == (("a", "b", "c"), 1.0)
    # a-b-c fell at its second placement: the best of the rest
    target, score = best_stable(fake_orders([("a", "b")]), pref, BOXES)
    stood = [o for o in itertools.permutations("abc") if o[:2] != ("a", "b")]
    assert score == pytest.approx(max(1 - phi(o, pref, BOXES) for o in stood))
    assert target[:2] != ("a", "b")
    assert best_stable(fake_orders([("a",), ("b",), ("c",)]), pref, BOXES) is None


def replay(steps, boxes):
    state = new_state(boxes)
    for obs, current, actions in steps:
        assert list(state.stack) == current
        acts = parse_actions(", ".join(actions), state)
        state = apply_all(state, [a for a in acts if a.kind != "wait"])
    return list(state.stack)


def test_online_episode_waits_stacks_and_restacks_to_the_target():
    pref = parse_preference("heaviest at the bottom")
    steps = online_episode(fake_orders(), pref, BOXES, ["b", "c", "a"])
    answers = [s[2] for s in steps]
    # b alone: wait; b and c known: b (2 kg) under c (1 kg); a (3 kg) arrives: take both off
    assert answers == [["wait"], ["stack b", "stack c"], ["unstack c", "unstack b", "stack a",
                                                          "stack b", "stack c"]]
    assert replay(steps, BOXES) == ["a", "b", "c"]
    # what the robot is told: unrevealed boxes have no weight or stability, sizes are visible
    first_obs = {o.box: o for o in steps[0][0]}
    assert first_obs["b"].weight_kg == 2.0 and first_obs["a"].weight_kg is None
    assert first_obs["a"].size_m == BOXES["a"].size_m


def test_online_episode_only_uses_stacks_that_stood():
    pref = parse_preference("heaviest at the bottom")
    # b under c fell in simulation: with b and c known the stack must be c, b
    orders = fake_orders([("b", "c"), ("a", "b")])
    steps = online_episode(orders, pref, BOXES, ["b", "c", "a"])
    assert steps[1][2] == ["stack c", "stack b"]
    for obs, current, actions in steps:
        assert not current or tuple(current) in orders.stood
    final = replay(steps, BOXES)
    # c-b-a and a-c-b both score 1/3; from c-b one stack reaches c-b-a, so the episode ends there
    assert 1 - phi(final, pref, BOXES) == pytest.approx(best_stable(orders, pref, BOXES)[1])
    assert final == ["c", "b", "a"]


def test_visible_preferences_are_planned_at_the_first_reveal():
    pref = parse_preference("biggest at the bottom")
    steps = online_episode(fake_orders(), pref, BOXES, ["b", "a", "c"])
    assert steps[0][2] == ["stack c", "stack a", "stack b"]
    assert [s[2] for s in steps[1:]] == [["wait"], ["wait"]]


def test_every_hand_written_paraphrase_reads_back_as_its_preference():
    """The hand-written paraphrases are the rule parser's test set."""
    for name, texts in TEMPLATES.items():
        assert len(texts) > HELD_OUT
        for t in texts:
            assert parse_preference(t).name == name, t
    for name in TEMPLATES:
        train, held = paraphrases(name, "train"), paraphrases(name, "heldout")
        assert not set(train) & set(held) and held and train  # from the generator now
    assert canonical("weight and size") == "weight & size"
    assert canonical("weight ascending") == "weight ascending"
    assert canonical("lightest at the bottom") == "weight ascending"
    with pytest.raises(Exception, match="cannot|not a preference"):
        canonical("purple")


@pytest.fixture(scope="module")
def scenes_and_orders():
    scenes = [sample_scene(3, s) for s in (0, 1, 2)]
    return scenes, [simulate_orders(s) for s in scenes]


def test_samples_are_chat_messages_whose_answers_are_legal(scenes_and_orders):
    scenes, results = scenes_and_orders
    rng = np.random.default_rng(0)
    n_restack = 0
    for scene, res in zip(scenes, results):
        samples, _ = scene_samples(scene, res, list(TEMPLATES), "train", rng, episodes=3)
        for s in samples:
            assert [m["role"] for m in s.messages] == ["system", "user", "assistant"]
            assert s.meta["preference_text"] in paraphrases(s.meta["preference"], "train")
            assert s.meta["best_score"] >= MIN_BEST_SCORE
            state = new_state(scene.names, s.meta.get("stack", []))
            acts = parse_actions(s.messages[-1]["content"], state)
            n_restack += any(a.kind == "unstack" for a in acts)
            if s.meta["mode"] == "offline":
                assert [a.box for a in acts] == s.meta["target"]
                assert "unknown" not in s.messages[1]["content"]
    assert n_restack > 0


def test_whole_stack_samples_name_the_stack_the_moves_build(scenes_and_orders):
    """ranked-stack: the same episodes as ranked (same seed), each answer the whole stack that the
    ranked answer's moves build from the sample's current stack; waits stay waits."""
    scenes, results = scenes_and_orders
    changed = 0
    for scene, res in zip(scenes, results):
        moves_, _ = scene_samples(scene, res, list(TEMPLATES), "train", np.random.default_rng(1),
                                  episodes=2, prompt_format="ranked")
        whole, _ = scene_samples(scene, res, list(TEMPLATES), "train", np.random.default_rng(1),
                                 episodes=2, prompt_format="ranked-stack")
        assert len(moves_) == len(whole)
        for m, w in zip(moves_, whole):
            assert m.messages[1] == w.messages[1] and "whole stack" in w.messages[0]["content"]
            before = m.meta.get("stack", [])
            built = apply_all(new_state(scene.names, before),
                              parse_actions(m.messages[-1]["content"], new_state(scene.names, before)))
            answer = w.messages[-1]["content"]
            if answer == "wait":
                assert m.messages[-1]["content"] == "wait"
                continue
            acts = parse_actions(answer, new_state(scene.names, []))
            assert all(a.kind == "stack" for a in acts) and [a.box for a in acts] == list(built.stack)
            changed += answer != m.messages[-1]["content"]
    assert changed > 0


def test_dataset_file_and_card(tmp_path, scenes_and_orders):
    scenes, results = scenes_and_orders
    out = tmp_path / "d.jsonl"
    card = build_dataset(scenes, results, ["weight", "size", "weight & stability"], out, episodes=1)
    lines = out.read_text().splitlines()
    assert len(lines) == card.samples > 0
    rows = [json.loads(line) for line in lines]
    assert sum(card.per_preference.values()) == card.samples == sum(card.per_mode.values())
    assert card.per_mode["offline"] == sum(r["meta"]["mode"] == "offline" for r in rows)
    assert sum(card.answers.values()) == card.samples
    md = (tmp_path / "d.card.md").read_text()
    assert "weight & stability" in md and str(card.samples) in md
    assert json.loads((tmp_path / "d.card.json").read_text())["samples"] == card.samples
    held = {t for name in TEMPLATES for t in paraphrases(name, "heldout")}
    assert not any(r["meta"]["preference_text"] in held for r in rows)
    assert not list(tmp_path.glob("*.partial"))


def test_a_full_disk_leaves_no_complete_looking_file(tmp_path, scenes_and_orders, monkeypatch):
    scenes, results = scenes_and_orders
    out = tmp_path / "d.jsonl"

    real_open = open

    class FullDisk:
        """A real file that runs out of space after a few lines."""

        def __init__(self, *a, **k):
            self.f, self.n = real_open(*a, **k), 0

        def __enter__(self):
            return self

        def __exit__(self, *e):
            self.f.close()
            return False

        def write(self, text):
            self.n += 1
            if self.n > 3:
                raise OSError(errno.ENOSPC, "No space left on device")
            return self.f.write(text)

        def __getattr__(self, name):
            return getattr(self.f, name)

    monkeypatch.setattr(dataset_mod, "open", FullDisk, raising=False)
    with pytest.raises(SceneError, match="No space left"):
        build_dataset(scenes, results, ["weight"], out)
    assert list(tmp_path.iterdir()) == []  # the partial file was written, then removed


def test_cli_build_end_to_end_and_resume(tmp_path):
    out = tmp_path / "d.jsonl"
    r = run_cli("dataset", "build", "--scenes", 2, "--boxes", 3, "--seed", 5, "-p", "weight",
                "-p", "footprint", "--out", out, "-j", 1)
    assert r.exit_code == 0, r.output
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert {row["meta"]["preference"] for row in rows} == {"weight", "footprint"}
    assert len(list((tmp_path / "d.jsonl.cache").glob("*.json"))) == 2
    before = snapshot(tmp_path)
    r = run_cli("dataset", "build", "--scenes", 2, "--boxes", 3, "--out", out)
    assert_clean_error(r, str(out), "exists", tmp_path)
    assert snapshot(tmp_path) == before
    # --force with the cache rebuilds the same file without simulating again
    r = run_cli("dataset", "build", "--scenes", 2, "--boxes", 3, "--seed", 5, "-p", "weight",
                "-p", "footprint", "--out", out, "--force")
    assert r.exit_code == 0 and snapshot(tmp_path) == before


@pytest.mark.parametrize("args, names, problem", [
    (["-p", "colour"], ["colour"], "not a preference the dataset builder can phrase"),
    (["--out", "{tmp}/missing/d.jsonl"], ["missing"], "does not exist"),
    (["--out", "{tmp}/file/d.jsonl"], ["file"], "does not exist"),
])
def test_cli_build_bad_input(tmp_path, args, names, problem):
    (tmp_path / "file").write_text("not a folder")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "d.jsonl")]
    before = snapshot(tmp_path)
    r = run_cli("dataset", "build", "--scenes", 1, "--boxes", 3, *args)
    assert_clean_error(r, names, problem, tmp_path)
    assert snapshot(tmp_path) == before


# --- best first (no all-orders simulation) ---------------------------------------------------------

PREFS = ["weight", "size ascending", "weight & stability"]


def test_best_first_equals_the_exhaustive_build(tmp_path, scenes_and_orders):
    """Simulating orders best first until one stands gives the very samples that simulating all
    K! orders gives (same placement noise per partial stack), with fewer placements."""
    from hiddenprops.sim.dataset import build_dataset_best_first

    scenes, results = scenes_and_orders
    build_dataset(scenes, results, PREFS, tmp_path / "all.jsonl", episodes=2, seed=4)
    build_dataset_best_first(scenes, PREFS, tmp_path / "bf.jsonl", episodes=2, seed=4, jobs=1,
                             progress=False)
    assert (tmp_path / "all.jsonl").read_bytes() == (tmp_path / "bf.jsonl").read_bytes()
    assert (tmp_path / "all.card.md").read_text().replace("all.jsonl", "x") == \
        (tmp_path / "bf.card.md").read_text().replace("bf.jsonl", "x")


def test_best_first_build_resumes_from_its_cache(tmp_path, monkeypatch):
    from hiddenprops.sim.dataset import build_dataset_best_first

    scenes = [sample_scene(3, s) for s in (5, 6, 7)]
    ref = build_dataset_best_first(scenes, PREFS, tmp_path / "ref.jsonl", jobs=1, progress=False)
    real = dataset_mod._scene_job
    calls = []

    def flaky(args):
        calls.append(args[0])
        if args[0] == 2 and len(calls) == 3:
            raise KeyboardInterrupt  # the build is interrupted at the third scene
        return real(args)

    monkeypatch.setattr(dataset_mod, "_scene_job", flaky)
    out = tmp_path / "d.jsonl"
    with pytest.raises(KeyboardInterrupt):
        build_dataset_best_first(scenes, PREFS, out, jobs=1, cache_dir=tmp_path / "cache", progress=False)
    assert not out.exists() and len(list((tmp_path / "cache").glob("samples-*.json"))) == 2
    calls.clear()
    card = build_dataset_best_first(scenes, PREFS, out, jobs=1, cache_dir=tmp_path / "cache", progress=False)
    assert calls == [2]  # only the missing scene was simulated
    assert out.read_bytes() == (tmp_path / "ref.jsonl").read_bytes() and card.samples == ref.samples


def test_wait_only_where_fewer_than_two_are_known_or_nothing_changes(tmp_path, scenes_and_orders):
    from hiddenprops.sim.dataset import build_dataset_best_first

    scenes, _ = scenes_and_orders
    card = build_dataset_best_first(scenes, PREFS, tmp_path / "d.jsonl", jobs=1, progress=False)
    rows = [json.loads(line) for line in (tmp_path / "d.jsonl").read_text().splitlines()]
    for r in rows:
        m = r["meta"]
        if m["mode"] != "online":
            continue
        assert (r["messages"][-1]["content"] == "wait") == m["answer"].startswith("wait")
        if m["answer"] == "wait: fewer than two boxes known":
            assert m["step"] < m["boxes"] - 1
    assert sum(card.per_reveal.values()) == sum(1 for r in rows if r["meta"]["mode"] == "online")
    assert "Online answers per reveal" in (tmp_path / "d.card.md").read_text()


def test_text_per_step_varies_the_phrasing_not_the_answers(scenes_and_orders):
    """--text-per-step: each online step's sample may carry another phrasing of the preference,
    always one that needs the same properties (so the known boxes, and the answers, are those of
    the episode's first phrasing: replayed here with online_episode)."""
    from hiddenprops.preferences import from_canonical, needed_keys, reading

    scenes, results = scenes_and_orders
    varied = 0
    for scene, res in zip(scenes, results):
        samples, _ = scene_samples(scene, res, list(TEMPLATES), "train", np.random.default_rng(2),
                                   episodes=2, text_per_step=True)
        episodes: dict = {}
        for s in samples:
            if s.meta["mode"] == "online":
                episodes.setdefault((s.meta["preference"], s.meta["episode"]), []).append(s)
        assert episodes
        for (pref, _), steps in episodes.items():
            texts = [s.meta["preference_text"] for s in steps]
            assert all(t in paraphrases(pref, "train") for t in texts)
            assert all(f"Preference: {t}" in s.messages[1]["content"] for s, t in zip(steps, texts))
            assert {needed_keys(reading(t)) for t in texts} == {needed_keys(reading(texts[0]))}
            varied += len(set(texts)) > 1
            replay = online_episode(res, from_canonical(pref), scene.observations(),
                                    steps[-1].meta["revealed"], texts[0])
            assert [", ".join(a) for _, _, a in replay] == [s.messages[-1]["content"] for s in steps]
    assert varied >= 5


def test_plain_split_shows_each_preference_in_its_one_fixed_sentence(scenes_and_orders):
    """--split plain: every sample of a preference carries the sentence the fine-tuned planner is
    shown for that reading (which the parser reads back as it), and its online answers are those
    of the episode replayed with that sentence."""
    from hiddenprops.preferences import from_canonical
    from hiddenprops.prompt import plain_wording

    scenes, results = scenes_and_orders
    for scene, res in zip(scenes, results):
        plain, _ = scene_samples(scene, res, list(TEMPLATES), "plain", np.random.default_rng(4), episodes=2)
        assert len({s.meta["preference"] for s in plain} & set(TEMPLATES)) >= 5  # some may be skipped
        episodes: dict = {}
        for s in plain:
            said = plain_wording(s.meta["preference"])
            assert s.meta["preference_text"] == said and f"Preference: {said}\n" in s.messages[1]["content"]
            assert parse_preference(said).name == s.meta["preference"]
            if s.meta["mode"] == "online":
                episodes.setdefault((s.meta["preference"], s.meta["episode"]), []).append(s)
        for (pref, _), steps in episodes.items():
            replay = online_episode(res, from_canonical(pref), scene.observations(),
                                    steps[-1].meta["revealed"], plain_wording(pref))
            assert [", ".join(a) for _, _, a in replay] == [s.messages[-1]["content"] for s in steps]
    assert paraphrases("weight & stability", "plain") == ["heaviest and most stable at the bottom"]
