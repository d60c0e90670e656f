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
import math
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

# --- training-only coverage: more words and constructions, never in the held-out split ----------
#
# A 135M model fine-tuned on three adjectives per end learns those tokens, not the direction they
# share, and guessed the direction of unseen words ("weightiest", "roomiest") at about chance.
# More synonyms and constructions in training push it to read the meaning instead.  They are
# added only to the training split, so the held-out split (and every evaluation's phrasings) is
# the same as before they existed, and the held-out words and templates stay unseen.

#: key -> (more high-end adjectives, noun phrases; more low-end adjectives, noun phrases)
EXTRA_WORDS: dict[str, tuple[tuple, tuple, tuple, tuple]] = {
    "weight": ((("massive", "more massive", "most massive"), ("heavyweight", "heavier", "heaviest")),
               ("that are the hardest to lift", "with the most kilograms"),
               (("featherweight", "lighter", "lightest"), ("weightless", "lighter", "lightest")),
               ("that are the easiest to lift", "with the fewest kilograms")),
    "stability": ((("rigid", "more rigid", "most rigid"), ("secure", "more secure", "most secure"),
                   ("settled", "more settled", "most settled")),
                  ("whose contents stay put", "that make no noise when tilted"),
                  (("loose", "looser", "loosest"), ("rickety", "ricketier", "ricketiest"),
                   ("unsteady", "unsteadier", "unsteadiest")),
                  ("whose contents slide around", "that rattle when tilted")),
    "size": ((("huge", "huger", "hugest"), ("sizeable", "more sizeable", "most sizeable"),
              ("voluminous", "more voluminous", "most voluminous")),
             ("that take up the most room", "with the biggest volume"),
             (("little", "littler", "littlest"), ("petite", "more petite", "most petite")),
             ("that take up the least room", "with the smallest volume")),
    "footprint": ((("expansive", "more expansive", "most expansive"), ("wide-based", "wider-based", "widest-based")),
                  ("with the widest base", "that cover the most table area"),
                  (("slim", "slimmer", "slimmest"), ("skinny", "skinnier", "skinniest")),
                  ("with the narrowest base", "that cover the least table area")),
}


#: a second, wider round of training-only words (session 7): the held-out failures of the
#: session-6 adapter were still directions guessed for unseen words, so each end gets more
#: neighbours in meaning.  Kept apart from EXTRA_WORDS so either can be switched off in tests.
EXTRA_WORDS_2: dict[str, tuple[tuple, tuple, tuple, tuple]] = {
    "weight": ((("ponderous", "more ponderous", "most ponderous"), ("leaden", "more leaden", "most leaden")),
               ("with the greatest weight", "that pull hardest on the arm", "with the most heft"),
               (("airy", "airier", "airiest"), ("flyweight", "lighter", "lightest")),
               ("with the least weight", "that weigh next to nothing", "with the lowest mass")),
    "stability": ((("balanced", "better balanced", "best balanced"), ("still", "stiller", "stillest"),
                   ("quiet", "quieter", "quietest"), ("robust", "more robust", "most robust")),
                  ("whose contents are packed tight", "that stay silent when tilted",
                   "with fixed contents"),
                  (("noisy", "noisier", "noisiest"), ("jiggly", "jigglier", "jiggliest"),
                   ("precarious", "more precarious", "most precarious"),
                   ("unsettled", "more unsettled", "most unsettled")),
                  ("whose contents shift", "with contents that move", "that clatter when tilted")),
    "size": ((("spacious", "more spacious", "most spacious"), ("capacious", "more capacious", "most capacious"),
              ("oversized", "more oversized", "most oversized"), ("enormous", "more enormous", "most enormous"),
              ("ample", "ampler", "amplest")),
             ("with the greatest capacity", "that hold the most", "with the largest volume"),
             (("minuscule", "more minuscule", "most minuscule"), ("teeny", "teenier", "teeniest"),
              ("modest", "more modest", "most modest"), ("miniature", "more miniature", "most miniature")),
             ("with the least capacity", "that hold the least", "with the lowest volume")),
    "footprint": ((("squat", "squatter", "squattest"), ("sprawling", "more sprawling", "most sprawling"),
                   ("large-based", "larger-based", "largest-based"), ("spread-out", "more spread-out",
                                                                       "most spread-out")),
                  ("with the biggest bottom face", "that sit on the most area", "with the biggest base"),
                  (("thin", "thinner", "thinnest"), ("slender", "more slender", "most slender"),
                   ("small-based", "smaller-based", "smallest-based")),
                  ("with the smallest bottom face", "that sit on the least area", "with the smallest base")),
}


def _extended(key: str) -> Key:
    k = LEXICON[key]
    hi_adj, hi_np, lo_adj, lo_np = (a + b for a, b in zip(EXTRA_WORDS[key], EXTRA_WORDS_2[key]))
    return Key(k.nouns, End(k.high.adj + hi_adj, k.high.np + hi_np), End(k.low.adj + lo_adj, k.low.np + lo_np),
               k.more, k.less)


def _x_start(hi, lo, k):
    for s in _sup(hi):
        yield f"start the stack with the {s} box"
    for s in _sup(lo):
        yield f"the {s} box goes last"


def _x_below_above(hi, lo, k):
    for a, b in zip(_cmp(hi), itertools.cycle(_cmp(lo))):
        yield f"{a} boxes below, {b} boxes above"
        yield f"put {b} boxes above {a} ones"


def _x_lowest(hi, lo, k):
    for s in _sup(hi):
        yield f"{s} boxes lowest"
        yield f"I'd like the {s} box at the very bottom"
    for s in _sup(lo):
        yield f"put the {s} boxes highest"
        yield f"{s} box up top"


