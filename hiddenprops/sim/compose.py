"""Composed reading texts: preference sentences built clause by clause, meaning known by
construction, for the llm-sort reader's training data.

The phrasing generator (:mod:`hiddenprops.sim.phrasings`) covers the words of each key well but
few sentence shapes.  The blind sets people wrote for llm-sort fail the reader mostly on the
*direction* of shapes it rarely saw: an orientation before a range ("Top down: heavy to light"),
a relation to the neighbour ("each box steadier than the one it rests on"), a negated relation
("never put a lighter box under a heavier one"), the order of placing ("start with ..., end with
..."), a trend ("the bases get broader as you go up"), and tie-break clauses after a main rule
("when two weigh the same, the wider one goes lower").  Blind set 13 added a rule on the box
below ("a box may only rest on a box that weighs at least as much"), lists of places ("bottom
slot: ..., second from the floor: ..."), specifications ("mass shall decrease with height"),
shapes ("an upside-down pyramid by volume") and ranges of nouns ("Top down: biggest footprint to
smallest footprint"), and tie clauses read from the top.  This module writes those shapes for every
key and both directions, joins them into joint preferences of two and three keys, and adds the
surface of typed text (case, punctuation, "pls", a misspelt word).

Every text is built from the key's ends: ``bottom`` is the end of the key that goes at the bottom
of the tower (the heavy end for ``weight``, the light end for ``weight ascending``), ``top`` the
other.  A template that names the top end first, or reads the tower from the top, swaps them
itself, so its label is still the pair (key, descending) it was given.  No text uses a word of
:data:`~hiddenprops.sim.phrasings.HELDOUT_WORDS`.
"""

from __future__ import annotations

import random
import re

from .phrasings import HELDOUT_WORDS, _is_heldout_text

# key -> end -> (positive, comparative, superlative) adjectives; "high" is the large-value end
WORDS: dict[str, dict[str, tuple[tuple[str, str, str], ...]]] = {
    "weight": {
        "high": (("heavy", "heavier", "heaviest"), ("hefty", "heftier", "heftiest"),
                 ("massive", "more massive", "most massive"), ("heavyweight", "heavier", "heaviest")),
        "low": (("light", "lighter", "lightest"), ("featherweight", "lighter", "lightest"),
                ("lightweight", "lighter", "lightest"), ("feather-light", "lighter", "lightest"),
                ("airy", "airier", "airiest")),
    },
    "stability": {
        "high": (("stable", "more stable", "most stable"), ("steady", "steadier", "steadiest"),
                 ("solid", "more solid", "most solid"), ("settled", "more settled", "most settled"),
                 ("rock-solid", "more rock-solid", "most rock-solid"), ("still", "stiller", "stillest"),
                 ("secure", "more secure", "most secure")),
        "low": (("unstable", "less stable", "least stable"), ("wobbly", "wobblier", "wobbliest"),
                ("rattly", "rattlier", "rattliest"), ("loose", "looser", "loosest"),
                ("sloshy", "sloshier", "sloshiest"), ("shaky", "shakier", "shakiest"),
                ("unsteady", "less steady", "least steady"), ("jiggly", "jigglier", "jiggliest")),
    },
    "size": {
        "high": (("big", "bigger", "biggest"), ("large", "larger", "largest"),
                 ("bulky", "bulkier", "bulkiest"), ("chunky", "chunkier", "chunkiest"),
                 ("huge", "huger", "hugest"), ("spacious", "more spacious", "most spacious"),
                 ("voluminous", "more voluminous", "most voluminous")),
        "low": (("small", "smaller", "smallest"), ("tiny", "tinier", "tiniest"),
                ("compact", "more compact", "most compact"), ("little", "littler", "littlest"),
                ("petite", "more petite", "most petite"), ("miniature", "more miniature", "most miniature")),
    },
    "footprint": {
        "high": (("wide", "wider", "widest"), ("wide-based", "wider-based", "widest-based"),
                 ("wide-bottomed", "wider-bottomed", "widest-bottomed"), ("squat", "squatter", "squattest"),
                 ("large-based", "larger-based", "largest-based"), ("expansive", "more expansive", "most expansive")),
        "low": (("narrow", "narrower", "narrowest"), ("slim", "slimmer", "slimmest"),
                ("narrow-based", "narrower-based", "narrowest-based"), ("skinny", "skinnier", "skinniest"),
                ("small-based", "smaller-based", "smallest-based"), ("slender", "more slender", "most slender")),
    },
}

