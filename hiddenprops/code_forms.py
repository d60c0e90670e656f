"""Preferences written as code, read exactly or not at all.

People who program write the order they want as code: a Python sort call with a comment saying
which end of the list is the floor, an SQL ``ORDER BY``, a pandas ``sort_values``, a JSON spec or
``key=value`` pairs::

    tower = sorted(boxes, key=lambda b: b.weight_kg, reverse=True)  # tower[0] sits on the floor
    ORDER BY volume ASC, stability DESC  -- first row goes on the floor
    {"sort_by": "base_area", "floor": "largest", "top": "smallest"}
    key=stability; floor=max; top=min

:func:`read_code` reads such a text completely or returns None, so the grammar
(:mod:`hiddenprops.preference_parser`) then reads it, or refuses it, as before.  It never
guesses: every name must be a measured property (``weight_kg``, ``volume``, ``base_area``,
``stability`` ...), every field must be one it knows, and the text must say which end the first
element is (a sort without "# [0] = floor" does not say whether the list runs up or down the
tower).  Python sorts ascending; SQL's ``ORDER BY`` is ascending unless ``DESC``.
"""

from __future__ import annotations

import json
import re

from .preference_parser import Reading

__all__ = ["read_code", "code_problem", "attribute_key"]

#: attribute name (lower case, units and a "contents" prefix taken off) -> (key, sign): sign -1
#: for a name whose large values are the small values of the key ("sloshiness": less stable)
_ATTRIBUTES: dict[str, tuple[str, int]] = {
    **{n: ("weight", 1) for n in ("weight", "mass", "heft", "heaviness")},
    **{n: ("size", 1) for n in ("volume", "vol", "size", "capacity", "litres", "liters", "bulk")},
    **{n: ("footprint", 1) for n in ("footprint", "base_area", "basearea", "bottom_area", "bottom_face_area",
                                     "base", "base_size", "floor_area", "area", "contact_area", "bottom_face")},
    **{n: ("stability", 1) for n in ("stability", "steadiness", "stable", "stableness")},
    **{n: ("stability", -1) for n in ("sloshiness", "slosh", "movement", "motion", "looseness", "rattle",
                                      "rattliness", "wobble", "wobbliness", "instability", "shift", "shifting")},
}
#: unit suffixes each key may carry ("weight_kg", "volume_l", "base_area_cm2", "stability_pct");
#: another key's unit is not taken off ("capacity_kg" is not the volume)
_UNITS = {"weight": r"kg|kgs|g|grams|lb|lbs|kilos", "size": r"l|litres|liters|ltr|m3|cm3|dm3",
          "footprint": r"cm2|m2|mm2|sqcm|sq_cm", "stability": r"pct|percent|score"}
_UNIT_RE = re.compile(r"^(?P<name>.+?)(?:_(?P<unit>[a-z0-9]+))?(?:_(?:value|est|estimate))?$")
_PREFIX = re.compile(r"^(?:box_|contents?_|content_|inner_)")


def attribute_key(name: str) -> tuple[str, int] | None:
    """(key, sign) of an attribute name as code writes it ("weight_kg" -> ("weight", 1),
    "contents_stability" -> ("stability", 1), "sloshiness" -> ("stability", -1)); None for a name
    that is not a measured property ("price", "label_text")."""
    n = re.sub(r"(?<=[a-z])(?=[A-Z])", "_", name.strip().strip("'\"")).lower().replace("-", "_")
    for cand in (n, _PREFIX.sub("", n)):
        if cand in _ATTRIBUTES:
            return _ATTRIBUTES[cand]
    m = _UNIT_RE.match(n)
    for cand in (m.group("name"), _PREFIX.sub("", m.group("name"))):
        if cand in _ATTRIBUTES:
            key = _ATTRIBUTES[cand]
            unit = m.group("unit")
            if unit is None or re.fullmatch(_UNITS[key[0]], unit):
                return key
            return None
    return None


# --- which end of the list is the floor -------------------------------------------------------------

