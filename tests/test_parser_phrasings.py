"""The rule parser on phrasings written by hand, apart from the generator that shares its
vocabulary: each is read right or refused, never read wrong.  ``None`` marks texts that must be
refused (they are ambiguous, or their words are outside the grammar)."""

import json
from collections import Counter
from pathlib import Path

import pytest

from hiddenprops.preferences import PreferenceError, parse_preference

W, WA, S, SA, Z, ZA, F, FA = ("weight", "weight ascending", "stability", "stability ascending",
                              "size", "size ascending", "footprint", "footprint ascending")

#: tie-break markers written for session 11 (questions, bare "ties:", approximate ties, "also" and
#: "too" naming the tie, two tied keys, the breaking key named in the marker, no comma after it)
TIE_MARKERS_11 = [
    ("heaviest at the bottom. same weight? the bigger one lower", "weight & size"),
    ("widest base at the bottom; tie? then the heavier one lower", "footprint & weight"),
    ("most stable at the bottom; if they have the same stability, the lighter one goes lower", "stability & weight ascending"),
    ("biggest at the bottom, and among items with roughly the same volume the heavier one goes lower", "size & weight"),
    ("heaviest at the bottom; if two weigh about the same, the wider one goes lower", "weight & footprint"),
    ("lightest at the bottom; if weights tie, the bigger box goes lower; if size also ties, the steadier one goes lower",
     "weight ascending & size & stability"),
    ("heaviest at the bottom; if weights tie, bigger lower; for equal weight and size, the more stable one goes lower",
     "weight & size & stability"),
    ("heaviest at the bottom, ties: bigger lower, still tied: steadier lower", "weight & size & stability"),
    ("biggest at the bottom; use weight as the tie-breaker, heavier lower", "size & weight"),
    ("heaviest at the bottom, and volume only breaks ties, with the smaller box lower", "weight & size ascending"),
    ("heaviest at the bottom; then for equal weights, narrower base lower", "weight & footprint ascending"),
    ("could you put the heaviest at the bottom, and if two weigh the same, the bigger one lower?", "weight & size"),
    ("heaviest at the bottom; if weights match, the one whose contents rattle more goes lower", "weight & stability ascending"),
    ("most stable at the bottom; when stability ties, the one with less base area goes lower",
     "stability & footprint ascending"),
    ("biggest at the bottom; if sizes match, heavier lower; if that ties too, wider base lower", "size & weight & footprint"),
    ("lightest at the bottom, and for equal weights put the steadier one underneath", "weight ascending & stability"),
    # the condition after the rule it governs
    ("biggest at the bottom, then the heavier one lower if sizes tie", "size & weight"),
    ("most stable at the bottom; the lighter one lower when they have the same stability", "stability & weight ascending"),
    ("heaviest at the bottom, then the bigger one lower if sizes tie", None),
    ("heaviest at the bottom, then the bigger one lower if possible", None),
    # the marker names keys that are not the ones before it, or names one twice
    ("heaviest at the bottom; for equal weight and stability, the bigger one lower", None),
    ("heaviest at the bottom; use size as the tie-breaker, steadier lower", None),
    ("heaviest at the bottom; same size? the steadier one lower", None),
    ("heaviest at the bottom; if size also ties, the steadier one lower", None),
    ("heaviest at the bottom; if weights tie, bigger lower; if weight and weight tie, steadier lower", None),
    # an orientation in one part and an order word in another; a word that blurs the scope
    ("from the top down, light to heavy; if weights tie, the wider one first", None),
    ("heaviest at the bottom; if two weigh the same the bigger one goes lower, generally", None),
    ("heaviest at the bottom; if two weigh the same, usually the bigger one lower", None),
]

#: more everyday forms (session 11): intensifiers, "anything" after a verb of placing, a trailing
#: purpose with no preference word, "down first", pyramids
EVERYDAY_11 = [
    ("the steadiest box at the base, then gradually looser ones above", "stability"),
    ("progressively lighter boxes toward the top", "weight"),
    ("never place anything heavy up high", "weight"),
    ("don't put anything that sloshes at the top", "stability ascending"),
    ("biggest boxes at the bottom so the scanner can read the labels", "size"),
    ("lightest at the bottom so it's easier for me to unpack", None),  # "unpack" may carry an order
    ("put the widest ones down first", "footprint"),
    ("the steadiest ones go down first", "stability"),
    ("from the top, the lightest ones go down first", None),  # first counted from where?
    ("stack them like a pyramid: big boxes low, small ones high", "size"),
    ("an inverted pyramid, please: narrowest base at the bottom", "footprint ascending"),
    # the pyramid must agree with the rest, and name volume or base area through it
    ("like a pyramid: narrow boxes at the bottom", None),
    ("like a pyramid, heaviest at the bottom", None),
    ("build it like a pyramid", None),
    ("an upside-down pyramid with the biggest at the bottom", None),
    # first ... at the bottom, last ... on top: placing order, when nothing says where counting starts
    ("begin with the heaviest box and finish with the lightest one on top", "weight"),
    ("steadiest first, at the bottom", "stability"),
    ("heaviest first, on top", None), ("heaviest last at the bottom", None),
    ("from the top, lightest last, at the bottom", None),
    # spoken priority labels: each part names one key and its direction, in order
    ("first priority is weight, heaviest at the bottom. second priority is size, smallest lower",
     "weight & size ascending"),
    ("main rule: footprint, widest base lower; second rule: stability, steadiest lower", "footprint & stability"),
    ("stability is the top priority, loosest at the bottom. then weight, heaviest at the bottom",
     "stability ascending & weight"),
    ("priority one: size, biggest lower. priority two: weight, lightest lower. priority three: stability, "
     "steadiest lower", "size & weight ascending & stability"),
    ("first priority is weight, biggest at the bottom", None),
    ("size is secondary, big lower", None),
    ("second rule: weight, heaviest lower. main rule: size, biggest lower", None),
    # the table is the bottom; two adjectives of one end before "contents"; "would you mind"
    ("the biggest box goes directly on the table", "size"),
    ("boxes with loose, rattling contents on the table", "stability ascending"),
    ("would you mind putting the narrowest base at the bottom?", "footprint ascending"),
    ("boxes with loose, rigid contents at the bottom", None),
    ("the lightest go on the table last", None),
    # a negated rule restated positively (both must say the same); a range "working up to"
    ("never put rattly boxes at the bottom. the most stable ones go at the bottom", "stability"),
    ("don't put small boxes underneath: biggest at the bottom", "size"),
    ("don't put heavy boxes on top; lightest at the bottom", None),
    ("avoid wide boxes up high; heaviest at the bottom", None),
    ("lightest at the bottom, working up to the heaviest", "weight ascending"),
    ("biggest at the bottom, working up to the heaviest", None),
    # "X decides first", "next comes X", "sort first by X", "rank by X"
    ("weight decides first (heavier lower), then volume breaks ties (smaller lower)", "weight & size ascending"),
    ("stability matters most: steadiest lower. next comes footprint, wider lower", "stability & footprint"),
    ("rank them first by size, biggest at the bottom", "size"),
    # each key named with the other's direction, whatever the other part says (misread before)
    ("by weight, biggest lower; then by size, heaviest at the bottom", None),
    ("weight matters most: smallest lower; then size, heaviest lower", None),
    # found by pairing single-key clauses (misread before): crowning is the top whichever way the
    # boxes are counted; a label places its list up to a "then", not the key after it; an
    # orientation in one sentence and first / last / a range in another refuses
    ("from the top down: lightest first. crown the pile with the biggest box", None),
    ("crown the pile with the biggest box", "size ascending"),
    ("top: the lightest, then footprint ascending", "weight & footprint ascending"),
    ("top layer: wobbly boxes, then weight ascending", "stability & weight ascending"),
    ("going from top to bottom, go from lightest to heaviest. widest first", None),
    ("from the top down: lightest first. the tiniest items finish the stack", None),
    # "the rest (of the load)" and "everything else" are the others; a purpose ends at its sentence
    ("let the widest box carry the rest of the stack", "footprint"),
    ("the steadiest boxes should support everything else", "stability"),
    ("biggest boxes on top so the camera can see them; smallest at the bottom", "size ascending"),
    ("heaviest at the bottom so the top stays light", None),
    ("heaviest at the bottom; the rest by size", None),
]

#: tie-break conditions in free words (session 12): any clause of a closed vocabulary (leads such as
#: if / when / where / among / any / matching, subjects, a tie word, key nouns, "equally" + adjective)
#: names the tied key, which must be the key before it
GENERIC_TIES_12 = [
    ("heaviest at the bottom. any boxes the same weight, the bigger one lower", "weight & size"),
    ("biggest at the bottom; two with the same volume: heavier one lower", "size & weight"),
    ("widest base at the bottom. when the base areas are identical, put the heavier box lower", "footprint & weight"),
    ("lightest at the bottom; matching weights: the steadier one lower", "weight ascending & stability"),
    ("smallest at the bottom, tie on volume, wider base goes lower", "size ascending & footprint"),
    ("most stable at the bottom. where two are equally stable, heavier one lower", "stability & weight"),
    ("narrow bases low, wide bases high. when two bases are the same size, the heavier box goes lower",
     "footprint ascending & weight"),
    ("heavy boxes down, light boxes up. when two boxes weigh exactly the same, the one with the smaller base "
     "area goes lower", "weight & footprint ascending"),
    ("heaviest at the bottom, but when two weigh the same, the bigger one lower", "weight & size"),
    ("heaviest at the bottom. if you've got a couple that are the exact same weight, the bigger one goes lower",
     "weight & size"),
    ("largest footprint at the bottom, and the heavier one lower whenever two footprints are equal",
     "footprint & weight"),
    ("biggest at the bottom; if volume ties, heavier lower; same volume and same weight: steadier lower",
     "size & weight & stability"),
    ("heaviest at the bottom; for ties in weight, the steadier lower; still a tie? the bigger one lower",
     "weight & stability & size"),
    ("heaviest at the bottom, ties by volume, bigger lower", "weight & size"),
    # the condition names another key than the one before it, two keys not joined, or is no tie
    ("heaviest at the bottom. any boxes the same size, the steadier one lower", None),
    ("biggest at the bottom; where two are equally heavy, the wider one lower", None),
    ("heaviest at the bottom; when the weight and size are identical, the steadier lower", None),
    ("heaviest at the bottom. if two are not the same, the bigger one lower", None),
    ("heaviest at the bottom; when two boxes weigh the same or more, the bigger one lower", None),
    # found by the session-12 review (each class is in adversarial_phrasings.json too): "but for"
    # is "except", a condition naming no key, the load on a box, numbers, "as" comparisons, a
    # condition naming the volume and the base
    ("heaviest at the bottom; if two are the same but for weight, wider lower", None),
    ("heaviest at the bottom; if two have the same contents, put the wider one lower", None),
    ("heaviest at the bottom; if the weight on them is the same, wider lower", None),
    ("heaviest at the bottom; if boxes 3 and 4 weigh the same, wider lower", None),
    ("heaviest at the bottom; if two weigh the same as the widest box the sturdier one lower", None),
    ("widest at the bottom; if two are the same size and have the same base, the heavier one lower", None),
    ("shifting heavy boxes to the bottom", None),  # the verb, not contents that shift
    # more closed forms: "if they're still tied", "if even that ties", "ties in weight are broken
    # by", "for ties in both", "at equal weight (and size)", "among equally sized boxes"
    ("heaviest at the bottom. if two weigh the same, the steadier lower. if they're still tied, the bigger lower",
     "weight & stability & size"),
    ("biggest at the bottom; when two are equally big, the narrower base lower; if even that ties, the lighter lower",
     "size & footprint ascending & weight ascending"),
    ("lightest at the bottom. ties in weight are broken by volume, biggest lower", "weight ascending & size"),
    ("by bulk, largest at the base; for ties in bulk, looser lower; for ties in both, heavier lower",
     "size & stability ascending & weight"),
    ("the heavier, the lower; at equal weight, the bigger, the lower", "weight & size"),
    ("smallest at the bottom; among equally sized boxes, the heavier one lower", "size ascending & weight"),
    ("heaviest at the bottom; for ties in both, bigger lower", None),
    ("widest base at the bottom; ties in size are broken by weight, heaviest lowest", None),
]