#: key -> nouns for the property itself ("sort by <noun>")
NOUNS = {
    "weight": ("weight", "mass", "kg", "heft", "kilos"),
    "stability": ("stability", "content stability", "how still the contents are", "how steady the load is"),
    "size": ("volume", "size", "bulk", "cubic volume", "capacity"),
    "footprint": ("footprint", "base area", "base size", "width times depth", "floor space", "bottom area"),
}

#: key -> (noun phrases of the box at the high end, ... at the low end): "the box ___"
BOX_WITH = {
    "weight": (("with the most mass", "that weighs the most", "with the most kilos"),
               ("with the least mass", "that weighs the least", "with the fewest kilos")),
    "stability": (("whose contents move the least", "with the steadiest contents", "whose load stays put"),
                  ("whose contents move the most", "with the loosest contents", "whose contents slosh around the most")),
    "size": (("with the most volume", "that takes up the most space", "with the largest volume"),
             ("with the least volume", "that takes up the least space", "with the smallest volume")),
    "footprint": (("with the largest base area", "with the biggest footprint", "with the widest base"),
                  ("with the smallest base area", "with the smallest footprint", "with the narrowest base")),
}

#: key -> (comparative phrases of "more of the value", "less of the value") for "the ___, the lower"
MORE_LESS = {
    "weight": (("the more it weighs", "the heavier the box", "the more kilos", "the more mass a box has"),
               ("the less it weighs", "the lighter the box", "the fewer kilos", "the less mass a box has")),
    "stability": (("the steadier the contents", "the less the contents move", "the more stable the box",
                   "the quieter the box when tilted"),
                  ("the more the contents move", "the more the load rattles", "the less stable the box",
                   "the looser the contents")),
    "size": (("the bigger the box", "the more volume", "the bulkier the box", "the more space it takes"),
             ("the smaller the box", "the less volume", "the more compact the box", "the less space it takes")),
    "footprint": (("the wider the base", "the bigger the footprint", "the more floor space it covers",
                   "the larger the base area"),
                  ("the narrower the base", "the smaller the footprint", "the less floor space it covers",
                   "the smaller the base area")),
}

#: "when two boxes ___" : key -> tie conditions
TIE_COND = {
    "weight": ("weigh the same", "are equally heavy", "have the same weight", "match in weight",
               "are tied on weight", "have equal mass"),
    "stability": ("are equally stable", "have the same stability", "are just as steady",
                  "match in stability", "rattle the same"),
    "size": ("have the same volume", "are the same size", "are equally big", "match in volume",
             "are tied on volume"),
    "footprint": ("have the same footprint", "have equal base areas", "are equally wide",
                  "share the same base area", "match in footprint"),
}
#: "for same-___ boxes", "among equal-___ boxes"
TIE_ADJ_NOUN = {"weight": ("weight", "mass"), "stability": ("stability",), "size": ("volume", "size"),
                "footprint": ("footprint", "base")}

#: key -> (noun phrases of the high end, of the low end) without an article: "most mass to least mass"
NOUN_END = {
    "weight": (("most mass", "most kilos", "highest weight", "most kilograms"),
               ("least mass", "fewest kilos", "lowest weight", "fewest kilograms")),
    "stability": (("steadiest contents", "most stable contents", "least movement inside", "stillest load"),
                  ("loosest contents", "most movement inside", "shakiest contents", "most rattling")),
    "size": (("largest volume", "most volume", "most litres", "most space inside"),
             ("smallest volume", "least volume", "fewest litres", "least space inside")),
    "footprint": (("largest base area", "biggest footprint", "widest base", "most floor space"),
                  ("smallest base area", "smallest footprint", "narrowest base", "least floor space")),
}
#: key -> nouns a specification uses ("mass shall decrease with height")
SPEC_NOUNS = {"weight": ("mass", "weight", "box weight"), "stability": ("stability", "content stability", "steadiness"),
              "size": ("volume", "box volume", "size"), "footprint": ("base area", "footprint", "bottom-face area")}
#: key -> (what the box below has "more of" than the one resting on it, ... "less of"): "on a box with more ___"
REST_MORE = {"weight": ("mass", "weight"), "size": ("volume", "space inside"), "footprint": ("base area", "floor space")}

