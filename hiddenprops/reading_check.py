"""Check a reading the rule parser could not make against what the grammar can still tell.

The rule parser refuses a text as a whole when one part of it is beyond its grammar, but it can
often read the parts: the keys the text names ("heavy", "base area"), and clauses that stand on
their own ("wide ones on top").  Another reader, such as the language model of ``llm-sort``,
reads the whole text; :func:`disagreement` says where its reading contradicts those parts, so
that the planner refuses instead of acting on it.  The check only ever turns a reading into a
refusal, never one reading into another.

The checks, each one the grammar can make for sure:

- the text takes its rule back or leaves it open ("heaviest at the bottom - no wait", "order by
  base area, I'll decide the direction tomorrow", "perhaps by weight"), or makes it hold only under
  a condition that is not a tie ("if it rains, biggest at the bottom"): no reading is the user's;
- the text asks for no order: a question ("what does footprint mean?"), a request for something
  else ("hand me the smallest box"), both directions of a key the reading uses ("the widest or the
  narrowest base at the bottom", "ascending or descending"), the direction left open ("I don't care
  which end is which"), or no word that could give a direction or ask for an order ("consider
  stability");
- the reading uses a key the text never names, although the text names keys ("big ones at the
  bottom, weight breaks ties" read with a stability key as well);
- the text speaks of ties or of a second rule ("same", "equal", "tie", "then") and the reading has
  one key only;
- a clause the parser reads on its own as one key in one direction ("wide ones on top") is
  contradicted: the reading has that key the other way, or not at all (clauses are cut at
  punctuation, "then", "and", "but" and "except", so that "smallest at the bottom but also biggest
  at the bottom" contradicts every reading of size).
"""

from __future__ import annotations

import re

from .preference_parser import _TOP_DOWN as _PARSER_TOP_DOWN

#: words of a tie: the main key is said before them
_TIE = (r"same|equal|equally|tie|ties|tied|tying|tiebreak\w*|tie-break\w*|identical|match|matches|matching|"
        r"similar|alike")
_TIE_WORDS = re.compile(rf"\b(?:{_TIE})\b")
#: words that announce a second key: a tie, a match, a second rule
_SECOND_KEY = re.compile(rf"\b(?:{_TIE}|secondarily|second|secondly|then)\b")
#: where a text is cut into the clauses read on their own
_CLAUSES = re.compile(r"[.;:!?(),]|\s[-\u2013\u2014]+\s|\bthen\b|\band\b|\bbut\b|\bexcept\b", re.I)
#: a clause read on its own must say where or which way ("heavy ones on top"), not only name a
#: key ("sort by weight", whose direction another clause may give)
_PLACED = re.compile(r"\b(?:bottom|bottoms|top|low|lower|lowest|high|higher|highest|up|down|under|underneath|below|"
                     r"beneath|above|over|on|onto|base|floor|ground|first|last|ascending|descending|increasing|"
                     r"decreasing|carry|carries|support|supports|hold)\b")
#: an orientation that turns "first" and "last" over ("from the top down: lightest first"): the
#: parser's, and "looking / reading from the top"
_TOP_DOWN = re.compile(_PARSER_TOP_DOWN.pattern + r"|\b(?:looking|reading|counting|seen|viewed) (?:from|at) (?:the )?top\b"
                       r"|\blooking down\b|\bfrom above\b")
#: words of each key beyond the parser's lexicon, so that a key said in words the grammar does not
#: know still counts as named (the check must not refuse a reading for a key the text does name)
_KEY_WORDS = {
    "weight": r"weigh\w*|heav\w*|light(?:er|est|weights?)?|mass|masses|kilos?|kilograms?|kg|pounds?|lbs?|heft\w*|"
              r"feather\w*",
    "stability": r"stab\w*|stead\w*|sturd\w*|contents?|insides?|innards|slosh\w*|rattl\w*|shift\w*|slid\w*|"
                 r"slide\w*|mov(?:e|es|ed|ing|ement)(?!\s+(?:house|home|furniture|flats?|offices?|day|vans?|trucks?|"
                 r"company|crews?))|wobbl\w*|shak\w*|loose\w*|secure\w*|settl\w*|jiggl\w*|"
                 r"liquids?|spill\w*|leak\w*|solid\w*|firm\w*|packed|clatter\w*|budge\w*|stay put|hold still|"
                 r"restless\w*|unquiet|calm\w*|jumbl\w*|jostl\w*",
    "size": r"siz(?:e|es|ed)|volumes?|bulk\w*|big\w*|larg\w*|small\w*|tin(?:y|ier|iest)|littl\w*|huge\w*|room(?:y|ier|iest)|"
            r"chunk\w*|compact|giant|enormous|hulking|capacity|takes? up (?:the )?(?:most|least|more|less) (?:room|space)",
    "footprint": r"footprints?|base areas?|bases|(?<!at the )(?<!on the )(?<!to the )(?<!the )base|bottom (?:face|surface|area)s?|"
                 r"bottoms|wide\w*|wid(?:er|est|ths?)|depths?|broad\w*|narrow\w*|slender\w*|skinn\w*|tiers?|"
                 r"(?:floor|table|ground|desk|contact|surface) (?:space|area)|\w+-(?:based|bottomed|footed)|"
                 r"cover(?:s|ing)? (?:the )?(?:most|least|more|less)|ground surface|underside\w*|"
                 r"(?:bigger|smaller|larger|wider|biggest|smallest|largest|littlest|tiniest|more|less|most|least) "
                 r"(?:ground |floor |contact )?"
                 r"(?:surface|bottom|underside)|area (?:in|of|on) the (?:base|bottom)|"
                 r"covers? (?:any|much|little|a lot|most|more|less) of the (?:floor|table|counter|ground)",
}
_KEY_WORD_RE = {k: re.compile(rf"\b(?:{v})\b") for k, v in _KEY_WORDS.items()}
#: a text that leaves its rule open: "direction? dunno", "perhaps by weight", "up to you"
_OPEN = re.compile(r"\b(?:no idea|dunno|i don'?t know|idk|not sure|i'?ll (?:decide|think about it)|undecided|up to you|"
                   r"leave it to you|your call|who knows|perhaps|maybe|or something|"
                   r"don'?t care about the (?:others|rest)|(?:will |i'?ll )?finish (?:it |this |the rest )?later|"
                   r"got interrupted|to be continued|i'?ll tell you later|ignore (?:that|this|what i said)|"
                   r"forget (?:i said anything|everything|all (?:of )?that)|do whatever with the (?:others|rest)|"
                   r"jk|just kidding|kidding|don'?t do anything|do nothing|hold off|not yet|"
                   r"i'?ll (?:sort|stack|do|arrange) (?:them|it|this|that|everything)(?: myself| later)?|"
                   r"your choice|you choose|wait (?:until|till|for)|until \w+ (?:\w+ )?(?:confirms|approves|says so|checks)|"
                   # session 19 (blind set 19's traps): doubt and waiting said otherwise, a tower imagined
                   r"or was it|(?:i'?ll )?get back to you|imagine|picture this|"
                   # session 21 (set 21's traps): a rule only thought of, the rest left unplaced
                   r"(?:i was|i'?m) (?:going|about) to say|(?:and )?then stop|stop there|"
                   # session 21 (blind set 22's traps): a list disregarded, only one box placed and
                   # the rest left alone or to the user
                   r"disregard (?:that|this|what|everything|all|my|the (?:list|above|previous|last|earlier|instructions?|rules?|"
                   r"message|plan))|nothing else(?! (?:matters|counts|is important))|"
                   r"leave (?:the )?(?:others|rest) (?:where|as|alone)|don'?t worry about the (?:others|rest)|"
                   r"i'?ll (?:handle|do|take care of|deal with) the (?:rest|others)|"
                   r"only (?:place|put|stack|move|set down) (?:the|one))\b|\bthat'?s all\W*$")