#: arrows as people type them (session 12): "to" between two ends or two positions, "at the"
#: before a place, a colon after a condition or label (between key names: their order); a chain
#: of arrows only as a range ("heavy -> medium -> light" is refused, "heaviest -> widest -> bottom" too)
ARROWS_12 = [
    ("heavy \u2192 light, bottom \u2192 top", "weight"),
    ("heavy -> light, top -> bottom", "weight ascending"),
    ("wide base \u2192 bottom, narrow base \u2192 top", "footprint"),
    ("steadiest -> bottom", "stability"),
    ("heaviest at the bottom; same weight \u2192 bigger one lower", "weight & size"),
    ("biggest at the bottom, ties -> heavier lower", "size & weight"),
    ("small to big, bottom to top", "size ascending"),
    ("light to heavy, from the top down", "weight"),
    ("sort by weight \u2192 size", "weight & size"),  # key names in order, as "sort by weight: size"
    ("weight -> stability -> size", None),  # a chain of arrows is read only as a range
    ("heavy \u2192 stable", None),
]

#: words and key phrases (session 12): contents that slosh or shift, quiet or snug boxes, nouns
#: for light and heavy boxes, "by how stable the contents are", "a box's contents"
WORDS_12 = [
    ("the sloshiest boxes at the bottom", SA), ("shifty boxes on top", S), ("stillest contents lowest", S),
    # quiet, calm and snug were taken out again: "quiet, please", "calm down", "stack snug"
    ("quiet boxes at the bottom", None), ("the calmest box at the base", None),
    ("lightweights at the base, heavyweights at the peak", WA), ("featherweights on top", W),
    ("order by how stable the contents are, most stable at the bottom", S),
    ("sort by how heavy they are, heaviest at the bottom", W),
    ("the more a box's contents slide around, the lower it goes", SA),
    ("sort by how light they are, heaviest at the bottom", None),
    ("by how stable the contents are", S),
    # a size word with no noun of its own in a sentence that names the footprint and no volume
    ("sort by base area, largest at the bottom", F), ("footprint biggest at bottom", F),
    ("small-footprint boxes on top", F), ("large footprint low, small high", None),
    ("by footprint, largest at the bottom, then by volume, smallest lower", "footprint & size ascending"),
    ("biggest footprint at the bottom and the biggest boxes on top", None),
    ("widest base at the bottom, smaller on top by volume", None),
    ("largest footprint at the bottom, small ones on top", None),
    # found by the second session-12 review: the footprint named as a later key or set aside, a
    # size word before the footprint, "the next largest", a new key after the footprint
    ("largest at the bottom, footprint next", None), ("biggest at the bottom, whatever the footprint", None),
    ("biggest lowest & footprint", None), ("the big heavy boxes at the bottom, smallest footprint on top", None),
    ("largest base area at the bottom, the next largest above it", None),
    ("widest footprint first, then the smallest on top", None),
    # where the stack starts and ends, said of the tower; a cap, a crown, a foundation
    ("start the tower with the heaviest box and work your way up to the lightest one", W),
    ("begin at the bottom with the steadiest box", S), ("end on top with the biggest box", ZA),
    ("the least stable box as the foundation and the most stable as the cap", SA),
    ("sort by volume, the bulkiest at the base and the tiniest crowning the tower", Z),
    ("from the top down, start with the heaviest", WA),
    ("largest base area down, smallest up", None),  # "base ... down" may say how each box is turned
    ("start at the top with the heaviest box, then lighter", None),
    ("from the top down, begin at the bottom with the heaviest", None),
    ("from the top down, start the tower with the lightest", None),
    ("quiet, please: heaviest at the bottom", None), ("end on top with a light cover", None),
    # found by the third session-12 review: vocatives, "calm down", two connectives in a row, the
    # load a box takes up
    ("quiet, robot: heaviest at the bottom", None), ("steady: heaviest at the bottom", None),
    ("calm down, heaviest at the bottom", None), ("sturdy, heaviest at the bottom", "stability & weight"),
    ("widest footprint at the bottom, then, after that, the smallest on top", None),
    ("widest footprint at the bottom, then the smaller ones on top", None),
    ("widest footprint first, then the smallest boxes on top", "footprint & size"),
    ("the more weight a box takes up, the lower it goes", None),
    # found by the fourth session-12 review: words said to someone anywhere, the load a box
    # takes, how to stack, a size word listed with the footprint
    ("very steady, please: biggest at the bottom", None), ("heaviest at the bottom - steady, robot", None),
    ("steady now - lightest on top", None), ("the boxes that take the most weight at the bottom", None),
    ("stack steady, heaviest at the bottom", None), ("widest footprint and biggest at the bottom", None),
    ("wider base, bigger lower", None), ("by footprint, widest lower, on top of that biggest at the bottom", None),
    # found by the fifth review: a tie phrase after the footprint, the same end said again
    ("widest base at the bottom, among equals the biggest lower", None),
    ("widest base at the bottom, of those the biggest lower", None),
    ("widest base at the bottom, biggest at the bottom", None),
    # the sixth review: another key said with a verb between the footprint and the size word
    ("widest base at the bottom, boxes that weigh more lower, smallest on top", None),
    ("widest base at the bottom, the ones whose contents stay still lower, smallest on top", None),  # a bare key, as "by stability": most at the bottom
]