_FLOOR = r"(?:floor|bottom|ground|base|deck|foundation)(?:\s+level)?(?:\s+of\s+the\s+(?:tower|stack|pile))?"
_TOP = r"(?:top|peak)(?:\s+of\s+the\s+(?:tower|stack|pile))?"
_SUBJECT = (r"(?:(?:[A-Za-z_][A-Za-z0-9_]*)?\[\s*0\s*\]|(?:index|element|elem|position|pos|item|row|entry|slot|idx)[\s_#]*0"
            r"|(?:row|position)[\s_#]*1|(?:the\s+)?(?:first|1st)(?:\s+(?:element|item|row|entry|"
            r"box|one|record|in\s+the\s+list))?(?:\s+placed)?)")
_VERB = (r"(?:=|==|:|->|\u2192|is|are|goes|go|sits|sit|lands|stands|gets\s+placed|is\s+placed|placed|is\s+put|"
         r"goes\s+down|is\s+laid)?\s*(?:on|at|to|in|onto|=)?\s*(?:the\s+)?(?:very\s+)?")
_ORIENT = re.compile(rf"^(?:with\s+)?(?P<subject>{_SUBJECT})\s*{_VERB}(?:(?P<floor>{_FLOOR})|(?P<top>{_TOP}))(?:\s+first)?$"
                     # "floor = first element", "floor = index 0", "floor first", "bottom to top", "floor up"
                     rf"|^(?:(?P<floor2>{_FLOOR})|(?P<top2>{_TOP}))\s*(?:=|==|:|is|->)?\s*(?P<subject2>{_SUBJECT})$"
                     rf"|^(?:from\s+the\s+)?(?:(?P<floor3>floor|bottom|ground)\s*(?:up|upwards?|to\s+(?:the\s+)?top|->\s*top|\u2192\s*top)"
                     rf"|(?P<top3>top)\s*(?:down|downwards?|to\s+(?:the\s+)?(?:bottom|floor)|->\s*(?:bottom|floor)|\u2192\s*(?:bottom|floor)))$")
_DIRECTION_WORDS = {"asc": 1, "ascending": 1, "desc": -1, "descending": -1}
_SAID_DIRECTION = re.compile(r"^(?:(?:it\s+is\s+|is\s+)?(?:sorted|sort(?:ed)?\s+in|in)\s+)?(asc|ascending|desc|descending)"
                             r"(?:\s+order)?(?:\s+by\s+(?:this|the)\s+key)?$")


def _first_end(comment: str) -> tuple[str | None, int | None, str, bool] | None:
    """(end of the first element: "floor" / "top", a direction said: +1 / -1 / None, the words
    naming the first element, whether the direction is said of the key as written: "ascending by
    this key") of a comment such as "index 0 = floor" or "ascending, index 0 is the
    floor"; None when the comment says anything else.  The end may be missing (None) only when the
    comment says a direction alone.  "first placed" is the floor: "first placed = top" is refused."""
    parts = [p.strip() for p in re.split(r"\s*[,;]\s*|\.\s+|\s+and\s+", comment.strip().rstrip(".!").lower()) if p.strip()]
    end, direction, subject, of_key = None, None, "", False
    for part in parts:
        if (m := _ORIENT.match(part)) is not None:
            said = "floor" if (m.group("floor") or m.group("floor2") or m.group("floor3")) else "top"
            subject = (m.group("subject") or m.group("subject2") or "").strip()
            if end not in (None, said) or (said == "top" and subject.endswith("placed")):
                return None
            end = said
        elif (d := _SAID_DIRECTION.match(part)) is not None:
            way = _DIRECTION_WORDS[d.group(1)]
            if direction not in (None, way):
                return None
            direction = way
            of_key = of_key or "key" in part
        else:
            return None
    return end, direction, subject, of_key


def _readings(terms: list[tuple[str, int]], end: str) -> list[Reading] | None:
    """Readings of sort ``terms`` ((attribute, +1 ascending / -1 descending) in priority order)
    when the first element of the sorted list goes at ``end``; None for an unknown attribute or
    a key named twice."""
    out, seen = [], set()
    for attr, way in terms:
        ks = attribute_key(attr)
        if ks is None:
            return None
        key, sign = ks
        if key in seen:
            return None
        seen.add(key)
        up = way * sign * (1 if end == "floor" else -1)  # +1: the key's values grow up the tower
        out.append(Reading(key, up < 0))
    return out