#: session 20 (blind set 20's traps): a rule taken back mid-text, no order at all, an order that
#: alternates (checked after :data:`_OPEN`, whose words name the reason first)
_NO_ORDER_AFTER_ALL = re.compile(r"\b(?:actually,? no|forget that|(?:don'?t|do not) (?:sort|order|arrange|rank|stack) "
                                 r"(?:them |it |anything )?at all|"
                                 # an alternating order, unless it is the one not wanted ("no
                                 # alternating this time", "rather than zigzagging")
                                 r"(?<!\bno )(?<!\bnot )(?<!n't )(?<!instead of the )(?<!instead of )(?<!rather than )"
                                 r"(?:zig-?zag(?:s|ged|ging)?|alternat(?:e|es|ed|ing)|interleav(?:e|es|ed|ing)))\b")
#: a text that ends by taking its rule back: "heaviest at the bottom - no wait", "... Cancel that."
_TAKEN_BACK = re.compile(r"\b(?:no,? wait|wait|scratch that|cancel(?: that)?|never ?mind|hang on|hold on|"
                         r"let me (?:rethink|think|reconsider)(?: (?:about )?(?:that|it|this))?(?: (?:first|again|more|over))?|"
                         # session 21 (set 21's traps): "Cancel that instruction.", "ignore what I just said"
                         r"cancel (?:that|this|it|my|the)(?: \w+){1,2}|ignore (?:what|everything) i (?:just )?(?:said|wrote|told you)|"
                         r"i take (?:it|that|both|them|everything|all that) back|forget (?:it|that))\W*$")
#: a condition that opens a clause: "if it rains, ...", "when the floor is uneven, ..." (not one
#: inside a clause: "the box that moves least when tilted")
_CONDITION = re.compile(r"(?:^|[.;,:!?]\s*|\b(?:but|and|only)\s+)(?:if|when|unless|in case|whenever|once|as soon as)\b([^,.;:]*)")
#: a condition that is a tie, a key, or courtesy ("if two weigh the same", "if a box is heavy",
#: "if you can", "when stacking"), not one about the world
_NOT_WORLD = re.compile(r"\b(?:same|equal\w*|tie\w*|identic\w*|match\w*|similar\w*|alike|level|draw|"
                        r"two (?:boxes|of them|ones|are|have)|just as|touch\w*|adjacent|neighbou?r\w*|done|finished|built|complete\w*|"
                        r"you can|possible|trouble|doubt|stack\w*|load\w*|plac\w*|build\w*|you|i|we)\b")


#: the direction left open, unless said of a tie ("if two weigh the same, either way" is a rule)
_OPEN_WAY = re.compile(r"\b(?:whichever (?:way|end|direction|order|you like|you want|you prefer)|whichever\W*$|"
                       r"which (?:end|way|direction)|either (?:way|direction|end)|any (?:way|direction)|can'?t decide|"
                       r"(?:no matter|doesn'?t matter|does not matter) (?:which|what) (?:way|end|direction|order)|"
                       r"(?:direction|the order|which way)\W+(?:\w+\W+){0,3}(?:doesn'?t|does not) matter|"
                       # where a box goes, or the rest, left open: "somewhere in the tower, it doesn't
                       # matter where", "the rest in any order you like", "whichever, I don't care"
                       r"(?:no matter|doesn'?t matter|does not matter) where|somewhere|"
                       r"in any order(?!\W+(?:\w+\W+){0,3}(?:so long as|as long as|provided))|"
                       r"anywhere (?:you (?:like|want)|in the (?:tower|stack|pile))|"
                       r"(?:can|may|could) go anywhere\b(?!\s+(?:near|you|in the))|"
                       r"whichever[,.!]+\s*(?:i (?:don'?t|do not) care|it (?:doesn'?t|does not) matter|either)|"
                       r"i (?:don'?t|do not) care\W*$)")
#: both directions offered: "ascending or descending", "at the top or bottom"
_BOTH_WAYS = re.compile(r"\b(?:ascending (?:or|and) descending|descending (?:or|and) ascending|(?:the )?top or (?:the )?bottom|"
                        r"(?:the )?bottom or (?:the )?top|up or down|down or up|high or low|low or high)\b")