CASES = {
    "synonyms": [
        ("hefty boxes at the bottom", W), ("feather-light boxes on top", W),
        ("the flimsiest box on top", S), ("chunky ones underneath", Z), ("tiny boxes at the top", Z),
        ("sturdy boxes at the base", S), ("wobbly ones on top", S), ("shaky boxes up high", S),
        ("broad boxes below", F), ("narrow boxes at the bottom", FA), ("massive boxes down low", W),
        ("lightweight boxes at the bottom", WA), ("bulky boxes at the top", ZA),
        ("the roomiest box at the bottom", Z), ("compact boxes underneath", ZA),
        ("solid boxes at the bottom", S), ("loose boxes at the bottom", SA),
        ("rigid boxes on top", SA), ("the steadiest box goes on the floor", S),
        ("rattly boxes higher up", S), ("the widest box on the ground", F),
        ("unsteady boxes at the top", S), ("large boxes lower down", Z), ("little boxes on top", Z),
    ],
    "superlatives and degree": [
        ("heaviest at the bottom", W), ("lightest at the bottom", WA), ("most stable on top", SA),
        ("least stable on top", S), ("the most massive box at the bottom", W),
        ("the least stable boxes at the bottom", SA), ("more stable boxes lower", S),
        ("less stable boxes lower", SA), ("the biggest box on top", ZA), ("smallest at the bottom", ZA),
    ],
    "noun phrases": [
        ("boxes that weigh the most at the bottom", W), ("boxes that weigh the least underneath", WA),
        ("the boxes with the largest base area at the bottom", F),
        ("boxes that take up the most floor space at the bottom", F),
        ("boxes that take up the least floor space on top", F),
        ("boxes whose contents rattle on top", S), ("boxes whose contents don't move at the bottom", S),
        ("boxes with loose contents at the bottom", SA), ("the box with the smallest footprint on top", F),
        ("boxes with the most volume underneath", Z), ("largest base area first", F),
        ("biggest footprint at the bottom", F),
    ],
    "negation": [
        # session 7: a negated position, then the opposite one for the same boxes ("they")
        ("Don't put the heavy boxes at the bottom; they belong at the top.", WA),
        ("Don't put the boxes with loose parts on top; they go at the bottom.", SA),
        ("don't put the big boxes at the bottom; put them up top", ZA),
        ("never put light boxes at the bottom; they should go on top", W),
        ("don't put heavy boxes on top; they go on top", None),
        ("don't put heavy or bulky boxes at the bottom; they go on top", None),
        ("don't put heavy boxes on top; they go at the bottom unless they are wobbly", None),
        ("don't put heavy boxes on top", W), ("do not put light boxes at the bottom", W),
        ("never put wobbly boxes at the bottom", S), ("avoid big boxes on top", Z),
        ("avoid narrow boxes at the bottom", F), ("no heavy box on a light one", W),
        ("no light box under a heavy one", W), ("no big box above a small one", Z),
        ("never put a heavy box on top of a light one", W),
        ("never put a stable box on top of a wobbly one", S),
        ("keep the light boxes away from the bottom", W), ("keep the wobbly boxes away from the bottom", S),
        ("keep the heavy boxes away from the top", W), ("don't put the lightest box at the bottom", W),
        ("no small box under a big one", Z), ("never put the wide boxes on top", F),
        # negations outside the known constructions refuse
        ("not heaviest at the bottom", None), ("heavy boxes not on top", None),
        ("nothing heavy on top", W), ("don't put heavy boxes on top of nothing", None),
        ("not the heaviest at the bottom but the lightest", None), ("never heavy", None),
        ("no boxes on top", None), ("heavy boxes at the bottom, not light ones", None),
        ("avoid putting heavy boxes on top", W), ("it is not true that heavy boxes go on top", None),
    ],
    "comparatives": [
        ("the more a box weighs, the lower it goes", W), ("the more a box weighs, the higher it goes", WA),
        ("the less a box weighs, the lower it goes", WA), ("the heavier the box, the lower it goes", W),
        ("the lighter the box, the higher it goes", W), ("the heavier a box is the lower it goes", W),
        ("the steadier a box is, the lower it goes", S), ("the more stable a box is, the lower it goes", S),
        ("the less stable a box is, the higher it goes", S), ("the more a box rattles, the higher it goes", S),
        ("the bigger a box is, the lower it goes", Z), ("the smaller the box, the higher it goes", Z),
        ("the wider a box is, the lower it goes", F), ("the narrower the box, the lower it goes", FA),
        ("the more volume a box has, the lower it goes", Z),
        ("the more floor space a box takes, the lower it goes", F),
        ("the heavier the box, the higher it should go", WA),
        ("the more a box weighs, the less it should be on top", None),
        ("the heavier, the better", None), ("the more the merrier", None),
    ],
    "first and last": [
        ("heaviest first", W), ("lightest first", WA), ("heaviest last", WA), ("lightest last", W),
        ("most stable first, least stable last", S), ("biggest first and smallest last", Z),
        ("widest first", F), ("narrowest last", F), ("first the heaviest, then the most stable", None),
        ("the sturdy ones first", S),
        ("The heaviest box goes in last, at the very top.", WA), ("heaviest first, at the bottom, then by size", "weight & size"),
        ("the heaviest box goes last, at the bottom", None), ("heaviest first, at the top", None),
        ("Avoid having heavy boxes underneath light ones.", WA), ("avoid putting heavy boxes on top", W),
        ("The bulkiest boxes should support the smaller ones.", Z), ("The roomiest boxes hold up everything else.", Z),
        ("the lightest boxes support the heavier ones", WA), ("the sturdiest box supports the heavy ones", None),
        # session 7: "X first, then Y" with Y the other end of X's key continues the range
        ("biggest boxes first then smaller ones", Z), ("heaviest first, then lighter ones", W),
        ("the lightest box first, then the heavier ones.", WA),
        ("top to bottom: lightest first, then heavier ones", W),
        ("heaviest first, then smallest", None), ("heaviest first then heavier", None),
        ("don't put the heaviest first, then lighter ones", None),
    ],
    "carry": [
        ("the sturdiest box should carry the others", S), ("the heaviest box carries the rest", W),
        ("the biggest boxes support the others", Z), ("let the widest box hold up the others", F),
        ("the lightest box should bear the others", WA), ("heavy boxes carry light ones", None),
        ("the others carry the heaviest", None), ("the heaviest box should not carry the others", None),
    ],
    "ranges": [
        ("heaviest to lightest", W), ("from lightest to heaviest", WA), ("stack them big to small", Z),
        ("order from wide to narrow", F), ("from bottom to top: heavy to light", W),
        ("from top to bottom, light to heavy", W), ("top to bottom: heaviest to lightest", WA),
        ("bottom to top, smallest first and biggest last", ZA), ("top to bottom, smallest first", Z),
        ("from stable to wobbly", S), ("from heavy to heavy", None), ("heavy to light at the top", None),
        ("from heavy to big", None),
    ],
    "mixed": [
        ("heaviest at the bottom, then most stable at the bottom", "weight & stability"),
        ("most stable first, then by weight", "stability & weight"),
        ("sort by weight, then by size", "weight & size"),
        ("light and small boxes on top", "weight & size"),
        ("heavy and stable boxes at the bottom", "weight & stability"),
        ("first the heaviest at the bottom, then the biggest at the bottom, then the steadiest at the bottom",
         "weight & size & stability"),
        ("lightest on top; after that, widest at the bottom", "weight & footprint"),
        ("don't put heavy boxes on top, then keep wobbly boxes away from the bottom", "weight & stability"),
        ("the more a box weighs, the lower it goes, then biggest at the bottom", "weight & size"),
        ("sort by size, smallest first, then by weight", "size ascending & weight"),
        ("heaviest at the bottom and lightest at the bottom", None),
        ("heavy boxes on top and at the bottom", None),
        ("heaviest at the bottom, then lightest at the bottom", None),
    ],
    "canonical": [
        ("weight", W), ("weight ascending", WA), ("weight & stability", "weight & stability"),
        ("size & stability", "size & stability"), ("footprint ascending", FA), ("by weight", W),
        ("stack by size", Z), ("sort by footprint", F), ("Weight & Size", "weight & size"),
        ("stability ascending & weight", "stability ascending & weight"),
    ],
    "unknown words": [
        ("make it pretty", None), ("blue boxes first", None), ("heavy-ish boxes at the bottom", None),
        ("put the boxes with bottles at the bottom", None), ("fragile boxes on top", None),
        ("cold boxes at the bottom", None), ("the boxes I like best at the bottom", None),
        ("heaviest at the bottom unless it is fragile", None), ("maybe heavy boxes at the bottom", None),
        ("heavy boxes at the bottom, except box3", None), ("sort by colour", None),
        ("expensive boxes on top", None), ("the boxes that clink when shaken go near the top", None),
        ("glass at the bottom", None), ("heaviest in the middle", None),
    ],
    "trends, labels, start and end (session 4)": [
        ("weight decreasing from bottom to top", W), ("mass increasing upwards", WA),
        ("size shrinking as you go up", Z), ("stability rising towards the top", SA),
        ("footprint decreasing from top to bottom", FA), ("volume goes down as you go up", Z),
        ("weight decreasing", None), ("weight increasing and decreasing upward", None),
        ("heaviness decreasing upward", None), ("weight decreasing sideways", None),
        ("bottom: the heaviest; top: the lightest", W), ("top layer: wobbly boxes", S),
        ("bottom row: the smallest", ZA), ("top: heaviest, bottom: heaviest", None),
        ("start the stack with the heaviest box", W), ("begin with the smallest crate", ZA),
        ("finish the stack with the wobbliest parcel", S), ("crown the pile with the biggest box", ZA),
        ("end with the lightest", W), ("the sturdiest cartons start the stack", S),
        ("the tiniest items finish the stack", Z), ("start with", None), ("crown the stack", None),
        ("start the stack with the heaviest box and end with the heaviest box", None),
        ("keep shaky packages off the bottom", S), ("keep heavy crates off the top", W),
        ("keep heavy crates off", None), ("the lightest box sits on top of all the others", W),
        ("the widest box goes under the others", F), ("heaviest first, and among equals the steadiest first",
                                                      "weight & stability"),
        ("biggest at the bottom, secondarily the heaviest at the bottom", "size & weight"),
        ("weight counts most, then size", "weight & size"),
        ("rock-solid containers at the foot of the stack", S), ("rickety totes at the summit", S),
        ("voluminous goods down low", Z), ("petite items at the base", ZA),
        ("slender boxes on the floor", FA), ("wide-based crates at the peak", FA),
        ("small-footprint boxes at the bottom", FA), ("solid-feeling boxes underneath", S),
        ("nothing rickety at the bottom", S), ("no lightweight parcels underneath", W),
        ("nothing at the bottom", None), ("no heavy and no light boxes on top", None),
        ("whichever box weighs least goes on top", W), ("the box whose insides slosh around goes on top", S),
        ("the steadier the crate, the closer to the floor", S), ("the wider it is, the further down", F),
        ("the more floor a box covers, the lower it belongs", F),
        ("the heavier the box, the further sideways", None),
        ("make the foundation out of the heaviest boxes", W), ("make the top out of the heaviest", None),
        ("top-down: lightest to heaviest", W), ("bottom-up: smallest to biggest", ZA),
        ("from least to most stable", SA), ("from most to least massive", W),
        ("blue crates at the summit", None), ("fragile parcels at the peak", None),
    ],
    "orders, tie-breaks, inherited positions and contents (session 5)": [
        ("stack by mass in descending order from the bottom", W), ("ascending weight from bottom to top", WA),
        ("sizes in ascending order", ZA), ("in descending order of stability", S),
        ("stability, ascending, from the top", S), ("weight increasing toward the top", WA),
        ("volume decreasing towards the bottom", ZA), ("weight increasing", None),
        ("descending order of colour", None),
        ("weight should decrease as the stack grows", W), ("size must grow as the pile rises", ZA),
        ("stability should drop with height", S), ("mass has to decrease down the stack", WA),
        ("heaviest at the bottom; break ties with stability", "weight & stability"),
        ("biggest first, ties broken by weight", "size & weight"),
        ("heaviest lowest, tiebreaker: steadiness", "weight & stability"),
        ("sort by stability first and weight second", "stability & weight"),
        ("by size first, weight second and stability third", "size & weight & stability"),
        ("sort by colour first and weight second", None),
        ("largest footprint first, then heaviest", "footprint & weight"),
        ("lightest on top, then the smallest", "weight & size"), ("then heaviest", None),
        ("sort them heaviest-first from the ground up", W), ("lightest-first, from the top down", W),
        ("smallest to biggest, top to bottom", Z), ("heaviest first, bottom to top", W),
        ("from the most stable at the bottom to the least stable at the top", S),
        ("from the lightest on top to the heaviest at the bottom", W),
        ("a wobbly box should never end up under a steady one", S),
        ("a heavy crate must not go on a light one", W), ("heavy boxes are never above light ones", W),
        ("a heavy box should never not go under a light one", None),
        ("the box that doesn't rattle at all goes at the bottom", S),
        ("boxes that clatter when tilted go up top", S), ("parcels which never shift go lowest", S),
        ("boxes that make noise when shaken on top", S), ("the box that rattles the most at the bottom", SA),
        ("the weightiest box anchors the stack", W), ("the roomiest carton forms the base", Z),
        ("the lightest box is the top of the tower", W), ("put the dense, heavy cartons at ground level", W),
        ("light boxes go at the very top of the tower", W), ("the box with the tiniest base sits on top", F),
        ("the crate with the broadest bottom goes first", F), ("largest base at the bottom", F),
        ("the stack should get lighter toward the top", W), ("boxes that weigh more go lower", W),
        ("items that weigh little near the top", W), ("well-packed boxes at the bottom", S),
        ("loosely packed cartons up high", S), ("above all, heaviest at the bottom", W),
        ("most importantly the sturdiest at the base", S), ("bottom-most: the biggest", Z),
        ("I'd prefer the heaviest at the bottom, ideally", W), ("reserve the top for the lightest", W),
        ("the base should be made of the widest boxes", F), ("prioritize weight, then size", "weight & size"),
        ("heaviest at the bottom unless the robot is tired", None), ("rattly boxes when possible on top", None),
        ("heavy boxes should never be on top", W), ("I don't want heavy boxes on top", W),
        ("try not to put heavy boxes on top", W), ("heavy boxes not on top", None),
        ("put the lightest box on top of the stack", W), ("heaviest comes first", W),
        ("sort by weight first, then by size", "weight & size"), ("from the bottom up: heaviest first", W),
        ("from the top down: lightest first", W), ("most weight at the bottom", W),
        ("boxes that rattle the least at the bottom", S), ("boxes that make no noise at the bottom", S),
        ("boxes that don't move much at the bottom", S), ("none of the heavy boxes on top", W),
        ("no heavy box should ever go under a light one", WA),
        ("heaviest at the bottom, in case of a tie by size", "weight & size"),
        ("in case of a tie, by size", None), ("heaviest to lightest going up", W),
        ("make the stack stable, heaviest at the bottom", None), ("nothing below the heaviest box", None),
        ("heavy boxes under small ones", None), ("prefer heavy over light", None),
        ("stability as the tiebreaker, heaviest at the bottom", None),
        ("heaviest at the bottom, with stability as the tiebreaker", "weight & stability"),
        ("weight ascending, top to bottom", None), ("weight ascending, heaviest at the bottom", None),
        ("heaviest, then smallest at the top", None), ("the bigger the footprint, the lower it goes", F),
        ("boxes that are a little heavier go lower", None), ("light boxes can go at the bottom", None),
        ("hi robot, heaviest at the bottom please", W), ("heaviest at the bottom, thanks!", W),
        ("um, lightest on top", W), ("the gripper is weak, so put the light boxes on top", W),
        ("put light boxes on top because the gripper is weak", W), ("weight desc", W),
        ("size asc, weight desc", "size ascending & weight"),
        ("the heavy ones are fragile, so put them on top", None),
        ("heaviest at the bottom because it is stable", None),
        ("the light ones break easily, so heaviest at the bottom", None),
    ],
    "tie-break clauses and dismissed keys": [
        ("heaviest at the bottom; if two weigh the same, the sturdier one lower", "weight & stability"),
        ("most stable at the bottom; among equally stable boxes, the heavier one lower", "stability & weight"),
        ("biggest at the bottom; for boxes of equal volume, the lighter one goes lower", "size & weight ascending"),
        ("lightest at the bottom, and if two weigh the same, the bigger one goes lower", "weight ascending & size"),
        ("sort by weight; ties broken by size", "weight & size"),
        ("widest footprint at the bottom. if two bases are the same, heavier below. if still tied, "
         "more stable below", "footprint & weight & stability"),
        ("heaviest at the bottom; for a tie, the one that rattles goes on top", "weight & stability"),
        ("biggest at the bottom; if two are equally big, the heavier one lower", "size & weight"),
        ("heaviest at the bottom; in a tie, biggest lower; if still tied, most stable lower",
         "weight & size & stability"),
        ("ignore the weight; sort by size, largest at the bottom", Z),
        ("not by size, by weight: heaviest goes lowest", W),
        ("not by weight but by size: big ones at the bottom", Z),
        ("forget the size, heaviest on top", WA),
        ("don't sort by weight, sort by size", Z),
        # the tie-break names another key than the one before it
        ("heaviest at the bottom; when two are the same size, lighter lower", None),
        ("biggest at the bottom; if two are equally heavy, the heavier one lower", None),
        # the same key decides and breaks ties
        ("heaviest at the bottom, and for the same reason, lightest on top", None),
        # a relation with no verb after a negation may borrow it
        ("never put a heavy box on a light one, or, when two weigh the same, a wide one on a narrow one", None),
        ("don't put heavy boxes on top; if two weigh the same, wide ones under narrow ones", None),
        # the orientation of the first part may or may not hold for the tie-break
        ("from top to bottom: lightest to heaviest; for equal weights, most stable first", None),
        ("ignore the weight; heaviest at the bottom", None),
        # a tie rule said first, then "otherwise" its rule: read since session 16 (reviews 16-17
        # labelled 45 such texts as the joint preference)
        ("if two weigh the same, the sturdier one lower; otherwise heaviest at the bottom", "weight & stability"),
        ("heaviest at the bottom; if two weigh the same, it doesn't matter", None),
    ],
    "priority labels": [
        ("weight first, heaviest at the bottom", W), ("weight first, lightest at the bottom", WA),
        ("by footprint first, widest base at the bottom", F), ("stability first: solid contents at the bottom", S),
        ("weight first (heaviest at the bottom), then footprint (widest lowest), then size (largest lowest)",
         "weight & footprint & size"),
        ("mainly by weight (heavy at the bottom), secondarily by stability (stable lower), and finally by "
         "size (big lower)", "weight & stability & size"),
        ("primary key: stability, rigid at the bottom. secondary: footprint, widest at the bottom. "
         "tertiary: weight, heaviest at the bottom", "stability & footprint & weight"),
        ("stability first: solid contents at the bottom. then weight: heavier lower", "stability & weight"),
        ("heaviest (and biggest) at the bottom", "weight & size"),
        ("stack from the floor up: heaviest first, lightest last", W),
        ("the heavier the box, the lower it should sit", W),
        ("could you stack them so the light ones are down low and the heavy ones are high?", WA),
        ("wider base lower", F), ("from the floor up: smallest base first, widest base last", FA),
        ("the box with the smaller footprint goes first", FA), ("the biggest base-first", None),
        ("order by capacity: the most litres at the bottom", Z), ("stack by kilograms, fewest kilos at the bottom", WA),
        ("order by weight: the more kilos, the closer to the floor", W),
        ("boxes with loose parts go on top", S), ("boxes with shifting contents at the bottom", SA),
        ("packed-tight boxes underneath", S), ("heavy boxes should sit lower than light ones", W),
        # "weight first" next to another key's direction: the heaviest first, or weight first?
        ("weight first, biggest at the bottom", None),
        ("by size, primarily by weight", None),
    ],
    "neighbour comparisons": [
        # each box compared with the one below (or above) it orders the whole stack by one key
        ("each box is lighter than the one below it", W), ("every box should weigh less than the one under it", W),
        ("each box should be heavier than the one above it", W), ("each box heavier than the box beneath it", WA),
        ("let each box be smaller in volume than the one it sits on", Z),
        ("each box should have more volume than the one beneath it", ZA),
        ("each box should have a bigger base than the one under it", FA),
        ("each box has a narrower base than the one below it", F), ("each box more stable than the one below it", SA),
        ("each box less stable than the one on top of it", SA), ("each box steadier than the one on top of it", S),
        ("make sure each box is lighter than the one below it", W),
        # a negation before it, a comparison without a key, or two keys for one comparison: refused
        # "no box heavier than the one below it" is each box lighter (read since session 16; review
        # 16 labelled it so)
        ("no box should be heavier than the one below it", W),
        ("don't let each box be heavier than the one below it", None),
        ("each box should not be heavier than the one below it", None),
        ("each box should contain less than the one below it", None),
        ("each box heavier in volume than the one below it", None),
        ("each box should be heavier than the one beside it", None),
        ("if each box is heavier than the one below it, the stack falls", None),
        ("each box is lighter than the one below it and smaller than the one above it", None),
    ],
    "area nouns and comparisons with verbs": [
        ("the box that covers the most table area should be at the bottom", F), ("larger bottom area goes lower", F),
        ("the smallest floor area on top", F), ("the box that occupies the least floor space at the bottom", FA),
        ("the more floor space a box occupies, the lower it belongs", F),
        ("the less table area a box covers, the lower it goes", FA),
        ("the less space a box takes up, the lower it should go", ZA),
        ("the steadier the contents, the lower the box goes", S),
        ("the more the contents slide around, the lower the box should be placed", SA),
        ("the more the contents inside it shift, the higher it goes", S),
        ("the more a box takes up, the lower", None), ("the more it covers, the lower", None),
        ("take up the heaviest box first, the lighter on top", None),
    ],
    "orientation, then a sort direction": [
        ("bottom to top, decreasing size", Z), ("from bottom to top: increasing weight", WA),
        ("top to bottom, increasing weight", W), ("top down: ascending stability", S),
        ("from the top down, decreasing volume", ZA), ("stack bottom to top, decreasing weight", W),
        ("going from top to bottom, go from lightest to heaviest", W),
        ("counting from bottom to top, heaviest first", W), ("going from top to bottom, then heaviest first", None),
        ("bottom up, decreasing weight and size", None),
        # two starting points for one order
        ("bottom to top, decreasing size from the top", None), ("bottom to top, size descending from the top", None),
    ],
    "a purpose that the stack stays up, and more tie-break markers": [
        ("put the ones with the largest base area underneath so it doesn't tip over", F),
        ("so it doesn't tip over, put the heaviest boxes lowest", W),
        ("heaviest at the bottom so that the stack won't fall over", W), ("heaviest at the bottom so nothing falls", W),
        ("heaviest on top so it doesn't tip over", WA),
        # the purpose is dropped only when it is about the stack as a whole
        ("heaviest at the bottom so it doesn't fall on the light ones", None),
        ("so the heavy box doesn't fall, lightest at the bottom", None),
        ("lightest at the bottom. for boxes that weigh the same, the more stable one goes lower", "weight ascending & stability"),
        ("heaviest lowest, and if some weigh the same, put the bulkier one lower", "weight & size"),
        ("put the rattly ones on top. between two equally rattly boxes, the bigger one goes lower", "stability & size"),
        ("widest base at the bottom. if two bases are the same, the heavier box goes underneath", "footprint & weight"),
        ("stable contents at the bottom, and when that's a tie, widest base lower", "stability & footprint"),
        ("lightest at the bottom; for a tie in weight, put the bigger one lower", "weight ascending & size"),
        ("heaviest at the bottom; if they're equally heavy, the widest lower", "weight & footprint"),
        # a purpose's own negation is not the tie-break part's: the negation before the marker may hold
        ("don't put heavy boxes on top; if two weigh the same, wide ones on top so nothing falls", None),
        # a marker that ends the clause before it, or a rule before it about "the ...er one": which is main?
        ("the sturdier one lower, when that's a tie; heaviest at the bottom", None),
        ("the wider one lower, for a tie, heaviest at the bottom", None),
        # contents that move, or do not
        ("boxes whose contents don't shift go at the bottom", S), ("boxes with contents that don't move on top", SA),
        ("can you put the boxes with contents that move around on top", S),
        ("don't put boxes with contents that move at the bottom", S),
        ("the sloshing ones should be up high, the solidly packed ones below", S),
        # plural bases and footprints
        ("wider bases lower", F), ("narrow bases on the floor, wider bases higher", FA),
        ("boxes with wide bases at the bottom", F), ("widest bases at the bottom, smaller ones on top", None),
        ("sort by footprint, biggest base lowest, ties by weight, heaviest lowest", "footprint & weight"),
        ("heaviest at the bottom, ties on stability, steadiest lower", "weight & stability"),
        ("ties by weight, heaviest lowest", None),
        # "bases up" / "base down" says how each box is turned, even with a position after it
        ("boxes with small bases at the bottom and wide bases up top", None), ("each box with its widest base down low", None),
        ("each box with its widest base at the bottom", None),
        # a clause before a ";" never takes the position after it; two orientations refuse
        ("boxes tightly packed; heaviest at the bottom", None),
        ("going from top to bottom, heaviest first, then from bottom to top", None),
        ("from top to bottom, then from bottom to top, heaviest first", None),
        ("anything that weighs a lot belongs near the floor", W),
        ("anything packed tight goes underneath, so the stack doesn't shift", S),
        ("anything but heavy boxes at the bottom", None),
        # the marker names another key than the one before it
        ("heaviest at the bottom; if they're equally stable, the widest lower", None),
        ("widest at the bottom; for a tie in weight, the heaviest lower", None),
    ],
    "tie-break markers said as people say them (session 11)": TIE_MARKERS_11,
    "intensifiers, anything, purposes, down first, pyramids (session 11)": EVERYDAY_11,
    "tie-break conditions in free words (session 12)": GENERIC_TIES_12,
    "arrows, and an orientation after its range (session 12)": ARROWS_12,
    "contents words, nouns for light and heavy, key phrases (session 12)": WORDS_12,
    "bad text": [
        ("", None), ("   ", None), ("x" * 501, None), ("\x00\x01\x02 binary", None),
        ("最重的箱子放在下面", None), ("les plus lourds en bas", None), ("schwerste Kisten unten", None),
    ],
}

