"""Reading an order listed box by box: from the top of the tower down, or from the bottom up.

"From the top down: lightest box first, then heavier and heavier, and the heaviest one last,
sitting on the floor" lists the boxes top first.  The grammar reads positions ("at the bottom") and
first/last (first = the floor) but refuses to mix them with a top-down lead.  This module reads
such a list item by item, with the grammar:

- the first item, said of the top ("lightest box" -> "lightest box at the top");
- the last item, said of the floor ("the heaviest one ... on the floor" -> "... at the bottom");
- the items between: comparatives ("then heavier and heavier", "a little bigger each step down",
  "getting lighter toward the floor") or "less and less" / "more and more".

Every item must be read, the first and last items must read the same key in the same direction,
every comparative must agree with them, and at least two of the three kinds of evidence must be
there.  Otherwise :func:`read_top_down` returns None and the grammar reads (or refuses) the text
as before.  Sentences after the list ("If two weigh the same, the smaller one goes lower") are read
by the grammar as tie-breaks, after the list is said again bottom first; they may not use
first/last or another orientation, which the lead would have turned over.

A list said from the bottom up with steps between its ends ("From the bottom up: heaviest, next
heaviest, ... all the way to the lightest", "bottom up: broadest base, then less broad, up to the
one with the tiniest base") is read the same way by :func:`read_bottom_up`, item by item, with the
ends swapped; the grammar tries it only on a text it cannot read itself.
"""

from __future__ import annotations

import re

__all__ = ["read_bottom_up", "read_top_down"]

_LEAD = re.compile(r"^\s*(?:(?:reading|counting|going|looking|listed|listing|starting|working|seen|viewed)\s+)?"
                   r"(?:(?:down\s+)?from\s+(?:the\s+)?top(?:\s+(?:down|downwards?))?|top\s*-?\s*down|"
                   r"(?:looking\s+)?down\s+from\s+(?:the\s+)?(?:top|above)|from\s+above)\s*[:,\-\u2013\u2014]+\s*", re.I)
#: words that lead to the list's last item ("..., down to the heaviest", "ending with the loosest")
_TO_THE_END = (r"down to|ending with|ending up with|finishing with|until|till|working down to|all the way (?:down )?to|"
               r"right down to")
#: joins between the items of the list
_JOIN = re.compile(r"\s*,\s*(?:and\s+)?(?:then\s+)?|\s+then\s+|\s*\.\.\.\s*|\s+and\s+then\s+|"
                   rf"(?<!working)(?<!way)(?<!right)(?<!way down)\s*,?\s+(?=(?:{_TO_THE_END}|"
                   r"and finally|and last(?:ly)?|and the)\b)", re.I)
#: what an item's own lead word adds nothing to
_ITEM_LEAD = re.compile(rf"^(?:and\s+)?(?:then\s+)?(?:{_TO_THE_END}|finally|last(?:ly)?|and finally)\s+", re.I)
#: the first item's "first" ("lightest box first", "the box where nothing moves comes first")
_FIRST = re.compile(r"\s+(?:comes?|goes|is|sits)?\s*first$|\s+on\s+top$|\s+at\s+the\s+(?:very\s+)?top$", re.I)
#: the last item's place ("the heaviest one last, sitting on the floor", "... at the floor")
_LAST = re.compile(r"(?:\s+(?:is\s+|goes\s+|comes\s+)?last)?(?:\s*,?\s*(?:(?:sitting|standing|resting|lying|down|"
                   r"ends up|end up|that sits|which sits|goes|is)\s+)?(?:on|at)\s+(?:the\s+)?(?:very\s+)?"
                   r"(?:floor|ground|bottom|base|deck)|\s*,?\s*touching\s+the\s+(?:floor|ground))?$", re.I)