#: a question, not a request or a suggestion: "what does footprint mean?", "is the red box heavy?"
_QUESTION = re.compile(r"(?:^|[.!;?]\s+)(?:(?:so|ok|okay|hey|hmm|and|but)[, ]+)?(?:what(?! about)|which|how(?! about)|why|"
                       r"who|whose|where|is(?! it (?:possible|ok|okay|alright|fine))|are|does|do(?! you mind)|did|was|were|"
                       r"has|have|should i|can i|could i|shall i|am i|"
                       r"(?:would|wouldn'?t|will) (?:it|that|this)(?! be (?:possible|ok|okay|alright|fine|great|nice))|"
                       r"(?:can|could|would|will) you (?:please )?(?:tell|show) me (?:which|what|how|whether|if))\b[^.!;]*\?\s*$")
#: a question about the stack, not a request: "Would placing the heaviest at the base help?"
_ASKS_ABOUT = re.compile(r"(?:^|[.!;]\s+)(?:would|will|does|do|is|could|can|should)\s+(?:placing|putting|stacking|having|"
                         r"sorting|ordering)\b[^.!;?]*\?|\bi'?m curious\b|\bwhat (?:do )?you think\b")
#: one box at both ends, or the same box twice: "the heaviest at the bottom and also at the top"
_TWICE = re.compile(r"\b(?:bottom|floor|base) and (?:also )?(?:at |on )?(?:the )?(?:very )?top\b(?! of)|"
                    r"\b(?:bottom|floor|base)\b[^.;]*\b(?:also|too)\b[^.;]*\btop (?:box|one|of the (?:stack|tower))\b|"
                    r"\btop and (?:also )?(?:at |on )?(?:the )?(?:very )?(?:bottom|floor|base)\b|"
                    r"\bthen (?:the )?[a-z]+(?: one| box)? (?:again|once more)\W*$|"
                    r"\b(?:top|bottom|floor|base)\b[^.;]*\b(?:top|bottom|floor|base)\b[^.;]*\bat the same time\b")
#: a fact about a box, with a number: "The biggest box is 40 litres", "the heaviest weighs 12 kg"
_FACT = re.compile(r"\b(?:is|are|weighs?|has|have|holds?|measures?|comes? to)\s+(?:about\s+|around\s+|roughly\s+|only\s+|"
                   r"just\s+|over\s+|under\s+|nearly\s+|almost\s+)?\d")
#: what the robot does not measure: "a FRAGILE sticker", "the red ones", "by price"
_UNMEASURED_WORDS = re.compile(r"\b(?:fragile|fragility|breakable|delicate|brittle|glass\w*|perishable|hazardous|flammable|"
                               r"stickers?|labels?|labell?ed|colou?rs?|red|blue|green|yellow|black|white|price\w*|"
                               r"cost\w*|cheap\w*|expensive|dates?|dated|owners?|names?|alphabetical\w*|barcodes?|"
                               r"shin(?:y|ier|iest)|gloss\w*|pretty|prettiest|ugl\w*|smell\w*|oldest|newest)\b")
#: an order of something other than the stack: "sort the spreadsheet by footprint"
_OTHER_THING = re.compile(r"\b(?:sort|order|arrange|rank|organi[sz]e|list)\s+(?:the\s+|my\s+|our\s+|this\s+|that\s+)?"
                          r"(?:\w+\s+)?(?:spreadsheet|database|inventory|csv|excel|catalog(?:ue)?|invoices?|records|report|"
                          r"file|files|rows|columns|table rows)\b")
#: things that are not the robot's boxes, in a text that names no box: "stack the plates in the
#: cupboard, biggest at the bottom", "fold the towels and pile them up" (session 21)
_NOT_BOXES = re.compile(r"\b(?:plates|dishes|bowls|cups|mugs|saucers|pans|pots|trays|towels|blankets|pillows|"
                        r"clothes|shirts|sweaters|jumpers|books|magazines|papers|documents|folders|chairs|tables|"
                        r"pancakes|coins|cans|tins|jars|bottles|logs|tyres|tires|emails|photos|pictures|cards|"
                        r"tiles|bricks|stones|rocks|cushions|mattresses|suitcases|luggage)\b")
_BOX_WORDS = re.compile(r"\b(?:box|boxes|crates?|cartons?|packages?|parcels?|containers?|cases)\b")
#: an order that is not one way up the stack: "the heaviest in the middle", "lighter ones above
#: and below it"; several stacks: "in two piles, biggest at the bottom of each" (session 21)
_NOT_ONE_WAY = re.compile(r"\b(?:\w+est|most \w+|least \w+)\b(?: \w+){0,3} (?:in|into|at) the (?:middle|cent(?:re|er))\b|"
                          r"\b(?:above and below|below and above|on (?:either|both) sides?) (?:of )?(?:it|them|that one|the \w+)\b|"
                          r"\b(?:two|three|four|2|3|4|several|multiple|separate) (?:piles|stacks|towers|columns)\b|"
                          r"\bin (?:a )?(?:row|line) (?:on|along|across)\b|\b(?:left to right|right to left)\b|"
                          r"\bline (?:them|the boxes|everything|all the boxes) up\b")
#: a fact about one named box, without a number: "Box 3 has a really wide base", "that one rattles"
_NAMED_FACT = re.compile(r"^(?:box\s*#?\s*\d+|box [a-z]\b|box (?:one|two|three|four|five|six|seven|eight|nine|ten)\b|(?:this|that) (?:\w+ )?(?:box|one|crate|carton)|"
                         r"the (?:red|blue|green|yellow|black|white|brown|grey|gray|orange|purple|pink|tall|short|"
                         r"first|second|third|left|right|middle|new|old) (?:box|one|crate|carton))\s+(?:\w+ly\s+)?"
                         r"(?:is|has|weighs|rattles|sloshes|feels|seems|looks|holds|sounds|makes|moves|shifts|"
                         r"wobbles|covers|takes)\b")
_INSTRUCTION = re.compile(r"\b(?:put|place|stack|go|goes|should|must|order|sort|first|last|bottom|top|floor|ground|"
                          r"under|underneath|below|above|lower|higher|lowest|highest|carry|support|want|need|please)\b")
