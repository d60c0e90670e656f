"""Stacking preferences: keys, directions, parsing everyday phrasings, sort_p, phi and the score.

Notation fixed in design.md: ``sort_p(a)`` is a stable sort of the boxes of ``a`` by key p, bottom
first; ``phi(a, p) = lev(a, sort_p(a)) / |a|`` (Levenshtein over box names); for a joint preference
P, ``phi(a, P)`` is the mean over its keys; the preference score is ``1 - phi(a, P)``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Mapping, Sequence

from .errors import ParameterError
from .records import BoxObservation

KEYS = ("weight", "stability", "size", "footprint")
#: keys a robot must measure; the others are visible from the start
HIDDEN_KEYS = ("weight", "stability")


class PreferenceError(ParameterError):
    """A preference text that cannot be read."""


@dataclass(frozen=True)
class Preference:
    """One key; ``descending`` = the largest value at the bottom (the default)."""

    key: str
    descending: bool = True

    def __post_init__(self) -> None:
        if self.key not in KEYS:
            raise PreferenceError(f"unknown preference key {self.key!r} (use {', '.join(KEYS)})")

    def __str__(self) -> str:
        return self.key if self.descending else f"{self.key} ascending"


@dataclass(frozen=True)
class JointPreference:
    """One or several preferences; phi is averaged over them."""

    parts: tuple[Preference, ...]
    text: str = ""

    def __post_init__(self) -> None:
        if not self.parts:
            raise PreferenceError("a preference needs at least one key")
        keys = [p.key for p in self.parts]
        if len(set(keys)) != len(keys):
            raise PreferenceError(f"preference names a key twice: {self.text or keys}")

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self.parts)

    @property
    def name(self) -> str:
        """Canonical name, e.g. ``weight & stability`` (the paper's table rows)."""
        return " & ".join(str(p) for p in self.parts)

    @property
    def needs_hidden(self) -> bool:
        return any(k in HIDDEN_KEYS for k in self.keys)

    def describe(self) -> str:
        """How the preference reads, e.g. ``weight (heaviest at the bottom)``."""
        return f"{self.name} ({', then '.join(_END_WORDS[p.key][0 if p.descending else 1] + ' at the bottom' for p in self.parts)})"


_END_WORDS = {"weight": ("heaviest", "lightest"), "stability": ("most stable", "least stable"),
              "size": ("largest", "smallest"), "footprint": ("widest footprint", "narrowest footprint")}


# --- values --------------------------------------------------------------------------------------

def _raw_value(obs: BoxObservation | Mapping, key: str) -> float | None:
    get = (lambda k: obs.get(k)) if isinstance(obs, Mapping) else (lambda k: getattr(obs, k, None))
    if key == "weight":
        return get("weight_kg")
    if key == "stability":
        return get("stability")
    size = get("size_m")
    return None if size is None else (size[0] * size[1] * size[2] if key == "size" else size[0] * size[1])


def is_known(obs: BoxObservation | Mapping, key: str) -> bool:
    """Whether ``obs`` has a value for ``key`` (weight and stability are unknown until measured)."""
    return _raw_value(obs, key) is not None


def needed_keys(pref: "JointPreference | None") -> tuple[str, ...]:
    """The keys a preference needs values for; every key when the text could not be read (an LLM
    planner given free text may use any of them)."""
    return KEYS if pref is None else pref.keys


def known_boxes(boxes: Sequence[BoxObservation], pref: "JointPreference | None") -> list[str]:
    """Names of the boxes that have a value for every key ``pref`` needs (:func:`needed_keys`), in
    input order.  The one definition of "known" for every planner: online, a plan is complete when
    every known box stands in the stack."""
    keys = needed_keys(pref)
    return [b.box for b in boxes if all(is_known(b, k) for k in keys)]


def value(obs: BoxObservation | Mapping, key: str) -> float:
    """A box's value for ``key`` (kg, [0, 1], m^3, m^2).  Raises if it is not known."""
    v = _raw_value(obs, key)
    if v is None:
        name = obs.get("box") if isinstance(obs, Mapping) else getattr(obs, "box", None)
        raise PreferenceError(f"box {name!r} has no known {key}")
    return float(v)


def sort_p(stack: Sequence[str], pref: Preference, boxes: Mapping[str, BoxObservation]) -> list[str]:
    """Stable sort of the box names in ``stack`` by ``pref``, bottom first."""
    sign = -1.0 if pref.descending else 1.0
    return sorted(stack, key=lambda b: sign * value(boxes[b], pref.key))


def lev(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two sequences of box names."""
    from rapidfuzz.distance import Levenshtein

    return int(Levenshtein.distance(list(a), list(b)))


def phi(stack: Sequence[str], pref: JointPreference | Preference,
        boxes: Mapping[str, BoxObservation]) -> float:
    """Normalised distance of ``stack`` from its sorted order: 0 = perfect, 1 = all positions wrong."""
    if not stack:
        return 0.0
    parts = pref.parts if isinstance(pref, JointPreference) else (pref,)
    return sum(lev(stack, sort_p(stack, p, boxes)) for p in parts) / (len(parts) * len(stack))


def preference_score(stack: Sequence[str], pref: JointPreference | Preference,
                     boxes: Mapping[str, BoxObservation]) -> float:
    """``1 - phi(stack, pref)``."""
    return 1.0 - phi(stack, pref, boxes)


# --- parsing everyday phrasings ------------------------------------------------------------------

# words naming a key, with the sign of the magnitude they mean (+1 large, -1 small, 0 neutral)
_WORDS: dict[str, tuple[str, int]] = {}
for _key, _words in {
    "weight": {"heavy": 1, "heavier": 1, "heaviest": 1, "heavily": 1, "light": -1, "lighter": -1,
               "lightest": -1, "weight": 0, "weights": 0, "weighs": 0, "weigh": 0, "mass": 0,
               "massive": 1, "weighty": 1},
    "stability": {"stable": 1, "stabler": 1, "stablest": 1, "stability": 0, "steady": 1,
                  "steadier": 1, "steadiest": 1, "solid": 1, "rigid": 1, "firm": 1, "unstable": -1,
                  "wobbly": -1, "rattling": -1, "rattly": -1, "rattle": -1, "rattles": -1,
                  "loose": -1, "looser": -1, "loosest": -1, "shaky": -1, "instability": 0},
    "size": {"big": 1, "bigger": 1, "biggest": 1, "large": 1, "larger": 1, "largest": 1,
             "small": -1, "smaller": -1, "smallest": -1, "size": 0, "sizes": 0, "volume": 0,
             "bulky": 1, "bulkier": 1, "bulkiest": 1, "tiny": -1, "little": -1},
    "footprint": {"footprint": 0, "footprints": 0, "wide": 1, "wider": 1, "widest": 1,
                  "narrow": -1, "narrower": -1, "narrowest": -1, "area": 0, "broad": 1,
                  "broader": 1, "broadest": 1},
}.items():
    for _w, _s in _words.items():
        _WORDS[_w] = (_key, _s)

_BOTTOM = ("at the bottom", "on the bottom", "to the bottom", "at the base", "underneath", "below",
           "beneath", "under", "lowest", "first", "bottom", "down", "lower", "ground", "floor")
_TOP = ("on top", "at the top", "on the top", "to the top", "above", "last", "top", "upper",
        "highest", "up")
_NEGATE = ("least", "less", "fewest", "fewer")
_SPLIT = re.compile(r"\s*(?:,|;|&|\+|\bthen\b|\band\b|\bfollowed by\b|\bafter that\b|\bplus\b)\s*")


def _clause(text: str, full: str) -> tuple[str, int, int, bool] | None:
    """(key, sign, position, ranged) of one clause: sign +1 = large values named, -1 = small, 0 =
    neutral ("by weight"); position +1 = bottom, -1 = top, 0 = not said; ``ranged`` = "heavy to
    light", which fixes the direction by itself."""
    words = re.findall(r"[a-z]+", text)
    found = [(i, _WORDS[w]) for i, w in enumerate(words) if w in _WORDS]
    if not found:
        return None
    keys = {k for _, (k, _) in found}
    if len(keys) > 1:
        # "large base area", "largest footprint" -> footprint; "wide and heavy" is split earlier
        if "footprint" in keys and (words.count("base") + words.count("area") > 0
                                    or keys == {"footprint", "size"}):
            keys = {"footprint"}
        else:
            raise PreferenceError(f"cannot read preference {full!r}: {text!r} names "
                                  f"{' and '.join(sorted(keys))} at once")
    key = keys.pop()
    i0, (_, sign) = next((i, ks) for i, ks in found if ks[0] == key and ks[1] != 0) \
        if any(ks[0] == key and ks[1] != 0 for _, ks in found) else found[0]
    if any(w in _NEGATE for w in words[max(0, i0 - 2):i0]):
        sign = -sign
    padded = f" {' '.join(words)} "
    # "heaviest to lightest", "from light to heavy": the first adjective goes at the bottom
    signs = [s for _, (k, s) in found if k == key and s != 0]
    if re.search(r"\bto\b", padded) and len(signs) >= 2 and signs[0] != signs[-1]:
        return key, signs[0], 1, True
    bottom = any(f" {p} " in padded for p in _BOTTOM)
    top = any(f" {p} " in padded for p in _TOP)
    if "base" in words and key != "footprint":
        bottom = True
    if bottom and top:
        raise PreferenceError(f"cannot read preference {full!r}: {text!r} says both top and bottom")
    return key, sign, 1 if bottom else -1 if top else 0, False


def parse_preference(text: str) -> JointPreference:
    """Read a preference such as "heaviest at the bottom", "lightest on top", "put the bigger boxes
    underneath" or "most stable first, then by weight".  Canonical names ("weight & stability",
    "footprint") work too.  Raises :class:`PreferenceError` for text it cannot read.
    """
    if not isinstance(text, str) or not text.strip():
        raise PreferenceError("empty preference")
    t = text.lower().strip().rstrip(".!")
    raw = []
    for clause in filter(None, (c.strip() for c in _SPLIT.split(t))):
        c = _clause(clause, text)
        if c is None:
            if re.fullmatch(r"(sort|stack|order|it|them|the boxes|boxes|by|please|\s)+", clause):
                continue
            raise PreferenceError(f"cannot read preference {text!r}: no property in {clause!r} "
                                  f"(name {', '.join(KEYS)})")
        raw.append(c)
    parts: list[Preference] = []
    for i, (key, sign, position, ranged) in enumerate(raw):
        if ranged:
            p = Preference(key, sign > 0)
        elif sign == 0:
            p = Preference(key, position >= 0)  # "by weight": largest at the bottom
        else:
            if position == 0:
                # "light and small boxes on top": a clause without a position takes the next
                # clause's; "heavy ones" alone means the named end goes down first
                position = next((q[2] for q in raw[i + 1:] if q[2] != 0 and q[1] != 0), 1)
            p = Preference(key, sign * position > 0)
        same = [q for q in parts if q.key == p.key]
        if same and same[0].descending != p.descending:
            raise PreferenceError(f"cannot read preference {text!r}: it asks for {p.key} both ways")
        if not same:  # "heavy ones down, light ones up" says the same thing twice
            parts.append(p)
    if not parts:
        raise PreferenceError(f"cannot read preference {text!r}: it names no property "
                              f"({', '.join(KEYS)})")
    return JointPreference(tuple(parts), text)