ALL = [(phenomenon, text, want) for phenomenon, cases in CASES.items() for text, want in cases]


def read(text):
    try:
        return parse_preference(text).name
    except PreferenceError:
        return None


def test_at_least_150_phrasings():
    assert len(ALL) >= 150


@pytest.mark.parametrize("phenomenon,text,want", ALL, ids=[f"{p}:{t[:40]}" for p, t, _ in ALL])
def test_right_or_refused_never_wrong(phenomenon, text, want):
    got = read(text)
    if want is None:
        assert got is None, f"read {text!r} as {got!r}: it must be refused"
    else:
        assert got in (want, None), f"MISREAD {text!r}: {got!r}, not {want!r}"


def test_session_11_tie_markers_and_everyday_forms_are_read():
    """Every readable phrasing of the session-11 groups is read (not only never misread)."""
    unread = [(t, read(t), w) for t, w in TIE_MARKERS_11 + EVERYDAY_11 + GENERIC_TIES_12 + ARROWS_12 + WORDS_12 if w is not None and read(t) != w]
    assert not unread, unread


def test_most_readable_phrasings_are_read():
    readable = [(t, w) for _, t, w in ALL if w is not None]
    got = Counter(read(t) == w for t, w in readable)
    assert got[True] >= 0.95 * len(readable), [t for t, w in readable if read(t) != w]


