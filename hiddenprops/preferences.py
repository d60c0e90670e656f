"""Stacking preferences: keys, directions, parsing everyday phrasings, sort_p, phi and the score.

Notation fixed in design.md: ``sort_p(a)`` is a stable sort of the boxes of ``a`` by key p, bottom
first; ``phi(a, p) = lev(a, sort_p(a)) / |a|`` (Levenshtein over box names); for a joint preference
P, ``phi(a, P)`` is the mean over its keys; the preference score is ``1 - phi(a, P)``.
"""

from __future__ import annotations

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


def from_canonical(name: str) -> JointPreference:
    """The preference a canonical name stands for: keys joined by `` & ``, each optionally followed
    by `` ascending`` (``weight & stability``, ``weight ascending``).  PreferenceError otherwise."""
    if not isinstance(name, str) or not name.strip():
        raise PreferenceError("empty preference name")
    parts = []
    for p in name.split("&"):
        words = p.split()
        if not words or words[0] not in KEYS or words[1:] not in ([], ["ascending"]):
            raise PreferenceError(f"not a canonical preference name: {name!r} (keys {', '.join(KEYS)} "
                                  "joined by ' & ', each optionally followed by 'ascending')")
        parts.append(Preference(words[0], not words[1:]))
    return JointPreference(tuple(parts), name.strip())


def all_readings(max_keys: int = 3) -> list[str]:
    """Every canonical preference name of 1 to ``max_keys`` distinct keys in order, each key
    descending or ascending: the finite set a text can be read as (248 names for 3 keys)."""
    import itertools

    out = []
    for n in range(1, max_keys + 1):
        for keys in itertools.permutations(KEYS, n):
            for asc in itertools.product((False, True), repeat=n):
                out.append(" & ".join(k + (" ascending" if a else "") for k, a in zip(keys, asc)))
    return out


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


# --- parsing everyday phrasings (the grammar: hiddenprops.preference_parser) ----------------------

def check_text(text) -> str:
    """The preference text if it is one a planner can be given: not empty, at most 500
    characters, plain printable English characters.  PreferenceError otherwise (any planner)."""
    from .preference_parser import ReadError, check_text as _check

    try:
        return _check(text)
    except ReadError as exc:
        raise PreferenceError(str(exc)) from None


def reading(text: str) -> JointPreference | None:
    """How a planner is given ``text``: the rule parser's reading, or None when it cannot read it
    (an LLM planner then reads the text itself, and every key counts as needed: :func:`known_boxes`)."""
    try:
        return parse_preference(text)
    except PreferenceError:
        return None


def parse_preference(text: str) -> JointPreference:
    """Read a preference such as "heaviest at the bottom", "don't put heavy boxes on top", "the
    more a box weighs, the lower it goes" or "most stable first, then by weight".  Canonical names
    ("weight & stability", "weight ascending") work too.  Raises :class:`PreferenceError` for text
    it cannot read for sure: an unknown word, a negation or comparison outside the constructions it
    knows, or cues that disagree (:mod:`hiddenprops.preference_parser`); it never guesses.
    """
    from .preference_parser import ReadError, read_preference

    if isinstance(text, str) and text.strip():
        try:
            return JointPreference(from_canonical(" ".join(text.split())).parts, text)
        except PreferenceError:
            pass
    try:
        readings = read_preference(text)
    except ReadError as exc:
        msg = str(exc)
        raise PreferenceError(msg if msg.startswith(("cannot read preference", "empty", "preference is"))
                              else f"cannot read preference {text!r}: {msg}") from None
    return JointPreference(tuple(Preference(r.key, r.descending) for r in readings), text)