BOTTOM = ("at the bottom", "on the bottom", "on the floor", "at the base", "down low", "on the ground",
          "at the very bottom", "lowest")
TOP = ("on top", "at the top", "up top", "up high", "at the very top", "highest", "on the peak")
BELOW = ("below it", "beneath it", "under it", "underneath it", "it sits on", "it rests on", "it's resting on",
         "it is stacked on")
ABOVE = ("above it", "on top of it", "resting on it", "stacked on it")
UP_WORDS = ("as you go up", "as the tower rises", "going up", "toward the top", "from the bottom up",
            "as the stack grows")
BOTTOM_UP = ("Bottom to top", "From the floor up", "From the bottom up", "Going up", "Ground up",
             "From the ground up", "Upward", "Bottom up", "Floor to ceiling", "Reading from the bottom")
TOP_DOWN = ("Top down", "Top to bottom", "From the top down", "Going down", "Reading from the top",
            "From the top", "Top first", "Downward")


def _pick(rng: random.Random, seq):
    return seq[rng.randrange(len(seq))]


class _Key:
    """One key of a reading with its two ends: ``b`` the end at the bottom, ``t`` the top end."""

    def __init__(self, key: str, descending: bool, rng: random.Random):
        self.key, self.desc, self.rng = key, descending, rng
        hi, lo = WORDS[key]["high"], WORDS[key]["low"]
        self.b_words, self.t_words = (hi, lo) if descending else (lo, hi)
        self.b_with, self.t_with = BOX_WITH[key] if descending else BOX_WITH[key][::-1]
        # "more of the value" goes lower when descending
        self.more_lower = MORE_LESS[key][0] if descending else MORE_LESS[key][1]
        self.more_higher = MORE_LESS[key][1] if descending else MORE_LESS[key][0]

    def b(self, form: int) -> str:
        return _pick(self.rng, self.b_words)[form]

    def t(self, form: int) -> str:
        return _pick(self.rng, self.t_words)[form]

    def noun(self) -> str:
        return _pick(self.rng, NOUNS[self.key])


# --- single-key sentences: each returns a text for (key, direction) ------------------------------

def _orient_range(k: _Key, r) -> str:
    if r.random() < 0.5:
        return f"{_pick(r, BOTTOM_UP)}{_pick(r, (': ', ', ', ' - '))}{k.b(0)} to {k.t(0)}"
    return f"{_pick(r, TOP_DOWN)}{_pick(r, (': ', ', ', ' - '))}{k.t(0)} to {k.b(0)}"


def _range_orient(k: _Key, r) -> str:
    if r.random() < 0.5:
        return f"{_pick(r, ('go', 'stack them', 'build it', 'arrange them'))} {k.b(0)} to {k.t(0)} " \
               f"{_pick(r, ('going upward', 'from the bottom up', 'as the tower rises', 'from the floor up'))}"
    return f"{_pick(r, ('go', 'stack them', 'order them', 'arrange them'))} {k.t(0)} to {k.b(0)} " \
           f"{_pick(r, ('from the top down', 'going down', 'reading from the top', 'top to bottom'))}"


def _relation(k: _Key, r) -> str:
    subj = _pick(r, ("each box", "every box", "each one", "every box in the stack", "each layer"))
    modal = _pick(r, ("should be", "must be", "has to be", "needs to be", "is"))
    if r.random() < 0.5:
        return f"{subj} {modal} {k.t(1)} than the {_pick(r, ('one', 'box'))} {_pick(r, BELOW)}"
    return f"{subj} {modal} {k.b(1)} than the {_pick(r, ('one', 'box'))} {_pick(r, ABOVE)}"


def _relation_noun(k: _Key, r) -> str:
    subj = _pick(r, ("each box", "every box", "each one"))
    noun = _pick(r, {"weight": ("mass", "weight", "kilos"), "stability": ("stability",),
                     "size": ("volume", "space inside"), "footprint": ("base area", "footprint", "floor space")}[k.key])
    more = "more" if not k.desc else "less"
    if noun == "kilos":
        more = "more" if not k.desc else "fewer"
    return f"{subj} {_pick(r, ('should have', 'must have', 'needs'))} {more} {noun} than the " \
           f"{_pick(r, ('one', 'box'))} {_pick(r, BELOW)}"