ADVERSARIAL = json.loads((Path(__file__).parent / "data" / "adversarial_phrasings.json").read_text())


def test_adversarial_phrasings_are_read_right_or_refused():
    """4,536 phrasings written to trick the parser (session 5: four reviewers reading the grammar, then 424 realistic ones written blind; session 6: 271 aimed at tie-break clauses, 291 at priority labels, base adjectives and reason clauses; session 7: 240 aimed at the continuation, restatement and "supports the Y ones" rules; session 8: 446 aimed at neighbour comparisons, area nouns, comparisons with verbs and oriented sorts, 332 at stack purposes and tie-break markers, 312 at contents clauses and plural bases, 384 at 'anything', orientation clauses and 'ties by', and 299 realistic ones written blind):
    stack adjectives ("make the stack stable"), boxes named after a preposition ("nothing below
    the heaviest"), relations between two keys, tie-breaks before the main key, orientations
    against a key name, "a little", permissions, preference verbs.  "preference": the reading
    (null: only a refusal is right); "acceptable": readings that are not wrong."""
    wrong = []
    for case in ADVERSARIAL:
        got = read(case["text"])
        if got is None:
            continue
        ok = case["acceptable"] if "acceptable" in case else [case["preference"]]
        if got not in ok:
            wrong.append((case["text"], got, ok))
    assert not wrong, wrong
    # and the grammar still reads most of those it should
    readable = [c for c in ADVERSARIAL if c.get("preference")]
    assert sum(read(c["text"]) == c["preference"] for c in readable) >= 0.5 * len(readable)


BLIND = {p.name: json.loads(p.read_text()) for p in sorted((Path(__file__).parent / "data").glob("fresh_phrasings*.json"))}


@pytest.mark.parametrize("name", sorted(BLIND))
def test_blind_sets_are_read_right_or_refused(name):
    """The sets written blind (by people who had not read the grammar; measured as they came, then
    kept here so that a later rule cannot start misreading them): none is read wrong."""
    readings = [(c["text"], read(c["text"]), c["preference"]) for c in BLIND[name]]
    wrong = [r for r in readings if r[1] not in (None, r[2])]
    assert not wrong, wrong
    assert len(BLIND[name]) >= 40


def test_generated_tie_breaks_are_read_right_or_refused():
    """Main rule x tie-break marker naming a key x tie-break rule, in both orders of condition
    and rule: read right exactly when the marker names the main rule's key and the tie-break is
    another key; refused otherwise (never a reading that breaks ties of the wrong key)."""
    import itertools

    mains = [("heaviest at the bottom", "weight"), ("smallest at the bottom", "size ascending"),
             ("widest base at the bottom", "footprint"), ("loosest contents at the bottom", "stability ascending")]
    words = {"weight": "weight", "size": "size", "footprint": "base area", "stability": "stability"}
    tails = [("the bigger one lower", "size"), ("the lighter one goes lower", "weight ascending"),
             ("the steadier one lower", "stability"), ("the narrower one lower", "footprint ascending")]
    marks = ["same {w}?", "if they have the same {w},", "if the {w} is tied,", "among boxes of similar {w},"]
    trailing = ["if {w} ties", "when they have the same {w}"]
    wrong, unread, readable = [], [], 0
    for (mt, mk), k, (tt, tk) in itertools.product(mains, words, tails):
        key = mk.split()[0]
        want = f"{mk} & {tk}" if k == key and tk.split()[0] != key else None
        texts = [f"{mt}; {m.format(w=words[k])} {tt}" for m in marks]
        texts += [f"{mt}, then {tt} {c.format(w=words[k])}" for c in trailing]
        for text in texts:
            got = read(text)
            readable += want is not None
            if got is not None and got != want:
                wrong.append((text, got, want))
            elif want is not None and got is None:
                unread.append(text)
    assert not wrong, wrong[:5]
    assert readable == 72 and not unread, unread[:5]


def test_a_refusal_quotes_the_text_as_the_user_wrote_it():
    """Arrows and a trailing orientation are rewritten before reading; a refusal still quotes the
    user's words, arrow and all."""
    text = "heavy \u2192 stable, bottom \u2192 top"
    with pytest.raises(PreferenceError) as exc:
        parse_preference(text)
    assert repr(text) in str(exc.value)


def test_the_generators_held_out_phrasings_are_all_read():
    """The evaluation's held-out phrasings (held-out templates and words, and 30 mixed ones) are
    read right by the parser, every one: a rule that starts refusing them (as the orientation
    check once did for "keep the heavy boxes away from the bottom; ... widest first") fails here."""
    from hiddenprops.sim.readings import heldout_cases

    cases = heldout_cases(30)
    assert len(cases) >= 200
    missed = [(t, read(t), w) for _, t, w in cases if read(t) != w]
    assert not missed, missed[:5]


def test_arrows_pass_the_command_line_check():
    """`plan -p` checks the text before any planner reads it; an arrow is text people type."""
    from hiddenprops.preferences import check_text

    assert check_text("heavy \u2192 light, bottom \u2192 top")
    assert parse_preference("heavy \u2192 light, bottom \u2192 top").name == "weight"
    with pytest.raises(PreferenceError):
        check_text("schwerste unten \u2192 leicht oben \u00fc")


#: session 14's guards: each text must be refused (None) or read exactly as given
GUARDED_14 = [
    # a priority word after another key was named first, a bare key named again, two orders
    ("heaviest at the bottom, though size takes priority", None),
    ("biggest at the bottom and heaviest at the bottom; weight comes first", None),
    ("heavy boxes low + biggest at the bottom + size matters first", None),
    ("rank by weight, then size - actually size first", None),
    ("heaviest at the bottom, mass as a tiebreaker", None),
    ("weight then size, size then weight", None),
    ("size & weight; weight & size", None),
    # ... and the forms that stay readable
    ("size matters most: biggest at the bottom, then heaviest lower", "size & weight"),
    ("heaviest at the bottom and biggest at the bottom; weight comes first", "weight & size"),
    ("weight first, heaviest at the bottom, then size first, biggest lower", "weight & size"),
    # a pronoun that is not the clause before it about the same key
    ("the heaviest at the bottom, and the biggest above that", None),
    ("the heavy box goes below it", None),
    ("light ones on top, heavy ones under them", "weight"),
    ("each box is lighter than the one below it", "weight"),
    # reports, states, questions
    ("we stacked the heavy ones on top", None),
    ("the robot has been stacking heavy ones on top", None),
    ("the heavy boxes are on top", None),
    ("this stack has the heaviest at the bottom", None),
    ("make sure the heavy boxes are at the bottom", "weight"),
    # lighting, the floor, another stack, subsets, contents, phrasal verbs
    ("in low light, widest at the bottom", None),
    ("with a firm floor, heaviest at the bottom", None),
    ("in the near stack, heaviest at the bottom", None),
    ("heaviest of small boxes at the bottom", None),
    ("boxes of small ones on top", None),
    ("boxes as heavy as the robot at the bottom", None),
    ("pile the big boxes up", None),
    ("heaviest at the bottom, the rest as they come", None),
    ("most heavy boxes go at the bottom", None),
    # legitimate orders the first guard refused
    ("never put a heavy box on a lighter one", "weight"),
    ("the most sturdy boxes at the bottom", "stability"),
    ("take the light boxes up top", "weight"),
    ("the heaviest of them all at the bottom", "weight"),
    ("don't make the stack top heavy", "weight"),
]


#: session 15: an orientation said before its range, "settled" contents, the table a box covers,
#: boxes "where nothing moves"; each read exactly, and the near misses refused
READ_15 = [
    ("Going up: heavy to light.", "weight"),
    ("Going up - light to heavy", "weight ascending"),
    ("going down: heavy to light", "weight ascending"),
    ("Going up the stack, go from least stable to most stable.", "stability ascending"),
    ("as you go up: small to big", "size ascending"),
    ("going upwards: big to small", "size"),
    ("Top to bottom: sloshiest to most settled.", "stability"),
    ("unsettled contents on top", "stability"),
    ("Let the boxes that cover the most table hold up the rest.", "footprint"),
    ("the box where nothing moves goes at the bottom", "stability"),
    ("boxes covering the least floor on top", "footprint"),
    ("the box that takes up the most table space on top", "footprint ascending"),
    ("First place the boxes where nothing moves inside, last the ones that rattle.", "stability"),
    ("boxes in which nothing rattles on top", "stability ascending"),
    # still refused: a range the grammar cannot see, a clause that reports, an unknown condition
    ("going up: lightest first, unless fragile", None),
    ("the boxes have settled, heavy at the bottom", None),
    ("boxes where nothing moves unless tilted at the bottom", None),
    # said of a place, of one box, or at the start; a state the boxes reached; "counting down"
    ("heavy at the bottom where nothing moves", None), ("where nothing moves, heaviest at the bottom", None),
    ("a box where nothing moves at the bottom", None), ("Covering the most table, heavy boxes go at the bottom", None),
    ("a box covering the most table at the bottom", None), ("Put boxes that have settled at the bottom", None),
    ("counting down: heavy to light", None), ("it put the boxes covering the most table at the bottom", None),
    ("the tower you built has the lightest at the bottom", None), ("the stack we made has the heaviest at the bottom", None),
    ("the stack you build should have the heaviest at the bottom", "weight"),
    ("heaviest at the bottom; ties in the weight are settled by footprint, wider lower", "weight & footprint"),
]


#: session 15: a comparative said of the footprint itself against a neighbour, and compounds
READ_15B = [
    ("Each box must have a bigger footprint than the box below.", "footprint ascending"),
    ("Each box should have a smaller base area than the one beneath it.", "footprint"),
    ("narrow-footed boxes up top, broad-footed ones down low", "footprint"),
    # "-volume" next to a rattle may be loudness: not a size word
    ("low-volume boxes on top", None), ("high-volume rattling boxes on top", None),
    # a generic size word that is not said of the footprint still refuses
    ("every box should have a bigger footprint than the one below, bigger ones on top", None),
    ("bigger footprint than small ones at the bottom", None),
]


