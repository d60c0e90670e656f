"""Reading a preference said in everyday language, and refusing whatever cannot be read for sure.

The grammar is closed: every word must be one the parser knows (a key word, a position, a
connective, a negation in one of the constructions below, or a word that cannot change the meaning
such as "the", "boxes", "put").  An unknown word, a negation outside the known constructions, or
cues that disagree make the parser refuse, naming the words, so a misread is impossible by
construction: a word it has not placed can only cause a refusal.

What it reads, clause by clause (clauses are split at ``,`` ``;`` ``&`` ``+`` and at "then",
"and then", "after that", "followed by", "finally"; "and" joins clauses that share a position:
"light and small boxes on top"):

- an end of a key and a position: "heaviest at the bottom", "lightest on top", "wobbly boxes up
  high", "most stable first" (first = bottom, last = top), "boxes that weigh the most underneath";
- ranges: "heaviest to lightest", "from light to heavy", "from bottom to top: big to small",
  "top to bottom, smallest first and biggest last";
- relations: "heavy boxes under light ones", "no heavy box on a light one", "never put a heavy box
  on top of a light one" (a negation flips the relation);
- negated positions: "don't put heavy boxes on top", "avoid wobbly boxes at the bottom", "keep
  the light boxes away from the bottom";
- comparatives: "the more a box weighs, the lower it goes", "the lighter the box, the higher it
  goes";
- "the sturdiest box should carry / support / hold up the others";
- sort orders: "sort by weight", "by size, biggest first", canonical names ("weight & stability",
  "weight ascending").
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

KEYS = ("weight", "stability", "size", "footprint")

# --- the lexicon -----------------------------------------------------------------------------------

#: word -> (key, sign): +1 names the large-value end, -1 the small-value end
ADJECTIVES: dict[str, tuple[str, int]] = {}
for _key, _hi, _lo in (
    ("weight",
     "heavy heavier heaviest hefty heftier heftiest weighty weightier weightiest massive heavily "
     "ponderous heavyweight heavyweights leaden beefy beefier beefiest",
     "light lighter lightest lightweight lightweights light-weight feather-light featherlight featherweight "
     "featherweights"),
    ("stability",
     "stable stabler stablest steady steadier steadiest sturdy sturdier sturdiest solid rigid firm "
     "firmer firmest secure stout stouter stoutest robust rock-solid rattle-free stiller stillest rock-steady "
     "settled well-settled",
     "unstable wobbly wobblier wobbliest rattling rattly rattlier rattliest rattle rattles loose "
     "looser loosest shaky shakier shakiest flimsy flimsier flimsiest unsteady rickety wobbling "
     "jiggly sloshing sloshy sloshier sloshiest shifty shiftier shiftiest clattery clattering clatter "
     "clatters clanking noisy noisier noisiest unsettled restless jittery"),
    ("size",
     "big bigger biggest large larger largest bulky bulkier bulkiest chunky chunkier chunkiest "
     "huge roomy roomier roomiest voluminous hulking giant enormous oversized sizable sizeable",
     "small smaller smallest tiny tinier tiniest little compact petite mini miniature teeny teensy teeny-tiny itty-bitty"),
    ("footprint",
     "wide wider widest broad broader broadest wide-based broad-based wide-footed broad-footed",
     "narrow narrower narrowest slender slenderer slenderest skinny skinnier skinniest narrow-footed "
     "slim slimmer slimmest"),
):
    for _w in _hi.split():
        ADJECTIVES[_w] = (_key, 1)
    for _w in _lo.split():
        ADJECTIVES[_w] = (_key, -1)

NOUNS = {"weight": "weight", "weights": "weight", "mass": "weight", "stability": "stability",
         "steadiness": "stability", "size": "size", "sizes": "size", "volume": "size",
         "footprint": "footprint", "footprints": "footprint", "basearea": "footprint",
         "floorspace": "footprint", "heft": "weight", "bulk": "size", "capacity": "size",
         "kilograms": "weight", "kilos": "weight", "kg": "weight", "pounds": "weight", "lbs": "weight",
         "litres": "size", "liters": "size"}

BOTTOM = {"bottom", "underneath", "beneath", "below", "under", "low", "lower", "lowest", "down",
          "first", "base", "floor", "ground", "foundation", "bottommost", "lowermost", "foot"}
TOP = {"top", "above", "over", "up", "high", "higher", "highest", "last", "upper", "uppermost",
       "topmost", "summit", "peak", "apex", "pinnacle"}
#: comparatives of degree: "most stable", "least stable"
DEGREE = {"most": 1, "more": 1, "least": -1, "less": -1, "fewest": -1}
#: words that cannot change the meaning
NEUTRAL = set("""
the a an box boxes one ones it its them they their those these that this which who i we you me us
is are be being been should must shall will would please want wants
need needs go goes going gone put puts place placed stack stacked stacking stacks sort sorted order
ordered ordering arrange arranged set sit sits lie lies end ends up_ let keep kept have has with
of in at on to from by as all every each any others other pile stay stays
make sure get gets come comes belong belongs position positioned also always
takes take has have want wanted then
crate crates package packages parcel parcels carton cartons container containers item items thing
things stuff object objects case cases tote totes bin bins goods very everything layer
layers level levels tier tiers row rows lay lays laid ride rides rests bury buries putting
placing setting whichever whatever i'd we'd i'm
tower towers column columns heap heaps toward towards near nearest close closer closest
for reserve reserved reserving preferably ideally
try trying aim aiming kindly now robot standing sitting resting
lying made built build building consist consists consisting composed generally usually
based according considering regarding terms respect ever move use
progressively increasingly gradually successively rank ranked ranking em 'em
""".split())
#: the nouns for a box, and what may stand in a clause that waits for the next clause's position
#: ("heavy, stable boxes at the bottom")
BOX_NOUNS = set("""box boxes one ones crate crates package packages parcel parcels carton cartons
container containers item items thing things stuff object objects case cases tote totes bin bins
goods""".split())
_WAITING_OK = BOX_NOUNS | {"the", "a", "an", "all", "very", "and", "put", "place", "stack", "set", "load", "have"}
#: adjectives that are also verbs; at the start of a clause before another adjective they are
#: the verb ("secure heavy boxes at the bottom")
_VERB_ADJECTIVES = {"secure", "steady", "firm", "level", "still", "settle", "compact"}
#: words an adjective stands next to when it describes the stack or is a verb ("make the stack
#: stable", "a solid foundation", "secure the boxes"): such a clause refuses
_STACK_NOUNS = {"stack", "stacks", "tower", "towers", "pile", "piles", "column", "columns", "heap",
                "heaps", "structure", "sort", "order", "arrangement", "foundation", "base", "bottom",
                "top", "it", "them", "everything", "result", "layout", "robot",
                "robots", "arm", "gripper", "wants", "want", "says", "asks", "needs", "thing"}
#: linking verbs: an adjective after one of them (not in a "that is" clause) says how something
#: is or becomes ("the stack is top heavy", "heavy boxes make the top unstable"), not where a
#: box goes
_LINKING = {"is", "are", "was", "were", "be", "been", "gets", "get", "got", "becomes", "become",
            "make", "makes", "made", "keep", "keeps", "kept", "seems", "seem", "looks", "look",
            "feels", "feel", "stays", "stay", "remains", "remain", "leave", "leaves", "render", "renders"}
#: words of nearness: an adjective after one of them names a box the others go next to
_NEAR = {"near", "nearer", "nearest", "close", "closer", "closest", "beside", "next", "by", "cover", "covers"}
_DETERMINERS = {"the", "a", "an", "your", "all", "every", "each", "this", "these", "those", "them",
                "it", "everything", "our", "my"}
_KEEP = {"keep", "keeps", "kept", "make", "makes", "made", "get", "gets", "leave", "leaves", "hold", "holds"}
_RELATION = ("onto", "on", "above", "over", "under", "below", "beneath", "underneath")
#: words that may stand before a negation inside a clause ("heavy boxes should never go on top",
#: "I don't want ...", "try not to put ...")
_NEG_AFTER = {"should", "must", "shall", "will", "would", "are", "is", "do", "does", "to", "try", "i",
              "we", "you", "please"}
#: hyphenated words the lexicon knows as one word ("feather-light", "rock-solid")
_HYPHENATED = {w for w in ADJECTIVES if "-" in w}
CARRY = {"carry", "carries", "support", "supports", "bear", "bears", "hold", "holds"}
NEGATION = {"no", "not", "never", "don't", "dont", "avoid", "without", "nothing", "none", "nor",
            "cannot", "can't", "shouldn't", "mustn't", "isn't", "aren't", "away"}
CONNECTIVES = ("and then", "after that", "followed by", "and finally", "finally", "then", "next")

EXAMPLES = '"heaviest at the bottom" or "most stable first, then by weight"'
#: "could you put the heaviest at the bottom?": a request, not a question; its "?" is dropped
_REQUEST_QUESTION = re.compile(r"^(\s*(?:please\s+)?(?:can|could|would|will)\s+you\b.*?)\s*\?\s*$")


class ReadError(ValueError):
    """The text cannot be read for sure (the message says why)."""


class _Refuse(ReadError):
    """Raised by a rewrite: the reason only; :func:`read_preference` adds the text."""


def _refuse(reason: str):
    def raise_(m):
        raise _Refuse(reason.format(m.group(0)))
    return raise_


def _key_after(m) -> bool:
    """Whether the words right after match ``m`` (past "by", "the", ":" and commas) name a key."""
    rest = re.findall(r"[a-z][a-z'-]*", m.string[m.end():])
    rest = [w for w in rest if w not in ("by", "the", "a", "then", "is", "with", "using", "on", "its")]
    return bool(rest) and (rest[0] in ADJECTIVES or rest[0] in NOUNS or rest[0] in DEGREE)


def _key_before_clause(m) -> bool:
    """Whether a key word comes before the clause of match ``m`` (before its last , or ;)."""
    head = m.string[:m.start()]
    cut = max(head.rfind(","), head.rfind(";"))
    return cut >= 0 and any(w in ADJECTIVES or w in NOUNS for w in re.findall(r"[a-z][a-z'-]*", head[:cut]))


def _tie(m):
    """A tie-break marker: needs a main key before it and the tie-break key after it."""
    head = m.string[:m.start()]
    own = "" if re.match(r"\s*[,;]", m.group(0)) else re.split(r"[,;]", head)[-1]
    if any(w in ADJECTIVES or w in NOUNS for w in re.findall(r"[a-z][a-z'-]*", own)):
        # "size is the tiebreaker, heaviest at the bottom": the tie-break key came first
        raise _Refuse(f"the tie-break key before the main key ({own.strip()} {m.group(0).strip()!r})")
    if not _key_before(m) or not _key_after(m):
        raise _Refuse(f"a tie-break marker {m.group(0).strip()!r} needs the main key before it and the "
                      "tie-break key after it")
    return " then "


def _key_said_before(m, key: str) -> bool:
    """Whether a word of ``key`` comes before match ``m`` in its text."""
    return any(ADJECTIVES.get(w, (None,))[0] == key or NOUNS.get(w) == key
               for w in re.findall(r"[a-z][a-z'-]*", m.string[:m.start()]))


def _key_before(m) -> bool:
    """Whether a key word comes before match ``m`` in its text (a tie-break needs a main key)."""
    return any(w in ADJECTIVES or w in NOUNS for w in re.findall(r"[a-z][a-z'-]*", m.string[:m.start()]))


@dataclass(frozen=True)
class Reading:
    """One key read from one clause: the key and whether its large values go at the bottom."""

    key: str
    descending: bool


# --- multi-word expressions, rewritten before the words are read -----------------------------------

def _owner_before(m) -> bool:
    """Whether the word before "with/having" names boxes ("boxes with a wide base"), not the
    stack ("a stack with a broad base")."""
    before = re.findall(r"[a-z][a-z'-]*", m.string[:m.start()])
    return bool(before) and (before[-1] in BOX_NOUNS or before[-1] in ("those", "anything", "everything", "whichever"))


#: an adjective on a base phrase ("wider base", "the smallest footprint"); not "a broad base" (the
#: stack's), "base-first", "base of" or a box turned "widest base down"
_BASE_ADJ = re.compile(r"(?:(?<=\bbox with a )|(?<=\bone with a )|(?<=\bboxes with a )|(?<=\bones with a )|(?<!\ba ))\b(?:(more|less|most|least) )?([a-z]+) (?:base areas?|footprints?|bases?|bottom face|bottom surface|"
                       r"floor area)\b(?!-)(?! of\b)(?! (?:down|up)\b)")


def _base_adjective(m) -> str:
    """"wider base" -> "wider", "smallest footprint" -> "narrowest", "more compact base" -> "narrower";
    anything else unchanged."""
    degree, word = m.group(1), m.group(2)
    key, sign = ADJECTIVES.get(word, ("", 0))
    if key not in ("size", "footprint"):
        return m.group(0)
    if degree in ("less", "least"):
        sign = -sign
    sup = degree in ("most", "least") or word.endswith("est")
    cmp_ = degree in ("more", "less") or (word.endswith("er") and not sup)
    hi, lo = ("widest", "narrowest") if sup else ("wider", "narrower") if cmp_ else ("wide", "narrow")
    return hi if sign > 0 else lo


#: words said to someone: with an adjective before the rule they make it an interjection
_SAID_FILLER = {"and", "very", "more", "all", "so", "really", "nice", "real", "stay", "keep", "be"}
_VOCATIVES = {"please", "robot", "you", "hey", "ok", "okay", "alright", "right", "now", "there", "buddy", "guys", "folks", "everyone",
              "sir", "mate", "pls", "plz"}


def _interjection(t: str, text: str) -> None:
    """Refuse an adjective said to someone before the rule ("quiet, please: ...", "steady, robot,
    ...", "hey, calm: ...", "steady, steady: ...", "quiet: ..."), and the idioms "calm down" and
    "quiet down": they are not about a box."""
    if re.search(r"\b(?:calm|quiet|settle|steady|simmer)\s+down\b", t):
        raise ReadError(f"cannot read preference {text!r}: 'calm down' / 'quiet down' is said to someone, "
                        f"not of a box (try {EXAMPLES})")
    said = re.search(r"\b([a-z-]+)\s+(?:please|now|robot|you|pls|plz)\b", t)
    if said and said.group(1) in ADJECTIVES:
        raise ReadError(f"cannot read preference {text!r}: {said.group(0)!r} is said to someone, not of a box "
                        f"(try {EXAMPLES})")
    # the text in groups between , ; : ! and dashes; a group of adjectives (and "and", "very", ...)
    # next to words said to someone, or at the start before : ; !, or said twice, is an interjection
    groups = [(m.group(1), m.group(2)) for m in re.finditer(r"([^,;:!]*?)(\s+-+\s+|\s*--\s*|[,;:!]|$)", t) if m.group(0)]
    kinds = []
    for body, _ in groups:
        words = re.findall(r"[a-z][a-z'-]*", body)
        if words and all(w in _VOCATIVES for w in words):
            kinds.append("vocative")
        elif words and all(w in ADJECTIVES or w in _VOCATIVES or w in _SAID_FILLER for w in words) and \
                any(w in ADJECTIVES for w in words):
            kinds.append("vocative" if any(w in _VOCATIVES for w in words) or len(set(words)) < len(words)
                         else "adjectives")
            if kinds[-1] == "vocative":
                raise ReadError(f"cannot read preference {text!r}: {body.strip()!r} is said to someone, "
                                f"not of a box (try {EXAMPLES})")
        else:
            kinds.append("rule")
    for i, kind in enumerate(kinds):
        if kind != "adjectives":
            continue
        near = kinds[i - 1:i] + kinds[i + 1:i + 2]
        lead = i == 0 and groups[0][1].strip() in (":", ";", "!")
        again = i + 1 < len(groups) and groups[i + 1][0].strip() == groups[i][0].strip()
        if "vocative" in near or lead or again:
            raise ReadError(f"cannot read preference {text!r}: {groups[i][0].strip()!r} is said to someone, "
                            f"not of a box (try {EXAMPLES})")


def _placed_with(m: re.Match, where: str) -> str:
    """"begin at the bottom with the heaviest" -> "the heaviest at the bottom", when what it
    begins with is a box ("the heaviest", "the biggest box", "the one whose ..."), not some other
    thing ("end on top with a light cover")."""
    phrase = m.group(1).strip()
    words = re.findall(r"[a-z][a-z'-]*", phrase)
    if words and (words[-1] in ADJECTIVES or words[-1] in BOX_NOUNS or re.search(r"\b(?:whose|that|which|with)\b", phrase)):
        return f"{phrase} {where}"
    return m.group(0)


#: an orientation earlier in a text that ends with the other one
_BOTH_WAYS_DOWN = re.compile(r"\btop to (?:the )?bottom\b|\bfrom (?:the )?top\b")
_BOTH_WAYS_UP = re.compile(r"\bbottom to (?:the )?top\b|\bfrom (?:the )?(?:bottom|floor|ground)\b")

_PHRASES = [
    # "carry the rest of the load", "support everything else": the others
    (r"\b(?:the rest of (?:the )?(?:load|stack|pile|boxes|tower)|everything else|all the rest|the rest)\b(?! of)", "the others"),
    # "on the table", "directly on the floor": the bottom of the stack
    # (not "the most room on the table", which is floor space)
    (r"(?<!\broom )(?<!\bspace )\b(?:directly |right )?(?:on|onto) the (?:table|tabletop|bare floor)\b", "at the bottom"),
    (r"\bdirectly (?=on the (?:floor|ground)\b)", ""),
    # "with loose, sloshing contents": two adjectives of one end of one key, as one
    (r"\bwith ([a-z-]+), ([a-z-]+) (contents|insides|stuff|items|parts)\b",
     lambda m: f"with {m.group(1)} {m.group(3)}" if m.group(1) in ADJECTIVES
     and ADJECTIVES.get(m.group(1)) == ADJECTIVES.get(m.group(2)) else m.group(0)),
    # "boxes with contents that don't move" is "boxes whose contents don't move"
    (r"\bwith (?:contents|insides) that\b", "whose contents"),
    # "anything that weighs a lot", "anything packed tight": at the start of a clause, any box
    # "avoid putting anything heavy on top", "don't place anything that rattles at the bottom":
    # after a verb of placing, "anything" is any box ("anything heavy": heavy boxes)
    (r"\b(put|putting|place|placing|stack|stacking|set|setting|lay|laying) anything ([a-z-]+)\b",
     lambda m: f"{m.group(1)} {m.group(2)} boxes" if m.group(2) in ADJECTIVES else
     (f"{m.group(1)} boxes {m.group(2)}" if m.group(2) in ("that", "which", "whose", "with") else m.group(0))),
    (r"(?:^|(?<=[,;:]\s)|(?<=[,;:]))\s*anything (?=that\b|which\b|packed\b|tightly\b|with\b|whose\b)",
     lambda m: "boxes " if set(re.findall(r"[a-z]+", re.split(r"[,;.]", m.string[m.end():])[0])) & (BOTTOM | TOP)
     else m.group(0)),
    # "boxes whose contents slide down": where the contents move, not where the box goes
    (r"\bwhose (?:contents|insides|innards) (?:(?:do not|don't|dont|never|always|often|sometimes|can|may|might|will) )?"
     r"(?:move|moves|shift|shifts|slide|slides|rattle|rattles|slosh|sloshes|roll|rolls|budge|budges|settle|settles|"
     r"sink|sinks|fall|falls|drop|drops)(?: around| about)?\s+(?:up|down|upwards?|downwards?|to|toward|towards|into|onto|over)\b",
     _refuse("where the contents move ({!r}) is not where the box goes")),
    # "boxes on their widest bases", "resting on their narrow bottoms": the face a box stands on
    (r"\b(?:on|upon) (?:their|its|the|a|one of their) [a-z]+ (?:bases?|footprints?|sides?|faces?|bottoms?|ends?)\b",
     _refuse("which face a box stands on ({!r}) is not an order of the boxes")),
    # "stacks with wide bases", "the stack needs broad bases": the stack's base, not a box's
    (r"\b(?:stacks?|towers?|piles?|columns?|heaps?)\b(?: (?:should|must|will|needs? to|has to|have to))?"
     r" (?:with|have|has|having|needs?|gets?|get)\b[^,;.]*\b(?:bases|footprints)\b",
     _refuse("the stack's base is not a box's ({!r})")),
    # "from the most stable at the bottom to the least stable at the top": two positioned ends
    (r"\bfrom (.+?) ((?:at|on|near) the (?:bottom|base|top|floor|ground)|on top|up top) to (.+?) "
     r"((?:at|on|near) the (?:bottom|base|top|floor|ground)|on top|up top)\b", r"\1 \2, \3 \4"),
    # "bottom-most", "topmost": a position, not a degree
    (r"\b(bottom|top|lower|upper)(?:-| )most\b", r"\1"),
    # "above all", "most important(ly)": emphasis, not a position or a degree
    (r"(?:^|(?<=,) ?)above all(?: else)?(?=\s*,)|\b(?:is )?(?:the )?most important(?:ly)?\b|\bfirst and foremost\b",
     lambda m: _refuse("emphasis after a key ({!r}): which key comes first is not said")(m) if _key_before(m) else ""),
    (r"\s*[,;]?\s*(?:with |and )?([a-z]+(?: [a-z]+)?) as (?:a|the) (?:secondary |second )?(?:tie-?break(?:er)?|secondary key|second key)\b",
     lambda m: f" then {m.group(1)}" if _key_before(m) else _refuse("a tie-break before the main key: {!r}")(m)),
    # "tiebreaker: stability", "the tie-breaker is size"
    (r"\s*[,;]?\s*(?:and )?(?:the )?tie-?break(?:er)?s?(?: is| are)?\b",
     _tie),
    # "boxes that weigh more", "weigh a lot", "weigh little"
    (r"\b(?:that|which|who) weighs? (?:more|a lot|the most)\b", "heavier"),
    (r"\b(?:that|which|who) weighs? (?:less|little|the least)\b", "lighter"),
    # packing: "well packed" contents do not move, "loosely packed" ones do
    (r"\b(?:well|tightly|firmly|snugly|securely|solidly|densely)[- ]packed\b|\bpacked (?:tight|tightly|firmly|securely|snugly)\b",
     "stable"),
    (r"\b(?:loosely|poorly|badly)[- ]packed\b|\bpacked loosely\b", "loose"),
    # "the largest base" is the footprint, not the volume
    (r"\b(largest|biggest|widest|broadest|greatest) bases?\b(?!\s*-?\s*(?:of|area|first|last)\b)", "widest"),
    (r"\b(smallest|tiniest|narrowest|littlest) bases?\b(?!\s*-?\s*(?:of|area|first|last)\b)", "narrowest"),
    # "loose contents up high": a stability word may describe the contents; any other use of
    # "contents" ("little content", "heavy contents") is left unknown, so it refuses
    (r"\b([a-z-]+) contents?\b", lambda m: m.group(1) if ADJECTIVES.get(m.group(1), ("",))[0] == "stability" else m.group(0)),
    # "... underneath too": "too" at the end of a clause is "also"; before a word ("too high") it
    # is a complaint and stays unknown
    (r"\b(bottom|top|underneath|beneath|below|above|low|high|lower|higher|base|floor|ground|first|last|up|down)\s+too"
     r"(?=\s*(?:[,;]|$))", r"\1"),
    # shorthand sort orders: "weight desc", "size asc"
    (r"\b(weight|mass|stability|size|volume|footprint|basearea) (asc|desc)\b\.?",
     lambda m: f"{m.group(1)} {'ascending' if m.group(2) == 'asc' else 'descending'}"),
    # meanings the grammar must not read: not required, complaints, questions, packing inside a box
    (r"\b(?:don't|do not|doesn't|does not|shouldn't|should not|mustn't|must not|not|never|needn't|won't)\s+"
     r"(?:really |necessarily )?(?:need|needs|have|has|always|all|necessarily|required|necessary)\b",
     _refuse("{!r} says what is not required, not where boxes go")),
    (r"\bno (?:need|reason|requirement|obligation) (?:to|for)\b|\bnot necessary\b|\bunnecessary\b|\bneed not\b",
     _refuse("{!r} says what is not required, not where boxes go")),
    (r"\blittle by little\b|\bbit by bit\b|\bone by one\b|\bby and large\b|\bsort of\b|\bkind of\b|\bkinda\b|\bsorta\b"
     r"|\ball over\b|\b(?:a|one|two|half a) (?:foot|feet|inch|inches|meter|metre|cm|kilo|kilos|pound|pounds)\b"
     r"|\b(?:set|sets|use|uses|take|takes|lay|lays|pick|picks|turn|turns|flip|flips|stand|stands|line|lines) (?:up|down)\b(?! the (?:most|least))"
     r"(?!\s*,?\s*the (?:lower|higher)\b)"
     r"|\b(?:stand|set|lay|turn|flip)\b.*\b(?:up|down)\s*$",
     _refuse("cannot place {!r}")),
    (r"\b(?:that|which) takes? up the most (?:room|space) on the (?:floor|table|ground|pallet|deck)\b", "widest"),
    (r"\b(?:that|which) takes? up the least (?:room|space) on the (?:floor|table|ground|pallet|deck)\b", "narrowest"),
    (r"\b(?:bottom|top|base) of (?:each|every|the|a|its|their|one) (?:box|boxes|crate|carton|package|parcel|container|bin|tote)\b"
     r"|\bin (?:each|every|the|a|any|one) (?:box|crate|carton|package|parcel|container|bin|tote|case)\b"
     r"|\bin (?:the )?(?:bottom|top|lowest|highest|upper|lower) (?:box|crate|carton|package|parcel|container|bin|tote|case)\b"
     r"|\b(?:bottom|top) (?:box|crate|carton|package|parcel|container|bin|tote|case)\b",
     _refuse("{!r} is about packing inside a box, or one box, not the order")),
    (r"^\s*(?:should|shall|is|are|was|were|must|may|might|do(?!\s+not)|does|did)\b|^\s*(?:can|could|would|will)\b(?! you)",
     _refuse("a question ({!r}...), not a preference")),
    (r"\bkeep\b(?!.*\baway\b)(?=.*\bfrom\b)", _refuse("'keep ... from' (what it keeps from where is not said for sure)")),
    (r"\bfor (?:the sake of |a |more |better |extra )?(?:stability|steadiness|safety|balance|support|security)\b"
     r"|\b(?:so|so that) (?:it|they|the stack|the boxes|everything) (?:stays?|is|are|remains?|keeps?)\b"
     r"|\bto (?:be|stay|remain|keep|feel|look|make|steady|stabili[sz]e|balance|secure)\b(?! (?:at|on|in|under|below|above)\b)",
     _refuse("a purpose ({!r}), not a position")),
    # "end up" is "go"; "when tilted": when the contents are heard, not where the box goes
    (r"\b(?:end|ends|ending) up\b", "go"),
    (r"\b(rattles?|rattling|clatters?|clattering|moves?|shifts?|slosh(?:es)?|sloshing|jiggles?|wobbles?|shakes?|"
     r"clanks?|noise|sound|noisy|rattly|clattery) (?:when|while|if) (?:it is |they are |it's |they're |being )?"
     r"(?:tilted|tipped|tilting|tipping|shaken|shaking|moved|moving|turned|handled)\b", r"\1"),
    # tie-breaks named with a key: "break ties with stability", "ties broken by size"
    # "break any weight ties by putting the larger box lower" (the ties of the key said before)
    (r"\s*[,;]?\s*(?:and )?(?:break|breaking|settle|settling) (?:any |all )?(?:(?P<of>weight|mass|size|volume|"
     r"stability|footprint) )?ties (?:with|by|on|using)(?: (?:putting|placing|having|keeping|setting))?\b"
     r"|\s*[,;]?\s*(?:and )?(?:with )?ties (?:broken|settled|decided) (?:by|with|on)\b",
     lambda m: _tie(m) if not m.group("of") or _key_said_before(m, NOUNS[m.group("of")])
     else _refuse("ties of a key not said before them: {!r}")(m)),
    # contents that do (not) move: "the box that doesn't rattle", "boxes that clatter"
    (r"\b(?:that|which|who|whose contents|whose insides) (?:do not|does not|don't|doesn't|never|won't|will not) "
     r"(?:rattle|clatter|move|shift|slide|slosh|jiggle|wobble|shake|budge|make (?:a |any )?(?:sound|noise))"
     r"(?: around| about| inside)?(?: at all| much)?\b", "steadiest"),
    (r"\b(?:that|which|who) (?:hardly |barely |rarely |seldom )(?:ever )?(?:rattles?|clatters?|moves?|shifts?|slides?|"
     r"slosh(?:es)?|jiggles?|wobbles?|shakes?)\b(?! first| last| next| to| up| down| onto| into| toward| over| under)"
     r"|\b(?:that|which|who) (?:rattles?|clatters?|moves?|shifts?|slides?|slosh(?:es)?|jiggles?|wobbles?|shakes?)"
     r"(?: around| about| inside)? (?:very little|little|less|the least|least|hardly at all|not at all)\b"
     r"|\b(?:that|which|who) (?:make|makes) (?:no|the least) (?:sound|noise)\b", "steadiest"),
    (r"\b(?:that|which|who) (?:rattle|rattles|clatter|clatters|move|moves|shift|shifts|slide|slides|slosh|"
     r"sloshes|jiggle|jiggles|wobble|wobbles|shake|shakes|clank|clanks|make (?:a |the most )?(?:sound|noise))"
     r"(?: around| about| inside)?(?: the most| a lot| most)?\b(?! first| last| next| little| less| least| very| to\b| up\b| down\b| onto| into| toward| over| under)", "loosest"),
    # "sort by stability first and weight second (and size third)"
    (r"\b(?:by )?([a-z]+) first,? (?:and |then )?(?:by )?([a-z]+) second(?:,? (?:and |then )?(?:by )?([a-z]+) third)?\b",
     lambda m: " then ".join(g for g in m.groups() if g) if all(g in NOUNS for g in m.groups() if g) else m.group(0)),
    # where the stack starts and ends: "start (the stack) with", "finish the stack with", "crown
    # the stack with" (the "with" stays for the noun phrases below), "X finish the stack"
    # "begin at the bottom with X", "end on top with X": the place is said, whichever way the
    # boxes are counted
    (r"\b(?:start|starts|begin|begins) (?:(?:the|your) (?:stack|pile|tower|column) )?(?:at|on|from) (?:the )?(?:very )?"
     r"(?:bottom|floor|base|ground) with ([^,;.:]+)", lambda m: _placed_with(m, "at the bottom")),
    (r"\b(?:end|ends|finish|finishes) (?:(?:the|your) (?:stack|pile|tower|column) )?(?:at|on) (?:the )?(?:very )?top "
     r"with ([^,;.:]+)", lambda m: _placed_with(m, "on top")),
    # "start the tower with X": building starts at the bottom, which a top-down orientation denies
    (r"\b(?:start|starts|begin|begins) (?:the|your) (?:stack|pile|tower|column) with\b",
     lambda m: _refuse("'start the stack' is its bottom, and the text counts from the top")(m)
     if _TOP_DOWN.search(m.string) else "first with"),
    (r"\b(?:start|starts|begin|begins) with\b", "first with"),
    # "the tiniest crowning the tower", "the most stable as the cap", "the least stable as the foundation"
    (r"\b(?:crowning|capping|topping(?: off)?) (?:the|your) (?:stack|pile|tower|column)\b|\bas the (?:cap|crown|topper)\b",
     "on top"),
    (r"\bas the (?:foundation|bottom)\b", "at the bottom"),
    # crowning or capping the stack is its top whichever way the boxes are counted
    (r"\b(?:crown|crowns|cap|caps|top off|tops off) (?:(?:the|your) (?:stack|pile|tower) )?with ([^,;.:]+)",
     r"\1 on top"),
    (r"\b(?:end|ends|finish|finishes) (?:the|your) (?:stack|pile|tower|column) with\b",
     lambda m: _refuse("'finish the stack' is its top, and the text counts from the top")(m)
     if _TOP_DOWN.search(m.string) else "last with"),
    (r"\b(?:end|ends|finish|finishes) with\b", "last with"),
    (r"\b(?:start|starts|begin|begins) (?:the|your) (?:stack|pile|tower|column)\b", "first"),
    (r"\b(?:crown|crowns|cap|caps) (?:the|your) (?:stack|pile|tower)\b", "at the top"),
    (r"\b(?:end|ends|finish|finishes) (?:the|your) (?:stack|pile)\b", "last"),
    (r"\bmake the (foundation|base|bottom) (?:out )?of\b", r"at the \1 put"),
    # a box that anchors / forms the base of the stack
    (r"\b(?:anchors?|grounds?) (?:the |your )?(?:stack|pile|tower|column)\b", "at the bottom"),
    (r"\b(?:(?:forms?|makes? up|makes?) (?:the )?|(?:is|are) the )(base|bottom|foundation|top)(?: of (?:the )?(?:stack|pile|tower))?"
     r"(?=\s*(?:[,;]|$|\band\b|\bthen\b))",
     r"at the \1"),
    # orientation words and a trailing "bottom first" (the default order)
    (r"\btop-down\b|\btop down(?:wards?)?\b", "top to bottom"),
    (r"\bbottom-up\b|\b(?:bottom|ground|floor|base) up(?:wards?)?\b", "bottom to top"),
    # a trailing orientation holds for the whole text: "lightest first, from top to bottom"
    (r"^(.+?)\s*[,;]?\s*(?:going |read |listed |counted |ordered )?(?:from )?(?:the )?top to (?:the )?bottom\s*$",
     lambda m: _refuse("a 'top to bottom' at the end of several parts: for which of them?")(m)
     if re.search(r"\b(?:then|after that|followed by|finally|next)\b", m.group(1))
     else _refuse("it says both 'top to bottom' and 'bottom to top'")(m) if _BOTH_WAYS_UP.search(m.group(1))
     else f"top to bottom, {m.group(1)}"),
    (r"^(.+?)\s*[,;]?\s*(?:going |read |listed |counted |ordered )?(?:from )?(?:the )?bottom to (?:the )?top\s*$",
     lambda m: _refuse("it says both 'top to bottom' and 'bottom to top'")(m) if _BOTH_WAYS_DOWN.search(m.group(1))
     else m.group(1)),
    (r"^(.+? to .+?)\s*[,;]?\s*(?:going up(?:wards?)?|upwards?|as you go up)\s*$", r"\1"),
    (r"^(.+? to .+?)\s*[,;]?\s*(?:going down(?:wards?)?|downwards?|as you go down)\s*$", r"top to bottom, \1"),
    (r"\s*[,;]?\s*(?:listed |read |going )?(?:from )?(?:the )?bottom (?:first|up)\s*$", ""),
    (r"\s*[,;]\s*(?:starting|beginning) (?:at|from|on) (?:the )?(?:very )?(?:floor|bottom|ground)\s*$", ""),
    # "from least to most stable": the degree goes with each end
    (r"\b(least|most) to (least|most) ([a-z-]+)\b", r"\1 \3 to \2 \3"),
    # "X-feeling", "small-footprint", "wide-based"
    (r"\b([a-z]+)-(?:feeling|looking)\b", r"\1"),
    (r"\b(?:small|smaller|smallest|little|tiny|tinier|tiniest|narrow|narrower|narrowest)-(?:footprint|based?)\b",
     lambda m: {"er": "narrower", "st": "narrowest"}.get(m.group(0).split("-")[0][-2:], "narrow")),
    (r"\b(?:big|bigger|biggest|large|larger|largest|wide|wider|widest|broad|broader|broadest)-(?:footprint|based?)\b",
     lambda m: {"er": "wider", "st": "widest"}.get(m.group(0).split("-")[0][-2:], "wide")),
    # a compound with a position or a negation in it ("low-rattle", "non-heavy"): not read
    (r"\b(?:low|high|top|bottom|up|down|under|over|non|no|not|less|least|most|more)-[a-z-]+\b|\b[a-z]+-(?:less|ish|free)\b",
     lambda m: m.group(0) if m.group(0) in _HYPHENATED else _refuse("cannot read the compound {!r}")(m)),
    # "heaviest-first", "lightest-on-top": a hyphenated run the lexicon does not know reads as words
    # "a wider base lower", "the smaller footprint first": an adjective of the base is the footprint's
    (_BASE_ADJ, _base_adjective),
    # "stack from the heaviest up": the heaviest at the bottom
    (r"\bfrom (?:the )?([a-z]+)(?: box| boxes| one| ones)? (up|upwards?|down|downwards?)\b",
     lambda m: (f"{m.group(1)} at the bottom" if m.group(2).startswith("up") else f"{m.group(1)} at the top")
     if m.group(1) in ADJECTIVES else m.group(0)),
    (r"\b[a-z]+(?:-[a-z]+)+\b", lambda m: m.group(0) if m.group(0) in _HYPHENATED else m.group(0).replace("-", " ")),
    # "keep X off the bottom" = away from it
    (r"\bkeep (.+?) off (?:of )?the (bottom|top|base|floor)\b", r"keep \1 away from the \2"),
    # "under all the others" / "on top of the others": a position, not the carry construction
    (r"\b(?:sits? |goes |go )?(?:under|beneath|below|underneath) (?:all )?(?:of )?(?:the )?"
     r"(?:others|rest|other boxes)\b", " at the bottom"),
    (r"\b(?:sits? |goes |go )?(?:on top of|above|over) (?:all )?(?:of )?(?:the )?(?:others|rest|other boxes)\b",
     " on top"),
    # tie-breaks: "among equals", "secondarily" start the next key
    (r"\s*,?\s*(?:and )?(?:among|between) (?:equals|ties|equal boxes)\b|\s*,?\s*(?:and )?secondarily\b|"
     r"\s*,?\s*(?:and )?(?:in case of|in the case of|if there is|if there's|on|for) (?:a |any )?ties?\b",
     _tie),
    (r"\b(?:matters|counts) (?:the )?(?:most|first)\b",
     lambda m: _refuse("{!r} after another key: which comes first is not said")(m)
     if _key_before_clause(m) else ""),
    # degrees the parser cannot place, permissions, preference verbs with a comparison
    (r"\ba little\b|\bat (?:least|most)\b|\ba (?:bit|tad)\b|\bslightly\b|\bsomewhat\b",
     _refuse("cannot place the degree {!r}")),
    (r"\b(?:it is|it's|is it) (?:okay|ok|fine|alright|allowed)\b|\b(?:can|could|may|might) (?:go|be|sit|stay|end)\b",
     _refuse("{!r} allows, it does not ask")),
    (r"^\s*(?:please )?(?:can|could|would|will) you(?: please)?(?: mind)?\b", ""),
    (r"^\s*(?:i|we)(?:'d| would)? (?:prefer|like)(?: it| that| to have| having| to see)?\b",
     lambda m: _refuse("a preference of one over another is not a stacking order: {!r}")(m)
     if re.search(r"\b(?:over|than|rather|instead)\b", m.string[m.end():]) or
        any(w in ADJECTIVES for w in re.findall(r"\bto (?:the |a )?([a-z-]+)", m.string[m.end():])) else ""),
    (r"\b(?:prefer|prefers|preferred|prioriti[sz]e[sd]?|prioriti[sz]ing|priority|priorities|primarily|"
     r"mainly|mostly|chiefly|favou?r|favou?rs)\b", _refuse("cannot tell which key comes first from {!r}")),
    # "pile up", "stack up": not a position
    (r"\b(pile|piles|stack|stacks|build|builds|line|lines|stacking|piling) up\b", r"\1"),
    (r"\bon top of (?:the |your )?(?:stack|pile|tower|column)\b", "on top"),
    # amounts of a key: "most weight at the bottom", "the least mass on top"
    (r"(?<!the )(?<!\bthe)\b(?:the )?(most|more|greatest|highest|biggest|largest|least|less|fewest|lowest|smallest) (weight|mass|volume|stability|steadiness|kg|kilos|kilograms|pounds|lbs|litres|liters|capacity)\b(?! a box| the box| it| on\b| above\b| over\b)",
     lambda m: {("weight", 1): "heaviest", ("weight", -1): "lightest", ("size", 1): "biggest",
                ("size", -1): "smallest", ("stability", 1): "steadiest", ("stability", -1): "loosest"}[
         (NOUNS[m.group(2)], 1 if m.group(1) in ("most", "more", "greatest", "highest", "biggest", "largest") else -1)]),
    # "the more kilos, the lower": units are amounts of their key
    # noun phrases for the two ends of each key
    (r"\b(?:that|which|whatever|whichever(?: box)?) weighs? (?:the )?most\b|\bwith the most mass\b",
     "heaviest"),
    (r"\b(?:that|which|whatever|whichever(?: box)?) weighs? (?:the )?least\b|\bwith the least mass\b",
     "lightest"),
    (r"\bwhose (?:contents|insides|innards) (?:do not|don't|dont|never) (?:move|shift|slide|rattle|slosh|budge)(?: at all| around| about)?\b"
     r"|\bwhose (?:contents|insides|innards) stay (?:put|still)\b"
     r"|\bwith (?:the )?(?:steadiest|fixed|still) contents\b", "steadiest"),
    # only said of boxes: "the bottom where nothing moves" is a place, "a box where ..." one box
    (r"\b(boxes|ones|those|crates|cartons|packages|parcels|items|containers|the (?:box|one|crate|carton|package|parcel|item|container)) "
     r"(?:where|in which) nothing (?:moves|shifts|slides|rattles|sloshes)(?: around| about)?(?: inside| in them| in it)?(?: at all)?\b",
     r"\1 steadiest"),
    (r"\bwhose (?:contents|insides|innards) (?:rattle|move|shift|slide|slosh)(?: around| about)? (?:very little|little|less|the least|least|hardly at all|not at all)\b", "steadiest"),
    # "the one whose contents rattle more", "with the most movement inside": the loosest of them
    (r"\bwhose (?:contents|insides|innards) (?:rattle|move|shift|slide|slosh)(?: around| about)? (?:more|the most|most)\b"
     r"(?! than)|\bwith (?:the )?(?:more|most) (?:movement|motion|rattling|sloshing) (?:inside|in it|within)\b", "loosest"),
    (r"\bwith (?:the )?(?:less|least) (?:movement|motion|rattling|sloshing) (?:inside|in it|within)\b", "steadiest"),
    # "the one with less base area", "with more floor space"
    (r"\bwith (?:the )?(?:more|most) (?:base area|floor space|footprint)\b(?! than)", "widest"),
    (r"\bwith (?:the )?(?:less|least) (?:base area|floor space|footprint)\b(?! than)", "narrowest"),
    # contents that move: "boxes with loose parts", "with shifting contents", "with stuff sliding around"
    (r"\bwith (?:loose|rattling|shifting|sliding|moving|sloshing) (?:parts|items|pieces|bits|stuff|things|objects|contents|insides)\b"
     r"|\bwith (?:stuff|things|items|parts|contents) (?:sliding|rolling|shifting|moving|rattling|sloshing) (?:around|about)\b",
     "with loose contents"),
    # "heavy boxes lower than light ones": a relation
    (r"\b(?:lower|further down|farther down) than\b", "below"), (r"\b(?:higher|further up|farther up) than\b", "above"),
    (r"\bwhose (?:contents|insides|innards) (?:rattle|move|shift|slide|slosh)(?: around| about)?\b(?! very| little| less| least| hardly| not)"
     r"|\bwith (?:loose|rattling|moving) contents\b", "loosest"),
    (r"\b(?:with|having) the (?:most|largest|biggest) (?:volume|space)\b|\b(?:that|which) takes? up the most (?:room|space)\b(?! (?:on|of|across) )",
     "biggest"),
    (r"\b(?:with|having) the (?:least|smallest) (?:volume|space)\b|\b(?:that|which) takes? up the least (?:room|space)\b(?! (?:on|of|across) )",
     "smallest"),
    (r"\b(?:with|having) (?:the |a )?([a-z]+) (?:base areas?|footprints?|bases?|bottom face|bottoms?|floor area)\b",
     lambda m: (("widest" if ADJECTIVES[m.group(1)][1] > 0 else "narrowest")
                if ADJECTIVES.get(m.group(1), ("",))[0] in ("size", "footprint") and _owner_before(m) else m.group(0))),
    (r"\b(?:with|having) (?:the |a )?(?:largest|biggest|widest|broadest|most) (?:base area|footprint|base)\b"
     r"|\b(?:that|which) (?:takes? up|covers?|occupies|occupy) the most (?:floor space|floor area|base area|table space|table area|table|floor|ground|ground space|desk space)\b"
     r"|\b(?:largest|biggest|widest|broadest) (?:base area|footprint)\b",
     "widest"),
    (r"\b(?:with|having) (?:the |a )?(?:smallest|narrowest|least) (?:base area|footprint|base)\b"
     r"|\b(?:that|which) (?:takes? up|covers?|occupies|occupy) the least (?:floor space|floor area|base area|table space|table area|table|floor|ground|ground space|desk space)\b"
     r"|\b(?:smallest|narrowest) (?:base area|footprint)\b",
     "narrowest"),
    (r"\b(boxes|ones|those|crates|cartons|packages|parcels|items|containers|the (?:box|one|crate|carton|package|parcel|item|container)) (?:taking up|covering|occupying) the (most|least) "
     r"(?:floor space|floor area|base area|table space|table area|table|floor|ground|ground space|desk space)\b",
     lambda m: f"{m.group(1)} {'widest' if m.group(2) == 'most' else 'narrowest'}"),
    (r"\bbase area\b", "basearea"), (r"\bfloor space\b", "floorspace"),
    (r"\b(at the bottom|at the top|on top|on the bottom|underneath|at the base|down low|up high) (?:and )?with (?=(?:the |a )?[a-z]+est\b)",
     r"\1, "),
    # "weight comes first" is a priority, "the sturdiest comes first" a position
    (r"\b([a-z]+) (?:comes|come|goes|go) first\b",
     lambda m: m.group(1) if m.group(1) in NOUNS else f"{m.group(1)} first"),
    # "biggest boxes first, then smaller ones": the second part continues the range of the same
    # key (the other direction, no position of its own) -> "biggest first, smaller last"
    (r"\b([a-z]+)(?: (?:box|boxes|ones|one))? first,?\s*(?:and )?then (?:the )?([a-z]+)(?: (?:box|boxes|ones|one))?\s*(?=$|[.;!]\s*$)",
     lambda m: f"{m.group(1)} first, {m.group(2)} last" if _continues(m.group(1), m.group(2))
     and not _after_degree(m) else m.group(0)),
    (r"\b(?:by )?([a-z]+) first(?=\s*,?\s*(?:and )?then\b)",
     lambda m: m.group(0).replace(" first", "") if m.group(1) in NOUNS else m.group(0)),
    (r"\bon top of\b", "onto"), (r"\bon to\b", "onto"),
    (r"\bdo not\b", "don't"), (r"\bdon t\b", "don't"), (r"\bnever ever\b", "never"),
    (r"\bat the very\b", "at the"), (r"\bas (?:low|high) as possible\b", lambda m: m.group(0).split()[1]),
    (r"\bup high\b", "high"), (r"\bdown low\b", "low"), (r"\bon the floor\b", "floor"),
    (r"\bon the ground\b", "ground"), (r"\bat the base\b", "at base"), (r"\bhigher up\b", "higher"),
    (r"\blower down\b", "lower"), (r"\bfurther down\b", "lower"), (r"\bfurther up\b", "higher"),
    # "the bulkiest boxes should support the smaller ones": the object is the other end of the
    # subject's key, so it is "the others"
    (r"\b([a-z-]+)((?: box| boxes| ones| one)? (?:should |must |will |can )?(?:carry|carries|support|supports|"
     r"hold up|holds up|bear|bears)) the ([a-z-]+)(?: ones| boxes| one)\b",
     lambda m: f"{m.group(1)}{m.group(2)} the others" if _continues(m.group(1), m.group(3))
     and not _after_degree(m) else m.group(0)),
    (r"\beverything else\b|\ball the others\b|\ball the rest\b|\ball the other boxes\b", "the others"),
    (r"\bavoid (?:having|putting|placing) ", "avoid "),
    # "the heaviest box goes last, at the top": a position that restates first / last
    (r"\b(first|last),? (?:at|on) (?:the )?(bottom|top)(?=\s*(?:[,;]|$))",
     lambda m: m.group(1) if (m.group(1), m.group(2)) in (("first", "bottom"), ("last", "top"))
     and not _TOP_DOWN.search(m.string) else m.group(0)),
    (r"\bthe others\b|\bthe rest\b|\bthe other boxes\b|\bthe remaining boxes\b", "others"),
]

#: size words that a user may say of the base area as well ("biggest footprint")
_GENERIC_SIZE = {"big", "bigger", "biggest", "large", "larger", "largest", "small", "smaller", "smallest",
                 "little", "tiny", "tinier", "tiniest", "huge", "giant", "mini"}
#: comparatives that say "more" or "less" of whatever key the noun names
_GENERIC_CMP = {"bigger": 1, "larger": 1, "greater": 1, "higher": 1, "smaller": -1, "lesser": -1,
                "lower": -1}
_CMP_MORE = {"weighs": ("weight", 1), "weigh": ("weight", 1), "mass": ("weight", 1),
             "floor": ("footprint", 1),
             "rattles": ("stability", -1), "rattle": ("stability", -1), "moves": ("stability", -1),
             "move": ("stability", -1), "slide": ("stability", -1), "slides": ("stability", -1),
             "shift": ("stability", -1), "shifts": ("stability", -1), "slosh": ("stability", -1),
             "sloshes": ("stability", -1),
             "volume": ("size", 1), "room": ("size", 1), "space": ("size", 1),
             "floorspace": ("footprint", 1)}


_TREND = re.compile(
    r"\b(weight|mass|heft|stability|steadiness|size|volume|bulk|footprint|base area)\s+"
    r"(?:should |must |has to |needs to |will |ought to |is to |to )?"
    r"(decreasing|decreases|decrease|falling|falls|fall|dropping|drops|drop|shrinking|shrinks|shrink|"
    r"goes down|going down|go down|reducing|reduces|reduce|diminishing|diminishes|diminish|"
    r"increasing|increases|increase|rising|rises|rise|growing|grows|grow|goes up|going up|go up)\s+"
    r"(as (?:you|it|we) go(?:es)? up|as (?:you|it|we) go(?:es)? higher|upwards?|going up|up the (?:stack|pile)|"
    r"towards? the top|from (?:the )?bottom to (?:the )?top|with height|"
    r"as the (?:stack|pile|tower) (?:grows|rises|gets taller|goes up|builds up|climbs)|"
    r"as (?:you|it|we) go(?:es)? down|as (?:you|it|we) go(?:es)? lower|downwards?|going down|down the (?:stack|pile)|"
    r"towards? the bottom|from (?:the )?top to (?:the )?bottom)\b")


_ORDER_NOUN = r"(weight|weights|mass|heft|stability|steadiness|size|sizes|volume|bulk|footprint|footprints|base area|floor space)"
_ORDER_DIR = r"(ascending|descending|increasing|decreasing)"
_ORDER_AT = (r"(?:\s*,?\s*(?:going |read |listed |counted |starting )?(?:(from|at) (?:the )?(bottom|top|ground|floor|base)"
             r"(?: (?:up|upwards?|down|downwards?)| to (?:the )?(?:top|bottom))?|(toward|towards) the (top|bottom)))?")
_ORDER = re.compile(rf"\b(?:in )?{_ORDER_DIR}(?: order)?(?: of| by)? {_ORDER_NOUN}{_ORDER_AT}\b"
                    rf"|\b{_ORDER_NOUN},? (?:in |by )?{_ORDER_DIR}(?: order)?{_ORDER_AT}\b")


#: "bottom to top, decreasing size": an orientation, then a sort direction of one key
_ORIENTED_ORDER = re.compile(
    r"\b(?:(?:from |going |counting |read |reading )?(?:the )?(bottom)(?: to (?:the )?top|[ -]up(?:wards?)?)"
    r"|(?:from |going |counting |read |reading )?(?:the )?(top)(?: to (?:the )?bottom|[ -]down(?:wards?)?))"
    rf"\s*[,:]?\s*(?:in |by )?{_ORDER_DIR}(?: order)?(?: of| by)? {_ORDER_NOUN}\b(?!\s*(?:from|at|toward|towards)\b)")


#: words after an oriented sort that would need the orientation too (another key, a range, a
#: second orientation): refused, since the rewrite uses the orientation up
_AFTER_ORIENTED = re.compile(r"\b(?:ascending|descending|increasing|decreasing|first|last|top|bottom|up|down|"
                             r"upwards?|downwards?|from|to|toward|towards|then|next|followed|finally|after)\b")


def _oriented_order(text: str) -> str:
    """Rewrite "bottom to top, decreasing size" as "decreasing size from the bottom" (and "top
    down: ascending weight" as "ascending weight from the top"), which :func:`_sort_order` reads.
    Only as the whole preference: with another key, a range or a second orientation after it,
    does the orientation hold for them too?  That refuses."""
    def sub(m):
        rest = m.string[m.end():]
        words = set(re.findall(r"[a-z][a-z'-]*", rest))
        if _AFTER_ORIENTED.search(rest) or words & (set(ADJECTIVES) | set(NOUNS)):
            raise _Refuse(f"does the orientation of {m.group(0).strip()!r} hold for what follows it?")
        return f"{m.group(3)} {m.group(4)} from the {m.group(1) or m.group(2)}"
    return _ORIENTED_ORDER.sub(sub, text)


#: an orientation said before "by <key> <direction>": "sort bottom to top by base area ascending"
_ORIENT_BEFORE_BY = re.compile(
    r"\b(?:(?:from )?(?:the )?(bottom|floor|ground)(?: to (?:the )?top| up(?:wards?)?)"
    r"|(?:from )?(?:the )?(top)(?: to (?:the )?(?:bottom|floor)| down(?:wards?)?)),?\s+"
    rf"by {_ORDER_NOUN},? (?:in )?{_ORDER_DIR}(?: order)?\b(?!\s*,?\s*(?:from|at|toward|towards|going|read|listed|counted|starting)\b)")


def _sort_order(text: str) -> str:
    """Rewrite "mass in descending order from the bottom", "ascending weight from bottom to top",
    "weight, increasing toward the top" into the key's canonical name.  Ascending means the
    smallest value first at the end the order starts from: the bottom unless "from the top" (or
    "toward the bottom") says otherwise; "increasing" and "decreasing" must say where they start
    or end.  An orientation before "by <key> <direction>" is where the order starts ("sort bottom
    to top by base area ascending").  Each key of a list may have its own direction ("by weight
    ascending, then by size descending"); one direction after several keys, or a key without one
    next to a key with one, refuses."""
    text = _ORIENT_BEFORE_BY.sub(lambda m: f"by {m.group(3)} {m.group(4)} from the {'top' if m.group(2) else 'bottom'}",
                                 text)

    def sub(m):
        g = m.groups()
        direction, noun, frm, end, toward, t_end = (g[0], g[1], *g[2:6]) if g[0] else (g[7], g[6], *g[8:12])
        # "weight and size in ascending order", "ascending weight, then size": one direction for
        # several keys, or for one of them; which is not said
        before, after = m.string[:m.start()], m.string[m.end():]
        nxt = re.match(r"\s*(?:,|and|&|then|,\s*then|and then)\s*(?:by\s+)?" + _ORDER_NOUN
                       + r"(,? (?:in |by )?" + _ORDER_DIR + r")?", after)
        # a key after this one with its own direction ("weight ascending, then size descending")
        # is a list, when this one's direction follows its noun too
        own = nxt is not None and nxt.group(2) is not None and g[0] is None
        if re.search(_ORDER_NOUN + r"\s*(?:,|and|&|then|,\s*then|and then)?\s*(?:by\s+)?$", before) or \
                (nxt is not None and not own):
            raise _Refuse(f"one direction for several keys in {m.group(0).strip()!r}")
        listed = own or re.search(_ORDER_NOUN + r",? (?:in |by )?" + _ORDER_DIR + r"(?: order)?"
                                  r"\s*(?:,|and|&|then|,\s*then|and then)\s*(?:by\s+)?$", before)
        if listed and (re.search(r"\b(?:from|at) (?:the )?top\b|\btop[ -]?(?:down|first|to[ -](?:the )?bottom)\b"
                                 r"|\btowards? the bottom\b|\bdownwards?\b", m.group(0) + after)):
            # "by weight ascending, then by size ascending, from the top down": for each key, or the last?
            raise _Refuse(f"a list of keys, each with a direction, and an orientation from the top after "
                          f"{m.group(0).strip()!r}: does it count for every key?")
        if (frm is not None or toward is not None) and re.search(
                r"\b(?:bottom|top)[ -]?(?:to[ -](?:the )?(?:top|bottom)|up|down)\b",
                re.split(r"[;.]|\bthen\b", before)[-1]):
            # "bottom to top, decreasing size from the top": two starting points
            raise _Refuse(f"an orientation and a starting end for {m.group(0).strip()!r}")
        if direction in ("increasing", "decreasing") and frm is None and toward is None:
            return m.group(0)  # "weight decreasing": which way up is not said (refused later)
        rising = direction in ("ascending", "increasing")
        starts_at_top = (frm is not None and end == "top") or (toward is not None and t_end == "bottom")
        key = NOUNS[noun.replace(" ", "")]
        if starts_at_top and re.search(r"\b(?:first|last|then|next)\b", after):
            # "size ascending from the top, then lightest first": does the rest count from the top too?
            raise _Refuse(f"{m.group(0).strip()!r} counts from the top; what follows it is not said to")
        return f"{key} ascending" if rising != starts_at_top else f"{key} descending"
    return _ORDER.sub(sub, text)


def _trend(text: str) -> str:
    """Rewrite "mass decreasing from bottom to top", "volume increasing upward", "weight goes
    down as you go up" into the key's canonical name ("weight", "size ascending")."""
    def sub(m):
        if re.match(r"\s*,?\s*(?:read |starting |counted |going |listed )?(?:from|at|starting) (?:the )?(?:top|bottom)|"
                    r"\s*,?\s*(?:top to bottom|bottom to top|top down|bottom up)", m.string[m.end():]):
            raise _Refuse(f"{m.group(0)!r} and an orientation after it")
        falls = re.match(r"decreas|fall|drop|shrink|goes down|going down|go down|reduc|dimin", m.group(2)) is not None
        upward = (re.search(r"up|top$|bottom to|higher|height|grows|rises|taller|climbs", m.group(3)) is not None
                  and "top to" not in m.group(3))
        key = NOUNS[m.group(1).replace(" ", "")]  # "base area" is NOUNS' "basearea"
        return f"{key} descending" if falls == upward else f"{key} ascending"
    return _TREND.sub(sub, text)


#: "each box (should be) lighter than the one below it", "every crate has more volume than the one
#: it sits on": a comparison of each box with its neighbour, which orders the whole stack by one key
_REL_SUBJECT = r"(?:each|every) (?:box|one|crate|carton|parcel|package|item)(?: in the (?:stack|pile|tower))?"
#: the modal before a neighbour comparison ("each box should be ...", "the lower box must have ...")
_REL_MODAL = r"(?:(?:should|must|has to|needs to|shall|will|is to|ought to|to) )?"
#: a box resting on another: "the box sitting on it" (the one above), "than the one that rests on it"
_ON_IT_VERB = r"(?:sits|rests|stands|sitting|resting|standing|lying|lies|placed|stacked)"
_REL_NEIGHBOUR = (r"(?:the (?:one|box|crate|carton|parcel|package|item)|whatever(?: box)? is) "
                  r"(?:(?:(?:directly|right|immediately) )?(below|beneath|under|underneath|above|over|on top of)(?: it)?"
                  r"|(?:that )?it (?:sits|rests|stands|is|lies) on"
                  r"|(?:that )?it(?:'s| is) (?:sitting|standing|resting|lying|placed|stacked|set) on"
                  # "the box sitting on it": the one above
                  rf"|(?:(?:that|which) )?(?:is )?{_ON_IT_VERB} on (?:top of )?it)")
_RELATIONAL = re.compile(
    rf"\b{_REL_SUBJECT}\s+{_REL_MODAL}"
    r"(?:(be|is|are|has|have|weighs?|weigh|takes? up|covers?|occupies|occupy) )?(?:a |an )?"
    r"(?:(more|less) (?:([a-z]+(?: area| space| face)?) )?|([a-z-]+er) (?:([a-z]+(?: area| space| face)?) )?)"
    r"(?:(?:in|by) ([a-z]+(?: area| space| face)?) )?"
    rf"than {_REL_NEIGHBOUR}(?:\s+in the (?:stack|pile|tower))?"
    r"(?=\s*(?:$|[;,.!?]|then\b|and then\b|if\b|when\b|unless\b|but\b|so\b|because\b|and (?:each|every) (?:box|one)\b|"
    r"(?:please|pls|thanks|thank you|now)\s*(?:$|[;,.!?])))")
#: words that place or orient a neighbour comparison's sentence (refused next to it)
_NEIGHBOUR_FRAME = re.compile(r"\b(?:from|at|toward|towards|top|bottom|upwards?|downwards?|starting|"
                              r"counted|counting|read|reading|listed|going|first|last|floor|ground|base)\b")
#: nouns a neighbour comparison may name, and their key
_REL_NOUNS = {"weight": "weight", "mass": "weight", "volume": "size", "size": "size", "bulk": "size",
              "space": "size", "room": "size", "base": "footprint", "footprint": "footprint",
              "base area": "footprint", "floor space": "footprint", "floor area": "footprint",
              "bottom": "footprint", "bottom face": "footprint", "base face": "footprint", "stability": "stability"}
_REL_GENERIC = {"bigger": 1, "larger": 1, "greater": 1, "smaller": -1, "lesser": -1}


#: "whenever two boxes touch, the one underneath has to have more volume than the one above it",
#: "for any two stacked neighbours, the lower box must have a larger base area than the upper box":
#: a pair of neighbours compared, said as "each box ... than the one above / below it"
_PAIR_FRAME = (r"(?:(?:whenever|wherever|when|where) (?:two|any two) (?:boxes|neighbours|neighbors) (?:touch|meet|"
               r"are stacked(?: on each other)?|sit on each other)"
               r"|(?:for|in|of|with) (?:any|every|each|all) (?:two|pair of|pairs of) (?:stacked |touching |neighbouring |"
               r"neighboring |adjacent )?(?:neighbours|neighbors|boxes)(?: that touch| on top of each other| stacked on each other)?)")
#: the two boxes of a pair: "the lower box", "the upper one"; with a frame ("whenever two boxes
#: touch, ...") also "the one underneath" / "the one on top" ("the top box", "the bottom one"
#: are the ends of the whole stack, not of a pair)
_PAIR_LOW = r"lower (?:one|box)"
_PAIR_HIGH = r"(?:upper|higher) (?:one|box)"
_PAIR_LOW_FRAMED = r"(?:one|box) (?:underneath|below|beneath|under)"
_PAIR_HIGH_FRAMED = r"(?:one|box) (?:on top|above)"
_PAIR_MID = (rf"\s+(?P<mid>{_REL_MODAL}(?:(?:be|is|has|have|weighs?) )?"
             r"(?:a |an )?(?:more|less|[a-z-]+er)\b[^;,.]*?) than ")
_PAIR = re.compile(rf"(?P<lead>^|[;.]\s*)(?:(?P<frame>{_PAIR_FRAME})\s*,?\s*)?the (?:(?P<xlow>{_PAIR_LOW}|{_PAIR_LOW_FRAMED})|"
                   rf"(?P<xhigh>{_PAIR_HIGH}|{_PAIR_HIGH_FRAMED})){_PAIR_MID}"
                   rf"the (?:(?P<ylow>{_PAIR_LOW}|{_PAIR_LOW_FRAMED})|(?P<yhigh>{_PAIR_HIGH}|{_PAIR_HIGH_FRAMED}))(?: it)?"
                   r"(?=\s*(?:$|[;,.!?]))")


def _pair_as_each(text: str) -> str:
    """Rewrite a comparison of the lower and the upper box of a pair (:data:`_PAIR`) as one of
    each box and its neighbour, for :func:`_relational`; the two must be the two ends of a pair."""
    def sub(m):
        if bool(m.group("xlow")) == bool(m.group("ylow")):
            raise _Refuse(f"{m.group(0).strip()!r} compares a box with one on the same side")
        if not m.group("frame") and not re.fullmatch(rf"{_PAIR_LOW}|{_PAIR_HIGH}", m.group("xlow") or m.group("xhigh")):
            raise _Refuse(f"{m.group(0).strip()!r} may be about the top and the bottom box of the stack")
        return f"{m.group('lead')}each box {m.group('mid')} than the one {'above' if m.group('xlow') else 'below'} it"
    return _PAIR.sub(sub, text)


def _relational(text: str) -> str:
    """Rewrite "each box is lighter than the one below it" into the key's canonical name
    ("weight"); "each box should have more volume than the one beneath it" is "size ascending".
    A negation before it in its sentence, or a comparative and a noun of different keys, refuse."""
    def sub(m):
        verb, degree, noun_a, adj, noun_b, noun_c, _ = m.groups()
        before = re.split(r"[;.]", m.string[:m.start()])[-1]
        if set(re.findall(r"[a-z][a-z'-]*", before)) & NEGATION:
            raise _Refuse(f"a negation before {m.group(0)!r}")
        # "below it" is the box under, whichever way the stack is read: an orientation or a
        # position next to it ("..., from the top", "... at the top") can only confuse it
        after = re.split(r"[;.]|\bthen\b", m.string[m.end():])[0]
        if _NEIGHBOUR_FRAME.search(before) or _NEIGHBOUR_FRAME.search(after):
            raise _Refuse(f"an orientation or a position next to {m.group(0)!r}")
        # "..., then smaller": smaller than the neighbour (the opposite end) or smaller at the bottom?
        tail = re.split(r"[;.]", m.string[m.end():])[0]
        bare = re.match(r"\s*,?\s*(?:and\s+)?then\s+(?:the\s+)?(?:(?:more|less)\s+)?([a-z-]+)(?:\s+(?:ones?|box|boxes))?\s*(?:$|,)", tail)
        if bare and (bare.group(1) in ADJECTIVES or bare.group(1) in _REL_GENERIC):
            raise _Refuse(f"{bare.group(0).strip(' ,')!r} after {m.group(0)!r} may compare with the neighbour too")
        # "more stable than ..." has an adjective where "more volume than ..." has a noun
        adj_after_degree = bool(degree and noun_a in ADJECTIVES)
        nouns = [n for i, n in enumerate((noun_a, noun_b, noun_c)) if n and not (i == 0 and adj_after_degree)]
        if len(nouns) > 1 or any(n not in _REL_NOUNS for n in nouns):
            raise _Refuse(f"cannot tell what {m.group(0)!r} compares")
        noun_key = _REL_NOUNS[nouns[0]] if nouns else None
        if verb in ("covers", "cover", "occupies", "occupy") and nouns and nouns[0] in ("space", "room"):
            raise _Refuse(f"cannot tell whether {m.group(0)!r} compares volume or base area")
        if verb in ("weigh", "weighs"):
            if noun_key not in (None, "weight"):
                raise _Refuse(f"cannot tell what {m.group(0)!r} compares")
            noun_key = "weight"
        if adj_after_degree:
            # "each box more stable than the one below it", "more compact in size"
            key, sign = ADJECTIVES[noun_a]
            sign = sign if degree == "more" else -sign
            if noun_key is not None and noun_key != key:
                raise _Refuse(f"cannot tell what {m.group(0)!r} compares")
        elif degree:
            if noun_key is None:
                raise _Refuse(f"'{degree}' without what it compares in {m.group(0)!r}")
            key, sign = noun_key, 1 if degree == "more" else -1
        elif adj in _REL_GENERIC and noun_key is not None:
            key, sign = noun_key, _REL_GENERIC[adj]
        elif adj in ADJECTIVES:
            key, sign = ADJECTIVES[adj]
            if noun_key is not None and noun_key != key:
                raise _Refuse(f"cannot tell what {m.group(0)!r} compares")
        else:
            raise _Refuse(f"cannot read the comparison {m.group(0)!r}")
        if key == "footprint" and adj in _REL_GENERIC and noun_key is None:
            raise _Refuse(f"cannot tell what {m.group(0)!r} compares")
        neighbour = m.group(0)[m.group(0).rindex(" than ") + 6:]
        below = not re.search(rf"\b(?:above|over|on top of)\b|\b{_ON_IT_VERB} on (?:top of )?it\b", neighbour)
        # more of the key than the box below it: the key grows going up, smallest at the bottom
        ascending = (sign > 0) == below
        return f"{key} ascending" if ascending else f"{key} descending"
    return _RELATIONAL.sub(sub, text)


def _comparative(text: str) -> tuple[str, list[Reading]]:
    """Rewrite "the more X ..., the lower/higher ..." into a placeholder and its reading."""
    found: list[Reading] = []
    pat = re.compile(r"\bthe (more|less|[a-z-]+er|most|least)\b([^,;]*?)[,;]?\s*\bthe (lower|higher|"
                     r"closer to the (?:bottom|floor|ground|base|top)|nearer (?:to )?the (?:bottom|floor|ground|base|top)|"
                     r"further down|farther down|deeper|further up|farther up)\b"
                     r"(?: (?:it|they|the box|the boxes|a box|each box|that box|that one)(?: (?:(?:should|must|will|shall|would|can|has to|have to|needs to|need to) )?"
                     r"(?:is placed|are placed|be placed|gets placed|get placed|gets put|get put|be put|"
                     r"goes|go|sits|sit|stands|stand|belongs|belong|be|is|are|ends up|end up|gets|get|lies|lie|rests|rest)"
                     r"(?: in the stack| in the pile| on the stack| in the tower)?)?)?")

    def sub(m):
        a, mid, b = m.group(1), m.group(2), m.group(3)
        words = re.findall(r"[a-z'-]+", mid)
        if a in ("more", "less", "most", "least"):
            sign = 1 if a in ("more", "most") else -1
            hits = [ADJECTIVES[w] for w in words if w in ADJECTIVES] + [_CMP_MORE[w] for w in words if w in _CMP_MORE]
            hits += [(NOUNS[w], 1) for w in words if w in NOUNS]
            if len({k for k, _ in hits}) != 1 or len({s for _, s in hits}) != 1:
                raise ReadError(f"cannot tell what {m.group(0)!r} compares")
            key, s = hits[0]
            sign *= s
        elif a in ADJECTIVES or a in _GENERIC_CMP:
            key, sign = ADJECTIVES.get(a, (None, 0))
            named = {NOUNS[w] for w in words if w in NOUNS}
            if words and words[-1] in ("base", "bases") and set(words) <= {"the", "its", "a", "box's", "base", "bases"}:
                # "the wider the base, ...", "the smaller its base, ...": the footprint
                named.add("footprint")
                words = [w for w in words if w not in ("base", "bases")]
            if named and named != {key}:
                # "the bigger the footprint": a generic comparative of a named key
                if len(named) != 1 or a not in _GENERIC_CMP:
                    raise ReadError(f"cannot tell what {m.group(0)!r} compares")
                key, sign = named.pop(), _GENERIC_CMP[a]
            elif key is None:
                raise ReadError(f"cannot tell what {m.group(0)!r} compares")
        else:
            raise ReadError(f"cannot read the comparison {m.group(0)!r}: unknown word {a!r}")
        if set(words) & {"stack", "pile", "tower", "column", "heap", "on", "onto", "above", "below", "under"}:
            # "the wider the stack, the lower": about the stack; "weight ... on it": the load on a box
            raise ReadError(f"cannot tell what {m.group(0)!r} compares")
        rest = [w for w in words if w not in ADJECTIVES and w not in _CMP_MORE and w not in NOUNS]
        # "the more floor space a box occupies", "the less space it takes up", "the steadier the
        # contents", "the more the contents slide around": verbs of having and the contents
        mid_ok = {"is", "box", "a", "the", "gets", "occupies", "occupy", "covers", "cover", "uses", "use",
                  "fills", "fill", "contents", "content", "inside", "insides", "its", "it"}
        load = {"take", "takes", "taking", "gets", "get", "carries", "bears"}
        if key != "weight" and re.search(r"\btakes? up\b", mid):
            mid_ok |= {"takes", "take", "up"}
        elif key == "footprint" and "floorspace" in words and not set(words) & load - {"take", "takes", "taking"}:
            mid_ok |= {"takes", "take"}  # "the less floor space a box takes": the space it covers
        elif set(words) & load:
            # "the more weight a box takes (up)": the load it bears, not its own weight
            raise ReadError(f"cannot tell what {m.group(0)!r} compares")
        if re.search(r"\b(?:slides?|shifts?|moves?|rattles?|slosh(?:es)?|rolls?|bounces?) (?:around|about)\b", mid):
            mid_ok |= {"around", "about"}
        # other boxes, the space around a box, or the contents' room: about something else than the
        # box's own property ("the heavier the others", "the more space around it", "the more room
        # the contents have")
        if set(words) & {"others", "other", "rest", "everything", "else", "all", "near", "nearer", "close",
                         "closer", "around", "about", "next", "beside", "with", "from", "neighbours",
                         "neighbors", "surrounding"} - mid_ok or \
                (set(words) & {"contents", "content", "inside", "insides"} and key != "stability"):
            raise ReadError(f"cannot tell what {m.group(0)!r} compares")
        unknown = [w for w in rest if w not in NEUTRAL and w not in mid_ok]
        if unknown or any(w in NEGATION for w in words):
            raise ReadError(f"cannot read the comparison {m.group(0)!r} (words: {', '.join(unknown) or 'not'})")
        pos = 1 if re.search(r"lower|bottom|floor|ground|base|down|deeper", b) else -1
        found.append(Reading(key, sign * pos > 0))
        return f" §{len(found) - 1} "

    return pat.sub(sub, text), found


# --- clauses -----------------------------------------------------------------------------------------

def _split(text: str) -> tuple[list[tuple[int, str]], set[int], set[int]]:
    """(group, clause) pairs: groups are separated by the connectives ("then", "after that"),
    clauses within a group by , ; & + and "and"; the groups that start with "then" (a
    tie-break: it may take the previous key's position); and the indices of the clauses that
    follow a ";" (a sentence break: a clause before it never takes their position)."""
    t = text
    for c in CONNECTIVES:
        t = re.sub(rf"\b{c}\b", " |^ " if c in ("then", "and then") else " | ", t)
    # "first A, then B": a leading "first" orders the groups, when A is one clause or says its
    # own position ("first the heaviest at the bottom, then ...")
    m0 = re.match(r"^\s*first\b(?=\s+\S)(?!\s*(?:,|$))(?=[^|]*\|)", t)
    if m0:
        head = t[m0.end():t.index("|")].rstrip(" ,;")
        first_clause = re.split(r"[,;]", head)[0]
        own = [w for w in re.findall(r"[a-z]+", first_clause) if (w in BOTTOM or w in TOP) and w not in ("first", "last")]
        fw = re.findall(r"[a-z]+", first_clause)
        noun_only = any(w in NOUNS for w in fw) and not any(w in ADJECTIVES for w in fw)
        if not re.search(r"[,;]", head) or own or noun_only:
            t = " " + t[m0.end():]
    out, tie, after_stop = [], set(), set()
    for g, group in enumerate(t.split("|")):
        if group.startswith("^"):
            tie.add(g)
            group = group[1:]
        pieces = re.split(r"\s*([,;&+]|\band\b)\s*", group)
        stop = False
        for i, p in enumerate(pieces):
            if i % 2:  # a delimiter
                stop = stop or p == ";"
                continue
            if p.strip():
                if stop:
                    after_stop.add(len(out))
                out.append((g, p.strip()))
                stop = False
    return out, tie, after_stop


_RESTATED = re.compile(
    r"^(?:don't|do not|never) (?:put|place|stack|set) (?P<np>[a-z][a-z' -]*?) (?:at|on) (?:the )?(?P<p1>bottom|top)"
    r"\s*[;,.]\s*(?:instead,?\s*)?(?:(?:they|those) (?:should |must )?(?:go|belong|sit|stay|come)|put them)"
    r"(?: instead)? (?:(?:at|on|up) )?(?:the )?(?P<p2>bottom|top)(?: instead)?$")
#: words that must not be in the restated noun phrase: it is read alone, so it may not hold a
#: negation, a position or a second clause of its own
_RESTATED_BAD = {"no", "not", "never", "don't", "top", "bottom", "on", "under", "underneath", "below",
                 "above", "over", "onto", "first", "last", "lower", "higher", "low", "high", "then",
                 "and", "or", "but", "if", "unless", "except", "than", "they", "them", "it",
                 "next", "followed", "finally", "after", "beside", "near", "close"}


def _restated(t: str, text: str) -> str:
    """ "don't put the heavy boxes at the bottom; they belong at the top" -> "the heavy boxes at the
    top": a negated position followed by the opposite one for the same boxes (a pronoun) says the
    positive one.  The same position twice ("...; they go at the bottom") is a contradiction."""
    m = _RESTATED.match(t)
    if m is None:
        return t
    if set(re.findall(r"[a-z][a-z'-]*", m.group("np"))) & _RESTATED_BAD:
        return t
    if m.group("p1") == m.group("p2"):
        raise ReadError(f"cannot read preference {text!r}: it says the same boxes must not go at the "
                        f"{m.group('p1')} and then go there (try {EXAMPLES})")
    return f"{m.group('np')} at the {m.group('p2')}"


#: an orientation that counts from the top: "first" is then the top, and "first, at the bottom"
#: contradicts it
_TOP_DOWN = re.compile(r"\btop[ -]?(?:to[ -]bottom|down)\b|\bfrom (?:the )?top\b|\bdownwards?\b|\bgoing down\b")


#: a leading orientation from the top said on its own, before a colon
_LEADING_TOP = re.compile(
    r"^(?:(?:going|counting|reading|read|listed|looking|working|moving|starting)\s+)?(?:down\s+)?"
    r"(?:from\s+(?:the\s+)?(?:very\s+)?top(?:\s+of\s+(?:the\s+)?(?:stack|tower|pile))?(?:\s+down(?:wards?)?)?"
    r"|from\s+above|(?:the\s+)?(?:tower|stack|pile)\s+(?:downwards?|from\s+(?:the\s+)?top(?:\s+down(?:wards?)?)?))\s*:")


def _after_degree(m: re.Match) -> bool:
    """Whether the match starts right after a degree word ("least heavy"): the adjective's end
    is then the other one, and the rewrites that pair two adjectives leave the text alone."""
    return bool(re.search(r"\b(?:least|less|most|more)\s*$", m.string[:m.start()]))


def _continues(a: str, b: str) -> bool:
    """Whether adjective ``b`` names the other end of ``a``'s key ("biggest" ... "smaller")."""
    return a in ADJECTIVES and b in ADJECTIVES and ADJECTIVES[a][0] == ADJECTIVES[b][0] \
        and ADJECTIVES[a][1] == -ADJECTIVES[b][1]


#: properties people stack by that the robot does not measure (the refusal says so)
_UNMEASURED = {"fragile", "fragility", "breakable", "delicate", "crushable", "brittle", "glass",
               "glassware", "perishable", "hazardous", "flammable"}


def _suggestion(word: str) -> str:
    """`` (did you mean 'heaviest'?)`` for an unknown word one edit (two from 7 letters on) from
    exactly one word the grammar knows, else "".  Only a hint in the refusal: a misspelt text is
    still refused, never read as the nearest word (a real word one letter from a known one,
    "bottle" or "wise", must not become "bottom" or "wide")."""
    if len(word) < 4:
        return ""
    from rapidfuzz.distance import Levenshtein

    limit = 1 if len(word) < 7 else 2
    close = {w: d for w in _suggestable() if (d := Levenshtein.distance(word, w, score_cutoff=limit)) <= limit}
    best = min(close.values(), default=None)
    nearest = [w for w, d in close.items() if d == best]
    return f" (did you mean {nearest[0]!r}?)" if len(nearest) == 1 else ""


@functools.lru_cache(maxsize=1)
def _suggestable() -> frozenset[str]:
    """The words a refusal may suggest: the grammar's content words of four letters or more."""
    return frozenset(w for w in set(ADJECTIVES) | set(NOUNS) | BOTTOM | TOP | set(DEGREE) | CARRY | NEGATION
                     if len(w) >= 4)


def _clause(clause: str, readings: list[Reading], full: str) -> tuple[list[tuple[str, int]], int, str]:
    """(adjectives [(key, sign)], position +1 bottom / -1 top / 0 none, kind) of one clause; a
    placeholder clause returns kind "reading"."""
    words = re.findall(r"§\d+|[a-z][a-z'-]*", clause)
    if len(words) == 1 and words[0].startswith("§"):
        return [], 0, words[0]
    m = re.fullmatch(r"(?:(?:going|counting|reading|working|moving) )?(?:from |stack |order |read |listed )?(?:the )?"
                     r"(top to bottom|bottom to top)", clause)
    if m:
        return [], 1 if m.group(1) == "bottom to top" else -1, "orient"
    if any(w.startswith("§") for w in words):
        raise ReadError(f"cannot read preference {full!r}: a comparison shares its clause with other words")
    unknown = [w for w in words if w not in ADJECTIVES and w not in NOUNS and w not in BOTTOM
               and w not in TOP and w not in DEGREE and w not in NEUTRAL and w not in CARRY
               and w not in NEGATION and w not in ("onto", "others", "ascending", "descending",
                                                    "from", "to", "by", "reverse", "reversed")]
    if unknown:
        named = ", ".join(repr(w) + _suggestion(w) for w in dict.fromkeys(unknown))
        unmeasured = [w for w in unknown if w in _UNMEASURED]
        why = (f"; {unmeasured[0]!r} is not something the robot measures: it knows weight, "
               "stability (whether the contents move), size and footprint" if unmeasured else "")
        raise ReadError(f"cannot read preference {full!r}: unknown word{'s' if len(unknown) > 1 else ''} "
                        f"{named}{why} (try {EXAMPLES})")
    # adjectives with their degree ("least stable" flips the sign)
    adjs: list[tuple[str, int, int]] = []
    for i, w in enumerate(words):
        if w in ADJECTIVES:
            key, sign = ADJECTIVES[w]
            if i > 0 and words[i - 1] in DEGREE:
                sign *= DEGREE[words[i - 1]]
            adjs.append((key, sign, i))
    dangling = [w for i, w in enumerate(words) if w in DEGREE and not (i + 1 < len(words) and words[i + 1] in ADJECTIVES)]
    if dangling:
        raise ReadError(f"cannot read preference {full!r}: {dangling[0]!r} without an adjective after it")
    for i, w in enumerate(words):
        # "heavy boxes that are not stable": a negated adjective (the position's negation rules
        # below flip a whole clause, not one adjective)
        if w in NEGATION and w not in ("no", "nothing", "none", "away"):
            j = i + 1
            while j < len(words) and words[j] in ("be", "is", "are", "very", "so", "that", "at", "all", "too"):
                j += 1
            if j < len(words) and (words[j] in ADJECTIVES or words[j] in DEGREE) and i > 0:
                raise ReadError(f"cannot read preference {full!r}: a negated adjective ({w} {words[j]}) "
                                f"(try {EXAMPLES})")
    if adjs and set(words) & {"reverse", "reversed"}:
        raise ReadError(f"cannot read preference {full!r}: 'reverse' with {words[adjs[0][2]]!r} (try {EXAMPLES})")
    for _, _, i in adjs:
        if words[i] in _VERB_ADJECTIVES and i + 1 < len(words) and \
                (words[i + 1] in ADJECTIVES or words[i + 1] in DEGREE or words[i + 1] in ("up", "down")):
            raise ReadError(f"cannot read preference {full!r}: {words[i]!r} reads as a verb here (try {EXAMPLES})")
    for i, w in enumerate(words):
        if w == "from" and "to" not in words[i + 1:] and (i == 0 or words[i - 1] != "away"):
            j = i + 1
            while j < len(words) and words[j] in ("the", "a", "an", "very"):
                j += 1
            if j < len(words) and (words[j] in BOTTOM or words[j] in TOP):
                # "take the heavy boxes from the top": where they come from, not where they go
                raise ReadError(f"cannot read preference {full!r}: 'from the {words[j]}' without a 'to'")
        if w == "for" and not set(words) & {"reserve", "reserved", "reserving", "save", "saved", "saving"}:
            j = i + 1
            while j < len(words) and words[j] in ("the", "a", "an", "more", "most", "better", "extra"):
                j += 1
            if j < len(words) and (words[j] in ADJECTIVES or words[j] in NOUNS):
                raise ReadError(f"cannot read preference {full!r}: 'for {words[j]}' is a purpose, not a position")
    for _, _, i in adjs:
        nxt = words[i + 1] if i + 1 < len(words) else None
        attributive = nxt is not None and (nxt in BOX_NOUNS or nxt in ADJECTIVES or nxt in NOUNS)
        j = i - 1
        skipped_noun = False
        while j >= 0 and (words[j] in ("the", "a", "an", "more", "less", "very", "so", "too", "quite")
                          or (not skipped_noun and words[j] in _STACK_NOUNS | {"things", "everything"})):
            skipped_noun = skipped_noun or words[j] in _STACK_NOUNS | {"things", "everything"}
            j -= 1
        if (not attributive and j >= 0 and words[j] in _LINKING
                and not (j > 0 and words[j - 1] in ("that", "which", "who"))):
            raise ReadError(f"cannot read preference {full!r}: '{words[j]} ... {words[i]}' says how something "
                            f"is, not where a box goes (try {EXAMPLES})")
        k = i - 1
        while k >= 0 and words[k] in ("the", "a", "an", "to"):
            k -= 1
        if k >= 0 and words[k] in _NEAR:
            raise ReadError(f"cannot read preference {full!r}: {words[i]!r} after {words[k]!r} names the box "
                            f"the others go near (try {EXAMPLES})")
    for _, _, i in adjs:
        # "make the stack stable", "a solid foundation", "secure the boxes", "keep it steady": the
        # adjective describes the stack or is a verb, not a box to place
        nxt = words[i + 1] if i + 1 < len(words) else None
        prev = words[i - 1] if i > 0 else None
        prev2 = words[i - 2] if i > 1 else None
        if (nxt in _STACK_NOUNS or nxt in _DETERMINERS
                or (prev in _STACK_NOUNS - {"base", "bottom", "top", "foundation", "it", "them", "everything"}
                    and prev2 in _DETERMINERS | {"keep", "make", "build", "get", "leave"})
                or (prev in ("it", "them", "everything") and prev2 in _KEEP)):
            raise ReadError(f"cannot read preference {full!r}: {words[i]!r} describes "
                            f"{'the ' + (nxt if nxt in _STACK_NOUNS else prev) if (nxt in _STACK_NOUNS or prev in _STACK_NOUNS) else 'an action'}, "
                            f"not where a box goes (try {EXAMPLES})")
        # "nothing below the heaviest box": a box named after a preposition is where the others
        # go, not where it goes; only the two-adjective relation below reads it
        j = i - 1
        while j >= 0 and words[j] in ("the", "a", "an", "any", "each", "every"):
            j -= 1
        if j >= 0 and words[j] in _RELATION and not (len(adjs) == 2 and adjs[1][2] == i):
            raise ReadError(f"cannot read preference {full!r}: {words[i]!r} after {words[j]!r} names the box "
                            f"the others go {words[j]} (try {EXAMPLES})")
    nouns = [(NOUNS[w], i) for i, w in enumerate(words) if w in NOUNS]
    neg = [w for w in words if w in NEGATION]
    ws = set(words)

    # canonical: "weight", "by weight", "weight ascending", "sort by size"
    if not adjs and nouns:
        if len({k for k, _ in nouns}) > 1 or neg or ws & (BOTTOM | TOP | CARRY | {"onto", "others"}):
            raise ReadError(f"cannot read preference {full!r}: {clause!r}")
        named = ws & {"ascending", "descending", "reverse", "reversed"}
        if len(named) > 1:
            raise ReadError(f"cannot read preference {full!r}: {' and '.join(sorted(named))} in {clause!r}")
        desc = not named & {"ascending", "reverse", "reversed"}
        # a bare key name ("by weight") gives way to a stated direction; a named one does not
        return [(nouns[0][0], 1 if desc else -1)], 1, "named" if named else "noun"
    if not adjs:
        if not (ws - NEUTRAL - {"by"}):
            return [], 0, "empty"
        raise ReadError(f"cannot read preference {full!r}: no property in {clause!r}")
    if "ascending" in ws or "descending" in ws:
        raise ReadError(f"cannot read preference {full!r}: 'ascending' goes with a key name (weight ascending)")
    keys = {k for k, _, _ in adjs}
    other = [words[i] for k, i in nouns if k not in keys]
    if other:  # "biggest mass at the base": an adjective of one key on a noun of another
        adj = next(words[i] for _, _, i in adjs)
        raise ReadError(f"cannot read preference {full!r}: {adj!r} ({ADJECTIVES[adj][0]}) and "
                        f"{other[0]!r} ({NOUNS[other[0]]}) in one clause (try {EXAMPLES})")

    # ranges: "heaviest to lightest", "from light to heavy", "top to bottom: small to big"
    if "to" in ws and len(adjs) == 2 and len(keys) == 1 and adjs[0][1] != adjs[1][1]:
        i_to = words.index("to")
        if ws & (_NEAR | {"move", "use", "belong", "belongs", "cover", "covers", "against", "attach"}):
            raise ReadError(f"cannot read preference {full!r}: {clause!r} (try {EXAMPLES})")
        if not adjs[0][2] < i_to < adjs[1][2] or neg or ws & {"first", "last"}:
            # "heaviest last to lightest first": the ends say their own positions
            raise ReadError(f"cannot read preference {full!r}: {clause!r}")
        flip = -1 if re.search(r"\btop to bottom\b", clause) else 1
        if flip < 0:
            # "heaviest to lightest from top to bottom": the first end is at the top
            return [(adjs[0][0], adjs[0][1])], -1, "range"
        if re.search(r"\b(?:bottom to top|top to bottom)\b", clause) is None and ws & (BOTTOM | TOP) - {"first", "last"}:
            raise ReadError(f"cannot read preference {full!r}: a range and a position in {clause!r}")
        return [(adjs[0][0], adjs[0][1] * flip)], 1, "range"
    if re.search(r"\b(?:bottom to top|top to bottom)\b", clause):
        raise ReadError(f"cannot read preference {full!r}: {clause!r}")

    if len(keys) > 1:
        # "heavy stable boxes at the bottom": several keys share the position
        pass
    # relations: "heavy boxes under light ones", "no heavy box on a light one"
    rel = [w for w in words if w in _RELATION]
    if len(adjs) == 2 and rel and words[adjs[0][2] + 1:adjs[1][2]] and \
            any(w in _RELATION for w in words[adjs[0][2] + 1:adjs[1][2]]) and \
            not (len(keys) == 1 and adjs[0][1] != adjs[1][1]):
        # "heavy boxes under small ones": two keys in a relation (or one key the same way round)
        raise ReadError(f"cannot read preference {full!r}: a relation between {words[adjs[0][2]]!r} and "
                        f"{words[adjs[1][2]]!r} (try {EXAMPLES})")
    if len(adjs) == 2 and len(keys) == 1 and adjs[0][1] != adjs[1][1] and rel:
        between = words[adjs[0][2] + 1:adjs[1][2]]
        r = [w for w in between if w in _RELATION]
        others = [w for w in words if (w in BOTTOM or w in TOP) and w not in r]
        if len(r) != 1 or others:
            raise ReadError(f"cannot read preference {full!r}: {clause!r}")
        pos = -1 if r[0] in ("onto", "on", "above", "over") else 1  # position of the first adjective
        if neg:
            # one negation, before the relation: "no heavy box on a light one", "a wobbly box
            # should never go under a steady one"
            at = words.index(r[0], adjs[0][2])
            if not (len(neg) == 1 and neg[0] in ("no", "never", "don't", "dont", "avoid", "not", "mustn't",
                                                 "shouldn't", "can't", "cannot")
                    and words.index(neg[0]) < at):
                raise ReadError(f"cannot read preference {full!r}: the negation in {clause!r}")
            pos = -pos
        return [(adjs[0][0], adjs[0][1])], pos, "relation"

    # carry / support / hold up the others
    if ws & CARRY:
        verb = next(i for i, w in enumerate(words) if w in CARRY)
        # "<the X box> carries <the others>": the named box first, the others after the verb
        if (neg or "others" not in ws or len(adjs) != 1 or ws & (BOTTOM | TOP) - {"up"}
                or not adjs[0][2] < verb < words.index("others")):
            raise ReadError(f"cannot read preference {full!r}: {clause!r}")
        return [(adjs[0][0], adjs[0][1])], 1, "carry"
    if "others" in ws:
        raise ReadError(f"cannot read preference {full!r}: {clause!r}")

    # a position (or none: it takes the next clause's)
    bottom = [w for w in words if w in BOTTOM]
    top = [w for w in words if w in TOP]
    if bottom and top:
        raise ReadError(f"cannot read preference {full!r}: {clause!r} says both top and bottom")
    pos = 1 if bottom else -1 if top else 0
    ordinal = bool(bottom or top) and set(bottom + top) <= {"first", "last"}
    if set(bottom + top) & {"first", "last"} and set(bottom + top) - {"first", "last"}:
        # "lightest last from the top": first/last count from an end that the clause also names.
        # With no orientation anywhere in the text, "first ... at the bottom" and "finish with ...
        # on top" count up from the floor, as placing does, and name one end twice
        placing = re.sub(r"\b(?:start|starts|starting|begin|begins|beginning) with\b", " ", full.lower())
        if _ORIENT_CUE.search(placing) or re.search(r"\b(?:from|counting|counted|reading|read|down|downwards?)\b", clause) \
                or not ((set(bottom) >= {"first"} and not top) or (set(top) >= {"last"} and not bottom)):
            raise ReadError(f"cannot read preference {full!r}: first/last and a position in {clause!r}")
        bottom = [w for w in bottom if w != "first"]
        top = [w for w in top if w != "last"]
    if len(adjs) > 1 and len(keys) == 1 and len({s for _, s, _ in adjs}) > 1:
        raise ReadError(f"cannot read preference {full!r}: {clause!r} names both ends of {adjs[0][0]}")
    if neg:
        # "don't put heavy boxes on top", "avoid wobbly boxes at the bottom",
        # "keep the light boxes away from the bottom"
        at = words.index(neg[0]) if len(neg) == 1 else -1
        first_pos = min((i for i, w in enumerate(words) if w in BOTTOM or w in TOP), default=-1)
        ok = pos != 0 and len(neg) == 1 and (
            (words[0] in ("don't", "dont", "never", "avoid", "no", "nothing", "none") and neg[0] == words[0])
            or (words[0] == "keep" and neg == ["away"] and "from" in ws)
            # "heavy boxes should never go on top", "I don't want heavy boxes on top", "try not
            # to put ...": one negation after a subject or a modal, before the position
            or (0 < at < first_pos and (neg[0] in ("never", "shouldn't", "mustn't", "can't", "cannot",
                                                    "won't", "don't", "doesn't", "isn't", "aren't")
                                         or (neg[0] == "not" and words[at - 1] in _NEG_AFTER))))
        if not ok:
            raise ReadError(f"cannot read preference {full!r}: the negation in {clause!r}")
        pos = -pos
    return [(k, s) for k, s, _ in adjs], pos, "ordinal" if ordinal else "position"


def one_line(text: str) -> str:
    """``text`` with its line breaks read as a writer means them (an e-mail, a list): a bullet at the
    start of a line is dropped, a break after punctuation is a space, any other break ends a
    sentence ("; ").  Text on one line is returned as it is."""
    if "\n" not in text and "\r" not in text:
        return text
    lines = [re.sub(r"^\s*(?:[-*\u2022]+\s+)", "", ln).strip() for ln in re.split(r"\r\n|\r|\n", text)]
    out = ""
    for ln in (x for x in lines if x):
        if not out:
            out = ln
        elif re.search(r"[.,;:!?]$", out):
            out += " " + ln
        else:
            out += "; " + ln
    return out


#: a rule taken back and another said after it ("..., actually no, ...", "scratch that:",
#: "on second thought", "sorry, I misspoke:")
_RETRACTED = re.compile(r"(?:^|(?<=[.;:!?,\u2013\u2014-])|\s)\s*(?:actually,?\s+no|no,?\s+wait|wait,?\s+no|scratch that|"
                        r"forget (?:that|what i said)|on second thought|sorry,?\s+i misspoke|correction|"
                        r"i take (?:it|that) back|let me rephrase|i mean(?:t)?)\b[\s,.:;!\u2013\u2014-]*", re.I)
_STEP_NUMBER = re.compile(r"(?:^|(?<=[.;:!?] ))\s*(?:step\s+)?\(?(\d{1,2})[.):]\s+", re.I)


def _unnumbered(text: str) -> str:
    """``text`` without the numbers of its steps ("1. lightest at the bottom. 2. if two weigh the
    same, ..."): only a run 1, 2, 3 ... from the start of the text counts, every other number is
    left for the reader to refuse."""
    marks = list(_STEP_NUMBER.finditer(text))
    if not marks or marks[0].start() != 0 or [int(m.group(1)) for m in marks] != list(range(1, len(marks) + 1)):
        return text
    return _STEP_NUMBER.sub("", text).strip()


def check_text(text) -> str:
    """``text`` if it can be a preference at all: not empty, at most 500 characters, printable
    plain English characters (no control bytes, no other scripts; line breaks are allowed).
    ReadError otherwise."""
    if not isinstance(text, str) or not text.strip():
        raise ReadError("empty preference")
    if len(text) > 500:
        raise ReadError(f"preference is {len(text)} characters long (at most 500)")
    if re.search(r"[^\x20-\x7e\u2019\u2018\u2013\u2014\u2192\u27f6\u21d2\t\n\r]", text):  # arrows are read
        raise ReadError(f"cannot read preference {text[:40]!r}: it has characters other than plain "
                        f"English text (try {EXAMPLES})")
    return text


def _has_key_words(part: str) -> bool:
    """Whether ``part`` has a word that could carry a preference: a key word, a position, a
    negation, a degree or a comparison word."""
    words = re.findall(r"[a-z][a-z'-]*", part)
    return any(w in ADJECTIVES or w in NOUNS or w in BOTTOM or w in TOP or w in NEGATION or w in DEGREE
               or w in CARRY or w in ("first", "last", "than", "more", "less", "ascending", "descending",
                                      "unless", "except", "only", "if", "when", "but")
               for w in words)


#: words that may carry an order or an orientation in a reason clause ("since we unload from the
#: top", "as the list is upside-down"): such a clause is never dropped
_ORDERISH = re.compile(r"unload|unpack|\bload|order|revers|upside|down|\bup\b|top|bottom|first|last|\blist|number|"
                       r"sequence|crane|come off|comes off|arriv|rank|flip|backward|"
                       r"invert|\bturn|\bfor\b|only|fragile|some|certain")


def _droppable(clause: str) -> bool:
    """Whether a greeting, reason or purpose clause can be dropped without changing the reading."""
    return not _has_key_words(clause) and not _ORDERISH.search(clause)


#: a purpose that only says the stack should not fall: "so it doesn't tip over", "so that the pile
#: won't topple", "so nothing falls": dropped wherever it stands (its negation is about the stack)
_FALL = r"(?:topple|topples|tip|tips|fall|falls|collapse|collapses|wobble|wobbles|lean|leans|crash|crashes|tumble|tumbles|shift|shifts)(?: over| down)?"
_STACK_PURPOSE = re.compile(
    r"(?:^|(?<=[,;.])|\s)\s*,?\s*(?:so(?: that)?|to make sure|to ensure|to be sure)\s+"
    r"(?:nothing\s+" + _FALL + r"|(?:it|the (?:stack|pile|tower|load|whole thing)|everything|things)\s+"
    r"(?:(?:doesn't|does not|won't|will not|can't|cannot|wouldn't|would not|never|don't|do not)\s+"
    rf"{_FALL}(?:\s+or\s+{_FALL})?|(?:stays|remains|is|keeps|stands)\s+(?:upright|balanced|standing)))"
    r"\s*(?=[,;.]|$)")


def _courtesy(t: str) -> str:
    """``t`` without greetings, thanks, fillers and reason clauses that carry no preference word:
    "hi robot, ...", "..., thanks!", "um, ...", "the gripper is weak, so ...", "... because the
    truck is waiting".  A dropped part must have no key word, position, negation or condition
    (:func:`_has_key_words`), so what it removes cannot change the reading."""
    t = _STACK_PURPOSE.sub("", t).strip(" ,;")
    t = re.sub(r"^\s*(?:hi|hello|hey|ok|okay|um+|uh+|well|so|alright|right)(?: (?:robot|there|then))?\s*[,!.:;]+\s*", "", t)
    t = re.sub(r"^\s*(?:um+|uh+|okay so|ok so|so|well|i guess|i think|i suppose|basically|just)\s+", "", t)
    t = re.sub(r"\s*[,.;!]?\s*(?:thanks|thank you|thx|cheers|ta)(?: (?:a lot|very much|so much|robot))?[.!]*\s*$", "", t)
    t = re.sub(r"\s*[,;]?\s*(?:please|pls|plz)[.!]*\s*$", "", t)
    t = re.sub(r"^\s*(?:pls|plz)\b[,!]?\s*", "", t)
    t = t.strip().rstrip(".!")
    # a leading purpose or reason clause with no preference word: "to keep the tower from
    # toppling, ...", "since the truck is waiting, ..."
    m = re.match(r"^(?:in order |so as )?to\s+(?:avoid\s+)?([^,;]+),\s*(.+)$", t)
    if m and _droppable(m.group(1)) and re.match(r"(?:keep|stop|prevent|make|help|avoid|protect|"
                                                          r"save|spare|get|have|reduce|minimi[sz]e)\b|\w+ing\b",
                                                          t.split(None, 2)[1] if len(t.split()) > 1 else ""):
        t = m.group(2)
    m = re.match(r"^(?:since|because|as|given that|seeing that)\s+([^,;]+),\s*(.+)$", t)
    if m and _droppable(m.group(1)) and re.search(
            r"\b(?:is|are|was|were|has|have|had|will|can|could|might|must|can't|cannot|won't|isn't|aren't)\b", m.group(1)):
        t = m.group(2)
    m = re.match(r"^(.+?)\s*[,.;]?\s*\b(?:so|therefore|thus|hence|that's why|that is why)\b\s*,?\s*(.+)$", t)
    if m and _droppable(m.group(1)):
        t = m.group(2)
    m = re.match(r"^(.+?)\s*[,;]?\s*\b(?:because|since|as|given that|seeing that)\b\s+(.+)$", t)
    if m and _droppable(m.group(2)) and re.search(r"\b(?:is|are|was|were|has|have|will|can|could|might|must)\b", m.group(2)):
        t = m.group(1)
    # a trailing purpose with no preference word: "..., so the operator can reach them", "... so
    # they're easy to spot" (a purpose about the stack falling is dropped above)
    m = re.match(r"^(.+?)\s*,?\s*\bso(?: that)?\s+([^;.]+?)\s*(;.*|\..*)?$", t)
    if m and _has_key_words(m.group(1)) and _droppable(m.group(2)) and re.search(
            r"\b(?:is|are|was|were|can|could|will|won't|doesn't|don't|isn't|aren't|stays?|gets?)\b|'re\b|'s\b", m.group(2)):
        t = m.group(1) + (m.group(3) or "")
    return t


# --- tie-break clauses and dismissed keys, read by composition --------------------------------------
#
# "heaviest at the bottom; if two weigh the same, the sturdier one lower" is two preferences and a
# marker that says the second only breaks ties of the first.  Each part is read on its own by the
# grammar below (so a part is read right or refused, as any text), and the marker adds nothing but
# the order: a key it names ("weigh the same") must be the key it breaks ties of.

#: words in a tie-break marker or a dismissal that name a key
_MARKER_KEYS = {"weigh": "weight", "weighs": "weight", "weight": "weight", "weights": "weight",
                "heavy": "weight", "mass": "weight", "masses": "weight", "light": "weight",
                "stable": "stability", "stability": "stability", "sturdy": "stability",
                "sturdiness": "stability", "steady": "stability", "steadiness": "stability",
                "firm": "stability", "solid": "stability", "rigid": "stability",
                "size": "size", "sizes": "size", "same-size": "size", "volume": "size",
                "volumes": "size", "big": "size", "bulky": "size", "large": "size", "sized": "size",
                "footprint": "footprint", "footprints": "footprint", "base": "footprint",
                "bases": "footprint", "wide": "footprint", "area": "footprint", "areas": "footprint"}
#: a closed grammar of tie-break markers; each may name the key it breaks ties of (checked)
_TN = r"(?P<{}>weight|weights|mass|heft|size|sizes|volume|volumes|footprint|footprints|base area|base areas|bases|stability|steadiness|sturdiness)"
_TW = r"(?P<{}>[a-z-]+)"
_TIE_FORMS = [
    # "if two weigh the same", "when both are equally stable", "where the two have the same volume"
    r"(?:if|when|where|whenever) (?:the )?(?:two|both|some|any|several)(?: boxes| of them| ones)? (?:weigh the same|are (?:equally|just as) "
    + _TW.format("a1") + r"|are the same " + _TN.format("n1") + r"|have the same " + _TN.format("n2")
    + r"|are of (?:equal|the same) " + _TN.format("n3") + r"|are (?:tied|equal))",
    # "for boxes that weigh the same", "among the ones that are equally stable"
    r"(?:for|among|between) (?:the )?(?:two |any )?(?:boxes|ones) (?:that|which) (?:weigh the same|are (?:equally|just as) "
    + _TW.format("a3") + r"|are the same " + _TN.format("n7") + r"|have the same " + _TN.format("n8")
    + r"|are of (?:equal|the same) " + _TN.format("n9") + r")",
    # "if weights are equal", "when sizes match", "where weights tie", "if two bases are the same"
    r"(?:if|when|where) (?:the )?(?:two )?" + _TN.format("n4") + r" (?:are (?:equal|the same|tied)|is (?:equal|the same|tied)|match|tie)",
    # "if they're equally stable", "when both are equally heavy"
    r"(?:if|when) (?:they(?:'re| are)|both are|the two are) (?:equally|just as) " + _TW.format("a4"),
    r"(?:if|when) (?:still |they are |they're )?(?:tied|equal)|(?:if|when) (?:it's|its|it is|there's|there is|that's|that is) (?:still )?a tie"
    r"|(?:if|when) (?:they(?:'re| are) |it's |it is |that's |that is )still (?:tied|equal|a tie|the same)"
    r"|in (?:the )?case of (?:a )?tie|(?:for|on|with) a tie in " + _TN.format("n10"),
    # "for same-sized boxes"
    r"(?:for|among|between) (?:the )?(?P<s1>same[- ]sized?) (?:boxes|ones)",
    # "for boxes of equal volume", "among boxes with the same weight", "for equal weights", "with the same sturdiness"
    r"(?:among|between|for|with) (?:(?:the )?(?:boxes|ones|two boxes) (?:of|with) )?(?:equal|the same|identical) " + _TN.format("n5")
    + r"(?: boxes| ones)?",
    # "among equally stable boxes", "for equally heavy ones"
    r"(?:among|between|for) (?:the )?(?:two )?(?:boxes |ones )?(?:that are )?equally " + _TW.format("a2") + r"(?: boxes| ones)?",
    # "for a tie", "on ties", "for a further tie"
    r"(?:for|on|in|at) (?:a |any )?(?:further |second |remaining )?ties?",
    # "equal weights:", "same size?"
    r"(?:equal|same|identical|matching) " + _TN.format("n6") + r"(?=\s*[:?])",
    # "if they're the same size", "if they have the same footprint", "when they match in volume"
    r"(?:if|when|where) they(?:'re| are) (?:the same|equal in|of (?:equal|the same)) " + _TN.format("p1")
    + r"|(?:if|when|where) they (?:weigh the same|have (?:the same|equal|identical) " + _TN.format("p2")
    + r"|match (?:in|on) " + _TN.format("p3") + r"|tie (?:in|on) " + _TN.format("p4") + r")",
    # "if size also ties", "if size is equal too", "when stability ties", "if the volumes match as well"
    r"(?:if|when|where) (?:the )?" + _TN.format("p5") + r" (?:also |too |as well |still )?(?:ties|tie|matches|match|"
    r"(?:is|are) (?:also |still )?(?:equal|the same|tied|a tie))(?: too| as well)?",
    # "if that ties too", "when that matches too", "if that's tied as well", "if it's a tie too"
    r"(?:if|when) (?:even )?(?:that|it|this|those)(?:'s| is| are)? (?:also |still )?(?:ties|tie|tied|a tie|matches|match|equal|"
    r"the same)(?: too| as well| again)?",
    # "if they also match in footprint", "if the two also tie on volume"
    r"(?:if|when) (?:they|the two|both) (?:also |still )(?:match|tie|are equal|are the same) (?:in|on) "
    + _TN.format("p6"),
    # "if two boxes weigh about the same", "when two are roughly the same size", "if two have a
    # similar base area", "if two tie on that", "if the two are tied on weight"
    r"(?:if|when|where) (?:the )?(?:two|both|some|any)(?: boxes| of them| ones| things| items)? (?:weigh (?:about|roughly|"
    r"nearly|approximately|more or less) the same|are (?:about|roughly|nearly|approximately|more or less) the same "
    + _TN.format("q1") + r"|have (?:about|roughly|nearly|approximately|more or less) the same " + _TN.format("q2")
    + r"|have (?:a )?similar " + _TN.format("q3") + r"|tie (?:on|in) " + _TN.format("q4")
    + r"|tie (?:on|in) that|are tied (?:on|in) " + _TN.format("q5") + r")",
    # "among boxes of similar weight", "for items with roughly the same footprint", "two boxes of
    # equal weight?"
    r"(?:(?:for|among|between|with) )?(?:the )?(?:two |any )?(?:boxes|ones|things|items|crates|packages|cartons|parcels) "
    r"(?:of|with) (?:a )?(?:similar|(?:about|roughly|nearly|approximately|more or less) the same|equal|the same|identical|"
    r"matching) " + _TN.format("q6"),
    # "when the weight is a tie", "if the size is tied"
    r"(?:if|when) (?:the )?" + _TN.format("q7") + r" is (?:a tie|tied)",
    # "if weight and size both tie", "for equal weight and size", "same size and weight?"
    r"(?:if|when|where) (?:the )?" + _TN.format("m1") + r" and (?:the )?" + _TN.format("m2")
    + r" (?:both |also |still )?(?:tie|are (?:both |also |still )?(?:equal|the same|tied)|match)(?: too| as well)?",
    r"(?:(?:for|among|between|with) )?(?:(?:the )?(?:boxes|ones|two boxes) (?:of|with) )?(?:equal|the same|identical|same) "
    + _TN.format("m3") + r" and " + _TN.format("m4") + r"(?: boxes| ones)?",
    # "tie?", "ties:", "still tied:"
    r"(?:a )?ties?(?=\s*[:?])|(?:still |if still )tied(?=\s*[:?,])|(?:if )?still a tie(?=\s*[:?,])|"
    r"(?:for |on |with )?ties? (?:in|on) both(?=\s*[:?,])|(?:for|if|on) (?:a )?(?:further|second|remaining) tie",
]
#: markers followed directly by the tie-break key ("ties broken by size")
_TIE_BY = r"ties? (?:(?:in|on|of) (?:the )?" + _TN.format("t1") + r" )?(?:are |is |get |gets |got )?(?:broken|decided|settled|resolved) (?:by|with|using)" \
          r"|break(?:ing)? (?:any |the |remaining |further )?ties (?:first )?(?:by|with|using|on)" \
          r"|ties (?:by|on|go by)" \
          r"|as (?:a|the) tie-?break(?:er)?,?|the tie-?break(?:er)? is" \
          r"|(?:(?:a|the|then|final|last|second|third|next|further) )?tie-?break(?:er)? (?:on|by|with|using|so)" \
          r"|(?:then |and )?(?:use )?(?:the )?" + _TN.format("b2") + r" (?:only )?(?:to )?breaks? (?:the |any )?ties,?(?: with)?" \
          r"|(?:then )?use (?:the )?" + _TN.format("b1") + r" as (?:a|the) (?:final |second |last )?tie-?break(?:er)?,?"
#: any one of the tie-break forms (the marker below, and a condition after its rule)
_TIE_FORM = "|".join(f"(?:{f})" for f in _TIE_FORMS)
_TIE_MARKER = re.compile(
    r"(?:^|(?<=[,;:.?]))\s*(?:and\s+)?(?:then\s+)?(?:(?:" + _TIE_FORM
    + r")\s*(?:,|:|;|\?(?:\s*then\b)?|\s+then\b|\s+(?=(?:put|place|stack|set|keep|the)\s))|(?:" + _TIE_BY + r")\b)\s*")
#: words that make a tie-break's scope or order unclear: refuse when composing
_TIE_DOUBT = re.compile(r"\b(?:generally|usually|always|mostly|normally|in general|overall|otherwise|except|unless|"
                        r"too|also|as well|either|neither|nor)\b")
_ORDER_WORDS = re.compile(r"\b(?:first|last|start|starts|starting|begin|begins|beginning|end|ends|ending|finish|to|from|"
                          r"ascending|descending|asc|desc|increasing|decreasing|increase|increases|decrease|decreases)\b")

#: "ignore the weight,", "forget about size;", "not by size, but", "don't sort by weight at all."
_KEY_PHRASE = (r"(?:the\s+|their\s+|its\s+)?(?:weight|weights|mass|size|sizes|volume|footprint|footprints|"
               r"base\s+area|stability|how\s+(?:big|heavy|large|stable|wide|much\s+they\s+weigh)"
               r"(?:\s+(?:they\s+are|it\s+is|each\s+one\s+is))?)")
_DISMISS = re.compile(
    rf"^\s*(?:(?:please\s+)?(?:ignore|forget(?:\s+about)?|disregard|never\s+mind|don't\s+worry\s+about)\s+"
    rf"(?P<k1>{_KEY_PHRASE})(?:\s+(?:for\s+now|this\s+time|completely|entirely))?\s*[,;:.]"
    rf"|not\s+by\s+(?P<k2>{_KEY_PHRASE})\s*[,;:.]?\s*(?:but\s+)?(?=by\b)"
    rf"|(?:don't|do\s+not)\s+(?:sort|order|stack|go|rank)\s+(?:them\s+)?by\s+(?P<k3>{_KEY_PHRASE})"
    rf"(?:\s+at\s+all)?\s*[,;:.])\s*")


#: an orientation that first/last and ranges in another part might count from
_ORIENT_CUE = re.compile(r"\btop[\s-]+(?:to|down)\b|(?<!\baway )\bfrom\s+(?:the\s+)?(?:top|bottom|floor|ground|base)\b"
                         r"|\bbottom[\s-]+(?:to|up)\b|\b(?:floor|ground)[\s-]+up\b|\bupwards?\b|\bdownwards?\b"
                         r"|\b(?:go|goes|going|went|read|reading|listed|counted|counting|starting|start|begin|beginning)\s+"
                         r"(?:up|down|at|from|with)\b|\btowards?\b|\bas you go\b")
def _phrase_key(phrase: str) -> str | None:
    keys = {_MARKER_KEYS[w] for w in re.findall(r"[a-z][a-z-]*", phrase) if w in _MARKER_KEYS}
    return keys.pop() if len(keys) == 1 else None


_TIE_NOUN_KEY = {"weight": "weight", "weights": "weight", "mass": "weight", "heft": "weight", "size": "size",
                 "sizes": "size", "volume": "size", "volumes": "size", "footprint": "footprint",
                 "footprints": "footprint", "base area": "footprint", "base areas": "footprint", "bases": "footprint",
                 "stability": "stability", "steadiness": "stability", "sturdiness": "stability"}


_WEIGH_SAME = re.compile(r"\bweigh (?:(?:about|roughly|nearly|approximately|more or less) )?the same\b")


def _marker_key(m) -> tuple[tuple[str, ...] | None, str | None]:
    """(the keys a tie-break marker says are tied, the key it says breaks the tie): ("weigh the
    same" -> (weight,), "equally stable" -> (stability,), "for equal weight and size" -> (weight,
    size), "use stability as the tie-breaker" -> breaking key stability); None where it names
    none.  _Refuse for a word in a key slot that is no key."""
    tied: list[str] = ["weight"] if _WEIGH_SAME.search(m.group(0)) else []
    breaking = None
    for g, v in m.groupdict().items():
        if not v:
            continue
        if g.startswith("s"):
            tied.append("size")  # "same-sized"
        elif g.startswith("a") and v in ("sized", "size"):
            tied.append("size")  # "among equally sized boxes"
        elif g.startswith("a"):
            if v not in ADJECTIVES:
                raise _Refuse(f"{m.group(0).strip(' ,;:?')!r}: {v!r} is not a property")
            tied.append(ADJECTIVES[v][0])
        elif g.startswith("b"):
            breaking = _TIE_NOUN_KEY[v]
        else:
            tied.append(_TIE_NOUN_KEY[v])
    if len(set(tied)) != len(tied):
        raise _Refuse(f"{m.group(0).strip(' ,;:?')!r} names one key twice")
    return (tuple(tied) or None), breaking


_TIE_CONDITION = re.compile(r"(?:" + _TIE_FORM + r")")
_TRAILING_TIE = re.compile(r"(?P<pre>(?:^|[,;.])\s*(?:and\s+)?(?:then\s+)?)(?P<rule>(?!(?:if|when|where|and|then|but|or|so)\b)[^,;.?:]+?)\s+"
                           r"(?P<cond>(?:if|when|where|whenever)\s[^,;.?:]+?)\s*(?=[,;.]|$)")


#: a tie-break condition said in words outside the closed forms above ("any boxes the same size,",
#: "two with the same base area:", "when the kilos are identical,", "where two are equally stable,",
#: "matching weights:", "tie on volume,") is rewritten into one of them.  Every word of it must be
#: one of these, so that no position, direction, negation or comparison can hide in it.
_TIE_LEADS = {"if", "when", "where", "whenever", "for", "among", "amongst", "between", "with", "in", "any", "only",
              "but", "should", "on", "two", "same", "equal", "equally", "matching", "identical", "tie", "ties",
              "tied", "still", "boxes", "and", "a", "both", "at"}
#: the words that make a condition a tie
_TIE_WORDS = {"same", "equal", "equally", "identical", "similar", "matching", "match", "matches", "matched", "tie",
              "ties", "tied", "tying", "alike"}
#: words a condition may have after its lead ("but", "only", "should", "level", "contents" are
#: not among them: "the same but for weight", "if only the sizes tie", "two should be the same",
#: "on the same level", "the same contents" say something else)
_TIE_FILLER = {"the", "two", "both", "of", "them", "they", "they're", "theyre", "are", "is", "be", "have", "has",
               "got", "you've", "you", "get", "there", "there's", "theres", "it", "it's", "that", "that's",
               "this", "those", "these", "ones", "one", "boxes", "items", "things", "cartons", "crates",
               "parcels", "packages", "any", "some", "a", "an", "couple", "pair", "exactly", "exact", "just",
               "precisely", "also", "too", "still", "as", "well", "again", "even", "each", "other", "another",
               "happen", "happens", "to", "turn", "turns", "out", "in", "on", "case", "event", "with", "whose",
               "which", "and", "their", "its", "for", "among", "amongst", "between", "if", "when", "where",
               "whenever"} | _TIE_WORDS
_TIE_KEY_NOUNS = {"weight": "weight", "weights": "weight", "weigh": "weight", "weighs": "weight", "mass": "weight",
                  "kg": "weight", "kilos": "weight", "kilograms": "weight", "heft": "weight", "pounds": "weight",
                  "lbs": "weight", "size": "size", "sizes": "size", "volume": "size", "volumes": "size",
                  "bulk": "size", "footprint": "footprint", "footprints": "footprint", "base": "footprint",
                  "bases": "footprint", "stability": "stability", "steadiness": "stability",
                  "sturdiness": "stability"}
_TIE_AREA = re.compile(r"\b(?:base|floor|table|bottom) (?:area|areas|space)\b")
#: "two bases are the same size", "bases of equal size": the size of a base is the footprint
_TIE_BASE_SIZE = re.compile(r"\b(?:bases?|footprints?) (?:are |is )?(?:(?:of )?(?:the same|equal|identical|similar) |"
                            r"(?:equal|identical|the same) in )(?:size|sizes)\b")
#: the noun a rewrite names each key by ("if the volume ties", "by stability")
_KEY_NOUN = {"weight": "weight", "size": "volume", "footprint": "footprint", "stability": "stability"}
_TIE_RULE_START = {"put", "place", "stack", "set", "keep", "go", "let", "make", "choose", "pick", "stick", "use"}
#: where "on" and "in" may stand: "tie on weight", "equal in size", "in case of"; anywhere else
#: ("the weight on them") they are not a tie's
_TIE_ON_IN = re.compile(r"\b(?:tie|ties|tied|tying|match|matches|matched|matching|equal|identical|same|alike|similar)"
                        r"(?: (?:exactly|just|precisely))? (?:on|in)\b|\bin (?:the )?(?:case|event)\b")
#: where "as" may stand: "as heavy as each other", "just as stable", "as well" at the end
_TIE_AS = re.compile(r"\bas [a-z-]+ as (?:each other|one another)\b|\b(?:just|exactly) as [a-z-]+$|\bas well$")


def _tie_clause_keys(words: list[str]) -> tuple[str, ...] | bool:
    """The keys a free-worded tie-break condition says are tied, or False when ``words`` is not
    one: a word outside the closed vocabulary, no tie word, no key named (the closed forms read
    "if two are equal"), "as", "on" or "in" outside a tie's phrase, or keys it does not join with
    "and"."""
    if not words or words[0] not in _TIE_LEADS:
        return False
    if words[0] == "should" and (len(words) < 2 or words[1] not in ("two", "both", "they", "the", "any", "some")):
        return False
    if words[0] == "boxes" and (len(words) < 2 or words[1] not in ("with", "of")):
        return False
    text = " ".join(words)
    if re.sub(r"\b(?:case|event)\b", "", _TIE_ON_IN.sub(" ", text)).split().count("on") or \
            " in " in f" {_TIE_ON_IN.sub(' ', text)} ":
        return False
    if " as " in f" {_TIE_AS.sub(' ', text)} ":
        return False
    adjectives = []
    for i, w in enumerate(words):
        if i == 0 or w in _TIE_FILLER or w in _TIE_KEY_NOUNS or (w in ("area", "areas", "space", "floor") and _TIE_AREA.search(text)):
            continue
        # an adjective only as the measure of a tie: "equally stable", "just as heavy as each other"
        if words[i - 1] in ("equally", "as") and w in ADJECTIVES and not w.endswith(("er", "est")):
            adjectives.append(ADJECTIVES[w][0])
            continue
        return False
    if not (set(words) & _TIE_WORDS or _TIE_AS.search(text)):
        return False
    keys: list[str] = []
    base_size = bool(_TIE_BASE_SIZE.search(text))
    for w in words:
        k = _TIE_KEY_NOUNS.get(w)
        if k == "size" and w in ("size", "sizes") and base_size:
            continue
        if k and k not in keys:
            keys.append(k)
    if _TIE_AREA.search(text) and "footprint" not in keys:
        keys.append("footprint")
    for k in adjectives:
        if k not in keys:
            keys.append(k)
    if not keys or len(keys) > 2 or (len(keys) == 2 and "and" not in words):
        return False
    return tuple(keys)


#: a clause that starts with a marker naming the breaking key ("ties by weight"): not a condition
_TIE_BY_START = re.compile(r"\s*(?:(?:and|but|then)\s+)?(?:" + _TIE_BY + r")\b")
_TIE_STOP = {"the", "a", "an", "of", "with", "in", "on", "to", "and", "or", "if", "when", "where", "for", "among",
             "between", "any", "but", "only", "should", "whose", "which", "who", "their", "its", "as", "than"}


def _tie_marker_text(keys: tuple[str, ...]) -> str:
    if not keys:
        return "if that ties"
    if len(keys) == 1:
        return f"if the {_KEY_NOUN[keys[0]]} ties"
    return f"if the {_KEY_NOUN[keys[0]]} and the {_KEY_NOUN[keys[1]]} tie"


def _generic_ties(t: str) -> str:
    """Tie-break conditions in free words (see :data:`_TIE_LEADS`) at the start of a clause,
    rewritten into a closed form the markers read ("any boxes the same size," -> "if the volume
    ties,"); any other text is left as it is.  A condition ends at a comma, colon, semicolon or
    question mark, before "then", or (with no comma) before a word that starts a rule."""
    out, pos = [], 0
    for seg in re.finditer(r"[^,;:.?]+", t):
        start, stop = seg.span()
        words = [(w.group(0), start + w.start(), start + w.end()) for w in re.finditer(r"[a-z][a-z']*", seg.group(0))]
        marker = _TIE_MARKER.match(t, start)
        if not words or (words[0][0] not in _TIE_LEADS) or re.search(r"[^a-z' ]", seg.group(0)) or \
                (marker and marker.group(0).strip(" ,;:.")) or _TIE_BY_START.match(t, start):
            continue
        after = t[stop:stop + 1]
        for n in range(len(words), 0, -1):
            ws = [w for w, _, _ in words[:n]]
            if n < len(words):
                nxt = words[n][0]
                if nxt == "then":
                    end = words[n][2]
                    tail = ", then"
                elif nxt in _TIE_RULE_START or nxt == "the":
                    # no comma: the condition must end on its tie or its key ("if two weigh the
                    # same the heavier ..."), never on a word that goes on ("... the same as the ...")
                    if ws[-1] in _TIE_STOP or not (ws[-1] in _TIE_WORDS or ws[-1] in _TIE_KEY_NOUNS
                                                   or ws[-1] in ("other", "another", "too", "again")):
                        continue
                    end, tail = words[n][1], ", "
                else:
                    continue
            else:
                if after not in (",", ":", ";", "?"):
                    continue
                end, tail = stop + 1, ","
            lead = ws[0] in ("and", "but", "then")
            keys = _tie_clause_keys(ws[1:] if lead and len(ws) > 1 else ws)
            if keys is False:
                continue
            pre = "and " if lead else ""
            first = words[0][1]
            out.append(t[pos:first] + pre + _tie_marker_text(keys) + tail + ("" if tail.endswith(" ") else " "))
            pos = end
            break
    out.append(t[pos:])
    return re.sub(r"\s+", " ", "".join(out)).strip()


def _trailing_tie(t: str) -> str:
    """A tie-break whose condition comes after its rule ("..., then the steadier one lower if
    sizes tie") with the condition put first, as the markers expect; only a condition that is
    one whole tie-break form moves (any other "if" or "when" stays, and is read or refused)."""
    def move(m: re.Match) -> str:
        if m.start() == 0 or not _has_key_words(m.group("rule")):
            return m.group(0)
        cond = m.group("cond")
        if not _TIE_CONDITION.fullmatch(cond):
            keys = _tie_clause_keys(cond.split())
            if keys is False:
                return m.group(0)
            cond = _tie_marker_text(keys)
        return f"{m.group('pre')}{cond}, {m.group('rule')}"
    return _TRAILING_TIE.sub(move, t)


def _composed(text: str) -> list[Reading] | None:
    """The reading of ``text`` when it dismisses a key or has tie-break clauses, read part by part;
    None when it has neither (the grammar reads it whole).  Refused, whatever the parts say: a
    marker before the main rule, an orientation ("top to bottom") anywhere with an order word
    (first, last, ascending, ...) in the text, a negation that the tie-break may share, and words
    that blur the scope (generally, too, unless, ...)."""
    t = text.lower().replace("\u2019", "'").replace("\u2018", "'")
    t = re.sub(r"^\s*(?:pls|plz|please)\b[,!]?\s*", "", t)
    t = re.sub(r"\s+", " ", t).strip().rstrip(".!")
    # "could you ..., and if two tie, ...?": a request, not a question about the last part
    t = _REQUEST_QUESTION.sub(r"\1", t)
    # a purpose that the stack stays up goes before the parts are found: its own negation ("so
    # nothing falls") must not pass for a part's negation
    t = _STACK_PURPOSE.sub("", t).strip(" ,;")
    dismissed = None
    m = _DISMISS.match(t)
    if m:
        phrase = m.group("k1") or m.group("k2") or m.group("k3")
        dismissed = _phrase_key(phrase)
        if dismissed is None:
            raise ReadError(f"cannot read preference {text!r}: which property does {phrase.strip()!r} "
                            f"set aside? (try {EXAMPLES})")
        t = t[m.end():]
    t = _trailing_tie(_generic_ties(t))
    marks = [mk for mk in _TIE_MARKER.finditer(t) if mk.group(0).strip(" ,;:.")]
    if not marks and dismissed is None:
        return None

    def refuse(why: str):
        raise ReadError(f"cannot read preference {text!r}: {why} (try {EXAMPLES})")

    if marks:
        if marks[0].start() == 0:
            refuse("a tie-break before the rule it breaks ties of")
        for mk in marks:
            ends = mk.group(0).rstrip()[-1:]
            body = mk.group(0).strip(" ,;:?")
            label = re.fullmatch(r"(?:and )?(?:then )?(?:a )?(?:ties?|still tied|(?:equal|same|identical|matching) [a-z ]+)", body)
            if ends in (";", ":") and t[:mk.start()].rstrip()[-1:] == "," and not label:
                # "the sturdier one lower, if it's a tie; heaviest at the bottom": the marker ends
                # the clause before it, which is then the tie-break, not the main rule
                refuse(f"does {mk.group(0).strip(' ,;:')!r} belong to the rule before it or after it?")
        if re.match(r"\s*(?:(?:put|place|stack|set) )?the [a-z-]+er one\b", t[:marks[0].start()]):
            # "the wider one lower, for a tie, ...": "the X-er one" compares the two tied boxes, so
            # the rule before the marker reads as the tie-break itself
            refuse("the rule before the tie-break compares two boxes ('the ...er one'): which rule is the main one?")
        # words that blur the scope, outside the markers ("if size also ties" says which tie)
        unmarked = _TIE_MARKER.sub(" | ", t)
        if _TIE_DOUBT.search(unmarked):
            refuse(f"{_TIE_DOUBT.search(unmarked).group(0)!r} leaves the scope of the tie-break unclear")
        # an orientation ("from the top down") in one part and an order word (first, last, to ...)
        # in another: does the orientation hold for both?  Within one part the grammar decides.
        if _orientation_crosses(unmarked.split(" | ")):
            refuse("an orientation and a tie-break: does the orientation hold for both? (use positions: "
                   "lower, higher, at the bottom)")
    parts, keys = [], []
    start = 0
    for mk in marks:
        parts.append(t[start:mk.start()])
        try:
            keys.append(_marker_key(mk))
        except _Refuse as exc:
            refuse(str(exc))
        start = mk.end()
    parts.append(t[start:])
    out: list[Reading] = []
    for i, part in enumerate(parts):
        part = part.strip(" ,;:.")
        if not part:
            refuse("a tie-break with nothing to break ties of, or nothing after it")
        if i > 0:
            if re.match(r"(?:and|but|or|nor|so)\b", part):
                refuse(f"what does {part.split()[0]!r} after the tie-break join?")
            pw = re.findall(r"[a-z][a-z'-]*", part)
            if any(w in NEGATION for w in re.findall(r"[a-z][a-z'-]*", " ".join(parts[:i]))) and \
                    not any(w in NEGATION for w in pw):
                # "don't put heavy boxes up high; if two weigh the same, wide ones up high"
                refuse(f"does the negation before the tie-break hold for {part!r} too? (say it again)")
        same = _SAME_WAY_TIE.fullmatch(part) if i > 0 and out else None
        try:
            # "when bases are equal, do the same with weight": the key before it, its direction
            got = [Reading(NOUNS[(same.group("key1") or same.group("key2")).replace(" ", "")], out[-1].descending)] \
                if same else read_preference(part)
        except ReadError as exc:
            reason = str(exc).split(": ", 1)[-1] if str(exc).startswith("cannot read") else str(exc)
            raise ReadError(f"cannot read preference {text!r}: in {part!r}: {reason}") from None
        if i > 0:
            tied, breaking = keys[i - 1]
            if re.search(r"\b(?:in|on) both\b", marks[i - 1].group(0)) and len(out) < 2:
                refuse(f"{marks[i - 1].group(0).strip(' ,;:?')!r} after one key: ties in both of what?")
            if tied is not None and len(tied) == 1 and tied[0] != out[-1].key:
                refuse(f"the tie-break is about ties of {tied[0]}, but the key before it is {out[-1].key}")
            if tied is not None and len(tied) > 1 and set(tied) != {o.key for o in out}:
                refuse(f"the tie-break is about ties of {' and '.join(tied)}, but the keys before it are "
                       f"{' and '.join(o.key for o in out)}")
            if breaking is not None and got[0].key != breaking:
                refuse(f"the tie-break names {breaking} but reads as {got[0].key}")
        for r in got:
            if any(o.key == r.key for o in out):
                refuse(f"{r.key} both decides and breaks ties")
            out.append(r)
    if dismissed is not None and any(r.key == dismissed for r in out):
        refuse(f"it sets {dismissed} aside and then asks for it")
    if len(out) > 3:
        refuse("more than three keys")
    return out


_SECTION_NOUN = r"(weight|mass|stability|steadiness|size|volume|footprint|base area)"

#: a tie-break that names its key and says it goes the way of the key before it: "do the same
#: with weight", "use weight the same way", "footprint, same direction", "by size in the same order"
_SAME_KEY = "(?P<{}>" + _SECTION_NOUN[1:]  # the keys of a section noun, as a named group
_SAME_WAY_TIE = re.compile(
    rf"(?:(?:then |and )?(?:do|go) the same(?: thing)?(?: but)? (?:with|for|by) (?:the )?{_SAME_KEY.format('key1')}"
    rf"|(?:(?:then |and )?(?:use|go by|sort by|order by|by|with|using)\s+)?(?:the )?{_SAME_KEY.format('key2')}(?: as the tie-?breaker)?,?"
    r" (?:in |going |sorted )?(?:the )?same (?:way|direction|order)(?: round| around| as (?:before|the first|that))?)")


def _sections(t: str) -> str:
    t = re.sub(r"\b(?:packed-tight|packed tight|tight-packed)\b", "tightly packed", t)
    if (re.search(r"\b(?:bases?|bottoms?|sides?|faces?)[ -](?:down|up)\b", t)
            or re.search(r"\bwith (?:its|their) [a-z-]+ (?:bases?|bottoms?|sides?|faces?|ends?)\b", t)) and not re.search(
            r"\b(?:from|at|on) (?:the )?(?:base|bottom) up\b|\bbottom[ -]up\b", t):
        # "put each box widest base down": how each box is turned, not an order
        raise _Refuse("how each box is turned is not an order of the boxes")
    t = re.sub(r"^\s*(?:stack|build|arrange|order|pile|sort)(?:\s+(?:them|it|the boxes|the stack|the pile|everything))?\s+"
               r"(?=from\s+the\s+(?:bottom|floor|ground|top)\b|top\s+to\s+bottom\b|bottom\s+to\s+top\b)", "", t)
    return _priority(t)


_LABEL = re.compile(r"(?:^|(?<=[;.,]))\s*(?:the\s+)?(primary|secondary|tertiary)(?:\s+key|\s+criterion|\s+sort)?\s*:\s*")
_ORDINAL = re.compile(r"(?:^|(?<=[;,]))\s*(?:and\s+)?(secondarily|secondly|second|thirdly|third)\s*,?\s+(?=by\b)")


_RANK_NOUN = r"(?:priority|rule|criterion|key|concern|consideration|sort key)"
#: (label, the words that rank a key so, the number said after "priority")
_RANKS = (("primary", r"first|1st|main|top|primary|highest|number one", "one"),
          ("secondary", r"second|2nd|secondary|next", "two"), ("tertiary", r"third|3rd|tertiary", "three"))


def _rank_labels(t: str) -> str:
    """Spoken priority labels as the primary / secondary / tertiary labels: "first priority is
    stability, ...", "priority two: ...", "main rule: ...", "weight is the main criterion, ...",
    "footprint is secondary, ..." (each section is then checked to name one key and its
    direction, and the labels to come in order)."""
    for label, words, num in _RANKS:
        t = re.sub(rf"(?:^|(?<=[;.,]))\s*(?:the\s+|my\s+|our\s+)?(?:{words})\s+{_RANK_NOUN}\s*(?:is\b|:)\s*",
                   f" {label}: ", t)
        t = re.sub(rf"(?:^|(?<=[;.,]))\s*{_RANK_NOUN}\s+{num}\s*(?:is\b|:)\s*", f" {label}: ", t)
        t = re.sub(rf"(?:^|(?<=[;.,]))\s*{_SECTION_NOUN}\s+(?:is|comes)\s+(?:the\s+)?(?:{words})"
                   rf"(?:\s+{_RANK_NOUN}|\s+thing|\s+one)?\s*[,:]\s*", lambda m: f" {label}: {m.group(1)}, ", t)
    return t.strip()


def _one_key_section(section: str) -> None:
    """A labelled section ("primary key: weight, heaviest at the bottom") names one key and only
    that key's adjectives; _Refuse otherwise ("primary key: weight, biggest at the bottom")."""
    sec = _BASE_ADJ.sub(_base_adjective, section)
    words = re.findall(r"[a-z][a-z'-]*", sec.replace("base area", "basearea"))
    nouns = {NOUNS[w] for w in words if w in NOUNS}
    adjs = {ADJECTIVES[w][0] for w in words if w in ADJECTIVES}
    if len(nouns) != 1 or not adjs <= nouns:
        raise _Refuse(f"the part {section.strip(' ,;.')!r} should name one key and its direction")


def _priority(t: str) -> str:
    """Priority labels rewritten as key names: "weight first (heaviest at the bottom), then
    footprint (widest lowest)" -> "by weight, heaviest at the bottom, then by footprint, widest
    lowest"; "primary key: stability, ...; secondary: ..." -> "stability, ...; then ...".
    Labels must come in order (primary, secondary, tertiary; second before third) after a main
    key, and each labelled part names one key and only its direction; _Refuse otherwise.

    "weight first" alone stays as it is (refused: the heaviest first, or weight as the first
    criterion?); it becomes a key name only when the clause after it gives that key's direction."""
    # a parenthesis that states a position is a clause of its own: "by weight (heavy at the bottom)";
    # one that names another key than the noun before it is refused ("by size (heaviest at the bottom)")
    def paren(m):
        words = re.findall(r"[a-z][a-z'-]*", m.group(1))
        if not any(w in BOTTOM or w in TOP for w in words):
            return m.group(0)
        before = re.findall(r"[a-z][a-z'-]*", m.string[max(0, m.start() - 40):m.start()].replace("base area", "basearea"))
        noun = next((NOUNS[w] for w in reversed(before[-3:]) if w in NOUNS), None)
        inner = _BASE_ADJ.sub(_base_adjective, m.group(1))
        keys = {ADJECTIVES[w][0] for w in re.findall(r"[a-z][a-z'-]*", inner) if w in ADJECTIVES}
        if noun is not None and keys and keys != {noun}:
            raise _Refuse(f"({m.group(1)}) names another key than {noun}")
        return f", {m.group(1)},"
    t = re.sub(r"\s*\(([^()]*)\)\s*,?", paren, t)
    t = _rank_labels(t)
    # "next comes weight, ..." is "then by weight, ..."; "sort first by size" is "sort by size"
    t = re.sub(rf"(?:^|(?<=[;.,]))\s*(?:and\s+)?(?:next|then|after that)\s+comes\s+{_SECTION_NOUN}\s*[,:]\s*",
               lambda m: f" then by {m.group(1)}, ", t)
    t = re.sub(r"\b(sort|order|stack|rank)(\s+them|\s+the\s+boxes)?\s+first\s+by\b", r"\1\2 by", t)
    labels = list(_LABEL.finditer(t))
    if labels:
        names = [m.group(1) for m in labels]
        if names not in (["primary"], ["primary", "secondary"], ["primary", "secondary", "tertiary"]) \
                or labels[0].start() > 0:
            raise _Refuse("the primary, secondary and tertiary keys must come in that order, from the start")
        bounds = [m.end() for m in labels] + [len(t)]
        sections = [t[bounds[i]:labels[i + 1].start() if i + 1 < len(labels) else len(t)] for i in range(len(labels))]
        for sec in sections:
            # a label's own part ends where a "then" or a new sentence starts the next key
            _one_key_section(re.split(r";|\.\s|\b(?:and then|then|after that|and finally|finally|next)\b", sec)[0])
        t = "; then ".join(sec.strip(" ,;.") for sec in sections)
    # only at the start: "by size, primarily by weight" puts weight first
    t = re.sub(r"^\s*(?:sort\s+|order\s+)?(?:mainly|primarily|chiefly|above all)\s+(?=by\b)", "", t)
    ords = list(_ORDINAL.finditer(t))
    if ords:
        seq = [2 if m.group(1).startswith("second") else 3 for m in ords]
        head = t[:ords[0].start()]
        if seq not in ([2], [2, 3]) or not re.search(r"[a-z]", head) or re.search(r"\b(?:then|after that|next)\b", head):
            raise _Refuse("'secondly' and 'thirdly' must follow the main key, in that order")
        for i, m in enumerate(ords):
            sec = t[m.end():ords[i + 1].start() if i + 1 < len(ords) else len(t)]
            _one_key_section(re.split(r";|\b(?:and then|then|after that|and finally|finally|next)\b", sec)[0])
        t = _ORDINAL.sub(lambda m: " then ", t)

    def first(m):
        key = NOUNS.get(m.group(3).replace(" ", ""))
        nxt = re.split(r"[,;:]|\bthen\b", m.string[m.end():], maxsplit=1)[0]
        words = re.findall(r"[a-z][a-z'-]*", _BASE_ADJ.sub(_base_adjective, nxt))
        if key and any(ADJECTIVES.get(w, (None,))[0] == key for w in words) and \
                not any(ADJECTIVES.get(w, (key,))[0] != key for w in words):
            return f"{m.group(1)}by {m.group(3)}, "
        return m.group(0)
    return re.sub(rf"(^|[,;]\s*|\bthen\s+)(sort\s+|order\s+|stack\s+)?(?:first\s+)?(?:by\s+)?{_SECTION_NOUN}"
                  r"\s+(?:first|decides|decides first|goes first|comes first|is first|matters most|takes priority|is the priority|"
                  r"comes before anything else|matters above all|is what matters most|is the most important)\s*[,:]\s*",
                  first, t)


def _orientation_crosses(pieces: list[str], ordered=None) -> bool:
    """Whether an orientation ("from the top down") in one piece meets an order word (first, last,
    to, ...) in another: does the orientation hold for both?  ``ordered(piece)`` says whether a
    piece has an order word (default: :data:`_ORDER_WORDS` outside its orientation cues)."""
    ordered = ordered or (lambda x: bool(_ORDER_WORDS.search(_ORIENT_CUE.sub(" ", x))))
    oriented = [bool(_ORIENT_CUE.search(x)) for x in pieces]
    has_order = [ordered(x) for x in pieces]
    return any(oriented[j] and has_order[i] for i in range(len(pieces)) for j in range(len(pieces)) if i != j)


def _orientation_guard(t: str, text: str) -> None:
    """Refuse an orientation ("from the top down", "top to bottom") in one sentence and an order
    word (first, last, start, finish, to, ...) in another: "from the top down: lightest first.
    the tiniest items finish the stack" may count the second sentence from the top or from the
    floor.  Within one sentence the grammar reads the orientation as it always has."""
    pieces = [x for x in re.split(r"\s*[;.]\s*", t) if x.strip()]
    if len(pieces) < 2:
        return
    if _orientation_crosses(pieces, lambda x: bool(_ORDER_WORDS.search(_ORIENT_CUE.sub(" ", x))
                                                   or re.search(r"\b(?:finish|finishes|start|starts)\b", x))):
        raise ReadError(f"cannot read preference {text!r}: an orientation in one sentence and first / last / "
                        f"a range in another: does the orientation hold for both? (try {EXAMPLES})")


_FOOTPRINT_OF = {"big": "wide", "large": "wide", "huge": "wide", "giant": "wide", "bigger": "wider", "larger": "wider",
                 "biggest": "widest", "largest": "widest", "small": "narrow", "little": "narrow", "tiny": "narrow",
                 "mini": "narrow", "smaller": "narrower", "tinier": "narrower", "smallest": "narrowest",
                 "tiniest": "narrowest"}


#: words that set the footprint aside, make it a later key or count boxes: a size word in their
#: sentence is not taken for the footprint's ("biggest at the bottom, whatever the footprint",
#: "largest at the bottom, footprint next", "the next largest above it")
_ELLIPSIS_BLOCK = {"whatever", "whichever", "any", "regardless", "matter", "next", "also", "secondarily", "finally",
                   "after", "tiebreaker", "tiebreak", "tie-breaker", "tie-break", "key", "criterion", "second",
                   "secondary", "third", "then", "each", "every", "all", "too", "as", "with", "ties", "tie", "end",
                   "lastly", "afterwards", "subsequently", "later", "eventually", "among", "amongst", "between",
                   "equal", "equals", "equally", "same", "those", "these", "them", "if", "when", "where",
                   # another key said with a verb or the contents: "boxes that weigh more lower", "the
                   # ones whose contents stay still lower"
                   "weigh", "weighs", "weighing", "weighed", "contents", "content", "inside", "rattle", "rattles",
                   "shift", "shifts", "move", "moves", "moving", "slide", "slides", "slosh", "sloshes", "wobble",
                   "wobbles", "shake", "shakes", "packed", "stay", "stays", "kilos", "kg", "pounds", "lbs"}


#: the nouns of the footprint in the guard below
_FOOTPRINT_NOUNS = r"footprints?|base area|floor space|floor area|bottom face|bottom surface"


def _footprint_owns(part: str, spans: list[tuple[int, int]], at: int) -> bool:
    """Whether a generic size word at ``at`` can only be the footprint's, named at ``spans``: the
    word right after the footprint's noun ("footprint biggest at bottom") or after "by
    <footprint>," ("sort by base area, largest at the bottom").  After the footprint's own position
    ("widest base at the bottom, smallest on top") it is not taken: six reviews found that form
    misread in many ways (a second key listed, a tie phrase, another key between), and none of the
    texts written by people (fresh sets 1-9, dev 4) needs it."""
    end = max(b for _, b in spans)
    if not part[end:at].strip():
        return True
    return bool(re.search(r"\bby (?:the |their |its )?(?:footprints?|base areas?|floor space|floor area)\s*[,:]\s*(?:the )?$",
                          part[:at]))


def _is_volume_word(w: str) -> bool:
    return (ADJECTIVES.get(w, ("", 0))[0] == "size" and w not in _GENERIC_SIZE) or NOUNS.get(w) == "size" or \
        w in ("volumes", "bulk", "litres", "liters")


def _footprint_guard(t: str, text: str) -> str:
    """A generic size word ("smaller", "biggest") in a part that talks of the footprint ("wider
    base lower, smaller on top"): small in volume, or in base area?  Words that are part of a base
    phrase ("the smaller footprint") are the footprint's and do not count.  A generic word with no
    noun of its own ("sort by base area, largest at the bottom") in a sentence that names the
    footprint and no volume word is the footprint's (rewritten to widest / narrowest); any other
    is refused."""
    pieces = re.split(r"(\b(?:and then|then|after that|followed by|and finally|finally|next|on top of that|in addition|"
                      r"additionally|besides|plus|as well as)\b)", t)
    before = False  # the piece before names the footprint
    for i in range(0, len(pieces), 2):
        part = pieces[i]
        spans = [m.span() for m in _BASE_ADJ.finditer(part) if _base_adjective(m) != m.group(0)]
        spans += [m.span() for m in re.finditer(rf"\b(?:{_FOOTPRINT_NOUNS})\b|\b[a-z]+-(?:footprint|based?)\b", part)]
        # "a bigger footprint than the box below": a comparative said of the footprint itself
        spans += [m.span() for m in re.finditer(rf"\b(?:bigger|larger|greater|smaller|lesser) (?:{_FOOTPRINT_NOUNS})(?= than\b)",
                                                part)]
        named = before
        if re.search(r"[a-z]", part):  # an empty piece between two connectives changes nothing
            before = bool(spans)
        if not spans:
            # "widest footprint first, then the smallest on top": a new key (volume) or the
            # footprint's other end said again?
            ws = re.findall(r"[a-z][a-z'-]*", part)
            # (a size word with a box noun of its own, "a tiny box", "a tiny box on a large one",
            # is the box's size; "the smaller ones" with no box named may point back at the bases)
            nouns = BOX_NOUNS if set(ws) & (BOX_NOUNS - {"one", "ones"}) else BOX_NOUNS - {"one", "ones"}
            if named and not any(_is_volume_word(x) for x in ws) and any(
                    x in _GENERIC_SIZE and (j + 1 == len(ws) or ws[j + 1] not in nouns)
                    # "the bigger a box is, the lower": a comparison of the box
                    and not (ws[j + 1:j + 2] in (["a"], ["the"]) and ws[j + 2:j + 3] and ws[j + 2] in nouns)
                    for j, x in enumerate(ws)):
                raise ReadError(f"cannot read preference {text!r}: after the footprint, is {part.strip()!r} the "
                                f"volume or the footprint again? (say biggest by volume, or narrowest)")
            continue
        noun_spans = list(spans)
        # a generic word tied to the volume ("smaller in volume", "the biggest volume") is the size's
        spans += [m.span() for m in re.finditer(r"\b[a-z]+[ -](?:in |by )?(?:size|sizes|volume|volumes|bulk)\b", part)]
        # "the larger the base area, the lower": a comparison of the footprint (read by _comparative)
        spans += [m.span() for m in re.finditer(rf"\bthe [a-z]+ the (?:{_FOOTPRINT_NOUNS})\b", part)]
        out, pos = [], 0
        for w in re.finditer(r"[a-z]+", part):
            if w.group(0) not in _GENERIC_SIZE or any(a <= w.start() < b for a, b in spans):
                continue
            # its sentence: names the footprint, no volume word; the word has no noun of its own
            lo = max(part.rfind(c, 0, w.start()) for c in ".;:") + 1
            hi = min([j for j in (part.find(c, w.end()) for c in ".;:") if j >= 0] or [len(part)])
            sentence = part[lo:hi]
            nxt = re.match(r"\s*([a-z][a-z'-]*)", part[w.end():])
            words = re.findall(r"[a-z][a-z'-]*", sentence)
            if not (any(lo <= a < w.start() for a, _ in noun_spans)
                    and not any(_is_volume_word(x) for x in words)
                    # no other key, nothing that sets the footprint aside or makes it a later key
                    and not any(x in ADJECTIVES and x not in _GENERIC_SIZE and ADJECTIVES[x][0] != "footprint"
                                or NOUNS.get(x) in ("weight", "stability") or x in _ELLIPSIS_BLOCK for x in words)
                    and not re.search(r"[&+]", sentence)
                    and nxt is not None and (nxt.group(1) in BOTTOM or nxt.group(1) in TOP
                                             or nxt.group(1) in ("at", "on"))
                    # the word follows the footprint ("footprint biggest at bottom") or the
                    # footprint is the sort key ("by base area, largest ..."): _footprint_owns
                    and _footprint_owns(part, [(a, b) for a, b in noun_spans if lo <= a < w.start()], w.start())):
                raise ReadError(f"cannot read preference {text!r}: {w.group(0)!r} next to the footprint may mean "
                                f"either (say widest / narrowest, or biggest by volume)")
            out.append(part[pos:w.start()] + _FOOTPRINT_OF[w.group(0)])
            pos = w.end()
        pieces[i] = "".join(out) + part[pos:]
    return "".join(pieces)


#: "like a pyramid", "pyramid-style", "an upside-down pyramid": wider (or bigger) boxes lower, or
#: higher when the pyramid is upside down
_PYRAMID = re.compile(r"(?:\b(?:make|build|stack|arrange|shape)(?: it| them| the (?:stack|boxes|pile|tower))? )?"
                      r"(?:\b(?:like|as|into|in the shape of|shaped like) )?(?:\ban? )?"
                      r"(?:\b(?P<inv>upside[- ]down|inverted|reversed?|reverse|flipped|overturned) )?"
                      r"\bpyramids?(?:[- ](?:style|shape|shaped|like|fashion))?\b")


def _pyramid(text: str, m: re.Match) -> list[Reading]:
    """A pyramid says bigger (by volume or by base) lower, an upside-down one bigger higher, but
    not which of the two keys: the rest of the text must say it, as one key in that direction."""
    t = text.lower()
    rest = (t[:m.start()] + " " + t[m.end():]).strip()
    rest = re.sub(r"^[\s,;:.-]+|[\s,;:-]+$", "", re.sub(r"\s*[,;:]\s*[,;:]\s*", ", ", rest))
    up = 1 if m.group("inv") else 0  # 1: the bigger boxes go higher
    if not rest or not _has_key_words(rest):
        raise ReadError(f"cannot read preference {text!r}: a pyramid of what, volume or base area? "
                        f"(say 'widest base at the bottom' or 'biggest at the bottom')")
    got = read_preference(rest)
    if len(got) != 1 or got[0].key not in ("size", "footprint") or got[0].descending == bool(up):
        raise ReadError(f"cannot read preference {text!r}: the pyramid and {rest!r} do not say the same "
                        f"(try {EXAMPLES})")
    return got


#: "no box may sit on a lighter one", "never put a box under a bigger one", "a box may only rest
#: on heavier boxes": a rule on every box and the one next to it, said as the whole text
_NEIGHBOUR_RULE = re.compile(
    r"(?P<lead>no box|never (?:put|place|set|stack|rest|lay) (?:a|any) box|(?:each|every|a|any) box)\s+"
    r"(?P<modal>(?:(?:may|can|could|should|must|shall|will|is allowed to|is to|ever|ever be allowed to|be allowed to)\s+)*)"
    r"(?P<only>only\s+)?"
    r"(?:(?:sit|sits|go|goes|rest|rests|stand|stands|be put|be placed|be stacked|be set|go)\s+)?"
    r"(?P<rel>on top of|onto|on|above|over|under|underneath|below|beneath)\s+"
    r"(?P<det>(?:a|an|any|one|the)\s+)?"
    r"(?P<head>(?:box|boxes|one|ones)\s+(?:(?:that is|that's|which is|that are|which are)\s+)?)?"
    r"(?P<cmp>(?:(?:more|less)\s+)?[a-z]+)"
    r"(?:\s+(?P<noun>base area|base|footprint|bottom face|volume|mass|weight|stability))?"
    r"(?:\s+(?P<what>one|ones|box|boxes))?"
    r"(?:\s+than\s+(?:itself|its own|it|it is|it does|the box on top|the one on top))?")
_NEIGHBOUR_WITH = re.compile(r"\b(?:box|boxes|one|ones) (?:with|that has|having) (?:a |an )?")


#: "no heavier than it" is the lighter (or an equal) one
_NO_MORE = {"heavier": "lighter", "lighter": "heavier", "bigger": "smaller", "larger": "smaller", "smaller": "bigger",
            "wider": "narrower", "narrower": "wider", "stabler": "shakier", "steadier": "shakier"}


def _neighbour_rule(text: str) -> list[Reading] | None:
    """The one key of a neighbour rule said as the whole text, None when the text is not one.
    "no box on a lighter one": the box below is never the lighter, so the heaviest goes at the
    bottom; "under" turns it round; "only" asks for what "no" forbids."""
    t = " ".join(text.lower().replace("\u2019", "'").split()).strip().rstrip(".!")
    # "one that weighs less than it does": the lighter one; "at least as much as it does" and "no
    # heavier than it" say the same with equal boxes allowed
    own = r"(?:\s+(?:than|as)\s+(?:itself|its own(?: do| does)?|it(?: does| is| has| do)?))?"
    t = re.sub(r"\b(?:one|box|a box) (?:that|which) weighs (less|more|at least as much|at most as much|no more|no less)" + own + r"$",
               lambda m: "lighter one" if m.group(1) in ("less", "at most as much", "no more") else "heavier one", t)
    t = re.sub(r"\b(?:one|box|a box) (?:that|which) is no ([a-z]+er)" + own + r"$",
               lambda m: f"{_NO_MORE.get(m.group(1), '?')} one", t)
    t = re.sub(r"\b(?:one|box|a box) (?:that has|with) (?:at least as much|no less) (volume|mass|weight)" + own + r"$",
               r"box with more \1", t)
    t = re.sub(r"\b(?:one|box|a box) (?:that has|with) (?:at most as much|no more) (volume|mass|weight)" + own + r"$",
               r"box with less \1", t)
    # "a box whose contents move no more than its own": the steadier one
    t = re.sub(r"\b(?:one|box|a box) whose contents (?:move|shift|slide|rattle) (less|no more|more|no less)" + own + r"$",
               lambda m: "steadier one" if m.group(1) in ("less", "no more") else "shakier one", t)
    # "a box whose base area is smaller than its own": the one with a smaller base
    t = re.sub(r"\b(?:one|box|a box) whose (?:base area|base|bottom face|footprint) is ([a-z]+er)" + own + r"$",
               r"box with a \1 base", t)
    t = _NEIGHBOUR_WITH.sub("box ", t)
    t = re.sub(r"\bbox (?:box|one)\b", "box", t)
    m = _NEIGHBOUR_RULE.fullmatch(t)
    if m is None or not (m.group("det") or m.group("head") or m.group("what") or m.group("noun")):
        return None  # "each box above lighter": the comparison is of the box, not of its neighbour
    negated = m.group("lead").startswith(("no ", "never "))
    if not negated and not m.group("only") and re.search(r"\b(?:may|can|could|allowed)\b", m.group("modal")):
        return None  # "every box may sit on a lighter one" allows, it does not ask
    if negated == bool(m.group("only")):
        # "no box may only sit on ...", "each box on a lighter one": not a rule this reads
        if negated or m.group("lead").startswith(("a ", "any ")):
            return None
    words = m.group("cmp").split()
    degree = words[0] if len(words) == 2 else None
    adj = words[-1]
    noun = m.group("noun")
    noun_key = _REL_NOUNS.get(noun) if noun else None
    if noun and noun_key is None:
        noun_key = {"bottom face": "footprint"}.get(noun)
    if degree:
        if adj in ADJECTIVES and noun is None:
            key, sign = ADJECTIVES[adj]
            sign *= DEGREE[degree]
        elif adj in _REL_NOUNS and noun is None:
            key, sign = _REL_NOUNS[adj], DEGREE[degree]
        else:
            return None
    else:
        if not adj.endswith("er") or adj not in ADJECTIVES:
            return None
        key, sign = ADJECTIVES[adj]
        if noun_key is not None and noun_key != key:
            if adj in _REL_GENERIC:
                key, sign = noun_key, _REL_GENERIC[adj]
            else:
                return None
        elif noun_key is None and key == "footprint" and adj in _REL_GENERIC:
            return None
    below = m.group("rel") in ("on top of", "onto", "on", "above", "over")
    # the neighbour (the compared box) is below the box for "on"; it has the compared property
    # when the rule asks for it, and the opposite when the rule forbids it
    lower_more = (sign > 0) == below
    if negated:
        lower_more = not lower_more
    return [Reading(key, lower_more)]


def _negation_restated(text: str) -> list[Reading] | None:
    """"Don't put heavy boxes on top; heaviest at the bottom": a negated rule, then the same rule
    said positively, as two sentences.  Each is read on its own; when both read as the same one
    key and direction, that is the reading.  None otherwise: the grammar reads the text whole, as
    it did before (and refuses a negation with a second position)."""
    t = text.lower().replace("\u2019", "'").strip().rstrip(".!")
    parts = [x.strip() for x in re.split(r"\s*[;:]\s*|\.\s+", t) if x.strip()]
    if len(parts) != 2:
        return None
    words = [set(re.findall(r"[a-z][a-z'-]*", x)) for x in parts]
    if not (words[0] & NEGATION) or (words[1] & NEGATION) or _TIE_MARKER.search(t) or _TIE_CONDITION.search(parts[1]):
        return None
    try:
        first, second = read_preference(parts[0]), read_preference(parts[1])
    except ReadError:
        return None
    return first if len(first) == 1 and first == second else None


_ARROW = re.compile(r"\s*(?:\u2192|->|=>|\u27f6|\u21d2)\s*")
_ARROW_POSITIONS = {"bottom", "top", "floor", "ground", "base", "summit", "peak", "up", "down"}
_ARROW_PLACES = {"bottom", "top", "floor", "ground"}
_ARROW_SIDES = {"lower", "higher", "low", "high", "underneath", "below", "above", "beneath", "under", "over"}


def _arrows(text: str) -> str:
    """Arrows as people type them: between two ends of one key or two positions, "to" ("heavy →
    light", "bottom → top"); before a place, "at the" ("wide base → bottom"); before a side, a
    space ("narrow base → lower"); after anything else (a condition, a label), a colon ("same size
    → heavier lower", "ties → ...")."""
    def sub(m: re.Match) -> str:
        left = re.findall(r"[a-z][a-z'-]*", m.string[:m.start()].lower())
        right = re.findall(r"[a-z][a-z'-]*", m.string[m.end():].lower())
        a, b = (left[-1] if left else ""), (right[0] if right else "")
        if a in _ARROW_POSITIONS and b in _ARROW_POSITIONS:
            return " to "
        if a in ADJECTIVES and b in ADJECTIVES and ADJECTIVES[a][0] == ADJECTIVES[b][0] and \
                ADJECTIVES[a][1] != ADJECTIVES[b][1]:
            return " to "
        if b in _ARROW_PLACES and a not in _ARROW_POSITIONS:
            return " at the "
        if b in _ARROW_SIDES:
            return " "
        return ": "
    def clause(m: re.Match) -> str:
        part = m.group(0)
        if len(_ARROW.findall(part)) > 1 and any(sub(a) != " to " for a in _ARROW.finditer(part)):
            return part  # "heaviest → widest → bottom": a chain says no one thing unless it is a range
        return _ARROW.sub(sub, part)
    return re.sub(r"[^,;.]+", clause, text)


#: "by how stable the contents are", "by how heavy they are": the key of the adjective
_BY_HOW = re.compile(r"\bby how (?P<adj>[a-z-]+)(?: (?:the |their |its |a box's |each box's )?(?:contents?|boxes|box|they|it|"
                     r"each (?:one|box)|things?|stuff inside))? (?:are|is|stay|stays|feel|feels|sit)\b", re.I)
#: "a box's contents", "each box's contents": the contents
_BOX_CONTENTS = re.compile(r"\b(?:a|each|every|the) (?:box|carton|crate|package|parcel)'s (?=contents?\b)", re.I)


def _key_phrases(text: str) -> str:
    def how(m: re.Match) -> str:
        adj = ADJECTIVES.get(m.group("adj").lower())
        if not adj or adj[1] < 0:
            return m.group(0)
        if adj[0] != "stability" and re.search(r"\b(?:contents?|stuff|inside)\b", m.group(0), re.I):
            return m.group(0)  # "how big the contents are": the contents' size is not the box's
        return f"by {_KEY_NOUN[adj[0]]}"
    return _BOX_CONTENTS.sub("the ", _BY_HOW.sub(how, text))


#: "going up: heavy to light", "as you go down the stack, small to big": an orientation before
#: the range it orients, moved after it ("heavy to light going up"), where the grammar reads it
_LEADING_ORIENT = re.compile(r"^(?:(?:going|moving|working|as you go|as we go|as it goes)\s+"
                             r"(?P<way>up|upwards?|down|downwards?)(?:\s+(?:the\s+)?(?:stack|tower|pile))?)"
                             r"\s*(?:[:,]|\s-+|\s*\u2013|\s*\u2014)\s*"
                             r"(?P<range>(?:go\s+)?(?:from\s+)?[a-z-]+(?:\s+[a-z-]+)?\s+to\s+(?:the\s+)?[a-z-]+(?:\s+[a-z-]+)?)"
                             r"\s*(?=[.;!]?\s*$)", re.I)


def _leading_orient(text: str) -> str:
    m = _LEADING_ORIENT.match(text)
    if m is None:
        return text
    way = "up" if m.group("way").lower().startswith("up") else "down"
    return f"{m.group('range')} going {way}"


#: "big to small, bottom to top": an orientation after the range it orients
_TRAILING_ORIENT = re.compile(r"^(?P<range>[^,;:.]*\b(?:to|from)\b[^,;:.]*?),\s*(?P<orient>(?:going |reading |counted )?"
                              r"(?:from )?(?:the )?(?:bottom|top|floor|ground)[ -]?(?:to|up|down|upwards?|downwards?)"
                              r"(?: (?:the )?(?:top|bottom))?)\s*(?=[.;]|$|,\s*by (?:the )?[a-z]+(?: [a-z]+)?\s*(?:[.;]|$))")


#: a sentence that only ranks keys: "Weight trumps size.", "Priority: weight, then size.",
#: "Weight first, size second."  The rest of the text must then say its rules in that order.
_DECL_THEN = r"(?:\s*,\s*(?:then\s+)?|\s+then\s+|\s*>\s*)"
_DECL_OVER = (r"\s+(?:over|trumps|beats|outranks|before|>|matters more than|counts more than|is more important than|"
              r"comes before|takes priority over|takes precedence over|wins over)\s+")
_DECLARATION = re.compile(
    rf"(?:(?:the\s+)?(?:priority|priorities|order of priority|ranking)\s*:\s*{_SECTION_NOUN}{_DECL_THEN}{_SECTION_NOUN}(?:{_DECL_THEN}{_SECTION_NOUN})?"
    rf"|{_SECTION_NOUN}{_DECL_OVER}{_SECTION_NOUN}(?:{_DECL_OVER}{_SECTION_NOUN})?"
    rf"|{_SECTION_NOUN}\s+first\s*,\s*{_SECTION_NOUN}\s+second(?:\s*,\s*{_SECTION_NOUN}\s+third)?)")


def _declared_order(text: str) -> tuple[list[str], str] | None:
    """(keys in the order a ranking sentence gives, the text without that sentence), when the
    first sentence of ``text`` only ranks keys and more follows; None otherwise."""
    m = re.match(r"\s*([^.;!?]+?)\s*[.;!]\s+(\S.*)$", text, re.S)
    d = m and _DECLARATION.fullmatch(" ".join(m.group(1).lower().split()))
    if not d:
        # "Weight trumps size: heaviest at the bottom, bigger lower" (a ranking, then a colon)
        m = re.match(r"\s*([^.;!?:]+?)\s*(?::|\s[-\u2013\u2014]+)\s+(\S.*)$", text, re.S)
        d = m and _DECLARATION.fullmatch(" ".join(m.group(1).lower().split()))
        if not d or re.match(r"(?:the\s+)?(?:priority|priorities|order of priority|ranking)\b", m.group(1).strip().lower()):
            return None
    keys = [NOUNS[k.replace(" ", "")] for k in d.groups() if k]
    if len(set(keys)) != len(keys):
        return None
    return keys, m.group(2)


#: who a trend is said of: "the boxes get lighter as you go up"
_TREND_SUBJECT = (r"(?P<lead>^\s*|[,;.]\s*|\band\s+)(?:the boxes|boxes|the crates|crates|each box|every box|each one)\s+"
                  r"(?:should |must |will |need to |needs to |have to |has to |ought to )?")
_GET = r"(?:get|gets|become|becomes|keep getting|keeps getting)"
_CMP_WORD = r"((?:more |less )?[a-z-]+)"
_UPWARD = (r"(?:as (?:you|we|it) go(?:es)? (?:up|higher)|going up(?:wards?)?|upwards?|as the (?:stack|tower|pile) "
           r"(?:rises|grows|goes up|gets taller)|towards? the top|higher up|further up|up the (?:stack|tower|pile))\b")
_GETTING = re.compile(_TREND_SUBJECT + _GET + r"\s+" + _CMP_WORD + r"(?:\s+and\s+" + _CMP_WORD + r")?\s+(?=" + _UPWARD + ")",
                      re.I)
_GETTING_ORIENTED = re.compile(r"\b(?:(?:from |going |reading )?(?:the )?bottom to (?:the )?top|from the (?:bottom|floor|ground) up)"
                               r"\s*" + _TREND_SUBJECT + _GET + r"\s+" + _CMP_WORD + r"\s+and\s+" + _CMP_WORD
                               + r"\s*(?=[,;.!]|$)", re.I)
#: a trend with its orientation said in other words than _GETTING's: "from the bottom up, the
#: boxes get lighter", "top down, the bases should get wider and wider", "the contents get
#: steadier as you go down", "the higher you go, the smaller the boxes get"
_UP_LEAD = (r"(?:from (?:the )?(?:bottom|floor|ground) up(?:wards?)?|(?:going |reading |counting |working )?(?:from )?(?:the )?"
            r"(?:bottom|floor) to (?:the )?top|(?:going|moving|working) up(?:wards?)?(?: the (?:stack|tower|pile))?|"
            r"as (?:you|we) go up(?: the (?:stack|tower|pile))?|upwards?|bottom[ -]up)")
_DOWN_LEAD = (r"(?:from (?:the )?top down(?:wards?)?|top[ -]down|(?:going |reading |counting |working )?(?:from )?(?:the )?top "
              r"to (?:the )?(?:bottom|floor)|(?:going|moving|working) down(?:wards?)?(?: the (?:stack|tower|pile))?|"
              r"as (?:you|we) go down(?: the (?:stack|tower|pile))?|downwards?|(?:counting|reading|starting|going) (?:from|at) "
              r"the top(?: of the (?:stack|tower|pile))?(?: (?:and going |and working )?down(?:wards?)?)?)")
_DOWNWARD = (r"(?:as (?:you|we|it) go(?:es)? (?:down|lower)|going down(?:wards?)?|downwards?|towards? the (?:bottom|floor|ground)|"
             r"further down|lower down|down the (?:stack|tower|pile))")
_HIGHER_GO = (r"(?:the (?:higher|further|farther) (?:up )?(?:you|we|it|they) go(?:es)?|the higher up|"
              r"the taller the (?:stack|tower|pile) gets)")
_LOWER_GO = r"(?:the (?:lower|further down|farther down) (?:you|we|it|they) go(?:es)?|the (?:further|farther) down)"
#: who a trend is said of, and the one key it may be of (None: any key the comparative names)
_TREND_WHO = {"the boxes": None, "boxes": None, "the crates": None, "crates": None, "each box": None,
              "every box": None, "they": None, "things": None, "the contents": "stability",
              "contents": "stability", "their contents": "stability", "the insides": "stability",
              "insides": "stability", "the bases": "footprint", "bases": "footprint",
              "their bases": "footprint", "the footprints": "footprint", "footprints": "footprint",
              "the base areas": "footprint", "base areas": "footprint", "the weights": "weight",
              "weights": "weight", "the volumes": "size", "volumes": "size"}
_WHO_RE = "|".join(sorted((re.escape(w) for w in _TREND_WHO), key=len, reverse=True))
_TREND_MODAL = r"(?:should |must |will |need to |needs to |have to |has to |ought to |are to |keep |)"
_GET_CMP = (rf"{_TREND_MODAL}(?:get|gets|become|becomes|keep getting|keeps getting|grow|grows)\s+"
            r"(?P<a>(?:more and more |less and less |more |less )?[a-z-]+)(?:\s+and\s+(?P<b>[a-z-]+))?")
_TREND_END = r"\s*(?=[,;.!]|$)"
_LEAD_GETTING = re.compile(rf"(?P<lead>^\s*|[;.]\s*)(?P<orient>(?P<up>{_UP_LEAD})|{_DOWN_LEAD})\s*[,:]?\s*(?P<who>{_WHO_RE})\s+"
                           rf"{_GET_CMP}{_TREND_END}", re.I)
_POST_GETTING = re.compile(rf"(?P<lead>^\s*|[,;.]\s*|\band\s+|\b(?:stack|pile|build|arrange|load) (?:them |'em |em |it |up )?so (?:that )?)(?P<who>{_WHO_RE})\s+{_GET_CMP}\s*,?\s*"
                           rf"(?P<orient>(?P<up>{_UPWARD}|{_HIGHER_GO})|{_DOWNWARD}|{_LOWER_GO}){_TREND_END}", re.I)
_THE_HIGHER = re.compile(rf"(?P<lead>^\s*|[;.]\s*)(?P<orient>(?P<up>{_HIGHER_GO})|{_LOWER_GO})\s*,?\s*the\s+"
                         r"(?P<a>(?:more |less )?[a-z-]+)(?:\s+(?P<who>" + _WHO_RE + r")(?:\s+(?:get|gets|become|becomes|"
                         r"should get|should be|must be|are|have to be|need to be))?)?" + _TREND_END, re.I)
#: words of an orientation elsewhere in the trend's sentence: two orientations may disagree
_TREND_ORIENTED = re.compile(r"\b(?:up|down|upwards?|downwards?|higher|lower|top|bottom|floor|ground|base|rises|taller)\b", re.I)
#: "steadier inside", "looser inside": a comparative of the contents is one of stability
_INSIDE = re.compile(r"\b(" + "|".join(sorted((w for w, (k, _) in ADJECTIVES.items() if k == "stability" and w.endswith("er")),
                                              key=len, reverse=True)) + r") inside\b", re.I)
#: "rest" said of the robot's act, as "put": "never rest a heavier box on a lighter one"
_REST_ON = re.compile(r"\brest(?= (?:a|an|any|the) (?:[a-z-]+ )?(?:box|boxes|one|ones|crate|crates) (?:on|onto|on top of|upon)\b)",
                      re.I)
#: "no box should ever have a smaller box sitting on it" (the whole text): no box sits under a
#: smaller one, which :func:`_neighbour_rule` reads
_HAVE_ON_IT = re.compile(r"^\s*(?P<who>no box|(?:each|every) box)\s+(?P<modal>(?:(?:may|can|could|should|must|shall|will|ever)\s+)*)"
                         r"(?:have|has) (?:a|an|any) (?P<cmp>(?:(?:more|less) )?[a-z-]+) (?P<what>box|one)"
                         r"(?: (?:sitting|resting|placed|stacked|standing|lying))? (?:on|on top of|upon) it\s*[.!]?\s*$", re.I)
#: words after a trend that an orientation may count for (ranges, first / last, steps, trends)
_TREND_SCOPED = re.compile(r"\b(?:to|from|first|last|start|starts|starting|begin|begins|beginning|end|ends|ending|"
                           r"finish|finishing|next|then|followed|after|before|until|up|down|upwards?|downwards?|top|"
                           r"bottom|increasing|decreasing|ascending|descending|rising|falling)\b|\b([a-z]+er) and \1\b", re.I)
#: an unread negation earlier in the sentence: the trend may be what is not wanted
_TREND_NEGATED = re.compile(r"\b(?:not|never|no|nor|avoid|without)\b|n't\b|\bdont\b", re.I)


def _trend_sign(word: str, who: str | None) -> tuple[str, int] | None:
    """(key, +1 or -1) of a trend's comparative ("lighter", "more stable", "less and less shifty",
    "bigger" of bases) said of ``who``; None when it is not a comparative of the lexicon, or names
    another key than ``who`` is of."""
    w = " ".join(word.lower().split())
    sign, prefixed = 1, False
    for lead, s in (("more and more ", 1), ("less and less ", -1), ("more ", 1), ("less ", -1)):
        if w.startswith(lead):
            w, sign, prefixed = w[len(lead):], s, True
            break
    # "lighter", "more stable"; not "light", "more lighter"
    if w not in ADJECTIVES or w.endswith("er") == prefixed:
        return None
    key, s = ADJECTIVES[w]
    subject = _TREND_WHO.get(" ".join((who or "").lower().split()))
    if subject is not None and key != subject:
        if key == "size" and subject in ("footprint", "weight", "size") and w in _GENERIC_CMP | _FOOTPRINT_OF.keys():
            key = subject  # "the bases get smaller", "the weights get bigger"
        else:
            return None  # "the contents get heavier"
    return key, s * sign


def _oriented_trends(text: str) -> str:
    """Rewrite a trend said with an orientation of its own (:data:`_LEAD_GETTING`,
    :data:`_POST_GETTING`, :data:`_THE_HIGHER`) as the key's canonical name with its direction
    ("weight descending"); a trend under an earlier negation of its sentence, with two different
    comparatives, or whose words are not the lexicon's is left for the grammar to refuse."""
    def sub(m: re.Match) -> str:
        before = re.split(r"[.;!?]", m.string[:m.start()])[-1]
        after = re.split(r"[.;!?]", m.string[m.end():])[0]
        if _TREND_NEGATED.search(before) or _TREND_NEGATED.search(m.group(0)):
            return m.group(0)
        if _TREND_ORIENTED.search(before) or _TREND_ORIENTED.search(after):
            return m.group(0)  # "from the bottom up, the boxes get lighter as you go down": which?
        if _TREND_SCOPED.search(m.string[m.end():]):
            # "bottom to top, the boxes get lighter, then smaller and smaller": the orientation
            # may be meant for what follows too, which the rewrite would leave without it
            return m.group(0)
        a, b = m.group("a"), m.groupdict().get("b")
        read = _trend_sign(a, m.groupdict().get("who"))
        if read is None or (b is not None and (b.lower() != a.lower() or " " in a.strip())):
            return m.group(0)
        key, sign = read
        up = 1 if m.group("up") is not None else -1
        return f"{m.group('lead')}{key} {'ascending' if sign * up > 0 else 'descending'}"
    for pattern in (_LEAD_GETTING, _POST_GETTING, _THE_HIGHER):
        text = pattern.sub(sub, text)
    return text


#: "the wobbly one on top, everything else whatever": the other boxes in no order
_REST_ANY = re.compile(r"\b(?:everything else|everything other|the rest|the others|all the rest|all others|the other boxes|"
                       r"the other ones|the remaining (?:boxes|ones)|others|rest)\s*(?:can go\s+|go\s+|goes\s+|in\s+)?,?\s*"
                       r"(?:whatever|anywhere|any order|any way|anyhow|however|as you like|randomly|random)\b", re.I)
#: "then by size, whichever": no direction said
_OPEN_DIRECTION = re.compile(r"[,;:(]\s*((?:whichever|whatever|either|any)(?:\s+(?:way|order|one|direction))?)"
                             r"\s*[.!)]?\s*$", re.I)
#: "remaining ties by footprint", "any further ties: ...": the next key after a tie rule
_FURTHER_TIES = re.compile(r"\b(?:(?:and\s+)?(?:any|all|the)\s+)?(?:remaining|further|leftover|residual)\s+ties?"
                           r"(?:\s+(?:are\s+|get\s+)?(?:broken|decided|settled|resolved))?\s*(?:(:)|(?:by|with|using)\b)", re.I)
_SAME_NOUN = re.compile(r"\b(for|among|amongst|with|between)\s+same-(weight|mass|size|volume|footprint|stability|base)\s+"
                        r"(boxes|ones|crates|items)\b", re.I)
_RANGE_BY = re.compile(r"\b([a-z-]+) to ([a-z-]+) (?:by|in) (volume|size|weight|mass|footprint|base area)\b(?!\s*,?\s*(?:from|at)\b)",
                       re.I)


#: "break weight ties with ...": the ties of the key just named
_KEYED_TIES = re.compile(r"\b(break|breaking|settle|settling|resolve|resolving)\s+(?:any\s+)?"
                         r"(weight|mass|size|volume|stability|footprint|base area|base-area)\s+ties\b", re.I)


def _keyed_ties(m: re.Match) -> str:
    """"break weight ties" is "break ties" after a rule of weight alone; otherwise left as it
    is (refused: whose ties?)."""
    before = _named_in_order(re.split(r"[;.]", m.string[:m.start()].lower())[-1])
    if before != [NOUNS[m.group(2).lower().replace("-", "").replace(" ", "")]]:
        return m.group(0)
    return f"{m.group(1)} ties"


_ONLY_TIES = (r"(?:(?:is\s+)?(?:used\s+)?only\s+(?:to\s+(?:break|settle|decide)\s+ties|when\s+(?:it'?s|there'?s|there\s+is)\s+a\s+tie|"
              r"as\s+(?:a\s+)?tie-?breaker|for\s+ties|in\s+a\s+tie))")
#: "heaviest at the bottom, with size used only to break ties (bigger lower)": a second key for ties
_ONLY_TRAILING = re.compile(r"\s*,?\s*(?:and\s+|with\s+|using\s+)" + _SECTION_NOUN + r"\s+" + _ONLY_TIES
                            + r"(?!\s*(?:in|on|of|by)\s+(?:the\s+)?" + _SECTION_NOUN + r")\s*[:,]?\s*", re.I)
#: a condition that is a tie, and words that make it something else ("not equal", "nearly the same")
_A_TIE = re.compile(r"\b(?:equal|equally|same|identical|match|matches|matching|tie|tied|ties)\b", re.I)
_NOT_A_TIE = re.compile(r"\b(?:not|no|never|un[a-z]+|nearly|roughly|about|almost|approximately|close|similar|"
                        r"more or less|differ|differs|different)\b|n't\b", re.I)
#: "use size only to break ties (bigger lower); the main rule is heaviest at the bottom",
#: "size is only a tiebreaker, bigger lower. weight decides first: heaviest at the bottom"
_ONLY_LEADING = re.compile(r"\s*(?:use\s+" + _SECTION_NOUN.replace("(", "(?P<k1>", 1) + r"\s+only\s+to\s+break\s+ties|"
                           + _SECTION_NOUN.replace("(", "(?P<k2>", 1) + r"\s+is\s+only\s+a\s+tie-?breaker)\s*(?P<effect>\([^()]*\)|,[^.;()]*)\s*[.;]\s*"
                           r"(?:the\s+main\s+rule\s+is\s+|" + _SECTION_NOUN.replace("(", "(?P<first>", 1) + r"\s+(?:decides|comes|goes)\s+first\s*:\s*)"
                           r"(?P<rule>[^.;]+?)\s*[.!]?\s*$", re.I)
#: "weight only matters if their contents are equally steady, and then the heavier one goes lower"
_ONLY_MATTERS = re.compile(r"(?P<lead>[.;,]\s*(?:and\s+)?)" + _SECTION_NOUN.replace("(", "(?P<key>", 1) + r"\s+only\s+matters\s+(?P<cond>(?:if|when|for|among)\s+[^,;.]+?)"
                           r"\s*,\s*and\s+then\s+", re.I)


def _only_for_ties(text: str) -> str:
    """A second key said to count "only" for ties, as "then by" that key: "heaviest at the
    bottom, with size used only to break ties (bigger lower)", "use size only to break ties
    (bigger lower); the main rule is heaviest at the bottom", "Most stable at the bottom. Weight
    only matters if their contents are equally steady, and then the heavier one goes lower" (the
    tie must be of the key just ruled on, or the text is left to refuse)."""
    def leading(m: re.Match) -> str:
        key, first = m.group("k1") or m.group("k2"), m.group("first")
        if first is not None and NOUNS[first.lower().replace(" ", "")] not in _named_in_order(m.group("rule").lower()):
            return m.group(0)
        return f"{m.group('rule')}, then by {key}, {m.group('effect').strip(' ,()')}"

    def matters(m: re.Match) -> str:
        prev = _named_in_order(re.split(r"[.;]", m.string[:m.start()].lower())[-1])
        cond = _named_in_order(m.group("cond").lower())
        if len(prev) != 1 or cond != prev or not _A_TIE.search(m.group("cond")) or _NOT_A_TIE.search(m.group("cond")):
            return m.group(0)
        return f"{m.group('lead')}then by {m.group('key')}, "

    def trailing(m: re.Match) -> str:
        # after a rule, and for the ties of that rule ("ties in volume" names the key itself)
        if not _named_in_order(m.string[:m.start()].lower()) or \
                re.match(r"\s*(?:in|on|of|by)\s+(?:the\s+)?" + _SECTION_NOUN, m.string[m.end():], re.I):
            return m.group(0)
        return f", then by {m.group(1)}, "

    text = _ONLY_LEADING.sub(leading, text)
    text = _ONLY_MATTERS.sub(matters, text)
    return _ONLY_TRAILING.sub(trailing, text)


#: "no box should be heavier than the one below it": each box the other way than its neighbour
_NO_REL = re.compile(r"\bno (box|one|crate|carton|parcel|package|item)\s+(should|may|can|must|shall|is to|is allowed to|is ever to)?\s*"
                     r"(?:ever\s+)?(be|weigh|have)\s+(?:(a|an)\s+)?(?:(more|less)\b|(more [a-z-]+|less [a-z-]+|[a-z-]+er)\b)"
                     r"(?=[^,;.]*?\bthan (?:the (?:one|box|crate|carton|parcel|package|item)|whatever)\b)", re.I)
#: the comparative of each key's two ends that the neighbour comparison reads
_OTHER_WAY = {("weight", 1): "lighter", ("weight", -1): "heavier", ("stability", 1): "less stable",
              ("stability", -1): "more stable", ("size", 1): "smaller", ("size", -1): "bigger",
              ("footprint", 1): "narrower", ("footprint", -1): "wider"}


def _no_relation(m: re.Match) -> str:
    """"no box should be heavier than ..." as "each box should be lighter than ...": for a
    comparative of the lexicon only; "more"/"less" of a noun ("weigh more") flip."""
    noun, modal, verb, article, more, cmp = m.groups()
    lead = f"each {noun} should {verb} {article + ' ' if article else ''}"  # "no box may be": none is
    if more is not None:
        return lead + ("less" if more.lower() == "more" else "more")
    w = cmp.lower()
    word = w.split(" ", 1)[1] if w.startswith(("more ", "less ")) else w
    adj = ADJECTIVES.get(word)
    if adj is None or (not w.startswith(("more ", "less ")) and not w.endswith("er")):
        return m.group(0)
    if adj[0] == "footprint" and article:  # "a wider footprint": the noun follows
        return m.group(0)
    return lead + _OTHER_WAY[(adj[0], adj[1] * (-1 if w.startswith("less ") else 1))]


#: "If two weigh the same, the steadier one goes lower; otherwise heaviest at the bottom": a tie
#: rule said first, then the rule it breaks ties of
_TIE_FIRST = re.compile(r"^\s*(?P<tie>(?:if|when|whenever|where|for|among|amongst|with|between|in case of)\b[^.;?!]*?)\s*[.;,]\s*"
                        r"(?:but\s+)?(?:otherwise|apart from that|other than that|aside from that|beyond that|in general|"
                        r"the main rule is|but the main rule is)\s*[,:]?\s+(?P<rule>[^.;?!]+?)\s*[.!]?\s*$", re.I)


#: a property that rises or falls along the tower, said as the whole text: "Going upward, the
#: kilos should increase box by box", "arrange them so the base areas grow as the tower goes up"
_TREND_NOUNS = {"weight": "weight", "weights": "weight", "mass": "weight", "kilos": "weight", "kilograms": "weight",
                "kg": "weight", "heft": "weight", "stability": "stability", "stability of the contents": "stability",
                "content stability": "stability", "steadiness": "stability", "size": "size", "volume": "size",
                "volumes": "size", "capacity": "size", "capacity in litres": "size", "bulk": "size",
                "footprint": "footprint", "footprints": "footprint", "base area": "footprint", "base areas": "footprint",
                "width times depth": "footprint", "width x depth": "footprint", "bottom area": "footprint",
                "bottom areas": "footprint"}
_TN_RE = "|".join(sorted((re.escape(n).replace(r"\ ", r"\s+") for n in _TREND_NOUNS), key=len, reverse=True))
_T_UP = r"increase|increases|increasing|grow|grows|growing|rise|rises|rising|go up|goes up|going up"
_T_DOWN = r"decrease|decreases|decreasing|shrink|shrinks|shrinking|drop|drops|dropping|fall|falls|falling|go down|goes down"
_T_MODAL = r"(?:(?:should|must|will|has to|have to|needs to|need to|ought to|is to)\s+)?(?:keeps?\s+(?:on\s+)?)?"
_T_FILLER = r"(?:\s+(?:box by box|layer by layer|step by step|steadily|gradually|with each box|from box to box|each time))?"
_T_UPWARD = (r"as (?:you|we) go up(?: the (?:tower|stack|pile))?|as the (?:tower|stack|pile) (?:goes up|rises|grows)|"
             r"going up(?:wards?)?|upwards?|up the (?:tower|stack|pile)|towards? the top|from (?:the )?bottom to (?:the )?top")
_T_DOWNWARD = (r"as (?:you|we) go down(?: the (?:tower|stack|pile))?|going down(?:wards?)?|downwards?|down the (?:tower|stack|pile)|"
               r"towards? the bottom|from (?:the )?top to (?:the )?bottom")
_T_LEAD_UP = (r"going up(?:wards?)?(?: the (?:tower|stack))?|as (?:you|we) go up(?: the (?:tower|stack))?|moving up|"
              r"up the (?:tower|stack)|from the (?:bottom|floor|ground) up|(?:from )?bottom to top")
_T_LEAD_DOWN = (r"going down(?:wards?)?(?: the (?:tower|stack))?|as (?:you|we) go down(?: the (?:tower|stack))?|moving down|"
                r"down the (?:tower|stack)|from the top down|(?:from )?top to bottom")
_T_CORE = (r"(?:the\s+)?(?P<noun>" + _TN_RE + r")\s+" + _T_MODAL + r"(?:(?P<up>" + _T_UP + r")|(?P<down>" + _T_DOWN + r"))"
           + _T_FILLER)
_TREND_LEADING = re.compile(r"^\s*(?:(?P<lup>" + _T_LEAD_UP + r")|(?P<ldown>" + _T_LEAD_DOWN + r"))\s*[,:]\s*" + _T_CORE
                            + r"\s*[.!]?\s*$", re.I)
_TREND_TRAILING = re.compile(r"^\s*(?:(?:please\s+)?(?:arrange|stack|order|build|set up)\s+(?:them|it|the boxes|the tower|the stack)"
                             r"\s+so(?:\s+that)?\s+)?" + _T_CORE + r"\s+(?:(?P<tup>" + _T_UPWARD + r")|(?P<tdown>"
                             + _T_DOWNWARD + r"))\s*[.!]?\s*$", re.I)


def _trend_text(text: str) -> str:
    """A whole text that only says one property rises or falls along the tower, as the key's
    canonical name; any other text unchanged."""
    m = _TREND_LEADING.match(text) or _TREND_TRAILING.match(text)
    if m is None:
        return text
    key = _TREND_NOUNS[" ".join(m.group("noun").lower().split())]
    upward = bool(m.groupdict().get("lup") or m.groupdict().get("tup"))
    rises = m.group("up") is not None
    return f"{key} ascending" if rises == upward else key


def _comparative_of(word: str) -> bool:
    """Is ``word`` ("lighter", "more stable") a comparative of the lexicon?"""
    w = word.lower()
    if w.startswith(("more ", "less ")):
        return w.split(" ", 1)[1] in ADJECTIVES
    return w in ADJECTIVES and w.endswith("er")


def _plain_forms(text: str) -> str:
    """Say a few everyday forms as the grammar's own: "the boxes get lighter as you go up" is
    "lighter and lighter as you go up", "bottom to top, the boxes get roomier and roomier" the
    same upward, "remaining ties by footprint" is "then by footprint", "for same-weight boxes"
    is "for boxes of the same weight", "big to small by volume" is "big to small, by volume".
    Each form is rewritten only when its words are the lexicon's; otherwise it is left for the
    grammar to refuse.  A few forms refuse here: "everything else whatever" (a rule for some boxes),
    a trailing "whichever" (no direction), "remaining ties" before another tie rule."""
    def getting(m: re.Match) -> str:
        a, b = m.group(2), m.group(3) or m.group(2)
        if not (_comparative_of(a) and a.lower() == b.lower()):
            return m.group(0)
        return f"{m.group('lead')}{a} and {a} "

    def oriented(m: re.Match) -> str:
        a, b = m.group(2), m.group(3)
        if not (_comparative_of(a) and a.lower() == b.lower()):
            return m.group(0)
        return f"{a} and {a} as you go up"

    def further(m: re.Match) -> str:
        # only after a rule, and only as the last tie rule ("remaining" says it comes last)
        if re.search(r"\bties?\b|\btied\b|\btie-?break|\bequal|\bsame\b|\bmatch", m.string[m.end():], re.I):
            raise ReadError(f"cannot read preference {m.string!r}: {m.group(0).strip(' :')!r} comes before another "
                            f"tie rule; which is last? (try {EXAMPLES})")
        if not _named_in_order(m.string[:m.start()].lower()):
            return m.group(0)
        return " then" if m.group(1) else " then by"

    text = _trend_text(text)
    rest = _REST_ANY.search(text)
    if rest:
        raise ReadError(f"cannot read preference {text!r}: a rule for some of the boxes only ({rest.group(0)!r}) "
                        f"(try {EXAMPLES})")
    open_end = _OPEN_DIRECTION.search(text)
    if open_end:
        raise ReadError(f"cannot read preference {text!r}: {open_end.group(1)!r} leaves a direction open "
                        f"(try {EXAMPLES})")
    text = _REST_ON.sub("put", text)
    text = _INSIDE.sub(r"\1", text)
    text = _HAVE_ON_IT.sub(r"\g<who> \g<modal>sit under a \g<cmp> \g<what>", text)
    text = _oriented_trends(text)
    text = _GETTING_ORIENTED.sub(oriented, text)
    text = _GETTING.sub(getting, text)
    text = _TIE_FIRST.sub(lambda m: f"{m.group('rule')}; {m.group('tie')}", text)
    text = _NO_REL.sub(_no_relation, text)
    text = _FURTHER_TIES.sub(further, text)
    text = _KEYED_TIES.sub(_keyed_ties, text)
    text = _SAME_NOUN.sub(lambda m: f"{m.group(1)} {m.group(3)} of the same {m.group(2)}", text)
    return _RANGE_BY.sub(lambda m: f"{m.group(1)} to {m.group(2)}, by {m.group(3)}"
                         if m.group(1).lower() in ADJECTIVES and m.group(2).lower() in ADJECTIVES else m.group(0), text)


def read_preference(text: str) -> list[Reading]:
    """The keys and directions ``text`` asks for, in order; :class:`ReadError` otherwise.
    Tie-break clauses ("...; if two weigh the same, the sturdier one lower") and a dismissed key
    ("ignore the weight; ...") are read part by part (:func:`_composed`)."""
    check_text(text)
    text = _unnumbered(one_line(text))
    from .code_forms import code_problem, read_code

    coded = read_code(text)
    if coded is not None:  # "sorted(boxes, key=lambda b: b.volume)  # [0] = floor", "ORDER BY mass DESC"
        return coded
    from .top_down import read_top_down

    listed = read_top_down(text)
    if listed is not None:  # "from the top down: lightest first, then heavier, the heaviest on the floor"
        return listed
    retracted = _RETRACTED.split(text)
    if len(retracted) > 1 and _has_key_words(retracted[0].lower()):
        # "Heaviest at the bottom. Actually, no: lightest at the bottom": the rule said last stands,
        # and it must read on its own
        last = retracted[-1].strip(" ,.;:!-\u2013\u2014")
        try:
            return read_preference(last)
        except ReadError as exc:
            raise ReadError(f"cannot read preference {text!r}: a rule is taken back, and what follows "
                            f"does not read on its own ({str(exc).split(': ', 1)[-1]})") from None
    try:
        return _read_whole(text)
    except ReadError:
        if (why := code_problem(text)) is not None:  # a sort in code: say what it lacks
            raise ReadError(f"cannot read preference {text!r}: {why}") from None
        from .top_down import read_bottom_up

        listed = read_bottom_up(text)
        if listed is not None:  # "from the bottom up: heaviest, next heaviest, ..., the lightest"
            return listed
        raise


def _read_whole(text: str) -> list[Reading]:
    """:func:`read_preference` of a text on one line that is neither code nor a top-down list."""
    said = text
    declared = _declared_order(text)
    if declared is not None:  # "Weight trumps size. Heaviest at the bottom, then bigger lower."
        keys, rest = declared
        try:
            readings = read_preference(rest)
        except ReadError as exc:
            raise ReadError(str(exc).replace(repr(rest), repr(said), 1)) from None
        if [r.key for r in readings] != keys:
            raise ReadError(f"cannot read preference {said!r}: the rules after it do not follow the order "
                            f"{' > '.join(keys)} that its first sentence gives (try {EXAMPLES})")
        return readings
    text = _only_for_ties(_plain_forms(_key_phrases(_arrows(text))))
    check_text(text)
    text = _TRAILING_ORIENT.sub(r"\g<orient>, \g<range>", text.strip())
    text = _leading_orient(text)
    if text == said:
        return _read_preference(text)
    try:
        return _read_preference(text)
    except ReadError as exc:  # the user's own words in the message, not the rewritten ones
        raise ReadError(str(exc).replace(repr(text), repr(said), 1)) from None


#: adjectives whose comparative is "-er": "more heavy boxes", "most sturdy boxes" count boxes
#: ("more of the heavy boxes"), where "more stable boxes" compares
_SYNTHETIC = ("heavy|hefty|weighty|light|big|large|bulky|chunky|roomy|small|tiny|little|huge|wide|broad|narrow|"
              "skinny|slender|sturdy|steady|wobbly|shaky|loose|noisy|rattly|sloshy|shifty|firm|stout")
_BOX_NOUN = r"(?:box|boxes|one|ones|crate|crates|carton|cartons|item|items|package|packages|parcel|parcels|container|containers)"
_ADJ_RE = "|".join(sorted((re.escape(w) for w in ADJECTIVES), key=len, reverse=True))
_SIZE_ADJ_RE = "|".join(sorted((re.escape(w) for w, (k, _) in ADJECTIVES.items() if k in ("size", "footprint")),
                               key=len, reverse=True))

#: (pattern, reason): words that limit a rule to some boxes, to one box, to another stack or to
#: something other than the order, or that report instead of asking.  Each refuses, whatever the
#: rest of the text says (found by the session-13 reviews: all were read as a whole order)
_CMP_ADJ_RE = "|".join(sorted((re.escape(w) for w in ADJECTIVES if w.endswith("er")), key=len, reverse=True))
_SUBJECT = (r"(?:we|you|i|he|she|the robot|this robot|that robot|the other robot|the other one|the last robot|the previous robot|the new robot|the operator|the arm|someone|somebody|"
            r"my colleague|the crew|the team|the last shift|the stack|the tower|the pile|the boxes)")
_SCOPE_REFUSALS = [(re.compile(p), why) for p, why in (
    (rf"(?<!\bthe )\b(?:more|most|fewer|fewest)\s+(?:{_SYNTHETIC})\s+{_BOX_NOUN}\b", "'{0}' may count boxes (more of them) rather than compare them"),
    (rf"\bfew(?:er|est)\s+(?:of\s+(?:the\s+)?)?(?:[a-z-]+\s+)?{_BOX_NOUN}\b", "'{0}' counts boxes"),
    (r"\bheavily\b", "'heavily' may mean 'a lot', not weight"),
    # "the tower you built has ...": a stack someone made, described (the past tense, or "has/is")
    (r"\b(?:the|this|that|your|our|my)\s+(?:tower|stack|pile|column|heap)\s+(?:(?:that|which)\s+)?(?:you|we|i|they|he|she|it|the robot|someone)\s+"
     r"(?:built|made|stacked|piled|did|set up|put together|left|have built|'ve built|just built)\b",
     "'{0}' describes a stack someone made, not what to do"),
    (r"\b(?:have|has|had|having|'ve|is|are|was|were)\s+(?:(?:not|already|now|just|all|finally)\s+)?(?:settled|unsettled)\b(?!\s+(?:by|with|using|on|through)\b)",
     "'{0}' says what happened to the boxes, not how their contents lie"),
    (rf"\bheavy\s+(?:slosh(?:ing)?|clatter(?:ing)?|rattl(?:e|es|ing)|shak(?:e|ing)|wobbl(?:e|ing)|movement|noise|shifting|vibrations?|use|duty)\b"
     rf"(?!\s+(?:[a-z-]+\s+)?{_BOX_NOUN}\b)",
     "'{0}' is not about weight"),
    (r"\blight(?:s|ing|ed)\s+up\b|\blight\s+up\s+(?:the|a|my|your|this|that|it|them)\b|\b(?:more|less|most|least|need|needs|some|enough|low|dim|bright|poor|good|bad|daylight)\s+light\b(?!\s*(?:-|,)?\s*(?:[a-z'-]+\s+)?"
     + _BOX_NOUN + r"\b)|\blights?\s+(?:stays?|turns?|switch\w*|goes|go|is|are)\s+(?:on|off|low|dim|bright)\b"
     r"|\b(?:in|with|under)\s+the\s+light\b(?!\s*(?:-|,)?\s*(?:[a-z'-]+\s+)?" + _BOX_NOUN + r"\b)|\b(?:a|the)\s+(?:(?:small|little|big|bright|dim|lamp)\s+)?light\s*(?:$|[,;.]|\b(?:on|at|in|near|up|above|over|under|below)\b)|\blamps?\b|\bbulbs?\b",
     "'{0}' may be about lighting, not weight"),
    (rf"(?:(?<!\beach )(?<!\bevery )(?<!\bthe )\bone|\bthese|\bthose|\bother|\banother|\bevery other|\bany other|\bno other)\s+(?:of\s+(?:the\s+)?)?(?:very\s+)?(?:{_ADJ_RE})\b(?!-)"
     rf"|(?:^|[,;.:]\s*|\b(?:put|place|set|stack|move|take|keep|leave|use|get|grab|pick|on|onto|under|below|above|over|beneath|with|for|of|is|be)\s+)(?:this|that)\s+(?:very\s+)?(?:{_ADJ_RE})\s+{_BOX_NOUN}\b",
     "'{0}' picks out some of the boxes, not an order of all of them"),
    (rf"(?:^|[,;:.]\s*|\b(?:put|place|set|stack|start with|end with|finish with|begin with)\s+)an?\s+(?:{_ADJ_RE})\s+{_BOX_NOUN}"
     r"(?![^,;.]*\b(?:on|onto|above|below|under|beneath|underneath|over|atop|of)\s+(?:a|an|any|one)\b)\s+"
     r"(?:at|on|goes|go|first|last|underneath|beneath|below|above|up|down|should|carries|carry|supports?|holds?)\b",
     "'{0}' is about one box, not an order of all of them"),
    (r"\b(?:start|end|finish|begin)\s+with\s+an?\b", "'{0}' names one box, not an order"),
    (rf"\b(?:the|a)\s+(?:first|last)\s+(?:(?:{_ADJ_RE})\b|{_BOX_NOUN}\b(?!\s+(?:you|we|i|to|placed|stacked|put|set|laid|going|should|must|is|has|needs|ought)\b))"
     r"|\b(?:first|last)\s+of\s+(?:the|those|these|them)\b",
     "'{0}' names one box, not a position in the order"),
    # two particular boxes: "the heavy box goes under the light box", "put the small one on the big one"
    (r"\bthe\s+(?![^,;.]*\b(?:" + _CMP_ADJ_RE + r"|more|less)\b)(?:[a-z-]+\s+)?(?:box|one|crate|carton|item|package|parcel|container)\b[^,;.]*?\b(?:on|onto|under|below|above|over|beneath|underneath|on top of|atop)\s+"
     r"the\s+(?:[a-z-]+\s+)?(?:box|one|crate|carton|item|package|parcel|container)\b",
     "'{0}' places one box on another, not an order of all of them"),
    (rf"(?<!\bfrom the )(?<!\bat the )(?<!\bto the )\b(?:{_ADJ_RE})\s+ends?\b(?!\s+(?:up|with))", "'{0}' is about which way a box is turned"),
    (r"\b(?:floor|ground|base|bottom|table|pallet)\s+(?:which|that)\s+(?:is|are)\b|\b(?:floor|ground|table|pallet|surface|shelf|deck)\s+(?:being|is|was|seems|looks)\b"
     rf"|\b(?:with|on|given|having)\s+(?:a|the|an)\s+(?:very\s+)?(?!(?:[a-z]+est|most|least)\b)(?:{_ADJ_RE})\s+(?:floor|ground|table|pallet|surface|shelf|deck)\b(?!\s+(?:area|space)\b)",
     "'{0}' describes the floor, not a box"),
    (rf"\b(?:{_SIZE_ADJ_RE})\s+(?:objects?|parts|pieces|contents?|products|articles|toys|tools|books)\b"
     rf"|\b(?:with|of|containing|holding|contains?|full of|filled with)\s+(?:the\s+|a\s+|an\s+|some\s+)?(?:{_SIZE_ADJ_RE})\s+(?:items?|things?|stuff|goods)\b"
     rf"|\b(?:containing|holding|contains?|full of|filled with)\s+(?:the\s+|some\s+)?(?:{_SIZE_ADJ_RE})\s+ones\b"
     rf"|\b(?:{_ADJ_RE}|much|a lot|lots|nothing|something|more|less)\s+(?:(?:ones|things|stuff|items)\s+)?(?:in|inside)\s+(?:them|it)\b|\b(?:{_SIZE_ADJ_RE})-(?:items?|things?|contents?|stuff)\b",
     "'{0}' is about what is inside a box, not the box's own size"),
    (rf"\b(?!rest\b)(?:[a-z]+est|most\s+[a-z-]+|least\s+[a-z-]+)\s+of\s+(?:the|those|these|all\s+the)\b(?!\s*(?:boxes|lot|bunch|pile|stack|tower|crates|cartons|packages|parcels|items|ones)\b)"
     r"|\bof\s+(?:those|these)\b(?!\s+(?:that|which|who|with|whose)\b)"
     rf"|\b(?:[a-z]+est|most\s+[a-z-]+|least\s+[a-z-]+)\s+of\s+(?:all\s+)?(?:the\s+)?(?:{_ADJ_RE})\s+{_BOX_NOUN}\b",
     "'{0}' limits the rule to some of the boxes"),
    (rf"\b(?:[a-z]+est|most\s+[a-z-]+|least\s+[a-z-]+)\s+(?:{_ADJ_RE})\s+{_BOX_NOUN}\b",
     "'{0}' limits one key to the boxes of another"),
    (rf"(?:^|[,;.]\s*)(?:{_ADJ_RE})\s+{_BOX_NOUN}\s*:(?!\s*(?:the\s+)?(?:bottom|top|low|high|lower|higher|up|down|underneath|base)\b)",
     "'{0}' limits the rule to some of the boxes"),
    (rf"\b(?:boxes|crates|cartons|packages|parcels|bags|bins)\s+of\s+(?:{_ADJ_RE})\s+(?:ones|things|items|stuff)\b",
     "'{0}' is about what is inside a box, not the box's own size"),
    (rf"\b(?:floor|ground|table|pallet|surface)\s+(?:(?:is|being|was|seems|looks)\s+)?(?:very\s+)?(?:{_ADJ_RE})\b"
     rf"|(?<!\bmost )(?<!\bleast )(?<!\bmore )(?<!\bless )\b(?:{_ADJ_RE})\s+(?:floor|ground|table|pallet|surface)\b(?!\s+(?:space|area|footprint|print)\b)",
     "'{0}' describes the floor, not a box"),
    (r"\b(?:in|on|for)\s+one\s+(?:stack|tower|pile|row)\b|(?:^|[,;.]\s*)(?:each|every)\s+(?:layer|row|level|tier)\b(?!\s+(?:is\s+|should\s+be\s+)?(?:[a-z]+er|more|less)\b)",
     "'{0}' may be about another stack or a case not said"),
    (rf"\bas\s+(?:{_ADJ_RE})\s+as\b(?!\s+(?:possible|you can|can be|each other|one another)\b)", "'{0}' compares boxes with something else"),
    (r"\b(?:other|next|another|their|its|that|those|these|which)\s+(?:towers?|stacks?|piles?|robots?|cases?|loads?|pallets?|shelf|shelves)\b"
     r"|\b(?:for|in|on|with)\s+(?:those|that|these)\b(?:\s+" + _BOX_NOUN + r")?\s*[,:]|\bin\s+(?:that|which|these|those|some|most|many)\s+cases?\b"
     r"|\b(?:towers?|stacks?|piles?|rows?|columns?)\s+(?:nearest|closest|near|close|closer|farthest|furthest|far|further|on the left|on the right|by the)\b"
     r"|\b(?:near|nearer|nearest|closest|closer|far|farther|farthest|further|left|right|front|back|first|second|third|last|new|old)\s+(?:towers?|stacks?|piles?|rows?|columns?)\b"
     r"|\bone of the (?:towers|stacks|piles|rows)\b|\b(?:in|for|within|on)\s+(?:each|every)\s+(?:layer|row|level|tier|shelf|column)\b|\b(?:per)\s+(?:layer|row|level|tier|shelf|column)\b",
     "'{0}' may be about another stack or a case not said"),
    (r"\bnow and then\b|\bby then\b|\bby now\b|\b(?:and )?then\s*$|\bat first\b|\bup next\b|\bas (?:above|below)\b|(?<!make it )(?<!keep it )(?<!the stack )(?<!the tower )(?<!the pile )\b(?:top|bottom)[ -]?heavy\b"
     r"|\b(?:in\s+)?(?:any|no particular|whatever|random)\s+order\b|\brandom(?:ly)?\b|\brows? of\b"
     r"|\b(?:the\s+)?(?:rest|others|remaining ones|remainder)\b[^,;.]*\b(?:whatever|however|as you (?:please|want|like|wish)|as they come|as (?:they|it) (?:are|is|comes?|lies?|stands?)|as is|any ?how|anywhere|any way|doesn't matter|don't care)\b"
     r"|\b(?:in case|considering|now that|given that|seeing that|seeing as|assuming|suppose|supposing)\s+(?:the|a|an|this|that|it|we|you|they|there)\b",
     "'{0}' is not read"),
    (r"(?:^|[;,.!?]\s*)(?:they|he|she|who|whoever|which|people|everyone|somebody|someone|the other robot)\s+(?!should\b|must\b|go\b|belong\b|need\b|have to\b|can\b|all\b|are all\b|'re all\b|'ll\b|will\b|weigh\b|come\b)",
     "'{0}' reports or asks what someone does, not what to do"),
    (r"(?:^|[;,.!?]\s*)you\s+(?:always|keep|usually|generally|often|sometimes|ever|never|put|want|stack|place|placed|did|do|are|were|just)\b"
     r"|\b(?:would|could|can|will|do|did|should)\s+you\s+(?:ever|generally|usually|normally|typically)\b"
     r"|(?:^|[;,.!?]\s*)(?:i'm|i am|i was|i've|i have|i)\s+(?:putting|stacking|placing|always|usually|put|stacked|placed|keep|kept)\b"
     rf"|(?:^|[;,.!?]\s*){_SUBJECT}\s+(?:(?:always|usually|often|sometimes|just|already|still|kept|keeps|keep|now)\s+)?"
     r"(?:(?!need\b|proceed\b|exceed\b|succeed\b)[a-z]+ed|laid|put|puts|kept|had|has|have|was|were|is|are|am|'re|'s|would(?!\s+(?:like|prefer|rather|love)\b)|will|must have|should have|could have|might|stacks|places|sorts|orders|lays|keeps|ends|tends|"
     r"builds|built|piles|loads|arranges|sets|made|makes|got|did)\b(?!\s+(?:to\s+)?(?:be\s+)?(?:go|goes|sorted|ordered|placed|stacked|put|arranged|built)\s+(?:so|such|with|by)\b)"
     r"|(?:^|[;,.!?]\s*)it\s+(?:(?:always|usually|often|just|already|still|kept|keeps)\s+)?(?:puts|put|sets|stacks|places|sorts|piles|loads|stacked|placed|sorted|piled|loaded|laid|kept|"
     r"has been|had been|(?:is|was) (?:putting|stacking|placing|piling|loading|sorting)|did|would (?:put|stack|place|pile|load|sort|always|usually|never))\b"
     r"|\b(?:must|should|would|could|might|may) have\s+(?:been|[a-z]+ed|put|laid|kept|set|built)\b",
     "'{0}' reports or asks what someone does, not what to do"),
    (r"\b(?:is|are|was|were|'re|'s)\s+(?:down|up)\b(?!\s+(?:low|high|top|here|there|the)\b)", "'{0}' says where boxes are, not where to put them"),
    (r"^\s*(?:up|down)\s+with\b|\bclose\s+up\b|\buse\s+(?:up\s+)?(?:the\s+)?(?:[a-z-]+\s+)?(?:boxes|ones)\s+up\b(?!\s+top\b)"
     r"|\btake\s+(?:the\s+)?(?:[a-z-]+\s+)?(?:boxes|ones|box|one)\s+(?:up|down|off|out)\b(?!\s+(?:top|to the)\b)|\bmove\s+(?:the\s+)?(?:[a-z-]+\s+)?(?:boxes|ones)\s+over\b"
     r"|\b(?:over|up|down|out|back)\s+(?:by|near|toward|towards|close|next|beside|against|there|here)\b"
     r"|\b(?:pile|heap|box|build|stack|load|lift|pick|stock|fill|bundle|wrap|tie|line)\s+(?:(?:it|them|everything)|the\s+(?:[a-z-]+\s+)?(?:boxes|ones|box|one))\s+up\b(?!\s+(?:top|high|on|there)\b)"
     r"|\bnarrow\s+(?:it\s+|them\s+|things\s+)?down\b",
     "'{0}' is not read as a place in the stack"),
)]


#: where boxes are, or how a stack was built: a state, not a request, unless a word of wanting
#: or obliging comes before it in its clause ("make sure the heavy boxes are at the bottom")
_STATE = re.compile(
    r"\b(?:is|are|was|were|'re|have been|has been|had been|been|(?:always|usually|often|keeps?) end(?:s|ing)? up|ended up|lay|lie|lies|sat)\s+"
    r"(?:now\s+|already\s+|still\s+|currently\s+|always\s+|all\s+)?(?:on|at|up|down|in|near)\s+(?:the\s+)?(?:very\s+)?(?:top|bottom|base|foot)\b"
    r"|\b(?:(?:was|were|has been|have been|had been|got)\s+|(?:is|are|'re)\s+(?:already|now|currently)\s+)(?:stacked|built|piled|arranged|sorted|ordered|made|placed|loaded|laid)\b"
    r"|\b(?:is|are|'re)\s+(?:stacked|built|piled|made|loaded)\s+(?:up\s+)?with\b"
    r"|\b(?:stack|tower|pile|it)\s+(?:has|had|consists?|consisted|contains?|holds|shows?|looks)\b(?!\s+to\b)")
_WANTING = re.compile(r"\b(?:should|must|shall|make sure|makes sure|ensure|ensures|so that|such that|see that|see to it|want|wants|need|needs|"
                      r"has to|have to|ought|to be|would like|'d like|prefer|please|let|can|could|will|has got to|have got to|never|always|"
                      r"only|if|when|whenever|where|unless|until|as long as|so|ideally|preferably|than|whatever|whichever)\b")


def _state_said(low: str) -> re.Match | None:
    """The first state ("the heavy boxes are on top", "this stack has ...") said with no word of
    wanting before it in its clause."""
    for m in _STATE.finditer(low):
        cuts = [c.end() for c in re.finditer(r"[,;.:!?]", low[:m.start()])]
        clause = low[cuts[-1] if cuts else 0:m.start()]
        if not _WANTING.search(clause):
            return m
    return None


#: a place said relative to a pronoun ("the heavy ones under them", "the biggest above that")
_PRONOUN_PLACE = re.compile(
    r"\b(?:above|below|over|under|beneath|underneath|on top of|atop|onto|on)\s+(?:(?:them|those|these)\b(?!\s+(?:that|which|who|with|whose)\b)|it|which|"
    r"(?:that|this)(?:\s+one)?\b(?!\s+(?:box|boxes|crate|crates|stack|pile|tower|pallet|shelf|table|floor|note|order|way|"
    r"rule|side|level|layer|row|case|point|end)\b))")
_CLAUSE_BREAK = re.compile(r"[,;.:]|\band\b|\bbut\b|\bwhile\b|\bwhereas\b")


def _keys_named(s: str) -> set[str]:
    """The keys whose adjectives or nouns ``s`` uses."""
    return set(_named_in_order(s))


def _pronoun_place(low: str) -> re.Match | None:
    """The first place said relative to a pronoun that does not refer to the clause before it
    about the same single key: "light ones on top, heavy ones under them" reads (one key on both
    sides), "the heaviest at the bottom, and the biggest above that" (which box is 'that'?) and
    "the heavy box goes below it" do not.  "Than the one below it" compares neighbours (read
    elsewhere) and passes."""
    for m in _PRONOUN_PLACE.finditer(low):
        if re.search(r"(?:\b(?:the|a|each|every)\s+(?:one|box|crate|carton|parcel|package|item)|\bwhat(?:ever|soever)?(?:\s+box)?\s+is)"
                     r"(?:\s+(?:right|directly|just|immediately))?\s*$", low[:m.start()]):
            continue
        if re.search(r"\bthan\s+the\s+(?:one|box|crate|carton|parcel|package|item)\s+(?:(?:that|which)\s+)?(?:is\s+)?"
                     rf"{_ON_IT_VERB}\s*$", low[:m.start()]):
            continue  # "than the box sitting on it": the neighbour above, compared (read elsewhere)
        if m.group(0) == "on top of that" and re.search(r"(?:^|[,;.]|\band)\s*$", low[:m.start()]):
            continue  # "heaviest at the bottom, on top of that the sturdiest lower": "moreover"
        cuts = [c.end() for c in _CLAUSE_BREAK.finditer(low, 0, m.start())]
        start = cuts[-1] if cuts else 0
        after = _CLAUSE_BREAK.search(low, m.end())
        here = _keys_named(low[start:after.start() if after else len(low)])
        # the nearest clause before it that names a key
        prev, bounds = set(), [0] + cuts
        for a, b in reversed(list(zip(bounds, bounds[1:]))):
            prev = _keys_named(low[a:b])
            if prev:
                break
        if len(here) == 1 and here == prev:
            continue
        return m
    return None


_KEY_NOUN_RE = (r"(?:the\s+|its\s+|their\s+|a\s+box's\s+)?(?:weights?|mass|heft|kilos|kg|stability|steadiness|sturdiness|"
                r"sizes?|volumes?|bulk|capacity|footprints?|base\s+areas?|floor\s+space|bases?)")
#: words that rank a key above the others ("size takes priority", "weight comes first", "above
#: all", "first of all"), and self-corrections ("actually", "scratch that")
_PRIORITY_MARK = re.compile(
    r"\b(?:takes?|taking|took|gets?|given|has|have|having)\s+(?:the\s+)?(?:top\s+|first\s+|highest\s+|absolute\s+)?(?:priority|precedence)\b"
    r"|\b(?:is|are|'s)\s+(?:the\s+|my\s+|our\s+)?(?:top\s+|first\s+|main\s+|highest\s+|biggest\s+|real\s+)?(?:priority|main\s+thing|most\s+important)\b"
    r"|\b(?:matters?|counts?|decides?)\s+(?:the\s+)?(?:most|more|first|above\s+all|before\s+anything)\b"
    r"|\b(?:comes?|goes?|ranks?|is|are)\s+(?:before|ahead\s+of|above)\s+(?:anything|everything|all)\b"
    r"|\b(?:most|more)\s+important(?:ly)?\b|\bfirst\s+of\s+all\b|\babove\s+all\b|\bfirst\s+and\s+foremost\b|\bforemost\b"
    r"|\b(?:primarily|mainly|chiefly|principally|predominantly)\b|\b(?:sort|order|rank|stack|arrange)\s+(?:them\s+|the\s+boxes\s+)?first\s+by\b"
    rf"|{_KEY_NOUN_RE}\s+(?:(?:comes?|goes?|is|was|decides?|wins?)\s+)?first\b"
    r"|\bactually\b|\bscratch\s+that\b|\bi\s+mean\b|\bon\s+second\s+thoughts?\b|\bcorrection\b|\bno\s+wait\b")
_TIE_HINT = re.compile(r"\b(?:same|equal|equally|tie|ties|tied|tying|identical|match|matching|similar|alike)\b")


_PUNCT = re.compile(r"[,;.:!?()+&/]|\s-+\s|\b(?:and|then|but|though|although|while|whereas|plus)\b")


def _named_in_order(s: str) -> list[str]:
    """The keys ``s`` names, in the order it first names them (no word is both an adjective and a
    noun of the lexicon)."""
    words = re.findall(r"[a-z][a-z'-]*", _BASE_ADJ.sub(_base_adjective, s).replace("base area", "basearea"))
    keys = [ADJECTIVES[w][0] if w in ADJECTIVES else NOUNS[w] for w in words if w in ADJECTIVES or w in NOUNS]
    return list(dict.fromkeys(keys))


def _priority_guard(low: str) -> re.Match | None:
    """The first priority word that puts a key first after another key was named first:
    "heaviest at the bottom, though size takes priority" (mention order or the priority word?),
    "biggest lowest and heaviest lowest; weight comes first".  A priority word in the first clause
    that names a key, one for the key named first anyway, one inside a tie-break ("if two weigh
    the same, size takes priority, ...") and "then X first" (the next key) pass."""
    # "not by size. by stability first, ...": a key set aside is not named first
    said = re.sub(r"(?:^|(?<=[.;!?]))\s*(?:not|don't|do not|never|forget|ignore)\s+(?:sort\s+|stack\s+|order\s+|go\s+)?(?:by\s+)?[^.;!?]*",
                  " ", low)
    named = _named_in_order(said)
    if len(named) < 2:
        return None
    for m in _PRIORITY_MARK.finditer(said):
        word = m.group(0)
        fix = word.startswith(("actually", "scratch", "i mean", "on second", "correction", "no wait"))
        cuts = [c.end() for c in _PUNCT.finditer(said, 0, m.start())]
        start = cuts[-1] if cuts else 0
        after = _PUNCT.search(said, m.end())
        clause = said[start:after.start() if after else len(said)]
        before = _keys_named(said[:start])
        if not before and not fix:
            continue
        sentence = re.split(r"[;.!?]", said[:m.start()])[-1]
        if _TIE_HINT.search(sentence) and not fix:
            continue
        own = _named_in_order(clause)
        if not fix and len(own) == 1 and own[0] == named[0]:
            continue
        if not fix and re.search(r"\b(?:then|next|after\s+that|second(?:ly)?|third(?:ly)?)\s*[,:]?\s*$", said[:start]) and \
                re.fullmatch(rf"{_KEY_NOUN_RE}\s+first", word):
            continue
        return m
    return None


#: the guards that find a word or construction the reader cannot place, and what each refusal says
_GUARDS = ((_state_said, "{0!r} says how boxes are, not how to stack them (try {1})"),
           (_priority_guard, "{0!r} ranks a key after others were named; which comes first? (say the keys in order, e.g. {1})"),
           (_pronoun_place, "{0!r} places boxes relative to other boxes, not in the stack (try {1})"))


def _scope_guard(text: str) -> None:
    """ReadError when the text limits its rule to some boxes, reports or states instead of asking,
    ranks keys against their mention order, or places boxes relative to a pronoun."""
    low = " ".join(text.lower().replace("\u2019", "'").replace("\u2018", "'").split())
    for pat, why in _SCOPE_REFUSALS:
        m = pat.search(low)
        if m:
            raise ReadError(f"cannot read preference {text!r}: {why.format(m.group(0).strip(' ,;:.!?'))} "
                            f"(try {EXAMPLES})")
    for guard, why in _GUARDS:
        m = guard(low)
        if m:
            raise ReadError(f"cannot read preference {text!r}: {why.format(m.group(0), EXAMPLES)}")


def _read_preference(text: str) -> list[Reading]:
    _scope_guard(text)
    pyramid = _PYRAMID.search(text.lower())
    if pyramid:
        return _pyramid(text, pyramid)
    neighbour = _neighbour_rule(text)
    if neighbour is not None:
        return neighbour
    restated = _negation_restated(text)
    if restated is not None:
        return restated
    composed = _composed(text)
    if composed is not None:
        return composed
    t = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("\u2014", ", ").replace("\u2013", ", ")
    t = t.strip().rstrip(".!")
    # "from the top: lightest first, ...", "looking down from above: ...", "reading the tower
    # downward: ...": an orientation said alone before a colon counts the boxes from the top
    t = _LEADING_TOP.sub("top to bottom:", t)
    # "sort key = volume, desc", "key: weight": what to sort by
    t = re.sub(r"^(?:(?:the )?sort(?:ing)? )?key\s*(?:=|:)\s*(?=[a-z])", "sort by ", t)
    t = re.sub(r"(?<=[,;:(]\s)(asc|desc)\b(?=\s*(?:[,;:)]|$))", lambda m: m.group(1) + "ending", t)
    # "index 0 = floor", "position 1 is the floor", "floor = first": the list starts at the bottom
    t = re.sub(r"\b(?:(?:index|position|slot|element|item|entry) (?:0|1|zero|one)|first (?:entry|element|item|position))"
               r"\s*(?:=|==|is)\s*(?:the\s+)?(?:floor|bottom|ground)\b"
               r"|\b(?:the\s+)?(?:floor|bottom|ground)\s*(?:=|==|is)\s*(?:(?:index|position|slot|element|item|entry) (?:0|1|zero|one)|first)\b",
               "bottom first", t)
    # "top = heaviest box, bottom = lightest": "=" after a place is a label
    t = re.sub(r"(^|[;,.]\s*)((?:the\s+)?(?:bottom|top|floor|ground)(?: box| layer| level| row| tier)?)\s*=\s*", r"\1\2: ", t)
    # "floor first", "floor to top", "top to the ground": the floor is the bottom
    t = re.sub(r"(?<!the )(?<!a )\b(?:floor|ground)(?:[- ]level)?[- ]first\b", "bottom first", t)
    t = re.sub(r"\b(?:floor|ground)(?:[- ]level)?(?=\s*(?:to|->|\u2192)\s*(?:the\s+)?top\b)", "bottom", t)
    t = re.sub(r"\b(top\s*(?:to|->|\u2192)\s*(?:the\s+)?)(?:floor|ground)\b", r"\1bottom", t)
    if re.search(r"\b(?:for|among) (?:all )?(?:the )?(?:others|rest|remaining(?: boxes| ones)?|other boxes|other ones)\b"
                 r"|\bfor everything else\b", t):
        # "heaviest at the bottom; for the others, widest lower": a rule for some boxes only
        raise ReadError(f"cannot read preference {text!r}: a rule for some of the boxes only (try {EXAMPLES})")
    # "bottom area", "table area", "floor area": the base area (the footprint)
    t = re.sub(r"\b(?:bottom|table|floor|ground|footprint|contact)(?: surface)? area\b", "base area", t)
    t = _REQUEST_QUESTION.sub(r"\1", t)
    # "biggest at the bottom, working up to the smallest": the other end on top
    def up_to(m):
        # only the other end of the key before it ("biggest ..., working up to the smallest")
        end = ADJECTIVES.get(m.group(1).split()[1])
        before = [ADJECTIVES[w] for w in re.findall(r"[a-z][a-z'-]*", re.split(r"[;:.]", m.string[:m.start()])[-1])
                  if w in ADJECTIVES]
        if end is None or not before or before[-1][0] != end[0] or before[-1][1] == end[1]:
            return m.group(0)
        return f", {m.group(1)} on top"
    t = re.sub(r"(?:,\s*|\s+)(?:and\s+)?(?:then\s+)?(?:work|works|working|go|going|move|moving|build|building)(?:\s+(?:your|their|its|the)\s+way)?\s+up\s+to\s+"
               r"(the\s+[a-z-]+(?:\s+(?:one|ones|box|boxes))?)\s*(?=[,;.]|$)", up_to, t)
    # "put the large boxes down first", "the weightiest go down first": placed first is the bottom,
    # which "down" says already (unless an orientation elsewhere says where counting starts)
    if not _ORIENT_CUE.search(re.sub(r"\b(?:go|goes|went|going) down first\b", " ", t)):
        t = re.sub(r"\b(go|goes|went|put|place|placed|set|lay|laid|stack|stacked)((?: [a-z'-]+){0,6}?) down first\b",
                   r"\1\2 down", t)
    _interjection(t, text)
    # "the boxes that take the most weight": the load a box bears, not its weight
    if re.search(r"\b(?:take|takes|taking|took|get|gets|getting|got|carry|carries|carrying|bear|bears|bearing|hold|holds|"
                 r"holding|support|supports|supporting|handle|handles|withstand|withstands)\s+(?:the\s+)?"
                 r"(?:most|least|more|less|much|a lot of|lots of)\s+(?:weight|mass|kilos|kg|load|pressure)\b", t):
        raise ReadError(f"cannot read preference {text!r}: the weight a box takes or bears is a load, not its own "
                        f"weight (try {EXAMPLES})")
    # "stack steady, ...", "put them down steady": how to stack, not which box goes where
    how = re.search(r"\b(?:stack|stacked|stacking|place|placed|build|built|put (?:them|it|everything)(?: down)?|"
                    r"set (?:them|it)(?: down)?|lay (?:them|it)(?: down)?)\s+([a-z-]+)\s*(?:[,;:.!]|-|$)", t)
    if how and how.group(1) in ADJECTIVES:
        raise ReadError(f"cannot read preference {text!r}: {how.group(0).strip(' ,;:.!-')!r} says how to stack, "
                        f"not which box goes where (try {EXAMPLES})")
    t = _courtesy(t)
    # "the next largest above it": a sequence said box by box, not a connective
    if re.search(r"\b(?:the )?next (?:[a-z]+est|most|least)\b", t):
        raise ReadError(f"cannot read preference {text!r}: 'the next ...' box by box is not read (try {EXAMPLES})")
    # "next" is a connective ("heaviest first, next the sturdiest"); "next to" never is
    t = re.sub(r"\bnext to\b", "beside", t)
    t = _restated(t, text)
    try:
        t = _sections(t)
    except _Refuse as exc:
        raise ReadError(f"cannot read preference {text!r}: {exc} (try {EXAMPLES})") from None
    t = _footprint_guard(t, text)
    _orientation_guard(t, text)
    t = re.sub(r"[()\"]", " ", t)
    t = re.sub(r"\.\s+(?=[a-z])", "; ", t)  # "heaviest at the bottom. lightest on top"
    # "bottom layer: the heaviest; top: the lightest": a label, before ":" becomes a clause break
    t = _REQUEST_QUESTION.sub(r"\1", t)
    if re.search(r"\d", t):
        raise ReadError(f"cannot read preference {text!r}: numbers are not read (try {EXAMPLES})")

    def label(m):
        # the label's position goes to each part of its list, up to a "then" (after it comes the
        # next key, which the label does not place: "top: the lightest, then footprint ascending")
        parts = [p.strip() for p in re.split(r",", m.group(3)) if p.strip()]
        out, placed = [], True
        for p in parts:
            placed = placed and not re.match(r"(?:and )?(?:then|after that|next|followed by|finally)\b", p)
            out.append(f"{p} at the {m.group(2)}" if placed else p)
        return m.group(1) + ", ".join(out)
    # "floor: the heaviest" is a bottom label; "middle: medium" between two labels says nothing more
    t = re.sub(r"(^|[;,]\s*)(?:the )?(?:floor|ground)(?: layer| level)?\s*:", r"\1bottom:", t)
    t = re.sub(r"(?:^|[;,])\s*(?:the )?(?:middle|mid|centre|center|halfway(?: up)?)(?: layer| level| row| tier| section)?\s*:\s*"
               r"(?:the )?(?:medium|mid|middling|average|moderate|in between|in-between)(?:[ -](?:size|sized|weight|weights|"
               r"weighted|ones|boxes|base|bases|volume|footprint|footprints))*\s*(?=[;,])", "", t)
    t = re.sub(r"(^|[;,]\s*)(?:(?:on|at) )?(?:the )?(bottom|top)(?:-?most| most)?(?: layer| level| row| tier)?\s*:\s*([^;:]+?)"
               r"(?=;|$|,\s*(?:(?:on|at) )?(?:the )?(?:bottom|top)\b[^,;]*:)", label, t)
    t = re.sub(r":", ",", t)
    t = re.sub(r"\s+", " ", t)
    try:
        t = _trend(t)
        t = _relational(_pair_as_each(t))
        t = _oriented_order(t)
        t = _sort_order(t)
        for pat, rep in _PHRASES:
            t = re.sub(pat, rep, t)
    except _Refuse as exc:
        raise ReadError(f"cannot read preference {text!r}: {exc} (try {EXAMPLES})") from None
    t, placeholders = _comparative(t)
    if re.search(r"[^a-z0-9 ,;&+|§'\-]", t):
        bad = sorted(set(re.findall(r"[^a-z0-9 ,;&+|§'\-]", t)))
        raise ReadError(f"cannot read preference {text!r}: unexpected {' '.join(bad)!r}")
    for part in re.split(r"\b(?:and then|then|after that|followed by|and finally|finally|next)\b", t):
        tw = set(re.findall(r"[a-z][a-z'-]*", part))
        if tw & {"footprint", "footprints", "basearea", "floorspace"} and tw & _GENERIC_SIZE and \
                not tw & {"size", "sizes", "volume", "bulk"}:
            # "sort by footprint, smallest at the bottom": small in volume, or in base area?
            word = sorted(tw & _GENERIC_SIZE)[0]
            raise ReadError(f"cannot read preference {text!r}: {word!r} next to the footprint may mean either "
                            f"(say widest / narrowest, or biggest by volume)")
    split, tie_groups, after_stop = _split(t)
    clauses = [(g, c, _clause(c, placeholders, text)) for g, c in split]
    out: list[Reading] = []
    weak: set[int] = set()  # indices in out of bare key names ("sort by weight")
    named_at: set[int] = set()  # indices in out of key names with a direction word ("reverse weight")
    pending: list[tuple[str, int]] = []
    orient = 0  # +1 after "bottom to top", -1 after "top to bottom": first/last follow it
    carried = 0  # an orientation stated in an earlier part
    group = -1
    #: per group, the positions its clauses stated and whether it can hand its position on to a
    #: tie-break: only one order-like clause (first/last, a range, a sort), no negation
    group_pos: dict[int, set[int]] = {}
    group_ordinal: dict[int, bool] = {}
    group_negated: dict[int, bool] = {}
    group_placed: set[int] = set()  # groups with a clause that states a position (not a key name)
    out_group: list[int] = []  # the group of each reading in out
    out_stop: set[int] = set()  # the readings in out whose clause starts a new sentence (after ";")
    pending_group = -1

    def inherit() -> None:
        # "sort by footprint, then heaviest": a tie-break with no position of its own takes the
        # position of the sort key before it
        nonlocal pending
        if not pending:
            return
        prev = pending_group - 1
        if (pending_group in tie_groups and pending_group not in group_pos and group_ordinal.get(prev)
                and len(group_pos.get(prev, ())) == 1):
            (p,) = group_pos[prev]
            for key, sign in pending:
                out.append(Reading(key, sign * p > 0))
                out_group.append(pending_group)
            pending = []
            return
        raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                        f"{' and '.join(dict.fromkeys(k for k, _ in pending))} boxes go (try {EXAMPLES})")

    for idx, (g, c, (adjs, pos, kind)) in enumerate(clauses):
        if pending and idx in after_stop:
            # "boxes tightly packed; heaviest at the bottom": no position across a sentence break
            raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                            f"{' and '.join(dict.fromkeys(k for k, _ in pending))} boxes go (try {EXAMPLES})")
        if g != group:  # a key waiting for a position never takes one from after a "then"
            inherit()
            # an orientation holds until the next "then"; after it, first/last and ranges are
            # left in doubt (does it still count from the top?) and refuse
            group, orient, carried = g, 0, carried or orient
        if kind == "empty":
            continue
        if kind == "orient":
            # the orientation comes first in its part and holds until the next "then"
            if carried and pos != carried:
                raise ReadError(f"cannot read preference {text!r}: it says both 'top to bottom' and 'bottom to top'")
            if orient or any(og == g for og in out_group) or pending:
                raise ReadError(f"cannot read preference {text!r}: 'top to bottom' / 'bottom to top' must come first")
            orient = pos
            continue
        if kind in ("noun", "named") and not orient:
            # "..., then sort by volume, biggest first": a key name starts a sort of its own, read
            # bottom first like every key name (the generator's phrasings say so)
            carried = 0
        if kind in ("ordinal", "range") and not orient and carried < 0:
            raise ReadError(f"cannot read preference {text!r}: does 'top to bottom' still hold after 'then'? "
                            "(say it again, or use a position)")
        if kind in ("ordinal", "range") and orient:
            pos *= orient
        elif orient < 0 and kind in ("noun", "named"):
            raise ReadError(f"cannot read preference {text!r}: a key name after 'top to bottom' "
                            "(say the order with first/last or a range)")
        elif orient and kind not in ("noun", "named") and not kind.startswith("§"):
            raise ReadError(f"cannot read preference {text!r}: after {'top to bottom' if orient < 0 else 'bottom to top'} "
                            "say the order with first/last or a range")
        if kind.startswith("§"):
            if pending:
                raise ReadError(f"cannot read preference {text!r}: no position for {pending[0][0]}")
            if idx in after_stop:
                out_stop.add(len(out))
            out.append(placeholders[int(kind[1:])])
            out_group.append(g)
            continue
        if pos == 0 and g in group_placed:
            # "heaviest at the bottom, sturdy ones, and lightest on top": which position?
            raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                            f"{' and '.join(dict.fromkeys(k for k, _, in adjs))} boxes go (try {EXAMPLES})")
        if pos == 0:
            cw = re.findall(r"[a-z][a-z'-]*", c)
            extra = [w for w in cw if w not in ADJECTIVES and w not in DEGREE and w not in _WAITING_OK]
            if extra:
                raise ReadError(f"cannot read preference {text!r}: {c!r} names no position "
                                f"(try {EXAMPLES})")
            if not pending:
                pending_group = g
            pending.extend(adjs)
            continue
        if pending:
            cw = [w for w in re.findall(r"[a-z][a-z'-]*", c) if w not in ("the", "a", "an", "all", "very")]
            if not cw or (cw[0] not in ADJECTIVES and cw[0] not in DEGREE):
                raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                                f"{' and '.join(dict.fromkeys(k for k, _ in pending))} boxes go (try {EXAMPLES})")
        if pending and pending_group > 0 and pending_group == g:
            # "..., then widest, lightest on top": after a "then" a key with no position of its
            # own is a tie-break or a new layer; which one is not said
            raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                            f"{' and '.join(dict.fromkeys(k for k, _ in pending))} boxes go (try {EXAMPLES})")
        if kind in ("noun", "named") and pending:
            raise ReadError(f"cannot read preference {text!r}: it does not say where the "
                            f"{' and '.join(dict.fromkeys(k for k, _ in pending))} boxes go (try {EXAMPLES})")
        if kind == "relation" and pending:
            raise ReadError(f"cannot read preference {text!r}: a relation with a key waiting for a position "
                            f"(try {EXAMPLES})")
        negated = any(w in NEGATION for w in re.findall(r"[a-z][a-z'-]*", c))
        if g in group_pos and (negated or group_negated.get(g)):
            # "avoid heavy boxes on top and wobbly ones at the bottom": does the negation hold
            # for the second half too?
            raise ReadError(f"cannot read preference {text!r}: a negation and a second position in one part "
                            f"(try {EXAMPLES})")
        group_negated[g] = group_negated.get(g, False) or negated
        if kind == "noun":
            weak.add(len(out))
        elif kind == "named":
            named_at.add(len(out))
        if idx in after_stop:
            out_stop.add(len(out))
        out_group.extend([g] * (len(pending) + len(adjs)))
        group_pos.setdefault(g, set()).add(pos)
        if kind not in ("noun", "named"):
            group_placed.add(g)
        # only a sort key hands its position on: after "heaviest at the bottom" or "widest first",
        # "then the most stable" may be a tie-break or the next layer up, which is not said
        order_like = kind in ("named", "noun") and not negated
        group_ordinal[g] = order_like and group_ordinal.get(g, True)
        for key, sign in pending + adjs:
            out.append(Reading(key, sign * pos > 0))
        pending = []
    inherit()
    if not out:
        raise ReadError(f"cannot read preference {text!r}: it names no property ({', '.join(KEYS)}; "
                        f"try {EXAMPLES})")
    if len(out_group) == len(out):
        for i in weak:
            same = [j for j in range(len(out)) if j not in weak and out_group[j] == out_group[i]]
            # (whatever other parts say: "by weight, biggest lower; then by size, heaviest lower"
            # gives each key the other's direction)
            if same and all(out[j].key != out[i].key for j in same):
                # "by weight, biggest at the bottom": the biggest weight, or size after weight?
                raise ReadError(f"cannot read preference {text!r}: {out[i].key} is named with the direction of "
                                f"{out[same[0]].key} (say 'heaviest', or 'then by size')")
    merged: list[Reading] = []
    source: list[int] = []  # the index in out of each merged reading
    strong: set[str] = set()
    second_pass: list[int] = []  # after a key is named again, the rank of each key named
    for i, r in enumerate(out):
        j = next((n for n, m in enumerate(merged) if m.key == r.key), None)
        grouped = len(out_group) == len(out)
        if j is not None and grouped and out_group[i] != out_group[source[j]] and (
                i in weak or (out_group[i] in tie_groups and source[j] not in weak and j != len(merged) - 1)):
            # "heaviest at the bottom, mass as a tiebreaker", "by weight, then size; by size first":
            # a key named again after a "then" breaks no tie and puts nothing first
            raise ReadError(f"cannot read preference {text!r}: {r.key} is named again after it was given "
                            f"(name each key once, in order: {EXAMPLES})")
        if j is not None or second_pass:
            rank = j if j is not None else len(merged)
            if second_pass and rank < second_pass[-1]:
                # "weight then size, size then weight": the order said twice, two ways
                raise ReadError(f"cannot read preference {text!r}: the keys are named again in another order "
                                f"(try {EXAMPLES})")
            if j is not None and not second_pass and i > 0 and (out[i - 1].key != r.key or i in out_stop):
                second_pass.append(rank)
            elif second_pass:
                second_pass.append(rank)
        if j is None:
            merged.append(r)
            source.append(i)
        elif merged[j].descending != r.descending:
            # a bare key name ("sort by weight") gives way to the direction a clause states
            # ("sort by weight, lightest first"); two stated directions that disagree refuse, and
            # so does the key named again with a direction word ("by weight and by reverse weight")
            if {i, source[j]} & weak and {i, source[j]} & named_at:
                raise ReadError(f"cannot read preference {text!r}: {r.key} is named twice, once with a direction "
                                f"and once without (try {EXAMPLES})")
            if i in weak:
                continue
            if r.key in strong:
                raise ReadError(f"cannot read preference {text!r}: it asks for {r.key} both ways")
            if len(out_group) == len(out) and out_group[source[j]] != out_group[i]:
                raise ReadError(f"cannot read preference {text!r}: {r.key} is named in one part and given "
                                f"a direction in another (try {EXAMPLES})")
            merged[j] = r
            source[j] = i
        if i not in weak:
            strong.add(r.key)
    if len(merged) > 3:
        raise ReadError(f"cannot read preference {text!r}: more than three keys")
    return merged