def _split_comment(text: str) -> tuple[str, str | None]:
    """(code, comment): the comment after ``#``, ``--`` or ``//`` (outside quotes), or None."""
    m = re.search(r"\s(?:#|--|//)\s*|^(?:#|--|//)\s*", text)
    if m is None:
        return text.strip(), None
    return text[:m.start()].strip(), text[m.end():].strip()


# --- Python ----------------------------------------------------------------------------------------

_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
_BOOL = r"(True|False|true|false|1|0)"


class _Sort:
    """What a sort in code says: ``terms`` ((attribute, +1 ascending / -1 descending) in priority
    order, every flag of the code applied), whether a term was negated (``-b.volume``), whether
    its rows count from 1 (SQL), and the list it returns (``tower`` in ``tower = sorted(...)``)."""

    def __init__(self, terms, negated=False, one_based=False, target=None, explicit=True):
        self.terms, self.negated, self.one_based, self.target = terms, negated, one_based, target
        #: whether the code says its direction itself (reverse=, ascending=, ASC / DESC, or a default)
        self.explicit = explicit


def _lambda_terms(expr: str) -> tuple[list[tuple[str, int]], bool] | None:
    """(terms, any negated) of a key expression: ``lambda b: b.weight``, ``lambda b: (b.weight,
    -b.volume)``, ``attrgetter('weight', 'volume')``, ``stability`` (a bare name); None otherwise."""
    expr = expr.strip()
    if (m := re.fullmatch(rf"lambda\s+({_IDENT})\s*:\s*(.+)", expr, re.S)) is not None:
        var, body = m.group(1), m.group(2).strip()
        if body.startswith("(") and body.endswith(")"):
            body = body[1:-1]
        elif "," in body:
            return None  # "lambda b: b.weight, b.volume" is not a tuple
        terms, negated = [], False
        for item in (x.strip() for x in body.split(",")):
            t = re.fullmatch(rf"(-?)\s*{var}\s*\.\s*({_IDENT})|(-?)\s*{var}\s*\[\s*['\"]({_IDENT})['\"]\s*\]", item)
            if t is None:
                return None
            neg, name = (t.group(1), t.group(2)) if t.group(2) else (t.group(3), t.group(4))
            negated = negated or bool(neg)
            terms.append((name, -1 if neg else 1))
        return (terms, negated) if terms else None
    if (m := re.fullmatch(r"(?:operator\.)?(?:attrgetter|itemgetter)\(\s*(.+?)\s*\)", expr)) is not None:
        names = [x.strip() for x in m.group(1).split(",")]
        if not all(re.fullmatch(rf"['\"]{_IDENT}['\"]", n) for n in names):
            return None
        return [(n.strip("'\""), 1) for n in names], False
    if re.fullmatch(_IDENT, expr):
        return [(expr, 1)], False
    return None


_SORT_CALL = re.compile(rf"^(?:(?P<target>{_IDENT})\s*=\s*)?(?:(?P<obj>{_IDENT})\s*\.\s*(?P<meth>sort)\s*\(\s*"
                        rf"|(?P<fn>sorted|sort)\s*\(\s*(?:(?P<arg>{_IDENT})\s*,\s*)?)(?P<args>.*)\)\s*;?$", re.S)