#: session 15: a first sentence that only ranks keys ("Weight trumps size.") is read as a check on
#: the rules after it: their keys must come in that order, or the text is refused
DECLARED_15 = [
    ("Weight trumps size. The heaviest boxes go at the bottom, then bigger lower.", "weight & size"),
    ("Priority: weight, then size. Heaviest at the bottom, bigger lower.", "weight & size"),
    ("size over weight. biggest at the bottom, heavier lower when sizes match.", "size & weight"),
    ("Base area over weight. Widest at the bottom; if two bases match, heavier lower.", "footprint & weight"),
    # the rules in another order, or fewer of them, than the ranking gives
    ("Weight trumps size. The biggest boxes go at the bottom, then heavier lower.", None),
    ("Weight trumps size. Heaviest at the bottom.", None),
    ("Priority: weight, then size, then stability. Heaviest at the bottom, bigger lower.", None),
    # a ranking alone, or one with words beyond keys and ranking words
    ("Weight trumps size.", None), ("not weight over size. heaviest at the bottom, then bigger lower", None),
    ("heavy over light. big over small.", "weight ascending & size ascending"),  # relations, not a ranking
]


#: session 16: everyday forms said as the grammar's own (a trend with "get", "remaining ties",
#: "same-weight boxes", "big to small by volume"), and the near forms that must still refuse
PLAIN_16 = [
    ("The boxes should get lighter as you go up.", "weight"),
    ("it gets steadier toward the top", None),  # "it" may be the stack
    ("Bottom to top, the boxes should get roomier and roomier.", "size ascending"),
    ("from the floor up, the boxes should get wider and wider", "footprint ascending"),
    ("heavy at the bottom; for same-weight boxes, the bigger one goes lower", "weight & size"),
    ("Bulky at the bottom, compact at the top; among same-volume boxes, the narrower base goes underneath.",
     "size & footprint ascending"),
    ("heavy at the bottom; ties by volume, bigger lower; remaining ties by footprint, wider lower",
     "weight & size & footprint"),
    ("heavy at the bottom; any further ties: the bigger box goes lower", "weight & size"),
    ("Bottom to top: big to small by volume.", "size"),
    # said of the stack, negated, mixed, or without an upward direction: refused
    ("the stack gets heavier as you go up", None), ("the boxes should not get lighter as you go up", None),
    ("it never gets lighter as you go up", None), ("the boxes get lighter and heavier as you go up", None),
    ("the boxes get lighter as you go up, except the top one", None), ("the boxes get light as you go up", None),
    # session 22: a trend downward reads too (fresh_phrasings_8 labels this "weight ascending")
    ("top to bottom, the boxes should get lighter and lighter", "weight ascending"),
    ("light to heavy by volume", None), ("large to small by footprint", None),
    # review 18: a trend said of some boxes, of the stack, of what is done to the boxes, or as a
    # permission; "remaining ties" first, alone, or before another tie rule
    ("The big boxes get lighter as you go up", None), ("Paint them so they get lighter as you go up", None),
    ("The tower: it gets narrower toward the top", None), ("The boxes can get lighter as you go up", None),
    ("Remaining ties by footprint, wider lower; heavy at the bottom", None), ("remaining ties: heavier lower", None),
    ("Heavy at the bottom; remaining ties by footprint; ties by volume", None),
    # a ranking before a colon checks the rules after it, as a ranking sentence does
    ("Weight matters more than size: heaviest at the bottom, bigger lower.", "weight & size"),
    ("size over weight - biggest at the bottom, then heavier lower", "size & weight"),
    ("weight trumps size: biggest at the bottom, heavier lower", None), ("weight over size: heaviest at the bottom", None),
    # "break weight ties" after a rule of weight alone; another key's ties refuse
    ("heaviest at the bottom, break weight ties by volume, bigger lower", "weight & size"),
    ("heaviest at the bottom, break size ties by volume, bigger lower", None),
    # a key said to count only for ties is the next key ("then by")
    ("The lightest boxes go at the bottom, with stability used only to break ties (steadier lower).",
     "weight ascending & stability"),
    ("heaviest at the bottom, and size only when it's a tie: smaller lower", "weight & size ascending"),
    ("Use footprint only to break ties (narrower footprint underneath); the main rule is heaviest on top.",
     "weight ascending & footprint ascending"),
    ("Size is only a tiebreaker, bigger lower. Weight decides first: heaviest at the bottom.", "weight & size"),
    ("Most stable at the bottom. Weight only matters if their contents are equally steady, and then the heavier one "
     "goes lower.", "stability & weight"),
    # the key said to decide first is not the one its rule names; the tie is of another key
    ("size is only a tiebreaker, bigger lower. stability decides first: heaviest at the bottom", None),
    ("Most stable at the bottom. Weight only matters if two boxes have the same size, and then the heavier one goes "
     "lower.", None),
    # a whole text that says one property rises or falls along the tower
    ("Going upward, the kilos should increase box by box.", "weight ascending"),
    ("Please arrange it so the stability of the contents increases as you go up the tower.", "stability ascending"),
    ("Arrange them so the base areas grow as the tower goes up.", "footprint ascending"),
    ("Top to bottom, the volume should grow.", "size"),
    ("going up, the weight should increase, except for the top box", None),
    ("going up, the weight should increase and the size decrease", None), ("going up, the price should increase", None),
    # "a box with a small footprint" is the box's base; "a broad base" alone may be the stack's
    ("Don't put a box with a small footprint on top of one with a larger footprint.", "footprint ascending"),
    ("boxes with a small footprint on top", "footprint"), ("Top down: broadest footprint to slimmest footprint.",
                                                           "footprint ascending"),
    ("a broad base, heaviest at the bottom", None), ("stack them with a wide base at the bottom", None),
    # review 19: a condition that is no tie, a tie rule first, a tie of the key itself, no direction
    ("Most stable at the bottom. Weight only matters if their contents are not equally steady, and then the heavier "
     "one goes lower.", None),
    ("Heaviest at the bottom. Size only matters if they're about the same weight, and then the bigger one goes lower.",
     None),
    ("With size used only to break ties (bigger lower), put the heaviest at the bottom.", None),
    ("Heaviest at the bottom, and size only when it's a tie in size: bigger lower.", None),
    ("Heaviest at the bottom, and size only when it's a tie: whichever.", None),
    ("heaviest at the bottom, then by size, whichever", None),
    ("the wobbly one on top, everything else whatever", None), ("heaviest at the bottom, the rest can go anywhere", None),
    ("each box should be lighter than the one on top of the stack", None),
    ("no box should be heavier than the one on top of the stack", None),
    # "no box heavier than the one below it": each box the other way
    ("no box should be heavier than the box under it", "weight"), ("no box may be lighter than the one above it", "weight"),
    ("no box should be less stable than the one on top of it", "stability"),
    ("no box should have more volume than the one beneath it", "size"),
    ("no box should be heavier than the box under it, except the top one", None),
    ("no box should be heavier than the one next to it", None), ("no box should be heavier than the heaviest one", None),
    # a tie rule first, then "otherwise" the rule it breaks ties of
    ("If the weights tie, put the wobblier one underneath; otherwise light boxes go underneath heavy ones.",
     "weight ascending & stability ascending"),
    ("For boxes of equal weight, put the smaller one underneath. Apart from that, lightest on top.", "weight & size ascending"),
    ("If two weigh the same, the steadier one goes lower; otherwise biggest at the bottom.", None),
    ("if the boxes are wet, heaviest at the bottom; otherwise lightest at the bottom", None),
    ("among the heavy ones, the wider one goes lower; apart from that, heaviest at the bottom", None),
]


#: session 17: a list of sort keys, each with its own direction, and an orientation said before
#: "by <key> <direction>"; an orientation from the top after such a list may be for every key
SORT_LISTS_17 = [
    ("sort by weight ascending, then by size ascending", "weight ascending & size ascending"),
    ("sort bottom->top by base area ascending, then by weight ascending", "footprint ascending & weight ascending"),
    ("Sort by volume descending, then base area ascending, bottom first!", "size & footprint ascending"),
    ("sort by weight ascending and size descending", "weight ascending & size"),
    ("sort by mass descending, then stability ascending, then volume descending, all from the floor up",
     "weight & stability ascending & size"),
    ("sort bottom to top by base area ascending", "footprint ascending"),
    ("sort top to bottom by base area ascending", "footprint"),  # the smallest base first, at the top
    ("by weight ascending, then by size ascending, from the top down", None),  # for both keys, or the last?
    ("sort by weight ascending, then size descending from the top", None),
    ("sort by weight ascending, then size descending, all counted from the top", None),
    ("sort top to bottom by base area ascending, then by weight ascending", None),
    ("sort by weight ascending, then by size", None),  # the second key's direction is not said
    ("sort by weight and size ascending", None),       # one direction for two keys
]


def test_no_word_is_both_an_adjective_and_a_noun_of_the_lexicon():
    # _keys_named is the set of _named_in_order, which looks a word up as an adjective first
    from hiddenprops.preference_parser import ADJECTIVES, NOUNS

    assert not set(ADJECTIVES) & set(NOUNS)


#: groups read exactly as given (a reading, or None: refused), not only never misread
# session 18: a leading "from the top:", labels with "floor:" and a "middle: medium" between them,
# "floor first" / "floor to top", and a rule on every box and its neighbour said as the whole text
FORMS_18 = [
    ("from the top: lightest first, heaviest last", "weight"),
    ("looking down from above: smallest first, biggest last", "size"),
    ("counting from the top of the tower: the narrowest base first, the widest base last", "footprint"),
    ("from the top: heaviest on the bottom", None),  # counted from the top, yet placed from the floor
    ("top: lightest, bottom: heaviest", "weight"),  # a label, not an orientation
    ("bottom: the largest boxes, middle: medium, top: the little ones", "size"),
    ("floor: heaviest. top: lightest", "weight"),
    ("top: largest capacity; middle: medium; bottom: smallest capacity", "size ascending"),
    ("bottom: heaviest, middle: lightest, top: medium", None),  # the middle label says something else
    ("bottom: heaviest; middle: the lightest; top: medium", None),
    ("volume ascending, floor first", "size ascending"),
    ("footprint ASC, floor-first", "footprint ascending"),
    ("weight descending, floor to top", "weight"),
    ("lightest first, top to floor", "weight"),
    ("the box who is heavy put on the floor first", "weight"),  # "the floor first" stays a place
    ("no box may sit on a lighter one", "weight"),
    ("Never put a box on a lighter one.", "weight"),
    ("no box can sit on a heavier one", "weight ascending"),
    ("never place a box under a lighter one", "weight ascending"),
    ("each box should go under a lighter one", "weight"),
    ("a box may only sit on heavier boxes", "weight"),
    ("every box should rest on a bigger one", "size"),
    ("no box may sit on a box with less volume than itself", "size"),
    ("no box should sit on a box with a wider base than its own", "footprint ascending"),
    ("no box may sit on a box with a smaller base", "footprint"),
    ("never put a box on top of a less stable one", "stability"),
    ("never put a box on a box that is shakier", "stability"),
    ("every box may sit on a lighter one", None),  # allows, does not ask
    ("no box may sit on a heavy one", None),  # not a comparison
    ("no box may sit on a lighter or bigger one", None),
    ("no box may only sit on heavier boxes", None),
    ("no box may sit on a narrower one", "footprint"),
    ("ORDER BY mass DESC, position 1 = floor.", "weight"),
    ("stability: ascending. index 0 = floor.", "stability ascending"),
    ("sort by weight, index 0 is the floor", "weight"),
    ("sort by size, index 1 = top", None),  # numbers are read only as the floor's index
    ("top = heaviest box, bottom = lightest box", "weight ascending"),
    ("bottom = heaviest, top = lightest", "weight"),
    ("the wider the base, the closer to the floor", "footprint"),
    ("the smaller the base, the lower it goes", "footprint ascending"),
    ("the bigger its base, the higher it goes", "footprint ascending"),
    ("the heavier the base, the lower", None),  # a weight comparative of the base
    ("the wider the base of the stack, the lower", None),
    ("Never place a box on top of one that weighs less than it does.", "weight"),
    ("never put a box under one that weighs less than it does", "weight ascending"),
    ("the more its insides slosh around, the lower it should sit", "stability ascending"),
    ("the heavier its insides, the lower", None),  # the contents' weight is not the box's
    ("sort key = volume, desc, bottom→top", "size"),
    ("key: base area, descending from ground", "footprint"),
    ("sort by weight, asc", "weight ascending"),
    ("A box may only rest on a box that weighs at least as much as it does.", "weight"),
    ("A box may only be placed on a box that is no heavier than it.", "weight ascending"),
    ("never put a box on a box that is no heavier than it", "weight"),
    ("A box may only rest on a box whose contents move no more than its own.", "stability"),
    ("A box may only sit on a box whose contents move more than its own do.", "stability ascending"),
    ("A box may only rest on a box that has at least as much volume as it.", "size"),
    ("A box may only sit on a box whose base area is smaller than its own.", "footprint ascending"),
    ("a box may only sit on a box that weighs at least as much as the floor", None),
    ("Stack from most stable to least stable, starting at the floor.", "stability"),
    ("lightest first, starting from the bottom", "weight ascending"),
    ("heaviest to lightest, starting at the top", None),
    ("each box above lighter", None),  # the box above is the lighter: a neighbour needs a noun
    ("No box should sit on one that's lighter than itself.", "weight"),
    ("a box may only rest on boxes with less volume than it", "size ascending"),
    # line breaks: after punctuation a space, otherwise a sentence break; bullets dropped
    ("Hi,\nheaviest at the bottom please\nThanks", "weight"),
    ("- heaviest at the bottom\n- if two weigh the same, the wider one lower", "weight & footprint"),
    ("heaviest at the bottom\nlightest at the bottom", None),  # two sentences that disagree
    ("heaviest at the\nbottom", None),  # a break inside a clause ends it: 'heaviest at the' places nothing
    # a key named bare and again with a direction word: two sorts, not one (blind set 18's trap)
    ("Sort them by weight and also by reverse weight.", None),
    ("sort by weight, lightest first", "weight ascending"),  # a stated direction still wins over a bare key
]