_FLOOR_SAID = re.compile(r"\b(?:floor|ground|bottom|base|deck)$", re.I)
#: a comparative between the ends ("heavier and heavier", "a little bigger each step down")
_STEP_WORDS = (r"^(?:an?\s+)?(?:(?:a little|a bit|slightly|ever|even|progressively|increasingly|gradually|successively)\s+)?"
               r"(?:getting\s+|growing\s+)?"
               r"(?:(?P<deg>more and more|less and less|more|less)\s+(?P<adj>[a-z-]+)|(?P<cmp>[a-z-]+er)(?:\s+and\s+(?P=cmp))?)"
               r"(?:\s+(?P<noun>ones?|boxes|bases|footprints|contents|volumes?))?")
_STEP = re.compile(_STEP_WORDS + r"(?:\s+(?:each|every)\s+(?:step|level|box)(?:\s+down)?|\s+as\s+you\s+go\s+down|"
                   r"\s+going\s+down|\s+(?:toward|towards)\s+the\s+(?:floor|bottom|ground))?$", re.I)
#: the same step said going up, for :func:`read_bottom_up` ("then a slightly less steady one",
#: "then smaller again", "bigger as you go up")
_STEP_UP = re.compile(_STEP_WORDS + r"(?:\s+(?:each|every)\s+(?:step|level|box)(?:\s+up)?|\s+as\s+you\s+go\s+up|"
                      r"\s+going\s+up|\s+(?:toward|towards)\s+the\s+top|\s+again)?$", re.I)
#: "next heaviest": the next box of the same end as the list's first item
_NEXT = re.compile(r"^(?:the\s+)?next\s+(?:(?P<deg>most|least)\s+)?(?P<adj>[a-z-]+)(?:\s+(?:one|box))?$", re.I)
_FILLER_STEP = re.compile(r"^(?:then\s+)?(?:less and less|more and more|and so on|and so forth|etc\.?|the rest in order|"
                          r"the others in between)$", re.I)
#: words that order by placing, or a range or a direction, which the lead turns over: not allowed
#: after the list ("Ties by size, smallest to largest" would be read bottom first)
_ORDER_WORDS = re.compile(r"\b(?:first|last|start\w*|begin\w*|ending|finish\w*|top\s*-?\s*down|from the top|"
                          r"downward\w*|from above|to|asc\w*|desc\w*|up|upwards?|bottom\s*-?\s*up|increas\w*|decreas\w*|"
                          r"grow\w*|shrink\w*|ris(?:e|es|ing)|fall\w*|revers\w*|order)\b", re.I)
#: a place-in-time word inside an item: only the first item may say "first" and the last "last"
_PLACING = re.compile(r"\b(?:first|last|start\w*|begin\w*|end|ends|ending|finish\w*|placed|put|laid|lay|goes in|"
                      r"initial\w*|final\w*|lastly|top|bottom|floor|ground|base of the|peak)\b", re.I)
_NEGATION = re.compile(r"\b(?:not|never|no|don'?t|doesn'?t|nor|without|neither|avoid\w*|except|but|unless|if|"
                       r"or|opposite|reverse\w*|back)\b|n't\b", re.I)


def _one_key(text: str):
    """The grammar's single-key reading of ``text``, or None."""
    from .preference_parser import ReadError, read_preference

    try:
        r = read_preference(text)
    except ReadError:
        return None
    return r[0] if len(r) == 1 else None