def _python(code: str) -> _Sort | None:
    """A Python sort call (``sorted(boxes, key=..., reverse=True)``, ``boxes.sort(key=...)``,
    ``sort(by='capacity', ascending=True)``) or a bare ``key=lambda ...``; None otherwise."""
    m = _SORT_CALL.match(code)
    if m is None:
        m2 = re.fullmatch(r"key\s*=\s*(lambda.+)", code, re.S)
        got = _lambda_terms(m2.group(1)) if m2 is not None else None
        return _Sort(got[0], got[1], explicit=False) if got else None
    target = m.group("target") or (m.group("obj") if m.group("meth") else None)
    args = m.group("args")
    km = re.search(r"\bkey\s*=\s*", args)
    if km is None:
        # pandas-like: sort(by='capacity', ascending=True)
        bm = re.fullmatch(r"\s*by\s*=\s*['\"](\w+)['\"]\s*,\s*ascending\s*=\s*" + _BOOL + r"\s*", args)
        if bm is None:
            return None
        return _Sort([(bm.group(1), 1 if bm.group(2).lower() in ("true", "1") else -1)], target=target)
    if args[:km.start()].strip():
        return None
    rest = args[km.end():]
    flags = re.search(r",\s*(reverse|desc|descending|ascending)\s*=\s*" + _BOOL + r"\s*$", rest)
    got = _lambda_terms(rest[:flags.start()] if flags else rest)
    if not got:
        return None
    terms, negated = got
    way = 1
    if flags is not None:
        on = flags.group(2).lower() in ("true", "1")
        way = (1 if on else -1) if flags.group(1) == "ascending" else (-1 if on else 1)
    # a sort function that is not Python's own (``sort(boxes, key=mass)``) says no direction itself
    own = m.group("fn") == "sorted" or m.group("meth") == "sort"
    return _Sort([(a, w * way) for a, w in terms], negated, target=target, explicit=own or flags is not None)


_NAME_LIST = r"\[\s*['\"]\w+['\"](?:\s*,\s*['\"]\w+['\"])*\s*\]|['\"]\w+['\"]"


def _pandas(code: str) -> _Sort | None:
    """``order_by("weight_kg", ascending=True)``, ``sort_values(["weight", "volume"], ascending=[True,
    False])`` or ``sort_values(by="weight", ascending=False)``: ascending unless it says not."""
    m = re.fullmatch(rf"(?:(?P<target>{_IDENT})\s*=\s*)?(?:{_IDENT}\s*\.\s*)?(?:order_by|sort_values|sort_by|orderby|sortby)\s*\(\s*"
                     rf"(?:by\s*=\s*)?(?P<names>{_NAME_LIST})\s*(?:,\s*ascending\s*=\s*(?P<asc>\[[^\]]*\]|\w+)\s*)?\)\s*;?", code)
    if m is None:
        return None
    names = re.findall(r"['\"](\w+)['\"]", m.group("names"))
    asc = m.group("asc")
    if asc is None:
        return _Sort([(n, 1) for n in names], target=m.group("target"))
    if asc.startswith("["):
        if not re.fullmatch(r"\[\s*\w+(?:\s*,\s*\w+)*\s*\]", asc):
            return None
        flags = re.findall(r"\w+", asc)
    else:
        flags = [asc] * len(names)  # one flag for every column; a list must name one per column
    if len(flags) != len(names) or not all(f.lower() in ("true", "false", "1", "0") for f in flags):
        return None
    return _Sort([(n, 1 if f.lower() in ("true", "1") else -1) for n, f in zip(names, flags)], target=m.group("target"))


# --- SQL -------------------------------------------------------------------------------------------

_SQL = re.compile(r"^(?:select\s+[\w*,\s]+?\s+from\s+\w+\s+)?order\s+by\s+(?P<items>.+?)\s*;?$", re.I | re.S)


def _sql(code: str) -> _Sort | None:
    """``[SELECT ... FROM boxes] ORDER BY a [ASC|DESC], ...``: ascending unless DESC; rows count from 1."""
    m = _SQL.match(code)
    if m is None:
        return None
    terms = []
    for item in m.group("items").split(","):
        t = re.fullmatch(rf"\s*({_IDENT})(?:\s+(asc|desc))?\s*", item, re.I)
        if t is None:
            return None
        terms.append((t.group(1), -1 if (t.group(2) or "").lower() == "desc" else 1))
    return _Sort(terms, one_based=True)


# --- JSON and key=value specs ------------------------------------------------------------------------

_KEY_FIELDS = {"key", "keys", "sort_by", "sortby", "order_by", "orderby", "by", "sort", "sort_key", "sort_keys", "field",
               "attribute", "property", "floor_up", "priority", "keys_in_priority", "order_keys"}