#: a question without its question mark: "whats the biggest box" (with no place in the stack)
_WH_START = re.compile(r"^(?:(?:so|ok|okay|hey|hmm)[, ]+)?(?:what|whats|what's|which|how|why|who|where)\b")
#: a request for something other than an order: "hand me the smallest box"
_OTHER_REQUEST = re.compile(r"^(?:(?:please|pls|robot|hey|ok|okay)[, ]+)*(?:(?:hand|give|bring|pass|show|tell|fetch|get) me|"
                            r"(?:pick up|grab|fetch|unstack|remove) the)\b")
#: words that can say which way an order goes, or ask for one by a key ("sort by weight")
_WAY_WORDS = re.compile(r"\b(?:ascending|descending|asc|desc|increas\w*|decreas\w*|grow\w*|shrink\w*|ris(?:e|es|ing)|"
                        r"fall\w*|drop\w*|revers\w*|invert\w*|upside|more|less|most|least|fewer|fewest|first|last|"
                        r"start\w*|begin\w*|end|ends|finish\w*|then|to|from|pyramid|cake|by|sort\w*|order\w*|rank\w*|"
                        r"key|primary|primarily|secondary|secondarily|before|after)\b|->|\u2192|[<>]")


#: a request not to order by something: "I don't want it sorted by base area", "don't sort by weight"
_NOT_SORTED = re.compile(r"\b(?:don'?t|do not|doesn'?t|does not|never|no need to)\s+(?:(?:want|need|like|wish)\s+)?"
                         r"(?:(?:it|them|these|those|the boxes|anything|everything)\s+)?(?:to be\s+)?"
                         r"(?:sorted|ordered|arranged|ranked|stacked|sort|order|arrange|rank|stack|go)\s+"
                         r"(?:(?:it|them|these|those|the boxes|everything)\s+)?(?:by|according to)\b([^,.;:!?]*)")
#: a report of what was or is done, not a request: "we used to do it by weight", "most people put ..."
_REPORT = re.compile(r"\bused to\b|\b(?:asked|told) the robot to\b|"
                     r"\b(?:yesterday|last (?:time|week|night)),? (?:my \w+|we|they|he|she|someone|somebody) "
                     r"(?:put|stacked|placed|did)\b|\b(?:most|many|some|other|lots of) (?:people|folks|warehouses|companies)\b|"
                     r"\bpeople (?:usually|often|normally|always|tend to)\b|\binteresting\W*$|"
                     r"\b(?:my|our|the) (?:colleague|boss|brother|sister|friend|manager|dad|mum|mom|partner|team)s? "
                     r"(?:usually|often|normally|always|sometimes) (?:puts?|stacks?|places?|does|do|sorts?)\b")
#: session 22 (set 23's traps): a hypothetical or a report of another place ("had we known, we
#: would have put ...", "in the last warehouse we sorted by footprint")
_HYPOTHETICAL = re.compile(r"\bwould have (?:put|placed|stacked|sorted|gone|done|been)\b|\bhad (?:we|i|they) known\b|"
                           r"\b(?:in|at) the (?:last|previous|old|other) (?:warehouse|job|place|site|shop|store|depot|"
                           r"company|plant|factory)\b")
#: some boxes placed and the rest left in no order: the parser's "the rest whatever", and "no
#: preference for the rest", "don't care about the others"
_REST_OPEN = re.compile(r"\bno (?:preference|order|rule|opinion)s? (?:for|about|on|regarding) (?:the )?(?:rest|others|other boxes|"
                        r"remaining (?:boxes|ones))\b|\b(?:don'?t|do not) care (?:about|how|where) (?:the )?(?:rest|others)\b|"
                        r"\b(?:the )?(?:rest|others) (?:don'?t|do not|doesn'?t) matter\b|"
                        r"\b(?:the )?(?:rest|others|other boxes|other ones|remaining (?:boxes|ones))\b(?: \w+){0,3} "
                        r"(?:in )?any (?:sequence|arrangement|order|position|place)s?\b")
#: a rule taken back in the middle of the text, with no key after it: "biggest down... actually
#: forget it, don't stack anything yet", "... ugh, never mind, I need to check with Sara first"
_TAKEN_BACK_MID = re.compile(r"\b(?:forget (?:it|that|this)|never ?mind|scratch that|cancel that|ignore that|disregard that)\b")
#: another task: a label on a box, a box moved somewhere else
_OTHER_TASK = re.compile(r"\b(?:put|stick|attach|write|add) (?:a |an |the )?(?:\w+ )?(?:label|sticker|tag|note|mark)s? (?:on|to)\b|"
                         r"\b(?:move|take|carry|bring|ship|send|wheel) (?:the|a|this|that|every|each|all) [^,.;]*?\b(?:to|into|onto) "
                         r"the (?:truck|van|lorry|shelf|shelves|car|door|dock|other room|office|trolley|cart|bin)\b|"
                         r"\btranslate\b|\b(?:write|compose) (?:me )?(?:a |an )?(?:\w+ )?(?:poem|story|song|haiku|limerick|"
                         r"essay|e-?mail|letter)\b")
#: a time the rule waits for: "when I get back from lunch", "once we're done"
_LATER = re.compile(r"(?:^|[.;,:!?]\s*)(?:when|once|after)\s+(?:i|we|you)(?:'re|'m)?\s+(?:get back|come back|return|"
                    r"finish|am done|are done|done|am back|are back|back)\b")


#: a trend up and a trend down toward the same end ("increasing upwards and also decreasing
#: upwards"): with one key named, both cannot hold
_RISE = r"(?:increas\w*|grow\w*|ris(?:e|es|ing)|climb\w*)"
_FALL = r"(?:decreas\w*|shrink\w*|fall\w*|drop\w*|diminish\w*|reduc\w*|declin\w*)"
_WAY_TO = r"(upwards?|downwards?|going up|going down|toward the top|towards the top|with height)"
_BOTH_TRENDS = re.compile(rf"\b{_RISE}\s+{_WAY_TO}\b.*\b{_FALL}\s+\1\b|\b{_FALL}\s+{_WAY_TO}\b.*\b{_RISE}\s+\2\b")


#: a later key said to go the same way as the one before: "break ties with footprint, same
#: direction", "do the same with weight" (session 21, blind set 22)
_SAME_WAY = re.compile(r"\b(?:same (?:direction|way|order)|do the same|doing the same|likewise|ditto|"
                       r"the same goes for|(?:in )?the same fashion)\b")