def _x_build_up(hi, lo, k):
    for a, b in zip(_sup(hi), itertools.cycle(_sup(lo))):
        yield f"build up from the {a} box to the {b} one"


def _x_place_first(hi, lo, k):
    for a in _adj(hi):
        yield f"place {a} boxes first"


def _x_trend(hi, lo, k):
    way = "decreases" if hi is k.high else "increases"
    for noun in k.nouns:
        yield f"{noun} {way} going up"


def _x_bears(hi, lo, k):
    for s in _sup(hi):
        yield f"the {s} box bears the load of the others"
        yield f"rest the others on the {s} box"


def _x_under_over(hi, lo, k):
    for a, b in zip(_adj(hi), itertools.cycle(_adj(lo))):
        yield f"{a} boxes go under {b} ones"
        yield f"don't put {b} boxes at the bottom"


def _x_props(hi, lo, k):
    for s in _sup(hi):
        yield f"the {s} box props up the stack"
        yield f"everything rests on the {s} box"


def _x_sit_on(hi, lo, k):
    for a, b in zip(_adj(hi), itertools.cycle(_adj(lo))):
        yield f"a {a} box should never sit on a {b} one"
    for a, b in zip(_adj(lo), itertools.cycle(_adj(hi))):
        yield f"only {a} boxes may go on {b} ones"


def _x_off_bottom(hi, lo, k):
    for a in _adj(lo):
        yield f"keep {a} boxes off the floor"
    for a in _adj(hi):
        yield f"keep {a} boxes out of the top spots"


def _x_downward(hi, lo, k):
    for a, b in zip(_sup(lo), itertools.cycle(_sup(hi))):
        yield f"from the top down: {a} to {b}"
        yield f"going down the stack, {a} first and {b} last"


#: training-only templates (the ids must not collide with :data:`TEMPLATES`)
EXTRA_TEMPLATES = {"x-start": _x_start, "x-below-above": _x_below_above, "x-lowest": _x_lowest,
                   "x-build-up": _x_build_up, "x-place-first": _x_place_first, "x-trend": _x_trend,
                   "x-bears": _x_bears, "x-under-over": _x_under_over, "x-props": _x_props,
                   "x-sit-on": _x_sit_on, "x-off-bottom": _x_off_bottom, "x-downward": _x_downward}
EXTRA_CLAUSE_TEMPLATES = ("x-lowest", "x-place-first", "x-props", "x-off-bottom")


def _extra_single(key: str, descending: bool, templates) -> list[tuple[str, str]]:
    k = _extended(key)
    hi, lo = (k.high, k.low) if descending else (k.low, k.high)
    every = {**TEMPLATES, **EXTRA_TEMPLATES}
    return [(tid, t) for tid in templates for t in every[tid](hi, lo, k)]


#: the most training-only phrasings drawn for one mixed preference
EXTRA_MIXED_MAX = 1500


def _extra_training(name: str, parts, have) -> list[str]:
    """Training-only phrasings of ``name``: the extended lexicon in the training templates and the
    extra ones.  None uses a held-out word or template, none is already in ``have``, and none that
    the rule parser reads as a different preference is kept."""
    from ..preferences import reading

    train_tids = [t for t in TEMPLATES if t not in HELDOUT_TEMPLATES] + list(EXTRA_TEMPLATES)
    texts: list[str] = []
    if len(parts) == 1:
        texts = [t for _, t in _extra_single(*parts[0], train_tids)]
    else:
        clause_tids = list(CLAUSE_TEMPLATES) + list(EXTRA_CLAUSE_TEMPLATES)
        clauses = [_extra_single(k, d, clause_tids) for k, d in parts]
        joiners = JOINERS if len(parts) == 2 else JOINERS3
        total = math.prod(len(c) for c in clauses)
        # every 5th / 1999th combination, but at most about EXTRA_MIXED_MAX of them: each is
        # checked by the rule parser, and 248 readings x thousands of texts took minutes
        stride = max(5 if len(parts) == 2 else 1999, -(-total // EXTRA_MIXED_MAX))
        for i, combo in _combinations([len(c) for c in clauses], 2, stride):
            picked = [c[j][1] for c, j in zip(clauses, combo)]
            texts.append(joiners[i % len(joiners)].format(a=picked[0], b=picked[1],
                                                           c=picked[2] if len(picked) > 2 else ""))
    out = []
    for t in dict.fromkeys(texts):
        if t in have or _is_heldout_text(t):
            continue
        r = reading(t)
        if r is not None and r.name != name:
            continue
        out.append(t)
    return out



def _combinations(sizes: list[int], start: int, stride: int):
    """(i, combination) for i = start, start + stride, ... of ``itertools.product`` over
    ``range(n)`` for each n in ``sizes`` (the last index fastest), without walking the others."""
    total = math.prod(sizes)
    for i in range(start, total, stride):
        combo, rest = [], i
        for n in reversed(sizes):
            rest, j = divmod(rest, n)
            combo.append(j)
        yield i, tuple(reversed(combo))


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
        for i, combo in _combinations([len(c) for c in clauses], 0, 7):
            picked = [c[j] for c, j in zip(clauses, combo)]
            j = joiners[i % len(joiners)]
            text = j.format(a=picked[0][1], b=picked[1][1], c=picked[2][1] if len(picked) > 2 else "")
            add(text, [t for t, _ in picked])
    if split != "heldout":
        for t in _extra_training(name, parts, found):
            found[t] = False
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