_WAY_FIELDS = {"order", "direction", "dir", "sort_order", "way"}
_END_FIELDS = {"floor": "floor", "bottom": "floor", "ground": "floor", "base": "floor", "top": "top"}
_FIRST_FIELDS = {"position_0", "index_0", "first", "element_0", "pos_0", "idx_0", "item_0", "first_element"}
_NAME_FIELDS = {"key", "by", "field", "attribute", "property", "name", "sort_by"}
_NEST_FIELDS = {"tower", "stack", "stacking", "policy", "rule", "spec", "preference"}
#: values that name an end of whatever the attribute measures ("floor": "max")
_HIGH = {"max", "maximum", "highest", "largest", "biggest", "greatest", "most", "high", "big", "large"}
_LOW = {"min", "minimum", "lowest", "smallest", "least", "fewest", "low", "small"}
#: values that name an end of the key itself, whatever the attribute ("floor": "most stable" for
#: "sloshiness" still puts the steadiest box on the floor)
_KEY_ENDS = {"weight": ({"heaviest", "heavy", "heavier"}, {"lightest", "light", "lighter"}),
             "footprint": ({"widest", "wide", "broadest", "broad"}, {"narrowest", "narrow"}),
             "stability": ({"most stable", "steadiest", "stablest", "stable", "steady", "most steady", "least movement"},
                           {"least stable", "shakiest", "wobbliest", "sloshiest", "unstable", "most movement", "loosest"}),
             "size": (set(), set())}


def _end_value(value: str, key: str, sign: int) -> int | None:
    """+1 when ``value`` names the key's high end ("max" of an attribute that grows with the key,
    "heaviest" for the weight), -1 the low end, None otherwise (a word of another key:
    "heaviest" for the volume; a direction: "desc")."""
    v = " ".join(str(value).lower().replace("_", " ").split())
    hi, lo = _KEY_ENDS[key]
    if v in hi:
        return 1
    if v in lo:
        return -1
    if v in _HIGH:
        return sign
    if v in _LOW:
        return -sign
    return None


class _Duplicate(ValueError):
    pass


def _no_duplicates(pairs):
    """json object hook: a field said twice (in any case) makes the spec unreadable."""
    seen = set()
    for k, _ in pairs:
        if str(k).lower().strip() in seen:
            raise _Duplicate(k)
        seen.add(str(k).lower().strip())
    return dict(pairs)


def _loads(code: str):
    """The JSON value of ``code``, or of ``code`` with bare words quoted (``{key: weight, floor:
    lightest}``); None when neither parses or a field is said twice."""
    for attempt in (0, 1):
        if attempt:
            if not re.fullmatch(r"[\[{][\w\s\"',:{}\[\]-]*[\]}]", code):
                return None
            code = re.sub(r"(?<![\"\w])([A-Za-z_][\w ]*?[\w])(?=\s*[,:}\]])|(?<![\"\w])([A-Za-z_])(?=\s*[,:}\]])",
                          lambda m: json.dumps(m.group(0)), code)
        try:
            return json.loads(code, object_pairs_hook=_no_duplicates)
        except _Duplicate:
            return None
        except ValueError:
            continue
    return None