#: a key named by "by how ..." ("order them by how stable they are"): no direction of its own
_BY_HOW = re.compile(r"(?:(?:sort|order|arrange|rank|stack)(?:ed)?(?: them| the boxes| everything| the tower)? )?"
                     r"(?:by|according to) how\b")


def _opposite_clauses(text: str, pieces: list[tuple[str, int, bool]]) -> str | None:
    """The key that two clauses of ``text`` (its :func:`_pieces`), each read on its own, read in
    both directions ("light to heavy, heavy to light"); None when there is none."""
    from .preference_parser import ADJECTIVES
    from .preferences import reading

    adjectives = set(ADJECTIVES)
    low = text.lower()
    footprint = _about_footprint(low)
    top_down = _TOP_DOWN.search(low) is not None
    seen: dict[str, str] = {}
    for piece, _, negated in pieces:
        c = piece.strip()
        if not c or c == text.strip() or negated:
            continue
        if top_down and _ORDER_WORDS.search(c.lower()):
            continue  # its "first" and "last" count from the top
        if not set(re.findall(r"[a-z][a-z'-]*", c.lower())) & adjectives or _BY_HOW.match(c.lower()):
            continue  # a key named bare ("then by size", "by how heavy they are") gives no direction
        r = reading(c)
        if r is None or len(r.parts) != 1:
            continue
        key, name = r.parts[0].key, r.name
        if key == "size" and footprint and not _SIZE_SAID.search(c.lower()):
            continue  # "smallest at the base" of a text about footprints: whose end it names is open
        if seen.get(key, name) != name:
            return key
        seen[key] = name
    return None


def _opposite_pair(low: str) -> tuple[str, str] | None:
    """(words, key) of two ends of one key offered as alternatives or both asked for ("the widest
    or the narrowest", "both the heaviest and the lightest"); None when there are none."""
    from .preference_parser import ADJECTIVES

    for m in re.finditer(r"\b(?:(both) (?:the |a )?)?([a-z-]+) (or|and) (?:the |a )?([a-z-]+)\b", low):
        both, a, joint, b = m.groups()
        if joint == "and" and not both:
            continue
        if a in ADJECTIVES and b in ADJECTIVES and ADJECTIVES[a][0] == ADJECTIVES[b][0] \
                and ADJECTIVES[a][1] == -ADJECTIVES[b][1]:
            return m.group(0), ADJECTIVES[a][0]
    return None


def _alternating(low: str) -> str | None:
    """The key whose two ends the text's superlatives take turns at more than once, in the order
    they are said ("the biggest at the bottom, then the smallest, then the second biggest"): a
    pattern no sort gives (a list from one end to the other turns only once); None otherwise."""
    from .preference_parser import ADJECTIVES

    ends: dict[str, list[int]] = {}
    for m in re.finditer(r"[a-z][a-z-]*", low):
        w = m.group(0)
        if re.match(r"\s+(?:foot\w*|bases?|bottoms?|undersides?|contact|floor)\b", low[m.end():]):
            continue  # "the smallest footprint": a size word of the base
        if w in ADJECTIVES and w.endswith("est"):
            key, sign = ADJECTIVES[w]
            seq = ends.setdefault(key, [])
            if not seq or seq[-1] != sign:
                seq.append(sign)
    return next((k for k, seq in ends.items() if len(seq) >= 3), None)


def _no_order(low: str, keys: list[str]) -> str | None:
    """Why ``low`` asks for no order that a reading of ``keys`` could be: a question, a request for
    something else, both directions of one of the keys offered, the direction left open, or no word
    that could give a direction or ask for an order; None when it may ask for one."""
    from .preference_parser import _REST_ANY
    from .preference_parser import _TIE_WORDS as TIE_WORDS  # the parser's set, not this module's pattern
    from .preference_parser import ADJECTIVES

    if _QUESTION.search(low) or (_WH_START.search(low) and not _PLACED.search(low)):
        return "it asks a question"
    if _FACT.search(low) and not _PLACED.search(low):
        return "it states a fact about a box, it does not ask for an order"
    if _NAMED_FACT.search(low.strip()) and not _INSTRUCTION.search(low):
        return "it states a fact about one box, it does not ask for an order"
    if (m := _OTHER_THING.search(low)) is not None and not re.search(r"\b(?:stack|tower|pile)\b", low):
        return f"it orders something other than the stack ({m.group(0)!r})"
    if (m := _NOT_BOXES.search(low)) is not None and not _BOX_WORDS.search(low):
        return f"it orders something other than the boxes ({m.group(0)!r})"
    if (m := _NOT_ONE_WAY.search(low)) is not None:
        return f"it asks for no order one way up one stack ({m.group(0)!r})"
    if _ASKS_ABOUT.search(low):
        return "it asks about the stack, it does not ask for an order"
    if (m := _TWICE.search(low)) is not None:
        return f"it puts one box in two places ({m.group(0).strip(' .,!?')!r})"
    if (m := _OTHER_REQUEST.search(low)) is not None and not _PLACED.search(low):
        return f"it asks for something else ({m.group(0)!r})"
    if (m := _BOTH_WAYS.search(low)) is not None:
        return f"it offers both directions ({m.group(0)!r})"
    for m in _NOT_SORTED.finditer(low):
        if keys_named(m.group(1)) & set(keys):
            return f"it asks not to order by that ({m.group(0).strip()!r})"
    for pattern, why in ((_REPORT, "it reports, it does not ask"),
                         (_HYPOTHETICAL, "it reports or supposes, it does not ask"),
                         (_REST_ANY, "it leaves some of the boxes in no order"),
                         (_REST_OPEN, "it leaves some of the boxes in no order"),
                         (_OTHER_TASK, "it asks for something else")):
        if (m := pattern.search(low)) is not None:
            return f"{why} ({m.group(0).strip(' .,!?')!r})"
    for m in _TAKEN_BACK_MID.finditer(low):
        if not keys_named(low[m.end():]):
            return f"it takes its rule back ({m.group(0)!r})"
    if (m := _LATER.search(low)) is not None:
        return f"its rule waits for a later time ({m.group(0).strip(' .,;:!?')!r})"
    if (key := _alternating(low)) is not None and key in keys:
        return f"its {key} goes back and forth between the two ends"
    if (pair := _opposite_pair(low)) is not None and pair[1] in keys:
        return f"it offers both directions ({pair[0]!r})"
    m = _OPEN_WAY.search(low)
    if m is not None and not set(re.findall(r"[a-z]+", low[:m.start()])) & TIE_WORDS:
        return f"it leaves the direction open ({m.group(0).strip(' .,!?')!r})"
    words = set(re.findall(r"[a-z][a-z'-]*", low))
    if not (_PLACED.search(low) or _WAY_WORDS.search(low) or words & set(ADJECTIVES)
            or any(w.endswith(("est", "ier")) for w in words)):
        return "it says no direction and asks for no order"
    return None


