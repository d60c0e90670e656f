"""`hiddenprops dataset readings`: the reader's training samples, with labelled phrasings written
by people (--texts) mixed in and the evaluation sets kept out (--exclude)."""

from __future__ import annotations

import json
import random

import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.errors import ParameterError
from hiddenprops.preferences import all_readings
from hiddenprops.sim.readings import _norm, reading_pairs, surface, write_readings


@pytest.fixture(autouse=True)
def quick_generator(monkeypatch):
    """The phrasing generator checks each of its mixed texts with the rule parser (minutes for
    all 248 readings); these tests are about what the builder does with its texts."""
    import hiddenprops.sim.readings as readings

    monkeypatch.setattr(readings, "phrasings", lambda name, split: (f"{name} please", f"by {name}"))


def _rows(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def _answers(path):
    return [(r["meta"]["text"], r["messages"][-1]["content"]) for r in _rows(path)]


def test_without_written_texts_the_samples_are_the_generators(tmp_path):
    out = tmp_path / "r.jsonl"
    write_readings(out, 300, seed=3)
    assert _answers(out) == reading_pairs(300, seed=3)
    assert all(name in all_readings(3) for _, name in _answers(out))


def test_written_texts_join_with_their_labels_and_the_excluded_ones_do_not(tmp_path):
    written = [{"text": "Park the heavy crates low", "preference": "weight"},
               {"text": "rattly ones up top please", "preference": "stability"},
               {"text": "sort by weight", "preference": None},  # no single reading: left out
               {"text": "heavy ones bases up at the bottom", "preference": "weight", "acceptable": [None]},
               {"text": "Smallest footprint lowest!", "preference": "footprint ascending"}]
    held = [{"text": "smallest  FOOTPRINT lowest", "preference": "footprint ascending"}]
    (tmp_path / "w.json").write_text(json.dumps(written))
    (tmp_path / "held.json").write_text(json.dumps(held))
    out = tmp_path / "r.jsonl"
    card = write_readings(out, 50, seed=1, texts=[tmp_path / "w.json"], exclude=[tmp_path / "held.json"],
                          repeat=2)
    got = _answers(out)
    assert len(got) == 50 + 2 * 2
    assert got.count(("Park the heavy crates low", "weight")) == 2
    assert got.count(("rattly ones up top please", "stability")) == 2
    assert not any("footprint lowest" in t.lower() for t, _ in got)  # the evaluation text stays out
    assert not any(t == "sort by weight" for t, _ in got)
    stats = card["written"]["w.json"]
    assert stats == {**stats, "entries": 5, "no single reading": 2, "excluded": 1, "used": 2}
    assert not any("bases up" in t for t, _ in got)
    assert "--texts" in card["command"] and "--exclude" in card["command"]


def test_surface_changes_only_case_and_punctuation():
    rng = random.Random(0)
    for text in ["heaviest at the bottom", "no roomy box on a tiny one", "weight & stability"]:
        for _ in range(20):
            s = surface(text, rng)
            assert _norm(s).replace(" please", "").replace(" thanks", "") == _norm(text)


def test_a_bad_written_file_is_one_line_naming_the_entry_and_writes_nothing(tmp_path):
    (tmp_path / "w.json").write_text(json.dumps([{"text": "heavy low", "preference": "weight"},
                                                 {"text": "light low", "preference": "lightness"}]))
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["dataset", "readings", "-n", "20", "--texts", str(tmp_path / "w.json"),
                                    "-o", str(out)])
    assert res.exit_code != 0
    assert "w.json: entry 1: unknown preference 'lightness'" in res.output
    assert "Traceback" not in res.output and not out.exists()
    res = CliRunner().invoke(main, ["dataset", "readings", "-n", "20", "--texts", str(tmp_path / "none.json"),
                                    "-o", str(out)])
    assert res.exit_code != 0 and "none.json: phrasings file not found" in res.output and not out.exists()


def test_the_generators_combination_stride_is_the_products():
    import itertools

    from hiddenprops.sim.phrasings import _combinations

    for sizes, start, stride in [([3, 4], 0, 7), ([5, 2, 3], 2, 4), ([60, 70, 96], 2, 1999)]:
        want = [(i, c) for i, c in enumerate(itertools.product(*[range(n) for n in sizes]))
                if i % stride == start]
        assert list(_combinations(sizes, start, stride)) == want


def test_with_unclear_the_texts_with_no_reading_join_as_unclear(tmp_path):
    written = [{"text": "heaviest at the bottom, or was it the lightest?", "preference": None},
               {"text": "heavy ones low, bases up", "preference": "weight", "acceptable": [None]},
               {"text": "sort by weight, maybe", "preference": None, "acceptable": ["weight", None]},
               {"text": "Park the heavy crates low", "preference": "weight"}]
    (tmp_path / "w.json").write_text(json.dumps(written))
    plain = write_readings(tmp_path / "a.jsonl", 5, seed=1, texts=[tmp_path / "w.json"])
    assert "unclear" not in {n for _, n in _answers(tmp_path / "a.jsonl")} and "unclear_samples" not in plain
    card = write_readings(tmp_path / "b.jsonl", 5, seed=1, texts=[tmp_path / "w.json"], unclear=True)
    got = _answers(tmp_path / "b.jsonl")
    assert ("heaviest at the bottom, or was it the lightest?", "unclear") in got
    assert ("heavy ones low, bases up", "unclear") in got  # only a refusal is right for it
    assert not any(t == "sort by weight, maybe" for t, _ in got)  # a reading is acceptable: neither
    assert ("Park the heavy crates low", "weight") in got
    assert card["unclear_samples"] == 2 and card["written"]["w.json"]["unclear"] == 2
    assert card["command"].endswith("--unclear -o b.jsonl")


def test_a_negative_composed_count_is_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["dataset", "readings", "--samples", "5", "--composed", "-1", "-o", str(out)])
    assert res.exit_code != 0 and "--composed" in res.output and "Traceback" not in res.output
    assert not out.exists()
    with pytest.raises(ParameterError, match="composed must be at least 0"):
        write_readings(out, 5, composed=-1)
    assert not out.exists()