def _spec(obj) -> list[Reading] | None:
    """Readings of a spec object: {"sort_by": ..., "order": ..., "position_0": "floor"}, {"floor":
    "max", "key": ...}, {"sort": [{"key": ..., "order": "desc"}, ...], "first": "floor"}, a list
    of such items in priority order; None when any field is unknown, said twice, or the ends are
    not said."""
    if isinstance(obj, dict) and len(obj) == 1 and next(iter(obj)).lower() in _NEST_FIELDS \
            and isinstance(next(iter(obj.values())), (dict, list)):
        return _spec(next(iter(obj.values())))
    first_end, way, ends, items = None, None, {}, None
    if isinstance(obj, list):
        items = obj
    elif isinstance(obj, dict):
        for field, value in obj.items():
            f = str(field).lower().strip()
            if f in _KEY_FIELDS:
                if items is not None:
                    return None
                items = value if isinstance(value, list) else [value]
            elif f in _WAY_FIELDS and isinstance(value, str):
                w = _DIRECTION_WORDS.get(value.lower().strip())
                if w is None or way is not None:
                    return None
                way = w
            elif f in _END_FIELDS and isinstance(value, str):
                if _END_FIELDS[f] in ends:
                    return None  # "floor" and "bottom" both
                ends[_END_FIELDS[f]] = value
            elif f in _FIRST_FIELDS and isinstance(value, str):
                v = value.lower().strip()
                if first_end is not None:
                    return None
                first_end = "floor" if re.fullmatch(_FLOOR, v) else "top" if re.fullmatch(_TOP, v) else None
                if first_end is None:
                    return None
            else:
                return None
    else:
        return None
    if not items or (ends and len(items) != 1):
        return None
    out, seen = [], set()
    for item in items:
        r = _spec_item(item, way, ends, first_end)
        if r is None or r.key in seen:
            return None
        seen.add(r.key)
        out.append(r)
    return out


def _spec_item(item, way, ends, first_end) -> Reading | None:
    """One key of a spec: a name ("volume", "volume asc") or {"key": ..., "order"/"floor": ...}.
    An item's own direction or ends and the spec's both, a negated name with a direction, or a
    direction with ends, refuse."""
    if isinstance(item, str):
        m = re.fullmatch(r"\s*(-?)(\w+)(?:\s+(asc|ascending|desc|descending))?\s*", item, re.I)
        if m is None or (m.group(1) and (m.group(3) or way is not None)):
            return None
        name, item_way = m.group(2), _DIRECTION_WORDS.get((m.group(3) or "").lower())
        if m.group(1):
            item_way = -1
        item_ends = {}
    elif isinstance(item, dict):
        name, item_way, item_ends = None, None, {}
        for field, value in item.items():
            f = str(field).lower().strip()
            if f in _NAME_FIELDS and isinstance(value, str) and name is None:
                name = value
            elif f in _WAY_FIELDS and isinstance(value, str) and value.lower().strip() in _DIRECTION_WORDS \
                    and item_way is None:
                item_way = _DIRECTION_WORDS[value.lower().strip()]
            elif f in _END_FIELDS and isinstance(value, str) and _END_FIELDS[f] not in item_ends:
                item_ends[_END_FIELDS[f]] = value
            else:
                return None
        if name is None:
            return None
    else:
        return None
    if (item_way is not None and way is not None) or (item_ends and ends):
        return None  # said for the item and for the whole spec
    ks = attribute_key(name)
    if ks is None:
        return None
    key, sign = ks
    item_way = item_way if item_way is not None else way
    ends = item_ends or ends
    if ends:
        if item_way is not None:
            return None  # an end and a direction in one item: keep it to one way of saying it
        said = set()
        for end, value in ends.items():
            hi = _end_value(value, key, sign)
            if hi is None:
                return None
            said.add(hi * (1 if end == "floor" else -1))
        if len(said) != 1:
            return None  # "floor: max, top: max"
        return Reading(key, said.pop() > 0)
    if item_way is None or first_end is None:
        return None
    up = item_way * sign * (1 if first_end == "floor" else -1)
    return Reading(key, up < 0)


_KV_PAIR = re.compile(r"^\s*(\w+)\s*[=:]\s*([\w ]+?)\s*$")


def _key_values(text: str) -> list[Reading] | None:
    """``key=stability; floor=max; top=min`` (pairs split at ``;`` or ``,``), or labelled specs on
    several lines: ``primary: {key: weight, floor: lightest}; secondary: {...}``."""
    label_re = r"(primary|secondary|tertiary|first|second|third|1|2|3)\s*[:=)]\s*(\{[^{}]*\})"
    labelled = re.findall(label_re, text, re.I)
    if labelled:
        if re.sub(r"[\s;,.]", "", re.sub(label_re, "", text, flags=re.I)):
            return None
        rank = {**_LABEL_RANK, "1": 0, "2": 1, "3": 2}
        if [rank[lab.lower()] for lab, _ in labelled] != list(range(len(labelled))):
            return None
        out = []
        for _, body in labelled:
            r = _spec(_loads(body))
            if r is None or len(r) != 1 or any(x.key == r[0].key for x in out):
                return None
            out.extend(r)
        return out
    obj = {}
    for p in (p for p in re.split(r"\s*[;,]\s*", text.strip().rstrip(".")) if p):
        m = _KV_PAIR.match(p)
        if m is None or m.group(1).lower() in obj:
            return None
        obj[m.group(1).lower()] = m.group(2)
    return _spec(obj) if len(obj) >= 2 else None


