"""The phrasing generator: wide coverage, meaning known by construction, held-out templates and
words kept out of training."""

import itertools

import pytest

from hiddenprops.preferences import from_canonical
from hiddenprops.sim.phrasings import (DATASET_PREFERENCES, HELDOUT_TEMPLATES, HELDOUT_WORDS, LEXICON,
                                       TEMPLATES, _ends, count_distinct, phrasings)


def test_at_least_2000_distinct_phrasings_in_training():
    assert count_distinct(split="train") >= 2000
    for p in DATASET_PREFERENCES:
        assert phrasings(p, "train") and phrasings(p, "heldout"), p
        from_canonical(p)  # every dataset preference is a canonical name


def test_no_text_means_two_different_things():
    seen = {}
    for p in DATASET_PREFERENCES:
        for t in phrasings(p, "all"):
            assert seen.setdefault(t, p) == p, (t, seen[t], p)


def test_held_out_words_and_templates_never_reach_training():
    for p in DATASET_PREFERENCES:
        train = phrasings(p, "train")
        for t in train:
            words = set(t.replace(",", " ").replace(";", " ").replace(":", " ").split())
            assert not words & HELDOUT_WORDS, t
        held_template_texts = set()
        for key, desc in [(k, d) for k, d in ((q.split()[0], "ascending" not in q) for q in [p]) if "&" not in p]:
            hi, lo, k = _ends(key, desc)
            for tid in HELDOUT_TEMPLATES:
                held_template_texts.update(TEMPLATES[tid](hi, lo, k))
        assert not held_template_texts & set(train)
        assert not set(train) & set(phrasings(p, "heldout"))


@pytest.mark.parametrize("text,name,split", [
    ("the more a box weighs, the lower it goes", "weight", "train"),
    ("no heavy box on a light one", "weight", "train"),
    ("don't put heavy boxes on top", "weight", "train"),
    ("the lightest box should carry the others", "weight ascending", "train"),
    ("keep the light boxes away from the bottom", "weight", "heldout"),
    ("never put a heavy box on top of a light one", "weight", "heldout"),
    ("boxes that take up the most floor space at the bottom", "footprint", "train"),
    ("the sturdiest box should carry the others", "stability", "train"),
    ("flimsiest on top", "stability", "train"),
    ("feather-light boxes up high, hefty boxes down low", "weight", "train"),
    ("from bottom to top: chunkiest to smallest", "size", "train"),
    ("top to bottom, smallest first and biggest last", "size", "heldout"),
    ("the roomiest box should carry the others", "size", "heldout"),
    ("sort by base area, widest first", "footprint", "train"),
])
def test_known_meanings(text, name, split):
    assert text in phrasings(name, split)
    opposite = name.replace(" ascending", "") if "ascending" in name else name + " ascending"
    assert text not in phrasings(opposite, "all")


def test_joint_preferences_name_their_keys_in_order():
    for t in phrasings("weight & stability", "train"):
        assert any(j in t for j in (", then ", "; after that ", ", and then ")), t  # two clauses
    assert len(LEXICON) == 4 and set(itertools.chain(*[(p.split()[0],) for p in DATASET_PREFERENCES])) == set(LEXICON)


def test_training_only_words_and_templates_leave_the_heldout_split_as_it_was(monkeypatch):
    """The extra training coverage (EXTRA_WORDS, EXTRA_TEMPLATES) must not change the held-out
    phrasings an evaluation draws from, and must not use a held-out word."""
    from hiddenprops.sim import phrasings as ph

    names = ("weight", "size ascending", "footprint", "weight & size", "stability & weight")
    with_extra = {p: ph.phrasings(p, "heldout") for p in names}
    train_extra = {p: set(ph.phrasings(p, "train")) for p in names}
    monkeypatch.setattr(ph, "EXTRA_TEMPLATES", {})
    monkeypatch.setattr(ph, "EXTRA_CLAUSE_TEMPLATES", ())
    monkeypatch.setattr(ph, "EXTRA_WORDS", {k: ((), (), (), ()) for k in ph.EXTRA_WORDS})
    monkeypatch.setattr(ph, "EXTRA_WORDS_2", {k: ((), (), (), ()) for k in ph.EXTRA_WORDS_2})
    ph.phrasings.cache_clear()
    try:
        for p in names:
            assert ph.phrasings(p, "heldout") == with_extra[p], p
            base = set(ph.phrasings(p, "train"))
            added = train_extra[p] - base
            assert len(added) >= 20, (p, len(added))
            for t in added:
                assert not ph._words(t) & ph.HELDOUT_WORDS, t
    finally:
        ph.phrasings.cache_clear()


def test_training_only_phrasings_the_parser_reads_mean_what_they_were_built_for():
    from hiddenprops.preferences import reading
    from hiddenprops.sim.phrasings import EXTRA_WORDS, EXTRA_WORDS_2

    def words(lexicon):
        return {a[i] for ws in lexicon.values() for group in (ws[0], ws[2]) for a in group for i in range(3)}

    first, second = words(EXTRA_WORDS), words(EXTRA_WORDS_2)
    for p in ("weight", "weight ascending", "stability", "size", "footprint ascending"):
        for extra, share in ((first, 4), (second, None)):
            texts = [t for t in phrasings(p, "train") if any(w in t.split() for w in extra)]
            assert len(texts) >= 10, p
            read = [reading(t) for t in texts]
            assert all(r is None or r.name == p for r in read), p
            # the check is not vacuous: the rule parser reads a good part of the first round's
            # texts (most of the second round's words are outside its grammar; it refuses them)
            if share:
                assert sum(r is not None for r in read) >= len(texts) // share, p