def _world_condition(low: str) -> str | None:
    """The first condition of ``low`` that is about the world ("if it rains"), not a tie, a key or
    courtesy; None when there is none."""
    for m in _CONDITION.finditer(low):
        clause = m.group(1)
        if _NOT_WORLD.search(clause) or keys_named(clause):
            continue
        return m.group(0).strip(" .;,:!?")
    return None


def keys_named(text: str) -> set[str]:
    """The keys ``text`` may name: by the parser's lexicon, or by a word of a key beyond it
    ("sloshes", "bottom face")."""
    from .preference_parser import _keys_named

    low = text.lower().replace("_", " ")  # "base_area desc": a code name is its words
    return _keys_named(low) | {k for k, r in _KEY_WORD_RE.items() if r.search(low)} | _misspelt_keys(low)


def _english_word(word: str) -> bool:
    """Whether ``word`` is in the English dictionary of :mod:`hiddenprops.spelling` (False when
    pyspellchecker, of the ``llm`` extra, is not installed: every near miss then counts)."""
    try:
        from .spelling import english_word
        return english_word(word)
    except ImportError:
        return False


def _misspelt_keys(low: str) -> set[str]:
    """Keys of words one edit (a letter added, dropped, changed or two swapped; two edits from 8
    letters on) from a key word of the lexicon: "footprnt",
    "wieght", "stabilty" still name their key for the check."""
    from rapidfuzz.distance import OSA  # a swap of two letters is one edit

    from .preference_parser import ADJECTIVES, NOUNS

    vocab = {w: k for w, (k, _) in ADJECTIVES.items()} | dict(NOUNS)
    out = set()
    for w in set(re.findall(r"[a-z]{5,}", low)) - set(vocab):
        if _english_word(w):
            continue  # "shiny", "tight": a word of its own, not a key word misspelt
        limit = 1 if len(w) < 8 else 2
        out |= {k for v, k in vocab.items() if abs(len(v) - len(w)) <= limit
                and OSA.distance(w, v, score_cutoff=limit) <= limit}
    return out


def clause_readings(text: str) -> list[tuple[str, str]]:
    """(clause, canonical name) for each clause of ``text`` that the rule parser reads on its own
    as a single key in one direction and that says where or which way; the text itself is not a
    clause of itself.  A size word in a text about the footprint ("largest base area down,
    smallest up") is left out: on its own the clause cannot tell whose end it names."""
    return [(c, name) for c, name, _ in _clause_readings(text)]


#: words that order boxes by when they are placed, which a top-down orientation turns over
_ORDER_WORDS = re.compile(r"\b(?:first|last|start\w*|begin\w*|end|ends|ending|finish\w*|then|next|before|after|"
                          r"initial|final|lastly|finally)\b")
#: a clause's lead that only joins it to the one before ("ending with the loosest at the floor")
_LEAD = re.compile(r"^(?:(?:and|then|so|ending with|finishing with|until|down to|up to)\s+)+")
#: a place in the stack said outright
_EXPLICIT_PLACE = re.compile(r"\b(?:bottom|top|floor|ground|base)\b")
#: "until / down to / all the way to the floor": toward that end
_UNTIL = re.compile(r"\b(?:until|till|down to|all the way (?:down |up )?to|right up to|up to)\s+(?:the )?"
                    r"(floor|bottom|ground|base|top)\b", re.I)
#: a place said as a label: "floor: biggest volume", "top - the smallest"
_PLACE_LABEL = {"floor": "bottom", "bottom": "bottom", "base": "bottom", "ground": "bottom", "bottom slot": "bottom",
                "floor level": "bottom", "top": "top", "top slot": "top", "very top": "top"}
#: a place said as the placing order, whichever way the text counts: "final box placed: the
#: narrowest base" (placed first is the bottom, placed last the top)
_PLACING_LABEL = re.compile(r"(?:the )?(?:(first|last|final|very last|very first) (?:box |one |crate )?"
                            r"(?:placed|to be placed|put down|laid down|set down|down|placement)|"
                            r"(first|last|final) placement)")


def _place_label(clause: str) -> str | None:
    """The place that a clause said as a label names ("floor", "top slot", "final box placed"), or None."""
    low = clause.lower()
    if (m := _PLACING_LABEL.fullmatch(low)) is not None:
        return "bottom" if "first" in (m.group(1) or m.group(2)) else "top"
    return _PLACE_LABEL.get(low)


#: a place said in a clause: as :data:`_PLACED`, but without "base", which is often the footprint's
#: noun ("widest base to narrowest base"); :data:`_BASE_PLACE` is "base" as a place
_OWN_PLACE = re.compile(_PLACED.pattern.replace("|base|", "|"))
#: "base" as a place: "at the base", "on the base", not "wide base to narrow base" or "by base area"
_BASE_PLACE = re.compile(r"\b(?:at|on|to|toward|towards|near|by) (?:the )?(?:very )?base\b(?!\s*area)")


def _says_a_place(low: str) -> bool:
    """Whether a lower-case clause says where or which way (:data:`_PLACED`), "base" counting only as
    a place ("at the base"), not as the footprint's noun ("widest base to narrowest base")."""
    return _OWN_PLACE.search(low) is not None or _BASE_PLACE.search(low) is not None