def _negated_relation(k: _Key, r) -> str:
    lead = _pick(r, ("never put", "don't put", "do not put", "don't ever stack", "never place", "avoid putting"))
    c = r.random()
    if c < 0.4:
        return f"{lead} a {k.t(1)} box {_pick(r, ('under', 'below', 'beneath', 'underneath'))} a {k.b(1)} one"
    if c < 0.8:
        return f"{lead} a {k.b(1)} box {_pick(r, ('on', 'on top of', 'above', 'over'))} a {k.t(1)} one"
    return f"no {k.b(1)} box should {_pick(r, ('ever sit', 'sit', 'rest', 'go'))} " \
           f"{_pick(r, ('on', 'on top of', 'above'))} a {k.t(1)} one"


def _negated_with(k: _Key, r) -> str:
    # "no box whose contents move the most ... above one ..." is awkward; use the plain 'a X box'
    lead = _pick(r, ("don't let any", "never let a", "no"))
    verb = "sit" if lead != "no" else _pick(r, ("should sit", "may sit", "goes"))
    if r.random() < 0.5:
        return f"{lead} {k.b(1)} box {verb} above a {k.t(1)} one"
    return f"{lead} {k.t(1)} box {verb} below a {k.b(1)} one"


def _placing(k: _Key, r) -> str:
    c = r.random()
    if c < 0.25:
        return f"start {_pick(r, ('the tower', 'the stack', ''))} with the {k.b(2)} box and end with the {k.t(2)} one"
    if c < 0.45:
        return f"first box placed: the {k.b(2)} one. last box: the {k.t(2)} one"
    if c < 0.65:
        return f"begin with the box {_pick(r, k.b_with)} and finish with the one {_pick(r, k.t_with)}"
    if c < 0.85:
        return f"put the {k.b(2)} one down first and keep placing {(w := k.t(1))} and {w} ones on it"
    return f"the first box down should be the {k.b(2)}; the last one placed, up top, the {k.t(2)}"


def _trend(k: _Key, r) -> str:
    c = r.random()
    if c < 0.4:
        w = k.t(1)
        return f"{_pick(r, ('bottom to top', 'from the floor up', 'going up'))}, the boxes should get {w} and {w}"
    if c < 0.7:
        return f"the boxes {_pick(r, ('should get', 'get', 'must get'))} {k.t(1)} {_pick(r, UP_WORDS)}"
    noun = _pick(r, {"weight": ("weight", "mass"), "stability": ("stability",), "size": ("volume", "size"),
                     "footprint": ("base area", "footprint")}[k.key])
    verb = _pick(r, ("grow", "increase", "go up", "rise")) if not k.desc else \
        _pick(r, ("shrink", "decrease", "go down", "drop"))
    return f"{noun} should {verb} {_pick(r, UP_WORDS)}"


def _comparative(k: _Key, r) -> str:
    if r.random() < 0.5:
        return f"{_pick(r, k.more_lower)}, the lower {_pick(r, ('it goes', 'the box goes', 'it sits', 'it should sit'))}"
    return f"{_pick(r, k.more_higher)}, the higher {_pick(r, ('it goes', 'the box goes', 'it sits', 'it should go'))}"


def _sort(k: _Key, r) -> str:
    noun = k.noun()
    c = r.random()
    if c < 0.35:
        up = r.random() < 0.6
        word = ("descending" if k.desc else "ascending") if up else ("ascending" if k.desc else "descending")
        frm = _pick(r, ("from the floor", "from the bottom", "from the ground", "bottom first", "floor first")) if up \
            else _pick(r, ("from the top", "top first", "counted from the top"))
        return f"sort by {noun} {word}, {frm}"
    if c < 0.7:
        most, least = ("most", "least") if k.desc else ("least", "most")
        if r.random() < 0.5:
            most, least = ("highest", "lowest") if k.desc else ("lowest", "highest")
        return f"order by {noun}, {most} at the {_pick(r, ('bottom', 'base', 'floor'))}" + \
            (f", {least} at the top" if r.random() < 0.5 else "")
    return f"rank them by {noun} and put the {_pick(r, ('biggest', 'highest', 'largest')) if k.desc else _pick(r, ('smallest', 'lowest'))} " \
           f"{_pick(r, ('value', 'number', 'one'))} {_pick(r, BOTTOM)}"


