"""The reading adapter shipped for llm-sort: the file its card describes, and what it reads on
phrasings written apart from the generator and outside the rule parser's lexicon
(tests/data/outside_lexicon.json, 40 phrasings with their meaning).  Right or refused is the goal;
the thresholds below are the measured levels (docs/planning.md), so a worse reader fails."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import pytest

from hiddenprops.planning import plan_offline
from hiddenprops.preferences import PreferenceError, from_canonical, parse_preference
from hiddenprops.records import PlanRequest
from hiddenprops.sim.scene import sample_scene
from planners.llm_sort import DEFAULT_READING_ADAPTER, LLMSortPlanner, ReadingRefused
from planners.rule_based import RuleBasedPlanner

CASES = json.loads((Path(__file__).parent / "data" / "outside_lexicon.json").read_text())


def test_the_reader_is_the_one_its_card_describes():
    weights = DEFAULT_READING_ADAPTER / "adapter_model.safetensors"
    card = (DEFAULT_READING_ADAPTER / "README.md").read_text()
    listed = re.search(r"SHA-256 `([0-9a-f]{64})`", card).group(1)
    assert hashlib.sha256(weights.read_bytes()).hexdigest() == listed
    assert weights.stat().st_size <= 25e6
    info = json.loads((DEFAULT_READING_ADAPTER / "training.json").read_text())
    assert info["prompt_format"] == "reading" and info["model"] in ("smollm2", None)
    assert "hiddenprops dataset readings" in card and "hiddenprops finetune" in card


@pytest.fixture(scope="module")
def reader():
    return LLMSortPlanner(device="cpu")  # SmolLM2 + the shipped reader, parser first, its min_p 0.97, checked


def test_the_parser_never_misreads_these(reader):
    for c in CASES:
        try:
            got = parse_preference(c["text"]).name
        except PreferenceError:
            continue
        assert got == c["preference"], c


def test_llm_sort_reads_right_or_refuses_outside_the_lexicon(reader):
    right = wrong = refused = 0
    for c in CASES:
        try:
            name, _, _ = reader.read(c["text"])
        except ReadingRefused:
            refused += 1
            continue
        right += name == c["preference"]
        wrong += name != c["preference"]
    assert right + wrong + refused == len(CASES) == 40
    assert right >= 36            # 36 measured (session 16: 35 by the parser, 1 by the model; the session-15 reader 37)
    assert wrong == 0             # 0 measured with the defaults (session 17 reader at 0.9; session 22 reader at its 0.97)


def test_plan_for_a_text_only_the_model_reads(reader):
    # (session 16: "prioritize weight, then size" is read right at p = 0.88-0.90, at the edge of
    # min_p 0.9; this text of set 12 is read at p = 0.99)
    text = "The smaller the bottom face's area, the lower the box goes."
    with pytest.raises(PreferenceError):
        parse_preference(text)
    scene = sample_scene(5, 424242)
    boxes = list(scene.observations().values())
    plan = plan_offline(reader, boxes, None, text=text)
    assert plan.reading == "footprint ascending" and plan.reading_p >= 0.97 and plan.reading_by == "model"
    want = RuleBasedPlanner().plan(PlanRequest(boxes, [], from_canonical("footprint ascending")))
    assert plan.final_stack == want.final_stack


def test_llm_sort_on_163_unseen_phrasings_is_right_or_refused(reader):
    """The hand-written phrasings (their wording apart from the generator) and the 40 outside the
    lexicon: llm-sort with its defaults reads at least 90 % right and misreads at most 2 %."""
    from test_parser_phrasings import CASES

    texts = [(t, w) for cases in CASES.values() for t, w in cases if w is not None]
    texts += [(c["text"], c["preference"]) for c in CASES_OUTSIDE]
    assert len(texts) >= 150
    right = wrong = 0
    for text, want in texts:
        try:
            name, _, _ = reader.read(text)
        except ReadingRefused:
            continue
        right += name == want
        wrong += name != want
    assert right >= 0.90 * len(texts), (right, len(texts))
    assert wrong <= 0.02 * len(texts), (wrong, len(texts))


CASES_OUTSIDE = CASES


def test_the_reader_answers_unclear_and_llm_sort_refuses_most_blind_traps(reader):
    """200 texts with no single reading, written apart from the project (tests/data/
    blind_traps_16.json, trained on by no shipped reader): the shipped reader can answer "unclear",
    its training.json names min_p 0.97 (the probability it was chosen at, session 22), and llm-sort
    acts on at most 5 of them (3 measured in session 22; 5 with the session-17 reader at min_p 0.9,
    3 of those by the parser's negation convention; 23 in session 16, before the reading check
    refused texts that take their rule back, leave it open, hold under a condition or ask for no
    order)."""
    assert reader.unclear and "unclear" in reader.choices and reader.min_p == 0.97
    traps = json.loads((Path(__file__).parent / "data" / "blind_traps_16.json").read_text())
    assert len(traps) == 200 and all(t["preference"] is None for t in traps)
    acted = 0
    for t in traps:
        try:
            reader.read(t["text"])
        except ReadingRefused:
            continue
        acted += 1
    assert acted <= 5, acted


def test_a_misspelt_text_is_planned_when_the_mended_text_reads_alike_to_both(tmp_path):
    """The parser refuses "heavist on botom" (it never guesses); llm-sort mends the two words, the
    parser and the shipped reader both read the mended text as weight, and `plan` says so."""
    from click.testing import CliRunner

    from hiddenprops.cli import main

    text = "pls heavist on botom, ligthest on top"
    with pytest.raises(PreferenceError, match="did you mean 'bottom'"):
        parse_preference(text)
    scene = sample_scene(4, 777)
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([b.to_dict() for b in scene.observations().values()]))
    r = CliRunner().invoke(main, ["plan", str(obs), "-p", text, "--planner", "llm-sort", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["preference"] == "weight" and out["reading_by"] == "spelling"
    assert out["reading_text"] == "pls heaviest on bottom, lightest on top"
    weights = {b.box: b.weight_kg for b in scene.observations().values()}
    assert out["final_stack"] == sorted(weights, key=weights.get, reverse=True)
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("read as: weight (heaviest at the bottom) (by the rule parser and the llm-sort model")
    assert "spelling mended" in line


@pytest.mark.parametrize("labelled, traps, least_right, most_wrong, most_acted", [
    # the shipped reader (session 22, stage 4; min_p 0.97) with session 23's final code; sets 14 to
    # 24 and their traps were trained on by it (their rows keep a worse reader or check from passing
    # unseen). Before, with the session-17 reader: set 14 108 / 0 / 1, 15 99 / 0 / 11, 16 94 / 1 / 3,
    # 17 64 / 1 / 1, 18 104 / 0 / 4, 19 111 / 1 / 6, 20 138 / 1 / 8, 21 126 / 0 / 5, 22 98 / 2 / 9
    # (right / wrong / traps acted on)
    ("fresh_phrasings_14.json", "blind_traps_17.json", 128, 1, 2),   # 132 / 0 / 0
    ("fresh_phrasings_15.json", "blind_traps_18.json", 116, 1, 8),   # 120 / 0 / 6
    ("fresh_phrasings_16.json", "blind_traps_19.json", 126, 1, 5),   # 130 / 0 / 3
    ("fresh_phrasings_17.json", "blind_traps_20.json", 115, 1, 2),   # 119 / 0 / 0
    ("fresh_phrasings_18.json", "blind_traps_21.json", 116, 1, 4),   # 120 / 0 / 2
    ("fresh_phrasings_19.json", "blind_traps_22.json", 117, 1, 6),   # 121 / 0 / 4
    ("fresh_phrasings_20.json", "blind_traps_23.json", 140, 1, 8),   # 144 / 0 / 6
    # sets 21 and 22: the dev sets of the stage-3 choice; set 23 measured blind once (stage 3 at 0.97: 121 / 1 / 9),
    # then it chose five reading checks; set 24 chose stage 3 (109 / 1 / 8); all four trained on by stage 4
    ("fresh_phrasings_21.json", "blind_traps_24.json", 131, 1, 6),   # 135 / 0 / 4
    ("fresh_phrasings_22.json", "blind_traps_25.json", 113, 2, 7),   # 117 / 1 / 5
    ("fresh_phrasings_23.json", "blind_traps_26.json", 121, 2, 8),   # 125 / 1 / 6
    ("fresh_phrasings_24.json", "blind_traps_27.json", 112, 1, 9),   # 116 / 0 / 7
    # set 25: measured blind once, it chose this reader (100 / 1 / 8); not trained on
    ("fresh_phrasings_25.json", "blind_traps_28.json", 99, 1, 10),   # 103 / 0 / 8
    # sets 26-29 (session 23), each measured blind once with the code of its time, then dev for the
    # checks chosen after it; none trained on. Measured: 26 107 / 3 / 6, 27 117 / 1 / 6, 28 107 / 5 / 7,
    # 29 111 / 1 / 4 (the final code)
    ("fresh_phrasings_26.json", "blind_traps_29.json", 103, 1, 7),   # 107 / 0 / 5
    ("fresh_phrasings_27.json", "blind_traps_30.json", 113, 1, 7),   # 117 / 0 / 5
    ("fresh_phrasings_28.json", "blind_traps_31.json", 103, 4, 9),   # 107 / 3 / 7
    ("fresh_phrasings_29.json", "blind_traps_32.json", 107, 2, 6),   # 111 / 1 / 4
])
def test_llm_sort_on_the_later_blind_sets_and_their_traps(reader, labelled, traps, least_right, most_wrong,
                                                          most_acted):
    """Sets 14 to 29 (150 labelled texts each) and their 100 trap texts each, written by helpers
    that read nothing of the project.  Set 14 was measured once after the reader was chosen (93
    right, 1 wrong, 12 traps), set 15 once at the session's end (91, 3, 15), set 16 once in session
    18 (94, 1, 7); each then chose some of the reading checks, so these are the levels after that,
    kept so that a worse reader or check fails."""
    data = Path(__file__).parent / "data"
    right = wrong = 0
    for c in json.loads((data / labelled).read_text()):
        try:
            name, _, _ = reader.read(c["text"])
        except ReadingRefused:
            continue
        right += name == c["preference"]
        wrong += name != c["preference"]
    assert right >= least_right and wrong <= most_wrong, (right, wrong)
    acted = 0
    for t in json.loads((data / traps).read_text()):
        try:
            reader.read(t["text"])
        except ReadingRefused:
            continue
        acted += 1
    assert acted <= most_acted, acted