# --- a list of sort keys said plainly ----------------------------------------------------------------

_WAY = r"(asc|ascending|desc|descending)"
_LIST_LEAD = re.compile(r"^(?:(?:stack(?:ing)?\s+)?(?:policy|rule|spec)\s*:\s*)?(?:(?:sort|order)(?:ing)?\s+)?"
                        r"(?:keys?|order|sort|by)(?:\s+in\s+priority\s+order)?\s*[:=]\s*", re.I)
_LABEL = re.compile(r"^(primary|secondary|tertiary|first|second|third|then|tie\s*-?>|ties?\s*:)(?:\s+(?:key|sort|tie-?break))?\s*[:=]?\s*",
                    re.I)
_LABEL_RANK = {"primary": 0, "first": 0, "secondary": 1, "second": 1, "tertiary": 2, "third": 2}


def _key_list(code: str) -> _Sort | None:
    """A plain list of sort keys, each with its direction: "sort keys in priority order:
    stability asc, footprint asc, size desc", "primary key: stability ASC; secondary: volume DESC",
    "key: (stability ascending, weight ascending)", "sort ascending on contents_stability", "sort by
    mass, descending"."""
    c = code.strip().rstrip(".")
    if (m := re.fullmatch(rf"(?:(?:stack(?:ing)?\s+)?policy\s*:\s*)?sort(?:ed)?\s+{_WAY}\s+(?:on|by)\s+({_IDENT})", c, re.I)) \
            or (m := re.fullmatch(rf"(?:(?:stack(?:ing)?\s+)?policy\s*:\s*)?sort(?:ed)?\s+(?:on|by)\s+({_IDENT})\s*[,:]?\s*{_WAY}", c, re.I)):
        attr, way = (m.group(2), m.group(1)) if m.group(1).lower() in _DIRECTION_WORDS else (m.group(1), m.group(2))
        return _Sort([(attr, _DIRECTION_WORDS[way.lower()])])
    first_label = _LABEL.match(c)
    labelled = first_label is not None and first_label.group(1).lower() in ("primary", "first")
    lead = _LIST_LEAD.match(c)
    if lead is None and not labelled:
        return None
    body = c[lead.end():] if lead is not None else c
    if body.startswith("(") and body.endswith(")"):
        body = body[1:-1]
    terms, rank = [], -1
    for item in (x.strip() for x in re.split(r"[,;]", body)):
        if (lab := _LABEL.match(item)) is not None:
            word = lab.group(1).lower()
            if word in _LABEL_RANK:
                if _LABEL_RANK[word] != rank + 1 or _LABEL_RANK[word] != len(terms):
                    return None
                rank = _LABEL_RANK[word]
            item = item[lab.end():]
        t = re.fullmatch(rf"({_IDENT})\s+{_WAY}", item, re.I)
        if t is None:
            return None
        terms.append((t.group(1), _DIRECTION_WORDS[t.group(2).lower()]))
    return _Sort(terms) if terms else None


def _trailing_orientation(code: str) -> tuple[str, str, str] | None:
    """(code, where the first element goes, the words naming it) when the code ends with its
    orientation: "ORDER BY weight DESC, with the first row at the bottom", "... (floor = first
    element)", "...; floor = index 0"."""
    c = code.strip().rstrip(".")
    cuts = []
    if c.endswith(")") and "(" in c:
        cuts.append((c.rindex("("), c[c.rindex("(") + 1:-1]))
    for sep in (",", ";"):
        if sep in c:
            cuts.append((c.rindex(sep), c[c.rindex(sep) + 1:]))
    for at, tail in cuts:
        said = _first_end(tail)
        if said is not None and said[0] is not None and said[1] is None:
            return c[:at].strip(), said[0], said[2]
    return None