def _positions(k: _Key, r) -> str:
    c = r.random()
    b = f"the {k.b(2)} {_pick(r, ('box', 'one', 'boxes'))} {_pick(r, BOTTOM + ('sitting on the ground',))}"
    t = f"the {k.t(2)} {_pick(r, ('box', 'one', 'ones'))} {_pick(r, TOP + ('crowning the stack',))}"
    if c < 0.5:
        return f"{_pick(r, ('I want ', 'put ', '', 'please put '))}{b} and {t}"
    return f"{_pick(r, ('I want ', 'put ', ''))}{t} and {b}"


def _pairs(k: _Key, r) -> str:
    c = r.random()
    if c < 0.5:
        return f"{k.b(0)} {_pick(r, ('boxes', 'ones', 'stuff', 'crates'))} {_pick(r, BOTTOM)}, " \
               f"{k.t(0)} {_pick(r, ('ones', 'boxes', 'stuff'))} {_pick(r, TOP)}"
    return f"{k.t(0)} {_pick(r, ('ones', 'boxes', 'stuff'))} {_pick(r, TOP)}, {k.b(0)} {_pick(r, ('ones', 'boxes'))} {_pick(r, BOTTOM)}"


def _carry(k: _Key, r) -> str:
    verb = _pick(r, ("carry", "support", "hold up", "bear the weight of", "take the load of", "prop up"))
    return f"the {k.b(2)} box should {verb} {_pick(r, ('the others', 'the rest', 'everything else', 'all the others'))}"


def _keep(k: _Key, r) -> str:
    c = r.random()
    if c < 0.5:
        return f"keep {k.t(0)} boxes {_pick(r, ('off the bottom', 'away from the floor', 'near the top', 'up high'))}"
    return f"keep {k.b(0)} boxes {_pick(r, ('off the top', 'away from the top', 'near the floor', 'down low'))}"


def _rest_on(k: _Key, r) -> str:
    """A rule on the box below: "a box may only rest on a box that is at least as heavy as it"."""
    subj = _pick(r, ("a box may only", "a box can only", "each box may only", "only let a box", "a box should only"))
    verb = _pick(r, ("rest on", "sit on", "be placed on", "be stacked on", "go on"))
    if subj == "only let a box":
        verb = _pick(r, ("rest on", "sit on", "go on"))
    below = _pick(r, ("a box", "one", "a box"))
    c = r.random()
    if k.key == "stability" and c < 0.3:
        # the box below moves less (descending) or more (ascending) than the one resting on it
        if c < 0.15:
            how = "less" if k.desc else "more"
            return f"{subj} {verb} {below} whose contents move {how} than {_pick(r, ('its own', 'its own do', 'its contents'))}"
        how = "no more than" if k.desc else "at least as much as"
        return f"{subj} {verb} {below} whose contents move {how} its own"
    if c < 0.35:
        return f"{subj} {verb} {below} that is {k.b(1)} than {_pick(r, ('it', 'itself', 'it is'))}"
    if c < 0.6:
        return f"{subj} {verb} {below} that is at least as {k.b(0)} as {_pick(r, ('it', 'it is', 'itself'))}"
    if c < 0.8:
        return f"{subj} {verb} {below} that is no {k.t(1)} than {_pick(r, ('it', 'it is', 'itself'))}"
    if k.key in REST_MORE:
        noun = _pick(r, REST_MORE[k.key])
        if r.random() < 0.5:
            return f"{subj} {verb} {below} with {'more' if k.desc else 'less'} {noun} than {_pick(r, ('it', 'itself', 'it has'))}"
        return f"{subj} {verb} {below} with {'at least as much' if k.desc else 'no more'} {noun} " + \
            ("as it" if k.desc else "than it")
    return f"{subj} {verb} {below} that is {k.b(1)}"


def _never_rest(k: _Key, r) -> str:
    """The same rule negated: "a box must never rest on a lighter one"."""
    c = r.random()
    if c < 0.5:
        return f"a box {_pick(r, ('must never', 'should never', 'may never', 'must not'))} " \
               f"{_pick(r, ('rest on', 'sit on', 'be stacked on', 'go on top of'))} a {k.t(1)} one"
    return f"{_pick(r, ('never stack a box on', 'do not stack anything on', 'nothing goes on'))} " \
           f"{_pick(r, ('a box that is', 'one that is'))} {k.t(1)} than {_pick(r, ('itself', 'it', 'the box above'))}"