def _list_reading(items: list[str]):
    """The one reading (key, descending) of a list of items said top first, or None."""
    if len(items) > 2 and (m := _LAST.search(items[-1])) is not None and m.start() == 0 and _FLOOR_SAID.search(items[-1]):
        items = items[:-2] + [f"{items[-2]} on the floor"]  # "..., the heaviest one last, sitting on the floor"
    if len(items) < 2 or any(_NEGATION.search(x) for x in items):
        return None
    first, last, steps = items[0], items[-1], items[1:-1]
    top = _FIRST.sub("", first).strip()
    if _STEP.match(top):
        return None  # "from the top down: gradually bigger boxes, ...": a step where the top item goes
    if _PLACING.search(top) or any(_PLACING.search(_ITEM_LEAD.sub("", x)) for x in steps):
        return None  # "heaviest last, lightest first": the item says another place than its own
    readings = []
    if top:
        r = _one_key(f"{top} at the top")
        if r is None:
            return None
        readings.append(r)
    last_m = _LAST.search(last)
    if _STEP.match(last) or _FILLER_STEP.match(last):
        steps = steps + [last]
    else:
        bottom = _ITEM_LEAD.sub("", last[:last_m.start()] if last_m else last).strip()
        if _PLACING.search(bottom):
            return None
        r = _one_key(f"{bottom} at the bottom") if bottom else None
        if r is None:
            return None
        readings.append(r)
    if len({(r.key, r.descending) for r in readings}) != 1:
        return None
    key, descending = readings[0].key, readings[0].descending
    evidence = len(readings)
    for step in steps:
        s = _ITEM_LEAD.sub("", step).strip()
        if _FILLER_STEP.match(s):
            continue
        m = _STEP.match(s)
        if m is None:
            return None
        k, sign = _step_key(m, s, key)
        if k != key:
            return None
        if (sign > 0) != descending:
            return None  # "heaviest first, then heavier": the values must grow toward the floor
        evidence += 1
    return (key, descending) if evidence >= 2 else None


def _step_key(m: re.Match, step: str, key: str) -> tuple[str | None, int]:
    """(key, sign) of the comparative step ``step`` (matched by :data:`_STEP` or :data:`_STEP_UP`
    as ``m``) in a list of ``key``: sign +1 toward the large end; key None when it is not one."""
    from .preference_parser import ADJECTIVES

    if m.group("cmp"):
        k, sign = ADJECTIVES.get(m.group("cmp").lower(), (None, 0))
    else:
        k, sign = ADJECTIVES.get(m.group("adj").lower(), (None, 0))
        sign *= 1 if m.group("deg").startswith("more") else -1
    if k is None:
        return None, 0
    noun = (m.group("noun") or "").lower()
    generic = k == "size" and re.search(r"\b(?:bigger|smaller|larger|tinier)\b", step)
    if noun in ("bases", "footprints"):
        k = "footprint" if generic or k == "footprint" else None
    elif noun.startswith("volume"):
        k = "size" if k == "size" else None
    elif k == "size" and key == "footprint" and generic:
        k = "footprint"  # "widest base first, then smaller, ...": the list is of bases
    return k, sign


def _with_after(key: str, descending: bool, after: str):
    """The readings of a list read as (key, descending) and the sentences after it (its
    tie-breaks, read by the grammar after the list is said again bottom first), or None."""
    from .preference_parser import Reading, ReadError, read_preference
    from .preferences import _END_WORDS

    if not after.strip():
        return [Reading(key, descending)]
    said = f"{_END_WORDS[key][0 if descending else 1]} at the bottom"
    if key == "stability":
        said = f"{'most' if descending else 'least'} stable boxes at the bottom"
    try:
        readings = read_preference(f"{said}. {after.strip()}")
    except ReadError:
        return None
    return readings if readings and readings[0] == Reading(key, descending) else None


def read_top_down(text: str):
    """The readings of a text that lists the boxes from the top down, or None (the grammar then
    reads the text as it is).  ``text`` is on one line."""
    m = _LEAD.match(text)
    if m is None:
        return None
    rest = text[m.end():]
    parts = re.split(r"\.\s+|;\s*|\?\s+|!\s+", rest, maxsplit=1)
    sentence, after = parts[0].strip().rstrip(".!"), parts[1] if len(parts) > 1 else ""
    items = [x.strip() for x in _JOIN.split(sentence) if x and x.strip()]
    got = _list_reading(items)
    if got is None:
        return None
    if _ORDER_WORDS.search(after):
        return None  # first/last or a direction after the list would count from the top
    return _with_after(*got, after)


_LEAD_UP = re.compile(r"^\s*(?:(?:reading|counting|going|listed|listing|working)\s+)?"
                      r"(?:(?:from|starting (?:at|from))\s+(?:the\s+)?(?:bottom|floor|ground)(?:\s+up(?:wards?)?)?|"
                      r"bottom\s*-?\s*up|(?:from\s+)?(?:the\s+)?bottom\s+to\s+(?:the\s+)?top|"
                      r"(?:from\s+)?(?:the\s+)?(?:floor|ground)\s+up(?:wards?)?|bottom\s*(?:->|\u2192)\s*top)"
                      r"\s*[:,\-\u2013\u2014]+\s*", re.I)