# --- the reader --------------------------------------------------------------------------------------

_LOOKS_LIKE_CODE = re.compile(r"[=\[\]{}()#]|\border\s+by\b|--|//", re.I)


def _fits(sort: _Sort, end: str | None, said_way: int | None, subject: str, of_key: bool = False) -> bool:
    """Whether the comment fits the code: it says the end, its direction (if any) is the code's,
    for every term and with none negated, its list is the one the code returns, and a 1-based
    "row 1" is said of SQL only."""
    if end is None:
        return False
    if said_way is not None:
        if (sort.negated and not of_key) or any(w != said_way for _, w in sort.terms) and sort.explicit:
            return False
    named = re.match(rf"({_IDENT})\s*\[", subject)
    if named is not None and named.group(1).lower() not in ("index", "element", "row", "item", "position") \
            and named.group(1) != sort.target:
        return False  # "tower = sorted(boxes, ...)  # boxes[0] = floor": another list
    if re.search(r"\b1\b", subject) and not sort.one_based:
        return False  # Python counts from 0: "item 1 = floor" is not the first
    return True


def read_code(text: str) -> list[Reading] | None:
    """The keys and directions of a preference written as code, or None when ``text`` is not one
    of the forms this module reads completely (the grammar then reads or refuses it)."""
    if not _LOOKS_LIKE_CODE.search(text) and not _LIST_LEAD.match(text.strip()) and not _LABEL.match(text.strip()):
        return None
    text = " ".join(text.split()) if "\n" not in text else text.strip()
    code, comment = _split_comment(text)
    if not code and comment:  # "# stack policy: sort by mass, descending, floor first"
        code, comment = comment, None
    if comment is None and (spec := _key_values(text.replace("\n", "; "))) is not None:
        return spec
    said = _first_end(comment) if comment else (None, None, "", False)
    if said is None:
        return None
    end, said_way, subject, of_key = said
    if end is None and (cut := _trailing_orientation(code)) is not None:
        code, end, subject = cut
    one = " ".join(code.split())
    for reader in (_python, _pandas, _sql, _key_list):
        sort = reader(one)
        if sort is None:
            continue
        if not _fits(sort, end, said_way, subject, of_key):
            return None
        terms = sort.terms
        if said_way is not None and not sort.explicit:
            terms = [(a, w * said_way) for a, w in terms]  # "sort(boxes, key=mass)  # descending"
        return _readings(terms, end)
    if said_way is not None:
        return None
    obj = _loads(one)
    if obj is not None:
        if end is not None:
            if not isinstance(obj, dict) or {str(k).lower() for k in obj} & _FIRST_FIELDS:
                return None
            obj = {**obj, "position_0": end}
        return _spec(obj)
    return None


def code_problem(text: str) -> str | None:
    """Why a text written as a sort in code cannot be read, in a few words, or None when it is
    not such a sort: an attribute the robot does not measure, or no word on which end of the
    sorted list is the floor.  For the refusal's message only: it never reads anything."""
    if not _LOOKS_LIKE_CODE.search(text):
        return None
    code, comment = _split_comment(" ".join(text.split()))
    one = " ".join((code or comment or "").split())
    for reader in (_python, _pandas, _sql):
        sort = reader(one)
        if sort is None:
            continue
        unknown = [a for a, _ in sort.terms if attribute_key(a) is None]
        if unknown:
            return (f"{unknown[0]!r} is not something the robot measures (it sorts by weight, volume, base_area "
                    f"or stability)")
        said = _first_end(comment) if comment is not None else (None,)
        if said is None:
            return f"the comment {comment!r} is not one it can read (say '# [0] = floor' or '# [0] = top')"
        if said[0] is None:
            return "the code does not say which end of the sorted list is the floor (add '# [0] = floor')"
        return "the comment does not fit the code (say '# [0] = floor' or '# [0] = top', and one direction)"
    return None