def _slots(k: _Key, r) -> str:
    """A list of places: "bottom slot: the heaviest box. second from the floor: the next heaviest. top: the lightest"."""
    b, t = k.b_words, k.t_words
    bw = _pick(r, b)[2]
    tw = _pick(r, t)[2]
    one = _pick(r, ("box", "one"))
    c = r.random()
    sep = _pick(r, (". ", ", ", "; ", " "))
    if c < 0.3:
        return sep.join((f"{_pick(r, ('bottom slot', 'bottom', 'floor level', 'level 1'))}: the {bw} {one}",
                         f"{_pick(r, ('second from the floor', 'next one up', 'level 2'))}: the next {bw}",
                         f"{_pick(r, ('top', 'top slot', 'last level'))}: the {tw} {one}"))
    if c < 0.5:
        return f"bottom slot the {bw} {one}{sep}second from the floor the next {bw}{sep}and so on up to the {tw} at the top"
    if c < 0.7:
        return sep.join((f"{_pick(r, ('top slot', 'top', 'highest level'))}: the {tw} {one}",
                         f"{_pick(r, ('next one down', 'second from the top', 'below that'))}: the next {tw}",
                         f"{_pick(r, ('bottom', 'floor', 'bottom slot'))}: the {bw} {one}"))
    if c < 0.85:
        return f"position 1 (the floor) = the {bw} {one}, position 2 = the next {bw}, and so on until the {tw} on top"
    return f"bottom: the {bw} {one}{sep}middle: the ones in between{sep}top: the {tw} {one}"


def _spec(k: _Key, r) -> str:
    """A specification: "Spec: mass shall decrease monotonically with height"."""
    noun = _pick(r, SPEC_NOUNS[k.key])
    lead = _pick(r, ("spec: ", "requirement: ", "constraint: ", "rule: ", ""))
    modal = _pick(r, ("shall", "must", "should"))
    c = r.random()
    if c < 0.35:
        verb = _pick(r, ("decrease", "go down", "fall")) if k.desc else _pick(r, ("increase", "go up", "rise"))
        return f"{lead}{noun} {modal} {verb} {_pick(r, ('monotonically ', 'strictly ', ''))}with height " \
               f"{_pick(r, ('in the stack', 'in the tower', 'above the floor', ''))}"
    if c < 0.7:
        word = "non-increasing" if k.desc else "non-decreasing"
        return f"{lead}{noun} {modal} be {word} from the {_pick(r, ('floor', 'bottom', 'base'))} upward"
    word = "descending" if k.desc else "ascending"
    return f"{lead}{noun} {word} with height, {'largest' if k.desc else 'smallest'} value at the floor"


def _analogy(k: _Key, r) -> str:
    """A shape: "like a pyramid by weight: heavy at the base, light at the peak"."""
    noun = _pick(r, NOUNS[k.key][:2])
    shape = _pick(r, ("like a pyramid", "a pyramid", "like a wedding cake", "pyramid-style")) if k.desc else \
        _pick(r, ("like an upside-down pyramid", "an inverted pyramid", "upside-down pyramid", "a reverse pyramid"))
    tail = ""
    if r.random() < 0.7:
        what = _pick(r, ("stuff", "boxes", "ones"))
        base = _pick(r, (("makes the base" if what == "stuff" else "make up the base"), "at the base", "at the bottom"))
        tail = f": the {k.b(0)} {what} {base}, the {k.t(0)} {_pick(r, ('stuff', 'ones', 'boxes'))} " \
               f"{_pick(r, ('the peak', 'at the peak', 'on top'))}"
    return f"{shape} {_pick(r, ('by', 'going by', 'in terms of'))} {noun}{tail}"


def _noun_range(k: _Key, r) -> str:
    """Ends named by nouns: "Top down: biggest footprint to smallest footprint", "most kilos at the floor"."""
    hb, lb = NOUN_END[k.key]
    bn, tn = (_pick(r, hb), _pick(r, lb)) if k.desc else (_pick(r, lb), _pick(r, hb))
    c = r.random()
    if c < 0.3:
        return f"{_pick(r, TOP_DOWN)}{_pick(r, (': ', ', ', ' - '))}{tn} to {bn}"
    if c < 0.5:
        return f"{_pick(r, BOTTOM_UP)}{_pick(r, (': ', ', ', ' - '))}{bn} to {tn}"
    if c < 0.75:
        return f"the box with the {bn} {_pick(r, BOTTOM)}, working up to the {tn} at the top"
    return f"{bn} {_pick(r, ('on the floor', 'at the base', 'at the bottom'))}, {tn} {_pick(r, TOP)}"


