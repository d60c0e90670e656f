"""The clause-by-clause reading generator (hiddenprops.sim.compose): its labels are the meaning
of its texts, checked against hand-read sentences and against the rule parser wherever the
parser reads a text."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from hiddenprops.preferences import all_readings, reading
from hiddenprops.sim import compose
from hiddenprops.sim.compose import SINGLE, _Key, composed_pairs
from hiddenprops.sim.phrasings import HELDOUT_WORDS, _words


class _First:
    """A stand-in random source: every choice takes the first option, every coin gives ``u``."""

    def __init__(self, u: float):
        self.u = u

    def random(self):
        return self.u

    def randrange(self, n):
        return 0


@pytest.mark.parametrize("template, key, descending, u, want", [
    ("orient-range", "weight", True, 0.1, "Bottom to top: heavy to light"),
    # read from the top, heavy comes first: the heavy box is on top
    ("orient-range", "weight", False, 0.9, "Top down: heavy to light"),
    ("range-orient", "size", False, 0.9, "go big to small from the top down"),
    ("relation", "stability", False, 0.1, "each box should be more stable than the one below it"),
    ("relation", "stability", True, 0.9, "each box should be more stable than the one above it"),
    ("relation-noun", "footprint", False, 0.0, "each box should have more base area than the one below it"),
    ("negated-relation", "weight", True, 0.1, "never put a lighter box under a heavier one"),
    ("negated-relation", "weight", False, 0.5, "never put a lighter box on a heavier one"),
    ("negated-with", "size", True, 0.9, "don't let any smaller box sit below a bigger one"),
    ("placing", "footprint", True, 0.1, "start the tower with the widest box and end with the narrowest one"),
    ("trend", "stability", False, 0.1, "bottom to top, the boxes should get more stable and more stable"),
    ("trend", "weight", True, 0.9, "weight should shrink as you go up"),
    ("comparative", "weight", True, 0.1, "the more it weighs, the lower it goes"),
    ("comparative", "stability", True, 0.9, "the more the contents move, the higher it goes"),
    ("sort", "size", True, 0.1, "sort by volume descending, from the floor"),
    ("sort", "weight", True, 0.1, "sort by weight descending, from the floor"),
    ("carry", "weight", False, 0.0, "the lightest box should carry the others"),
    ("keep", "footprint", True, 0.1, "keep narrow boxes off the bottom"),
    # the box below is the one compared: heavier below, heaviest at the bottom
    ("rest-on", "weight", True, 0.1, "a box may only rest on a box that is heavier than it"),
    ("rest-on", "weight", True, 0.7, "a box may only rest on a box that is no lighter than it"),
    ("rest-on", "stability", False, 0.1, "a box may only rest on a box whose contents move more than its own"),
    ("never-rest", "size", True, 0.1, "a box must never rest on a smaller one"),
    ("slots", "weight", True, 0.1,
     "bottom slot: the heaviest box. second from the floor: the next heaviest. top: the lightest box"),
    ("spec", "weight", False, 0.1, "spec: mass shall increase monotonically with height in the stack"),
    ("analogy", "weight", False, 0.9, "like an upside-down pyramid by weight"),
    # read from the top, the widest base comes first: it is on top
    ("noun-range", "footprint", False, 0.1, "Top down: largest base area to smallest base area"),
])
def test_each_shape_says_its_label(template, key, descending, u, want):
    r = _First(u)
    assert SINGLE[template](_Key(key, descending, r), r) == want


def test_pairs_are_distinct_reproducible_and_cover_every_key_both_ways():
    pairs = composed_pairs(2000, seed=7)
    assert pairs == composed_pairs(2000, seed=7)
    assert pairs != composed_pairs(2000, seed=8)
    assert len({t for t, _ in pairs}) == 2000
    names = Counter(n for _, n in pairs)
    assert set(names) <= set(all_readings(3))
    singles = {n for n in names if "&" not in n}
    assert len(singles) == 8  # four keys, both directions
    by_count = Counter(n.count("&") + 1 for n in names.elements())
    assert 0.45 < by_count[1] / 2000 < 0.65 and by_count[3] > 100  # 55 % / 33 % / 12 % drawn
    ascending = sum(n.count("ascending") for n in names.elements())
    keys = sum(n.count("&") + 1 for n in names.elements())
    assert 0.4 < ascending / keys < 0.6  # no direction is the default
    assert not any(_words(t) & HELDOUT_WORDS for t, _ in pairs)


def test_where_the_rule_parser_reads_a_text_it_reads_the_label():
    """The parser is an independent reader of the same sentences: it never misreads (tested
    elsewhere), so a disagreement would be a wrong label.  It must read enough of them for this
    to be a check (a quarter of 3,000)."""
    read = wrong = 0
    for text, name in composed_pairs(3000, seed=11):
        r = reading(text)
        if r is not None:
            read += 1
            wrong += r.name != name
    assert wrong == 0
    assert read > 750


def test_composed_samples_join_the_dataset_and_evaluation_texts_stay_out(tmp_path, monkeypatch):
    import hiddenprops.sim.readings as readings

    monkeypatch.setattr(readings, "phrasings", lambda name, split: (f"{name} please",))
    first = composed_pairs(40, seed=2)
    held = tmp_path / "held.json"
    held.write_text(json.dumps([{"text": first[0][0].upper() + "!!", "preference": first[0][1]}]))
    out = tmp_path / "r.jsonl"
    card = readings.write_readings(out, 10, seed=2, composed=40, exclude=[held])
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(rows) == 50 and card["composed_samples"] == 40
    texts = {r["meta"]["text"]: r["messages"][-1]["content"] for r in rows}
    assert first[0][0] not in texts  # the evaluation text is kept out, another takes its place
    assert all(texts[t] == n for t, n in first[1:])
    assert "--composed 40" in card["command"]


def test_no_word_list_uses_a_held_out_word():
    words = {w for ends in compose.WORDS.values() for e in ends.values() for t in e for w in t}
    assert not words & HELDOUT_WORDS