#: session 19: preferences written as code (hiddenprops/code_forms.py), lists said from the top
#: down (hiddenprops/top_down.py) and the two boxes of a pair compared
FORMS_19 = [
    # Python sorts ascending: with index 0 on the floor the smallest value is at the bottom
    ("tower = sorted(boxes, key=lambda b: b.weight_kg, reverse=True)  # tower[0] sits on the floor", "weight"),
    ("sorted(boxes, key=lambda b: b.stability)  # first = floor", "stability ascending"),
    ("sorted(boxes, key=lambda b: b.weight)  # [0] = top", "weight"),
    ("sorted(boxes, key=lambda b: -b.weight)  # [0] = floor", "weight"),
    ("sorted(boxes, key=lambda b: b.sloshiness)  # [0] = floor", "stability"),  # least slosh at the floor
    ("boxes.sort(key=lambda b: (-b.volume, b.base_area))  # first element goes on the floor", "size & footprint ascending"),
    ("key=lambda b: (b.weight, -b.volume, b.base_area)  # sorted ascending by this key, element 0 = floor",
     "weight ascending & size & footprint ascending"),
    ("sort(boxes, key=mass)  # ascending, index 0 is the floor", "weight ascending"),
    ("order_by(\"weight_kg\", ascending=True)  # first item = top of the tower", "weight"),
    ("sort_values(['weight', 'volume'], ascending=[False, True])  # row 0 = floor", "weight & size ascending"),
    ("sorted(boxes, key=lambda b: b.weight)", None),  # which end is index 0?
    ("sorted(boxes, key=lambda b: b.weight)  # not [0] = floor", None),
    ("sorted(boxes, key=lambda b: b.weight, reverse=True)  # ascending, [0] = floor", None),  # the comment disagrees
    ("sorted(boxes, key=lambda b: b.price)  # [0] = floor", None),  # not measured
    ("sorted(boxes, key=lambda b: (b.weight, b.weight_kg))  # [0] = floor", None),  # one key twice
    ("sorted(boxes, key=lambda b: b.weight)[::-1]  # [0] = floor", None),
    ("reversed(sorted(boxes, key=lambda b: b.weight))  # [0] = floor", None),
    ("sorted(boxes, key=lambda b: b.weight)  # [0] = floor, but only on Mondays", None),
    ("sorted(boxes, key=lambda b: b.weight)  # [-1] = floor", None),
    ("stack = sorted(boxes, key=lambda b: b.weight)  # TODO: decide reverse=True or False", None),
    ("sort_values(['weight', 'volume'], ascending=[False])  # row 0 = floor", None),  # one flag for two columns
    # SQL: ascending unless DESC
    ("ORDER BY volume ASC, stability DESC  -- first row goes on the floor", "size ascending & stability"),
    ("SELECT * FROM boxes ORDER BY base_area DESC; -- row 1 = floor level", "footprint"),
    ("ORDER BY weight DESC -- first row = top", "weight ascending"),
    ("ORDER BY weight DESC, volume ASC, with the first row at the bottom.", "weight & size ascending"),
    ("ORDER BY weight DESC LIMIT 3  -- first row = floor", None),
    ("ORDER BY weight DESC -- last row = floor", None),
    ("ORDER BY price_eur DESC  -- row 1 = floor", None),
    # JSON and key=value specs
    ('{"sort_by": "base_area", "floor": "largest", "top": "smallest"}', "footprint"),
    ('{"sort": [{"key": "footprint", "order": "desc"}, {"key": "volume", "order": "asc"}], "first": "floor"}',
     "footprint & size ascending"),
    ('{"tower": {"order_by": "stability", "direction": "asc", "index_0": "floor"}}', "stability ascending"),
    ("key=stability; floor=max; top=min", "stability"),
    ("primary: {key: weight, floor: lightest}\nsecondary: {key: stability, floor: least stable}",
     "weight ascending & stability ascending"),
    ('{"sort_by": "weight", "order": "desc"}', None),  # which end is first?
    ('{"sort_by": "volume", "floor": "heaviest"}', None),  # an end of another key
    ('{"sort_by": "weight", "floor": "max", "top": "max"}', None),
    ('{"sort_by": "weight", "heaviest_at": "floor", "lightest_at": "floor"}', None),
    ('{"sort_by": "colour", "order": "desc"}', None),
    ("key=weight; floor=max; top=max", None),
    # plain lists of sort keys
    ("sort keys in priority order: stability asc, footprint asc, size desc (floor = first)",
     "stability ascending & footprint ascending & size"),
    ("primary key: stability ASC; secondary: volume DESC; tertiary: weight ASC (floor = first element)",
     "stability ascending & size & weight ascending"),
    ("sort keys: weight desc, volume asc (top = first)", "weight ascending & size"),
    ("sort keys: weight desc, volume asc", None),  # no end said
    ("secondary: weight desc; primary: volume asc; floor first", None),
    # lists from the top down: the first item is the top, the last the floor
    ("From the top down: lightest box first, then heavier and heavier, and the heaviest one last, sitting on the floor.",
     "weight"),
    ("From the top: heaviest box first, then lighter ones, and the lightest one down at the bottom.", "weight ascending"),
    ("from the top: lightest first, getting heavier as you go down", "weight"),
    ("From the top down: widest base first, then narrower, ending with the box that has the smallest base on the floor.",
     "footprint ascending"),
    ("From the top: smallest box first, biggest box at the floor. If two are the same size, the one whose contents "
     "slosh more is the higher one.", "size & stability"),
    ("From the top: heaviest first, then heavier", None),  # the values must grow toward the floor
    ("From the top: lightest first, then lighter, the heaviest on the floor", None),
    ("From the top: lightest first, the lightest on the floor", None),
    ("From the top: lightest first, then bigger, the heaviest on the floor", None),  # another key between
    ("From the top: lightest first, heaviest on the floor. Same weight: the smaller one first.", None),  # 'first' after it
    # found by a review of the top-down reader: an item's own first / last must be its place in the list
    ("From the top: heaviest last, lightest first", "weight"),  # read by the grammar, not as a list
    ("From the top: lightest box first, heaviest box placed first", None),
    ("From the top: never the lightest first, never the heaviest last", None),
    ("From the top: the biggest box first, then the box with the smallest base", None),  # two keys
    ("From the top: smallest first, then bigger bases, biggest last", None),
    ("From the top: lightest first, heaviest last. Ties by size, smallest to largest.", None),  # a range after it
    ("Top down: smallest box first, working down to the biggest box", "size"),
    ("Reading from the top: most stable box first, then less stable ones, least stable box last", "stability ascending"),
    # found by a review of the code reader
    ("sorted(boxes, key=lambda b: b.weight)  # descending, [0] = floor", None),  # Python sorts ascending
    ('df.sort_values("weight", ascending=False)  # descending, first row = floor', "weight"),
    ('{"key": "weight", "floor": "max", "floor": "min"}', None),  # a field twice
    ('{"key": "sloshiness", "floor": "most stable"}', "stability"),  # a word of the key itself
    ('{"key": "sloshiness", "floor": "max"}', "stability ascending"),  # the most sloshing at the floor
    ('{"key": "weight", "floor": "desc"}', None),
    ('df.sort_values(["-weight", "volume"])  # first row = floor', None),
    ("sorted(boxes, key=lambda b: b.weight, b.volume)  # [0] = floor", None),  # not a tuple
    ("sorted(boxes, key=lambda b: b.capacity_kg, reverse=True)  # [0] = floor", None),  # a weight unit
    ("tower = sorted(boxes, key=lambda b: b.weight)  # boxes[0] = floor", None),  # another list
    ("sorted(boxes, key=lambda b: b.weight, reverse=True)  # item 1 = floor", None),  # Python counts from 0
    ("sorted(boxes, key=lambda b: b.weight, reverse=True)  # first placed = top", None),
    ("key=volume; order=desc; first=floor", "size"),
    # a pair of neighbours compared
    ("Whenever two boxes touch, the one underneath has to have more volume than the one above it.", "size"),
    ("For any two stacked neighbours, the lower box must have a larger base area than the upper box.", "footprint"),
    ("the upper box must be heavier than the lower one", "weight ascending"),
    ("the lower box must be heavier than the bottom one", None),  # both boxes on one side
    ("the lower box must not be heavier than the upper box", None),
    ("Each box should have a bigger bottom face than the box it's sitting on.", "footprint ascending"),
    ("Every box should have more volume than the box it's standing on.", "size ascending"),
    # found by a review of the neighbour comparisons
    ("the top box must be lighter than the bottom box", None),  # the ends of the stack, not a pair
    ("the bottom box must be heavier than the box above it", None),
    ("the one on top must be lighter than the one underneath", None),  # a pair only with a frame
    ("whenever two boxes touch, the one on top must be lighter than the one underneath", "weight"),
    ("the lower box must be heavier than the box above this one", None),
    ("each box should be lighter than the one below this one", None),  # the neighbour is not 'it'
    ("each box should be lighter than the one below it wants", None),
    ("each box should be lighter than the one below it and all the others", None),
    ("each box should be lighter than the one below it, then smaller", None),  # smaller than it, or lower?
    ("each box should be lighter than the one below it; then by size", "weight & size"),
    ("each box should cover more space than the one below it", None),  # volume or base area?
    ("each box is lighter than the one below it in the stack", "weight"),
    ("each box is lighter than the one below it and each box is heavier than the one above it", "weight"),
    # "the box sitting on it" is the one above, "the box it sits on" the one below
    ("Each box should weigh more than the box sitting on it.", "weight"),
    ("Each box should weigh less than the box that sits on top of it.", "weight ascending"),
    ("each box must be bigger than the one resting on it", "size"),
    ("each box must be bigger than the one it is resting on", "size ascending"),
    ("heaviest at the bottom, the box sitting on it lighter", None),  # 'it' is no neighbour compared
]