SINGLE = {"orient-range": _orient_range, "range-orient": _range_orient, "relation": _relation,
          "relation-noun": _relation_noun, "negated-relation": _negated_relation, "negated-with": _negated_with,
          "placing": _placing, "trend": _trend, "comparative": _comparative, "sort": _sort,
          "positions": _positions, "pairs": _pairs, "carry": _carry, "keep": _keep, "rest-on": _rest_on,
          "never-rest": _never_rest, "slots": _slots, "spec": _spec, "analogy": _analogy, "noun-range": _noun_range}


# --- short rules and tie clauses for joint preferences --------------------------------------------

def _short(k: _Key, r) -> str:
    """A short main rule for one key."""
    c = r.random()
    if c < 0.2:
        return f"{k.b(0)} {_pick(r, ('boxes', 'ones', 'stuff'))} {_pick(r, BOTTOM)}"
    if c < 0.35:
        return f"{k.b(2)} {_pick(r, BOTTOM)}, {k.t(2)} {_pick(r, TOP)}"
    if c < 0.5:
        return f"{k.b(0)} low, {k.t(0)} high"
    if c < 0.65:
        return f"go {k.b(0)} to {k.t(0)} from the bottom up"
    if c < 0.8:
        return f"{k.t(2)} {_pick(r, TOP)}"
    return _pick(r, (_sort, _comparative, _relation, _orient_range))(k, r)


def _tie_effect(k: _Key, r) -> str:
    """What a tie-break rule does: 'the heavier one goes lower'."""
    c = r.random()
    one = _pick(r, ("one", "box"))
    if c < 0.3:
        return f"the {k.b(1)} {one} {_pick(r, ('goes lower', 'goes underneath', 'goes below', 'sits lower', 'goes first', 'goes under'))}"
    if c < 0.5:
        return f"the {k.t(1)} {one} {_pick(r, ('goes higher', 'goes on top', 'goes above', 'sits higher', 'goes last'))}"
    if c < 0.65:
        return f"put the {k.b(1)} {one} {_pick(r, ('lower', 'below', 'underneath', 'first'))}"
    if c < 0.8:
        return f"the one {_pick(r, k.b_with)} {_pick(r, ('goes lower', 'goes first', 'goes underneath'))}"
    if c < 0.9:
        # read from the top, the top end comes first
        return f"{_pick(r, ('top down', 'from the top', 'reading from the top'))}, go from {k.t(2)} to {k.b(2)}"
    return f"go {k.b(0)} to {k.t(0)} {_pick(r, ('from the bottom', 'going up', 'from the floor up'))}"


def _tie_clause(prev: _Key, k: _Key, r, still: bool) -> str:
    """A tie-break rule for ``k`` on boxes that ``prev`` leaves tied."""
    if still:
        lead = _pick(r, ("if still tied, ", "for anything still tied, ", "any remaining ties: ",
                         "if those match too, ", "after that, ", "and finally, "))
        return lead + _tie_effect(k, r)
    c = r.random()
    effect = _tie_effect(k, r)
    noun = _pick(r, TIE_ADJ_NOUN[prev.key])
    if c < 0.3:
        return f"{_pick(r, ('when', 'if', 'where'))} two boxes {_pick(r, TIE_COND[prev.key])}, {effect}"
    if c < 0.36:
        return f"{_pick(r, ('tie on', 'same', 'equal'))} {noun}? {_pick(r, ('then ', 'then, ', ''))}{effect}"
    if c < 0.45:
        return f"{_pick(r, ('for', 'among'))} same-{noun} boxes, {effect}"
    if c < 0.55:
        return f"{_pick(r, ('with equal', 'for equal', 'at equal'))} {noun}, {effect}"
    if c < 0.65:
        return f"{_pick(r, ('tie-break:', 'tiebreaker:', 'ties:', 'break ties so that'))} {effect}"
    if c < 0.8:
        knoun = _pick(r, NOUNS[k.key][:2])
        end = (k.b(2) + " lower") if r.random() < 0.5 else (k.t(2) + " higher")
        if r.random() < 0.2:
            return f"use {knoun} to settle ties, {end}"
        return f"{_pick(r, ('ties broken by', 'break ties by', 'settle ties with', 'ties go by'))} {knoun}, {end}"
    if c < 0.9:
        return f"among equals, {effect}"
    if r.random() < 0.5:
        return f"then by {_pick(r, NOUNS[k.key][:2])}, {k.b(2)} lower"
    return f"{_pick(r, ('then', 'next,', 'secondly,'))} {_short(k, r)}"