#: a word that can only be of the size (volume), not of the base: a size word of a clause in a text
#: about footprints counts only with one of these
_SIZE_ONLY = r"volum\w*|bulk\w*|siz\w*|roomy|chunk\w*"
_SIZE_SAID = re.compile(rf"\b(?:{_SIZE_ONLY})\b")


def _about_footprint(low: str) -> bool:
    """Whether the lower-case text speaks of the footprint (by the lexicon or a footprint word)."""
    from .preference_parser import _keys_named

    return "footprint" in _keys_named(low) or _KEY_WORD_RE["footprint"].search(low) is not None


#: a word of the volume: a size-only word, or what a box holds
_VOLUME_WORDS = rf"\b(?:{_SIZE_ONLY}|capacity|holds?)\b"


def _degree_size(low: str) -> set[str]:
    """{"size"} when the text's only size word is a degree ("a little less loose", "a bit"), else {}."""
    rest = re.sub(r"\ba (?:little|tiny|small) (?:bit )?(?=(?:more|less|lighter|heavier|\w+er)\b)", " ", low)
    return set() if _KEY_WORD_RE["size"].search(rest) else {"size"}


#: a negation that does not reach the next piece: a purpose ("to avoid crushing anything"), a bare
#: "no", courtesy ("if it's not too much trouble", "don't worry about the labels")
_ASIDE = re.compile(r"^\s*(?:to|so|in order to)\b|^\W*(?:\w+\W+)?(?:no|nope|not really)\W*$|not too much trouble|"
                    r"don'?t (?:worry|rush|mind|forget|panic)")


def _named_bare(text: str) -> bool:
    """Whether ``text`` names a key by a noun or a key word ("not by size"), spelt right."""
    from .preference_parser import NOUNS

    low = text.lower()
    return bool(set(re.findall(r"[a-z][a-z'-]*", low)) & set(NOUNS)) or any(r.search(low) for r in _KEY_WORD_RE.values())


def _pieces(text: str) -> list[tuple[str, int, bool]]:
    """(piece, offset, after an unread negation) for each piece of ``text`` cut at :data:`_CLAUSES`;
    the flag is set when an earlier piece of the same sentence has a negation that it does not
    read itself ("I don't want any box with tight, settled contents under loose ones": the second
    piece is under the first one's "don't")."""
    from .preference_parser import NEGATION
    from .preferences import reading

    out, start, negated = [], 0, False
    cuts = list(_CLAUSES.finditer(text)) + [None]
    for m in cuts:
        end = m.start() if m is not None else len(text)
        piece = text[start:end]
        out.append((piece, start, negated))
        words = set(re.findall(r"[a-z][a-z'-]*", piece.lower()))
        if m is not None and m.group(0) == "," and words & NEGATION \
                and not _named_bare(piece) and not _ASIDE.search(piece.lower()) \
                and reading(piece.strip()) is None:
            negated = True  # "I don't want any box with tight, ...": the sentence goes on under it
        elif m is None or m.group(0) != ",":
            negated = False
        start = m.end() if m is not None else len(text)
    return out


def _clause_readings(text: str, pieces: list[tuple[str, int, bool]] | None = None) -> list[tuple[str, str, int]]:
    """:func:`clause_readings` with each clause's offset in ``text``; ``pieces`` are its
    :func:`_pieces` when the caller has them already."""
    from .preferences import reading

    footprint = _about_footprint(text.lower())
    out = []
    label = None
    for clause, at, negated in pieces if pieces is not None else _pieces(text):
        c = clause.strip()
        place, label = label, _place_label(c)
        if label is not None or c == text.strip() or negated:
            continue  # a place label, the whole text (it is not a clause of itself), or under a negation
        if place is not None and c:
            c = f"{c} at the {place}"  # "floor: biggest volume" is "biggest volume at the bottom"
        elif _LEAD.match(c.lower()) and _EXPLICIT_PLACE.search(c.lower()):
            c = _LEAD.sub("", c.lower())  # the place is said: the lead adds nothing
        # "lighter and lighter until the floor" goes toward the floor
        c = _UNTIL.sub(r"toward the \1", c)
        if not c or not _says_a_place(c.lower()):
            continue
        r = reading(c)
        if r is None or len(r.parts) != 1:
            continue
        if r.parts[0].key == "size" and footprint and not _SIZE_SAID.search(c.lower()):
            continue
        out.append((c, r.name, at))
    return out


def disagreement(text: str, name: str) -> str | None:
    """Why the reading ``name`` (a canonical name, such as ``weight & size ascending``) of
    ``text`` contradicts what the grammar reads of ``text``, in a few words; None when nothing
    does."""
    return check_reading(text, name)[0]


def confirmed(text: str, name: str) -> bool:
    """Whether the grammar confirms the reading ``name`` of ``text`` part by part: each of its keys,
    in its order, is the reading of a clause the parser reads on its own, in that order in the text
    ("Light to heavy going up. Same weight: shaky ones first." -> ``weight ascending & stability
    ascending``), the first before any talk of ties, and nothing contradicts it
    (:func:`disagreement`).  Not for a text that turns "first" and "last" over (from the top down),
    or whose priority words put a later key first ("heaviest at the bottom, but size matters
    most"): there the order of the clauses is not the order of the keys."""
    return check_reading(text, name)[1]


def stated(text: str, name: str) -> bool:
    """Whether ``name`` is one key and the first clause of ``text`` that the parser reads on its own
    reads as exactly that key and direction (of a list said from the top, only a clause that places
    the key by an end counts: "..., down to the rock-steady box on the floor", not "lightest first")."""
    if " & " in name:
        return False
    said = _placed_clauses(text)
    return bool(said) and said[0][1] == name


def _placed_clauses(text: str, pieces: list[tuple[str, int, bool]] | None = None) -> list[tuple[str, str, int]]:
    """:func:`_clause_readings` of ``text`` that hold whichever end it counts from: in a text said
    from the top down, a clause's "first" and "last" are turned over, so only the clauses that
    place a key by the bottom or the top ("the loosest contents at the floor") are kept."""
    clauses = _clause_readings(text, pieces)
    if _TOP_DOWN.search(text.lower()) is not None:
        clauses = [c for c in clauses if not _ORDER_WORDS.search(c[0].lower())]
    return clauses