_TO_THE_TOP = r"up to|ending with|ending up with|finishing with|until|till|all the way (?:up )?to|right up to"
_JOIN_UP = re.compile(r"\s*,\s*(?:and\s+)?(?:then\s+)?|\s+then\s+|\s*\.\.\.\s*|\s*\u2026\s*|\s+and\s+then\s+|"
                      rf"(?<!way)(?<!right)\s*,?\s+(?=(?:{_TO_THE_TOP}|and finally|and last(?:ly)?|and the)\b)", re.I)
_ITEM_LEAD_UP = re.compile(rf"^(?:and\s+)?(?:then\s+)?(?:{_TO_THE_TOP}|finally|last(?:ly)?|and finally)\s+", re.I)
_FIRST_UP = re.compile(r"\s+(?:comes?|goes|is|sits)?\s*first$|\s+(?:at|on)\s+the\s+(?:very\s+)?(?:bottom|floor|ground)$",
                       re.I)
_LAST_UP = re.compile(r"(?:\s+(?:is\s+|goes\s+|comes\s+)?last)?(?:\s*,?\s*(?:(?:sitting|standing|resting|goes|is|"
                      r"ends up|end up)\s+)?(?:on|at)\s+(?:the\s+)?(?:very\s+)?top|\s+up\s+top)?$", re.I)


def _list_up(items: list[str]):
    """The one reading (key, descending) of a list of items said bottom first, or None."""
    from .preference_parser import ADJECTIVES

    if len(items) < 3 or any(_NEGATION.search(x) for x in items):
        return None  # two items are a range, which the grammar reads itself
    first, last, steps = items[0], items[-1], items[1:-1]
    bottom = _FIRST_UP.sub("", first).strip()
    top = _ITEM_LEAD_UP.sub("", _LAST_UP.sub("", last)).strip()
    if not bottom or not top or _STEP.match(bottom) or _NEXT.match(bottom):
        return None
    if any(_PLACING.search(x) for x in [bottom, top] + [_ITEM_LEAD_UP.sub("", x) for x in steps]):
        return None  # an item says another place than its own
    low, high = _one_key(f"{bottom} at the bottom"), _one_key(f"{top} at the top")
    if low is None or high is None or (low.key, low.descending) != (high.key, high.descending):
        return None
    key, descending = low.key, low.descending
    for step in steps:
        s = _ITEM_LEAD_UP.sub("", step).strip()
        if _FILLER_STEP.match(s) or re.fullmatch(r"so (?:on|forth)", s, re.I):  # ", and so on," lost its "and"
            continue
        if (m := _NEXT.match(s)) is not None:
            # "next heaviest": the first item's key, from the same end
            k, sign = ADJECTIVES.get(m.group("adj").lower(), (None, 0))
            if m.group("deg") == "least":
                sign = -sign
            superlative = m.group("deg") is not None or m.group("adj").lower().endswith("est")
            if k != key or not superlative or (sign > 0) != descending:
                return None
            continue
        m = _STEP_UP.match(s)
        if m is None:
            return None
        k, sign = _step_key(m, s, key)
        if k != key or (sign < 0) != descending:
            return None  # going up, the values must shrink for a list that starts with the largest
    return key, descending


def read_bottom_up(text: str):
    """The readings of a text that lists the boxes from the bottom up, item by item, with steps
    between its ends, or None.  ``text`` is on one line."""
    m = _LEAD_UP.match(text)
    if m is None:
        return None
    parts = re.split(r"(?<!\.)\.\s+|;\s*|\?\s+|!\s+", text[m.end():], maxsplit=1)  # not at "..."
    sentence, after = parts[0].strip().rstrip(".!"), parts[1] if len(parts) > 1 else ""
    got = _list_up([x.strip() for x in _JOIN_UP.split(sentence) if x and x.strip()])
    return None if got is None else _with_after(*got, after)