def _joint(keys: list[_Key], r) -> str:
    c = r.random()
    if c < 0.15:
        labels = (("primary rule", "secondary rule", "third rule"), ("first", "second", "third"),
                  ("main rule", "tie-break", "last resort"))[r.randrange(3)]
        return ". ".join(f"{lab}: {_short(k, r)}" for lab, k in zip(labels, keys))
    if c < 0.3:
        body = ", then ".join(f"{_pick(r, NOUNS[k.key][:2])} ({_short(k, r)})" for k in keys)
        return f"{_pick(r, ('priority:', 'order of importance:', 'rank by'))} {body}"
    if c < 0.4:
        up = r.random() < 0.6
        parts = []
        for k in keys:
            asc = (not k.desc) if up else k.desc
            parts.append(f"{_pick(r, NOUNS[k.key][:2])} {'ascending' if asc else 'descending'}")
        tail = _pick(r, (", all from the floor up", ", counted from the bottom", ", bottom first")) if up \
            else _pick(r, (", all counted from the top", ", top first", ", reading from the top"))
        return "sort by " + ", then ".join(parts) + tail
    text = _short(keys[0], r) if r.random() < 0.5 else SINGLE[_pick(r, list(SINGLE))](keys[0], r)
    for i, k in enumerate(keys[1:]):
        clause = _tie_clause(keys[i], k, r, still=i > 0)
        text += _pick(r, ("; ", ". ", ", ") if clause.startswith("and ") else ("; ", ", and ", ". ", ", ")) + clause
    return text


# --- surface --------------------------------------------------------------------------------------

def _typo(word: str, r) -> str:
    if len(word) < 5 or not word.isalpha():
        return word
    i = r.randrange(1, len(word) - 1)
    c = r.random()
    if c < 0.4:
        return word[:i] + word[i + 1:]
    if c < 0.7:
        return word[:i] + word[i] + word[i:]
    return word[:i] + word[i + 1] + word[i] + word[i + 2:]


def _surface(text: str, r) -> str:
    if r.random() < 0.12:
        words = text.split(" ")
        j = r.randrange(len(words))
        words[j] = _typo(words[j], r)
        text = " ".join(words)
    c = r.random()
    if c < 0.55:
        text = text[:1].upper() + text[1:]
        text = re.sub(r"([.:]\s+)([a-z])", lambda m: m.group(1) + m.group(2).upper(), text)
        text += _pick(r, (".", ".", ".", "!", ", please.", ""))
    elif c < 0.8:
        text += _pick(r, ("", " pls", " please", " thx", " thanks"))
    else:
        text = _pick(r, ("please ", "robot, ", "ok so ", "hey, ", "i'd like this: ")) + text
    return re.sub(r"\s+", " ", text).strip()


def composed_pairs(n: int, seed: int = 0) -> list[tuple[str, str]]:
    """``n`` (text, canonical name) pairs, reproducible from ``seed``: 55 % one key, 33 % two,
    12 % three keys, every key and direction equally likely, no held-out word."""
    from ..preferences import KEYS

    r = random.Random(seed)
    out: list[tuple[str, str]] = []
    seen: set[str] = set()
    while len(out) < n:
        u = r.random()
        count = 1 if u < 0.55 else 2 if u < 0.88 else 3
        names = r.sample(list(KEYS), count)
        keys = [_Key(name, r.random() < 0.5, r) for name in names]
        label = " & ".join(k.key + ("" if k.desc else " ascending") for k in keys)
        text = SINGLE[_pick(r, list(SINGLE))](keys[0], r) if count == 1 else _joint(keys, r)
        text = re.sub(r"\ba ([aeiou])", r"an \1", re.sub(r"\s+", " ", text).strip())
        text = _surface(text, r)
        if text in seen or _is_heldout_text(text):
            continue
        seen.add(text)
        out.append((text, label))
    return out


assert not any(w in HELDOUT_WORDS for ends in WORDS.values() for e in ends.values() for t in e for w in t)