#: what a range said in a text counted from the top is read as: "from top to bottom, <range>"
_FROM_THE_TOP = "from top to bottom, "


def _counted_from_the_top(text: str, pieces: list[tuple[str, int, bool]]) -> list[tuple[str, str]]:
    """(clause, reading) of each clause of a text counted from the top down ("From top to bottom:
    lightest to heaviest; if tied on weight, from most stable to least stable") that names no
    place, no placing order and no orientation of its own and is under no unread negation, read
    as the rule parser reads it in the text's orientation: the range "from most stable to least
    stable" then puts the least stable lowest.  A clause the parser does not read so, or reads
    as more than one key, gives nothing."""
    from .preferences import reading

    cue = _TOP_DOWN.search(text.lower())
    if cue is None:
        return []
    out = []
    for i, (clause, at, negated) in enumerate(pieces):
        c = clause.strip(" -\u2013\u2014>").strip()
        low = c.lower()
        if negated or at + len(clause) <= cue.start() or not c or _ORDER_WORDS.search(low):
            continue
        if (own := _TOP_DOWN.search(low)) is not None:
            # "equal weight -> top down from big to small": what follows the clause's own orientation
            # (the same as the text's), or what comes before it ("biggest to smallest going down")
            c = c[own.end():].strip(" ,:") or c[:own.start()].strip(" ,:")
            low = c.lower()
        # "biggest to smallest going down", "heaviest down to lightest": the text's own way, said again
        c = re.sub(r"\s+(?:(?:going|moving|heading|as you go) )?down(?:wards?)?(?=\s*$)", "", c)
        c = re.sub(r"\bdown to\b", "to", c)
        c = re.sub(r"^(?:(?:the )?ties|tied ones|tie-?breaks?)\s+(?:go|goes|run|runs)\s+", "", c, flags=re.I)  # "ties go ..."
        low = c.lower()
        # the piece after it when only a comma parts them ("wide to narrow, bottom to top")
        nxt = pieces[i + 1] if i + 1 < len(pieces) else None
        after = nxt[0].lower() if nxt is not None and text[at + len(clause):nxt[1]].strip() == "," else ""
        after = re.sub(r"\bdown to\b", "to", after)
        if not c or any(_OWN_PLACE.search(x) or _TOP_DOWN.search(x) or _PARSER_TOP_DOWN.search(x) for x in (low, after)):
            continue  # a place or an orientation of its own ("wide to narrow, bottom to top"): not counted from the top
        r = reading(_FROM_THE_TOP + c)
        if r is not None and len(r.parts) == 1:
            out.append((c, r.name))
    return out


def check_reading(text: str, name: str) -> tuple[str | None, bool]:
    """(:func:`disagreement`, :func:`confirmed`) of the reading ``name`` of ``text``, with the
    text's clauses read once."""
    from .preference_parser import _priority_guard

    low = text.lower()
    if (m := _OPEN.search(low) or _TAKEN_BACK.search(low) or _NO_ORDER_AFTER_ALL.search(low)) is not None:
        return f"it takes its rule back or leaves it open ({m.group(0).strip(' .,!?')!r})", False
    if (cond := _world_condition(low)) is not None:
        return f"its rule holds only under a condition ({cond!r})", False
    parts = name.split(" & ")
    keys = [p.split()[0] for p in parts]
    if (why := _no_order(low, keys)) is not None:
        return why, False
    if len(parts) == 2 and len({p.endswith("ascending") for p in parts}) > 1 and (m := _SAME_WAY.search(low)):
        # (of three keys, which two go the same way is not said here)
        return f"it says a later key goes the same way ({m.group(0)!r}), and the reading turns it", False
    pieces = _pieces(text)
    if (key := _opposite_clauses(text, pieces)) is not None:
        return f"two of its parts read {key} in both directions", False
    named = keys_named(text)
    if len(keys) == 1 and len(named) <= 1 and (m := _BOTH_TRENDS.search(low)) is not None:
        # "I want volume increasing upwards and also decreasing upwards"
        return f"it has {keys[0]} both rise and fall the same way ({m.group(0)!r})", False
    if not named and (m := _UNMEASURED_WORDS.search(low)) is not None:
        return f"it orders by {m.group(0)!r}, which the robot does not measure", False
    if "size" in keys and "size" in named and "footprint" in named:
        # "then smaller bottoms going up": a size word of the base names the footprint, not the size
        of_base = re.sub(rf"\b(?:{_KEY_WORDS['size']})\s+(?:bottoms?|bases?|footprints?|faces?|surfaces?|undersides?)\b",
                         " ", low)
        if not keys_named(of_base) & {"size"}:
            named = named - {"size"}
    if named and not set(keys) <= named:
        extra = ", ".join(k for k in keys if k not in named)
        return f"it uses {extra}, which the text does not name", False
    if keys == ["footprint"] and "size" in named and not re.search(_VOLUME_WORDS, low):
        named = named - {"size"}  # "the box with the littlest bottom": a size word of the base
    if len(keys) == 1 and len(named - _degree_size(low)) >= 2 and (m := _SECOND_KEY.search(low)):
        return f"the text has a second rule ({m.group(0)!r}) and the reading one key", False
    top_down = _TOP_DOWN.search(low) is not None
    clauses = _placed_clauses(text, pieces)
    by_key = dict(zip(keys, parts))
    for clause, said, _ in clauses:
        if by_key.get(said.split()[0]) != said:
            return f"the clause {clause!r} reads as {said!r}", False
    if top_down:
        for clause, said in _counted_from_the_top(text, pieces):
            if by_key.get(said.split()[0], said) != said:
                return f"the clause {clause!r}, counted from the top as the text says, reads as {said!r}", False
        return None, False
    if _priority_guard(low) is not None:
        return None, False
    found = {}
    for _, said, at in clauses:
        found.setdefault(said.split()[0], (said, at))
    at = -1
    for part in parts:
        said, where = found.get(part.split()[0], (None, -1))
        if said != part or where <= at:
            return None, False
        at = where
    tie = _TIE_WORDS.search(low)
    return None, tie is None or tie.start() > found[keys[0]][1]