#: session 20, after blind set 20's one measurement: steps numbered 1, 2, ...;
#: "progressively heavier" in a top-down list; "break any weight ties by putting ..."; "em"
FORMS_20 = [
    ("1. heaviest box at the bottom. 2. if two weigh the same, the steadier one lower", "weight & stability"),
    ("1) lightest at the bottom; 2) break ties by size, bigger lower", "weight ascending & size"),
    ("Step 1: widest base on the floor. Step 2: break ties with weight", "footprint & weight"),
    ("1. biggest at the bottom\n2. smallest on top", "size"),
    ("2. heaviest at the bottom", None),  # not a run from 1: the number is not read
    ("1. heaviest at the bottom. 3. biggest lower", None),
    ("heaviest at the bottom, 2 at a time", None),
    ("From the top down: the loosest box first, then steadier and steadier, and the steadiest on the floor",
     "stability"),
    ("From the top down: smallest first, then progressively bigger, with the biggest sitting on the floor", "size"),
    ("From the top down: heaviest first, then gradually lighter, down to the lightest at the bottom", "weight ascending"),
    ("From the top down: lightest first, then progressively lighter, with the heaviest on the floor", None),
    ("heaviest at the bottom, break any weight ties by putting the steadier box lower", "weight & stability"),
    ("largest volume at the bottom; break any size ties by placing the heavier box lower", "size & weight"),
    ("heaviest at the bottom; break any size ties by putting the larger box lower", None),  # ties of another key
    ("stack em heavy to light from the floor up", "weight"),
    ("put 'em biggest first", "size"),
    # a comparative step is no top item
    ("From the top down: gradually bigger boxes, with the smallest on the floor.", None),
    # a rule taken back: the one said last stands, and it must read on its own
    ("Widest base at the bottom. Actually, no: narrowest base at the bottom.", "footprint ascending"),
    ("steadiest lower... scratch that, lightest lower", "weight ascending"),
    ("Biggest on top, wait no, biggest at the bottom, and if two are the same size the heavier lower",
     "size & weight"),
    ("On the floor the lightest; on second thought, the heaviest on the floor", "weight"),
    ("heaviest at the bottom. Actually no, I'm not sure yet.", None),
    ("heaviest at the bottom, forget that, don't sort them at all", None),
    ("Lightest on the floor. Sorry, I misspoke: heaviest on the floor and lightest at the top.", "weight"),
]

#: session 21 (from blind set 21): a list said from the bottom up with steps between its ends
FORMS_21 = [
    ("from the floor up: widest base, then narrower, then the narrowest", "footprint"),
    ("bottom up: loosest contents, a little steadier, ..., the steadiest", "stability ascending"),
    ("From the bottom up: the smallest box, then a slightly bigger one, up to the biggest.", "size ascending"),
    ("starting from the bottom: lightest, next lightest, and so on, ending with the heaviest", "weight ascending"),
    ("From the bottom up: largest, next largest, ... up to the smallest. Same size? Heavier one lower.",
     "size & weight"),
    ("bottom to top: steadiest, then less and less steady, up to the wobbliest", "stability"),
    # a step the wrong way, a step of another key, a negated step, a "next" from the other end
    ("From the bottom up: heaviest, then heavier, up to the lightest.", None),
    ("From the bottom up: biggest, then lighter, up to the smallest.", None),
    ("From the bottom up: heaviest, then not lighter, up to the lightest.", None),
    ("From the bottom up: heaviest, next lightest, up to the lightest.", None),
    ("From the bottom up: biggest, then smaller, then bigger, up to the smallest.", None),
    # the ends disagree, or only one end
    ("From the bottom up: heaviest, then lighter, up to the heaviest.", None),
    ("From the bottom up: heaviest, then lighter, then lighter again", None),
    # volumes are sizes, also in a list of bases (as in the top-down lists)
    ("From the bottom up: widest, then smaller volumes, ..., the narrowest", None),
    ("teeny boxes on top, big ones below", "size"),
    ("itty-bitty ones at the bottom", "size ascending"),
]


#: session 22: a trend with an orientation of its own, before it, after it or as "the higher you go"
FORMS_22 = [
    ("From the bottom up, the boxes get lighter.", "weight"),
    ("Going up, the boxes get lighter.", "weight"),
    ("Top down, the boxes get heavier.", "weight"),
    ("Going from top to bottom, the boxes should get lighter and lighter.", "weight ascending"),
    ("Counting from the top of the tower down, boxes get bigger.", "size"),
    ("Top down, the bases should get wider and wider.", "footprint"),
    ("From the floor up, footprints get smaller.", "footprint"),
    ("From the floor up, footprints should get wider; for equal footprints, put the steadier box underneath.",
     "footprint ascending & stability"),
    ("the boxes get lighter as you go down", "weight ascending"),
    ("Stack 'em so the boxes get bigger as you go up.", "size ascending"),
    ("Contents should get firmer the higher you go.", "stability ascending"),
    ("the boxes get more and more stable as you go up", "stability ascending"),
    ("Going up, boxes get lighter; if two weigh the same, the wider one lower.", "weight & footprint"),
    ("Build it so the contents get steadier as you go up; if two boxes are equally steady, the more compact one "
     "(less volume) sits lower.", "stability ascending & size ascending"),
    ("The higher up you go, the smaller the boxes get.", "size"),
    ("the lower you go, the heavier the boxes", "weight"),
    # negated, two orientations, two comparatives, a comparative of another key than the subject
    ("Don't let the boxes get lighter as you go up.", None),
    ("From the bottom up, the boxes don't get lighter.", None),
    ("From the bottom up, the boxes get lighter as you go down.", None),
    ("From the bottom up, the boxes get lighter, going down.", None),
    ("Going up, boxes get lighter and heavier.", None),
    ("From the bottom up, the contents get heavier.", None),
    ("going up, the boxes get more lighter", None),
    ("If the boxes get lighter as you go up, that's fine.", None),
    ("I wish that from the bottom up, the boxes get lighter.", None),
    ("Paint them so the boxes get lighter as you go up", None),
    # a neighbour rule said with "rest", or as what a box may have on it
    ("Never rest a heavier box on a lighter one.", "weight"),
    ("Never rest a box on a lighter one.", "weight"),
    ("No box should ever have a smaller box sitting on it.", "size ascending"),
    ("No box should have a heavier box on it.", "weight"),
    ("Every box should have a lighter box on top of it.", "weight"),
    ("No box may have a more stable box on it.", "stability"),
    ("No box should have a wider box on it.", "footprint"),
    ("Don't rest the heavy box on the light one.", None),
    ("No box should have a box on it.", None),
    ("No box should have a heavy box on it.", None),
    ("Every box may have a lighter box on it.", None),
    ("No box should have a bigger box on it; ties by weight", None),
    # a tie-break that goes the same way as the key before it
    ("Heaviest at the bottom; if two weigh the same, do the same with size", "weight & size"),
    ("Lightest at the bottom; when weights tie, size the same way", "weight ascending & size ascending"),
    ("Smallest at the bottom, by volume. Break ties with footprint, same direction.",
     "size ascending & footprint ascending"),
    ("Narrowest base at the bottom, widest at the top; when bases are equal, do the same with weight.",
     "footprint ascending & weight ascending"),
    ("Lightest at the bottom; when weights tie, do the same with weight", None),
    ("Lightest at the bottom; when weights tie, don't do the same with size", None),
    ("Lightest at the bottom; ties: size the same way, unless it rains", None),
    # a comparative of the contents said with "inside"
    ("Each box should be steadier inside than the one below it.", "stability ascending"),
    ("Each box must be steadier inside than the one it's resting on.", "stability ascending"),
    ("Each box should be heavier inside than the one below it.", None),
    # room on the table is floor space, not volume (set 22 had it confirm a size reading)
    ("Put the one that takes up the most room on the table at the bottom", "footprint"),
    ("the box that takes up the least space on the ground goes at the bottom", "footprint ascending"),
    ("the one that takes up the most room at the bottom", "size"),
    ("the one that takes up the most room in the van at the bottom", None),
    # a comparative whose second half names the box ("the lower a box should go")
    ("The more its contents rattle around, the further down a box should go.", "stability ascending"),
    ("the more the contents rattle, the lower the box", "stability ascending"),
    ("the more a box weighs, the higher that one goes", "weight ascending"),
    ("the more a box weighs, the lower a box should not go", None),
    ("the more a box weighs, the lower a box should go unless it is red", None),
]

#: session 23: "beefy" is heavy; "restless" and "jittery" contents move
FORMS_23 = [
    ("beefiest box at the bottom", "weight"),
    ("the beefier the box, the higher it goes", "weight ascending"),
    ("restless boxes on top, then by size", "stability & size"),
    ("jittery crates at the base", "stability ascending"),
    ("the least restless box on top", "stability ascending"),
    ("beefy-ish boxes at the bottom", None),
    # a relation negated with "mustn't", "shouldn't", "can't" or "cannot", as with "never"
    ("a smaller box mustn't ever be underneath a bigger one", "size"),
    ("the shakier mustn't be underneath the steadier", "stability"),
    ("a light box can't be under a heavy one", "weight"),
    ("wide boxes cannot sit on narrow ones", "footprint"),
    ("Lightest at the bottom; if two weigh the same, a big one shouldn't go on a small one.",
     "weight ascending & size"),
    ("a heavy box mustn't be on a light one unless it is red", None),
    ("a heavy box mustn't not be on a light one", None),
]


EXACT = {"session 14 guards": GUARDED_14, "session 15 forms": READ_15,
         "session 15 footprint comparatives": READ_15B, "session 15 declared order": DECLARED_15,
         "session 16 plain forms": PLAIN_16, "session 17 sort lists": SORT_LISTS_17,
         "session 18 forms": FORMS_18, "session 19 forms": FORMS_19,
         "session 20 forms": FORMS_20, "session 21 forms": FORMS_21,
         "session 22 forms": FORMS_22, "session 23 forms": FORMS_23}
EXACT_CASES = [(group, text, want) for group, cases in EXACT.items() for text, want in cases]


@pytest.mark.parametrize("group,text,want", EXACT_CASES, ids=[f"{g}:{t[:40]}" for g, t, _ in EXACT_CASES])
def test_read_exactly(group, text, want):
    assert read(text) == want
