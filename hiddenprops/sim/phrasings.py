"""A generator of preference phrasings with known meaning, for the fine-tuning data and the
evaluation.

Every phrasing is built from a template and a lexicon, so its meaning (the canonical preference
name, e.g. ``weight``, ``stability ascending`` or ``weight & stability``) is known by
construction, not by parsing.  Coverage: synonyms for both ends of every key (hefty, flimsy,
feather-light, chunky, base area, ...), superlatives, comparatives ("the more a box weighs, the
lower it goes"), negation ("no heavy box on a light one", "don't put heavy boxes on top"),
first/last, "carry / support / hold up the others", bottom-to-top and top-to-bottom ranges, noun
phrases ("boxes that take up the most floor space"), and joint preferences of two or three keys.

Held out for evaluation: whole templates (:data:`HELDOUT_TEMPLATES`) and whole words
(:data:`HELDOUT_WORDS`).  A training phrasing uses neither; a held-out phrasing uses at least one.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from functools import lru_cache


@dataclass(frozen=True)
class End:
    """Words for one end of a key: adjectives (plain, comparative, superlative) and noun-phrase
    descriptions ("that weigh the most")."""

    adj: tuple[tuple[str, str, str], ...]
    np: tuple[str, ...]


@dataclass(frozen=True)
class Key:
    nouns: tuple[str, ...]
    high: End  # the large-value end
    low: End
    #: "the more a box weighs": the phrase whose growth means a larger value
    more: tuple[str, ...]
    less: tuple[str, ...]


LEXICON: dict[str, Key] = {
    "weight": Key(
        ("weight", "mass"),
        End((("heavy", "heavier", "heaviest"), ("hefty", "heftier", "heftiest"),
             ("weighty", "weightier", "weightiest")),
            ("that weigh the most", "with the most mass")),
        End((("light", "lighter", "lightest"), ("feather-light", "lighter", "lightest"),
             ("lightweight", "lighter", "lightest")),
            ("that weigh the least", "with the least mass")),
        ("the more a box weighs", "the heavier a box is"),
        ("the less a box weighs", "the lighter a box is")),
    "stability": Key(
        ("stability", "steadiness"),
        End((("stable", "more stable", "most stable"), ("steady", "steadier", "steadiest"),
             ("sturdy", "sturdier", "sturdiest"), ("solid", "more solid", "most solid"),
             ("firm", "firmer", "firmest")),
            ("whose contents do not move", "with the steadiest contents")),
        End((("unstable", "less stable", "least stable"), ("wobbly", "wobblier", "wobbliest"),
             ("flimsy", "flimsier", "flimsiest"), ("rattly", "rattlier", "rattliest"),
             ("shaky", "shakier", "shakiest")),
            ("whose contents rattle", "with loose contents")),
        ("the steadier a box is", "the more stable a box is"),
        ("the more a box rattles", "the less stable a box is")),
    "size": Key(
        ("size", "volume"),
        End((("big", "bigger", "biggest"), ("large", "larger", "largest"),
             ("bulky", "bulkier", "bulkiest"), ("chunky", "chunkier", "chunkiest"),
             ("roomy", "roomier", "roomiest")),
            ("with the most volume", "that take up the most space")),
        End((("small", "smaller", "smallest"), ("tiny", "tinier", "tiniest"),
             ("compact", "more compact", "most compact")),
            ("with the least volume", "that take up the least space")),
        ("the bigger a box is", "the more volume a box has"),
        ("the smaller a box is", "the less volume a box has")),
    "footprint": Key(
        ("footprint", "base area"),
        End((("wide", "wider", "widest"), ("broad", "broader", "broadest")),
            ("with the largest base area", "with the biggest footprint",
             "that take up the most floor space")),
        End((("narrow", "narrower", "narrowest"),),
            ("with the smallest base area", "with the smallest footprint",
             "that take up the least floor space")),
        ("the wider a box is", "the more floor space a box takes"),
        ("the narrower a box is", "the less floor space a box takes")),
}

#: words that appear only in held-out phrasings
HELDOUT_WORDS = frozenset({"weighty", "weightier", "weightiest", "firm", "firmer", "firmest",
                           "roomy", "roomier", "roomiest", "broad", "broader", "broadest",
                           "steadiness"})

# --- single-key templates: (id, function(hi, lo, key) -> texts), hi = the end at the bottom ------


def _sup(end: End):
    return [a[2] for a in end.adj]


def _adj(end: End):
    return [a[0] for a in end.adj]


def _cmp(end: End):
    return [a[1] for a in end.adj]


def _t_bottom(hi, lo, k):
    for s in _sup(hi):
        yield f"{s} at the bottom"
        yield f"put the {s} box at the bottom"
        yield f"{s} boxes go on the floor"


def _t_top(hi, lo, k):
    for s in _sup(lo):
        yield f"{s} on top"
        yield f"the {s} boxes at the top"


def _t_both(hi, lo, k):
    for a, b in zip(_sup(hi), itertools.cycle(_sup(lo))):
        yield f"{a} at the bottom, {b} on top"


def _t_range(hi, lo, k):
    for a, b in zip(_sup(hi), itertools.cycle(_sup(lo))):
        yield f"stack them {a} to {b}"
    for a, b in zip(_adj(hi), itertools.cycle(_adj(lo))):
        yield f"order the boxes from {a} to {b}"


def _t_bottom_to_top(hi, lo, k):
    for a, b in zip(_sup(hi), itertools.cycle(_sup(lo))):
        yield f"from bottom to top: {a} to {b}"


def _t_top_to_bottom(hi, lo, k):
    for a, b in zip(_sup(lo), itertools.cycle(_sup(hi))):
        yield f"top to bottom, {a} first and {b} last"


def _t_under(hi, lo, k):
    for c in _cmp(hi):
        yield f"put the {c} boxes underneath"
        yield f"{c} boxes lower down"


def _t_up_down(hi, lo, k):
    for a, b in zip(_adj(lo), itertools.cycle(_adj(hi))):
        yield f"{a} boxes up high, {b} boxes down low"


def _t_np(hi, lo, k):
    for n in hi.np:
        yield f"boxes {n} at the bottom"
    for n in lo.np:
        yield f"the boxes {n} on top"


def _t_sort(hi, lo, k, ascending_words=False):
    for noun in k.nouns:
        for s in _sup(hi):
            yield f"sort by {noun}, {s} first"


def _t_first_last(hi, lo, k):
    for a, b in zip(_sup(hi), itertools.cycle(_sup(lo))):
        yield f"{a} first, {b} last"


def _t_carry(hi, lo, k):
    for s in _sup(hi):
        yield f"the {s} box should carry the others"
    for c in _cmp(hi):
        yield f"let the {c} boxes support the rest"


def _t_hold_up(hi, lo, k):
    for s in _sup(hi):
        yield f"the {s} box holds up the others"


def _t_no_on(hi, lo, k):
    for a, b in zip(_adj(lo), itertools.cycle(_adj(hi))):
        yield f"no {a} box under a {b} one"
    for a, b in zip(_adj(hi), itertools.cycle(_adj(lo))):
        yield f"no {a} box on a {b} one"


def _t_never_on_top(hi, lo, k):
    for a, b in zip(_adj(hi), itertools.cycle(_adj(lo))):
        yield f"never put a {a} box on top of a {b} one"


def _t_dont_top(hi, lo, k):
    for a in _adj(hi):
        yield f"don't put {a} boxes on top"
        yield f"avoid {a} boxes at the top"


def _t_keep_away(hi, lo, k):
    for a in _adj(lo):
        yield f"keep the {a} boxes away from the bottom"


def _t_more_lower(hi, lo, k):
    more = k.more if hi is k.high else k.less
    for m in more:
        yield f"{m}, the lower it goes"
    for c in _cmp(lo):
        yield f"the {c} the box, the higher it goes"


#: template id -> generator; ids in HELDOUT_TEMPLATES only make held-out phrasings
TEMPLATES = {
    "bottom": _t_bottom, "top": _t_top, "both": _t_both, "range": _t_range,
    "bottom-to-top": _t_bottom_to_top, "top-to-bottom": _t_top_to_bottom, "under": _t_under,
    "up-down": _t_up_down, "noun-phrase": _t_np, "sort": _t_sort, "first-last": _t_first_last,
    "carry": _t_carry, "hold-up": _t_hold_up, "no-on": _t_no_on, "never-on-top": _t_never_on_top,
    "dont-top": _t_dont_top, "keep-away": _t_keep_away, "more-lower": _t_more_lower,
}
HELDOUT_TEMPLATES = frozenset({"top-to-bottom", "hold-up", "never-on-top", "keep-away"})
#: short single-key templates used as the clauses of joint preferences
CLAUSE_TEMPLATES = ("bottom", "top", "under", "noun-phrase", "sort", "more-lower", "dont-top", "carry")
JOINERS = ("{a}, then {b}", "{a}; after that {b}", "first {a}, then {b}", "{a}, and then {b}")
JOINERS3 = ("{a}, then {b}, then {c}", "first {a}, then {b}, and finally {c}")

SPLITS = ("train", "heldout", "all")


def _ends(key: str, descending: bool) -> tuple[End, End, Key]:
    k = LEXICON[key]
    return (k.high, k.low, k) if descending else (k.low, k.high, k)


def _words(text: str) -> set[str]:
    return set(re.findall(r"[a-z]+(?:-[a-z]+)?", text.lower())) | set(re.findall(r"[a-z]+", text.lower()))


def _is_heldout_text(text: str) -> bool:
    return bool(_words(text) & HELDOUT_WORDS)


def _single(key: str, descending: bool, templates) -> list[tuple[str, str]]:
    hi, lo, k = _ends(key, descending)
    out = []
    for tid in templates:
        for t in TEMPLATES[tid](hi, lo, k):
            out.append((tid, t))
    return out


def parse_name(name: str) -> list[tuple[str, bool]]:
    """``"weight & stability ascending"`` -> [("weight", True), ("stability", False)]
    (:func:`hiddenprops.preferences.from_canonical`, at most three keys)."""
    from ..preferences import PreferenceError, from_canonical

    try:
        parts = [(p.key, p.descending) for p in from_canonical(name).parts]
    except PreferenceError:
        raise ValueError(f"not a canonical preference name: {name!r}") from None
    if len(parts) > 3:
        raise ValueError(f"not a canonical preference name: {name!r}")
    return parts


@lru_cache(maxsize=None)
def phrasings(name: str, split: str = "train") -> tuple[str, ...]:
    """Every phrasing of canonical preference ``name`` in ``split``, sorted and distinct."""
    if split not in SPLITS:
        raise ValueError(f"unknown phrasing split {split!r} (use {', '.join(SPLITS)})")
    parts = parse_name(name)
    found: dict[str, bool] = {}  # text -> held out

    def add(text: str, tids) -> None:
        held = any(t in HELDOUT_TEMPLATES for t in tids) or _is_heldout_text(text)
        found[text] = found.get(text, False) or held

    if len(parts) == 1:
        for tid, text in _single(*parts[0], TEMPLATES):
            add(text, [tid])
    else:
        clauses = [_single(k, d, CLAUSE_TEMPLATES + tuple(sorted(HELDOUT_TEMPLATES)))
                   for k, d in parts]
        joiners = JOINERS if len(parts) == 2 else JOINERS3
        # a deterministic sample of the clause combinations (all of them would be millions)
        for i, combo in enumerate(itertools.product(*[range(len(c)) for c in clauses])):
            if i % 7:
                continue
            picked = [c[j] for c, j in zip(clauses, combo)]
            j = joiners[i % len(joiners)]
            text = j.format(a=picked[0][1], b=picked[1][1], c=picked[2][1] if len(picked) > 2 else "")
            add(text, [t for t, _ in picked])
    if split == "all":
        return tuple(sorted(found))
    want = split == "heldout"
    return tuple(sorted(t for t, h in found.items() if h == want))


#: the preferences the fine-tuning data covers: the paper's five, the other single keys, their
#: ascending variants, and mixed preferences of two and three keys
DATASET_PREFERENCES = (
    "weight", "size", "footprint", "stability",
    "weight ascending", "size ascending", "footprint ascending", "stability ascending",
    "weight & size", "weight & stability", "size & stability", "footprint & weight",
    "stability & weight", "weight ascending & size", "weight & stability & size",
)


def count_distinct(preferences=DATASET_PREFERENCES, split: str = "all") -> int:
    return len({t for p in preferences for t in phrasings(p, split)})
