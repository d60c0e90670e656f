"""The check of a model's reading against what the grammar reads of the text's parts
(hiddenprops.reading_check): it refuses contradictions and lets agreeing readings through,
including texts whose key words the parser's lexicon does not know."""

from __future__ import annotations

import pytest

from hiddenprops.reading_check import clause_readings, disagreement, keys_named


@pytest.mark.parametrize("text,keys", [
    ("heaviest at the bottom", {"weight"}),
    ("boxes whose contents slosh go on top, then by weight", {"stability", "weight"}),
    ("the box with the bigger bottom face lower", {"size", "footprint"}),  # 'bigger' counts too
    ("by volume, I mean", {"size"}),
    ("put them at the bottom", set()),
    # misspelt key words still name their key (one edit; two from 8 letters on)
    ("pls stack by wieght", {"weight"}), ("order by stabilty", {"stability"}),
    ("the biggest footprnt first", {"size", "footprint"}),
    ("sort by width x depth, descending from the ground", {"footprint"}),
    # an English word one edit from a key word names nothing ("shiny", "tight", "loser")
    ("the shiny ones low, the tight ones high", set()), ("the huger one below", {"size"}),
    # session 23: a code name is its words; restless, calm and jostling contents are stability
    ("ORDER BY base_area DESC", {"footprint"}), ("restless cargo up top", {"stability"}),
    ("the calmest crate lowest", {"stability"}), ("jostling goods high", {"stability"}),
    # moving house is not contents that move
    ("we're moving house: heaviest at the bottom", {"weight"}), ("contents moving about", {"stability"}),
])
def test_keys_named(text, keys):
    assert keys_named(text) == keys


def test_clause_readings_take_only_clauses_that_place_a_key():
    got = clause_readings("Sort by weight, lightest on the floor; break ties by base area, widest lower")
    assert ("lightest on the floor", "weight ascending") in got
    assert not any(c == "Sort by weight" for c, _ in got)  # a key with no direction of its own
    # a size word in a text about the footprint: whose end is it?
    from hiddenprops.preferences import parse_preference

    assert parse_preference("smallest up").name == "size"  # alone, the size's end
    assert not any(name.startswith("size") for _, name in clause_readings("Largest base area down, smallest up"))


@pytest.mark.parametrize("text,reading,why", [
    ("Size matters most: big ones at the bottom. Weight only breaks ties, and then the light one goes below "
     "the heavy one.", "size & weight ascending & stability ascending", "stability"),
    ("Start with the box with the smallest base; break ties by placing the heavier one first.",
     "footprint ascending", "second rule"),
    ("Keep the liquids and loose rattly stuff low; the boxes whose contents stay perfectly still go higher.",
     "stability", "loose rattly stuff low"),
    ("Like a pyramid, but by volume: roomy boxes at the base, tiny ones at the tip.", "size ascending",
     "roomy boxes at the base"),
    # a rule taken back at the end, or left open, is nobody's reading
    ("heaviest at the bottom - no wait", "weight", "no wait"),
    ("Biggest on the bottom. Scratch that.", "size", "scratch that"),
    ("heavy ones low, light ones high... hmm, hang on", "weight", "hang on"),
    ("order by base area, I'll decide the direction tomorrow", "footprint", "i'll decide"),
    ("sort on weight. direction? no idea", "weight", "no idea"),
    ("perhaps the sturdy ones at the bottom", "stability", "perhaps"),
    # a condition about the world, not about the boxes
    ("if it rains, biggest at the bottom", "size", "condition"),
    ("When the floor is wet, heavy boxes low.", "weight", "condition"),
    # no order asked for: a question, another request, both directions, the direction left open,
    # no direction at all
    ("what's the volume of the biggest box?", "size", "question"),
    ("hey whats the biggest box in the pile", "size", "question"),
    ("hand me the smallest box", "size ascending", "something else"),
    ("arrange by footprint, ascending or descending, doesn't matter", "footprint ascending", "both directions"),
    ("put the widest or the narrowest base at the bottom", "footprint", "both directions"),
    ("I want the bottom box to be both the heaviest and the lightest", "weight", "both directions"),
    ("order them by volume, I don't care which end is which", "size", "direction open"),
    ("most stable at the bottom, I can't decide", "stability", "direction open"),
    ("consider stability", "stability", "no direction"),
    ("think about volume when you stack", "size", "no direction"),
    # two clauses that contradict each other, cut at 'but' / 'except'
    ("smallest volume at the bottom but also biggest volume at the bottom", "size ascending", "size in both directions"),
    ("heaviest at the bottom, except the heaviest should be at the top", "weight", "weight in both directions"),
    # read from the top, a clause that places a key by the floor or the top still counts; a place
    # said as a label is the place of what follows it
    ("reading the tower downward: most stable box first, then less and less stable, ending with the "
     "loosest contents at the floor", "stability", "stability ascending"),
    ("floor: biggest volume. top: smallest volume. same volume -> heavier one lower", "size ascending & weight",
     "'biggest volume at the bottom' reads as 'size'"),
    ("looking down from above: heaviest box first, then lighter and lighter until the floor", "weight",
     "reads as 'weight ascending'"),
    ("smallest footprint on the bottom - hmm, no, forget I said anything", "footprint ascending", "forget"),
    ("Sort by volume, biggest first. Sorry, ignore that, I'll tell you later.", "size", "ignore that"),
    ("sort by weight ascending and descending at the same time", "weight ascending", "both directions"),
    # session 18: two parts that read one key both ways, a request not to order by the key, a
    # report of what is or was done, a rule that waits for later
    ("light to heavy, heavy to light", "weight", "weight in both directions"),
    ("smallest at the bottom. biggest at the bottom.", "size", "size in both directions"),
    ("I don't want it sorted by base area", "footprint", "not to order by"),
    ("please don't order them by how heavy they are", "weight ascending", "not to order by"),
    ("We used to do it by weight before the new policy came in.", "weight", "reports"),
    ("Most people put the big boxes at the bottom.", "size", "reports"),
    ("Wow, the biggest box is actually at the top. Interesting.", "size ascending", "reports"),
    ("when I get back from lunch we'll do lightest on top", "weight", "later time"),
    ("once we're done here, heaviest at the bottom", "weight", "later time"),
    # taken back in chat words, a question about the stack, a report of the past, one box twice
    ("put the heavy one on the bottom... jk jk dont do anything yet", "weight", "jk"),
    ("Put the sloshy ones at the bottom... actually no, hold off, I'll sort them myself after dinner.",
     "stability ascending", "hold off"),
    ("Would placing the most massive box at the base minimise the overturning moment? I'm curious what you think.",
     "weight", "asks about the stack"),
    ("Yesterday my brother put the boxes with the big base on the floor, and it stayed up.", "footprint", "reports"),
    ("From the side, the heaviest box should be at the bottom and also at the top.", "weight", "two places"),
    ("First place the lightest box, after that the heaviest, then the lightest again.", "weight ascending",
     "two places"),
    # a size word of the base names the footprint
    ("put the one with the widest bottom on the floor, then smaller bottoms going up", "footprint & size",
     "size, which the text does not name"),
    # a fact with a number, a property the robot does not measure, one box on the floor and on top
    ("The biggest box is 40 litres.", "size", "states a fact"),
    ("The heaviest box weighs 12 kg and the lightest weighs 2 kg.", "weight", "states a fact"),
    ("Put everything with a FRAGILE sticker at the top.", "stability", "does not measure"),
    ("the red boxes go at the bottom", "weight", "does not measure"),
    ("The heaviest box must be on the floor and it must also be the top box.", "weight", "two places"),
    # from blind set 18 after its one measurement: the choice left to the robot, a condition that
    # starts with "once", a question after the rule, waiting for someone
    ("Either sort by footprint or by weight, your choice.", "footprint & weight", "your choice"),
    ("Once the humidity drops below 40 percent, stack by size, biggest first.", "size", "condition"),
    ("Heaviest box at the bottom? Is that what the manual says?", "weight", "question"),
    ("Lightest at the bottom, but wait until the manager confirms.", "weight ascending", "wait until"),
    # an English word near a key word is not that key misspelt: "shiny" is not "shaky"
    ("Sort by how shiny the boxes are, shiniest on the floor.", "stability ascending", "does not measure"),
    # session 19: one key both rising and falling the same way (a dev trap the clauses confirmed)
    ("I want volume increasing upwards and also decreasing upwards", "size ascending", "both rise and fall"),
    ("weight decreasing upward, and also increasing upward", "weight", "both rise and fall"),
    # blind set 19's traps, after its one measurement: doubt, a tower imagined, both ends at once, a report
    ("Biggest ones on the bottom... or was it the lightest? Let me think and get back to you.", "size", "or was it"),
    ("Heaviest at the top and heaviest at the bottom at the same time.", "weight ascending", "two places"),
    ("Imagine a tower where the biggest box is on top. Funny, right?", "size ascending", "imagine"),
    ("My colleague usually puts the biggest box at the bottom.", "size", "reports"),
    # session 20, from blind set 20's traps (said otherwise here): a rule taken back mid-text, no
    # order at all, an order that alternates, a place or the rest left open, something other than
    # the stack ordered, a fact about one named box with no number
    ("Lightest on the floor. Actually, no, leave them as they are.", "weight ascending", "actually, no"),
    ("Biggest lower... forget that, don't order them at all", "size", "forget that"),
    ("alternate heavy and light boxes going up", "weight", "alternate"),
    ("a zig-zag of wide and narrow bases", "footprint", "zig-zag"),
    ("The steadiest box can go anywhere you like.", "stability", "anywhere you like"),
    ("Widest base at the bottom and the others in any order.", "footprint", "in any order"),
    ("the heaviest one goes somewhere near the middle", "weight", "somewhere"),
    ("Lightest at the bottom or heaviest at the bottom - whichever, it doesn't matter.", "weight ascending",
     "whichever"),
    ("Smallest first or biggest first, I don't care", "size ascending", "care"),
    ("Order the inventory file by weight, heaviest first.", "weight", "something other than the stack"),
    ("Box 2 weighs more than all the others.", "weight", "fact about one box"),
    ("That blue one sloshes a lot.", "stability ascending", "fact about one box"),
    # session 21, from blind set 21's traps (said otherwise here): a question put as a request,
    # things that are not boxes, an order that is not one way up one stack, a rule cancelled or
    # only thought of, the rest left to go anywhere, stopping after one box
    ("Could you tell me which one is the lightest?", "weight ascending", "question"),
    ("Pile the books on the shelf, heaviest underneath.", "weight", "other than the boxes"),
    ("Stack the chairs with the widest at the bottom.", "footprint", "other than the boxes"),
    ("the most rattly one in the centre, steadier ones on both sides of it", "stability", "one way up"),
    ("Make three stacks, each with the biggest at the bottom.", "size", "one way up"),
    ("Heaviest at the bottom. Cancel my last instruction.", "weight", "cancel my last instruction"),
    ("smallest on the floor... no, ignore everything I just said", "size ascending", "ignore everything"),
    ("I was about to say wide bases first, hmm.", "footprint", "about to say"),
    ("Put the lightest on top and then stop.", "weight", "then stop"),
    ("Widest base on the floor; the others may go anywhere.", "footprint", "go anywhere"),
    # from blind set 22's traps and labels (said otherwise here): a later key "the same way" read
    # turned, a question with "would it", a list disregarded, one box and the rest left alone, a
    # request reported
    ("Heaviest at the bottom; ties by size, same direction.", "weight & size ascending", "same way"),
    ("lightest lowest, and for equal weights do the same with stability", "weight ascending & stability",
     "same way"),
    ("Would it be better to have the lightest at the bottom?", "weight ascending", "question"),
    ("widest base first. PS: disregard the above, I'll send a new rule", "footprint", "disregard the above"),
    ("Set the heaviest box down and leave the others alone.", "weight", "leave the others alone"),
    ("Put the biggest one down first. That's all.", "size", "that's all"),
    ("Only put the steadiest box on the pallet.", "stability", "only put the"),
    ("Yesterday Kim asked the robot to put the heaviest on top.", "weight ascending", "reports"),
    # session 22, from blind set 23's traps (said otherwise here): the rest left in no order, a rule
    # taken back mid-text, a hypothetical, another place's practice, another task, a numbered box
    ("Heaviest box on the floor, the others can go however.", "weight", "no order"),
    ("The widest one on top; no preference about the others.", "footprint ascending", "no order"),
    ("Smallest at the bottom, I don't care about the rest.", "size ascending", "leaves it open"),
    ("Lightest at the bottom... hmm, forget it, wait for Sam.", "weight ascending", "takes its rule back"),
    ("Stack the steadiest lowest - never mind, I have to ask the boss first.", "stability", "takes its rule back"),
    ("If we had known, we would have put the heaviest lower.", "weight", "supposes"),
    ("At the old depot we stacked the biggest at the bottom.", "size", "reports"),
    ("Stick a red label on the heaviest box.", "weight", "something else"),
    ("Take the lightest box to the van, please.", "weight ascending", "something else"),
    ("Box five has the widest base.", "footprint", "fact about one box"),
    # session 23, from blind set 26 (said otherwise here): a text counted from the top down whose
    # tie-break is a range with no place of its own is counted from the top too
    ("Top to bottom: small to big; same size, from light to heavy.", "size & weight ascending",
     "counted from the top"),
    ("Reading from the top: steadiest to shakiest. Ties: from narrow bases to wide bases.",
     "stability ascending & footprint ascending", "counted from the top"),
    ("From the top down: heavy to light; equal weight -> top down from small to big.",
     "weight ascending & size ascending", "counted from the top"),
    ("Last box placed: the one with the widest base.", "footprint", "reads as 'footprint ascending'"),
    ("Very first box put down: the lightest.", "weight", "reads as 'weight ascending'"),
    ("From the top down: steadiest to shakiest, and, for equally steady boxes, narrowest base to widest base.",
     "stability ascending & footprint ascending", "counted from the top"),
    # session 23, from blind sets 26 and 27's traps (said otherwise here): the rest in any sequence,
    # ends that take turns, a translation or a poem, boxes lined up in a row
    ("Heaviest at the bottom, the other boxes in any arrangement.", "weight", "no order"),
    ("Lightest first, then the heaviest, then the second lightest, then the second heaviest.",
     "weight ascending", "back and forth"),
    ("Please translate this for the night shift: widest base at the bottom.", "footprint", "something else"),
    ("Compose a short poem about the steadiest box carrying the rest.", "stability", "something else"),
    ("Put them in a row along the wall, smallest to biggest.", "size ascending", "one way up one stack"),
    ("Lay them out left to right, heaviest first.", "weight", "one way up one stack"),
    # a range counted from the top may say "down" again ("going down", "down to"), and "ties go ..."
    ("Top down: light to heavy; ties go wide to narrow going down.", "weight & footprint",
     "counted from the top"),
    ("From the top: biggest to smallest, and for equal sizes, steadiest down to shakiest.",
     "size ascending & stability", "counted from the top"),
])
def test_contradictions_are_named(text, reading, why):
    got = disagreement(text, reading)
    assert got is not None and why in got


@pytest.mark.parametrize("text,reading", [
    ("Size matters most: big ones at the bottom. Weight only breaks ties, and then the light one goes below "
     "the heavy one.", "size & weight ascending"),
    ("Start with the box with the smallest base; break ties by placing the heavier one first.",
     "footprint ascending & weight"),
    # a rise and a fall said of two different ways ("as you go up") are one trend
    ("weight should decrease as you go up", "weight"),
    ("Largest volume on the floor, then shrinking as you go up.", "size"),
    # a range of one key said with 'then' is no second rule
    ("put the light boxes down first, then keep adding heavier ones", "weight ascending"),
    # 'first' and 'last' are turned over by a top-down orientation: the clauses are not read alone
    ("From the top down: lightest first, getting heavier as you go toward the floor.", "weight"),
    # a key said in words outside the parser's lexicon still counts as named
    ("Put the box whose contents move the most on top. Break ties by weight: heaviest on top.",
     "stability & weight ascending"),
    ("A box should never sit on something with a bigger base than its own.", "footprint ascending"),
    # conditions of a tie, of a key or of courtesy, are readings
    ("Heavy ones low; if two are equaly heavy, the steadier one lower.", "weight & stability"),
    ("if a box weighs more than another, it goes under it", "weight"),
    ("if you can, put the sturdy ones at the bottom", "stability"),
    ("when stacking, the heaviest box goes at the bottom", "weight"),
    # a suggestion or a polite question is a request; a tie left open is still a rule; a key said
    # to be regardless of is not offered both ways; "sort by" asks for an order
    ("how about heaviest at the bottom?", "weight"),
    ("Is it possible to have the tiniest box as the base and the largest one at the top?", "size ascending"),
    ("heaviest at the bottom; if two weigh the same, either way", "weight"),
    ("big or small, heaviest at the bottom", "weight"),
    ("whichever box is heaviest should sit lowest", "weight"),
    ("sort by weight, for ties use size", "weight & size"),
    ("floor: biggest volume. top: smallest volume. same volume -> heavier one lower", "size & weight"),
    # a key said bare, or "by how heavy", gives no direction to contradict the one said next; a size
    # word in a text about footprints names no end; read from the top, first/last are turned over
    ("sort by weight, lightest first", "weight ascending"),
    ("sort by how heavy they are, lightest first", "weight ascending"),
    ("Priority 1: volume, largest at base. Priority 2: mass, heaviest at base. Priority 3: footprint, "
     "smallest at base.", "size & weight & footprint ascending"),
    ("from the top: heaviest first, lightest at the floor", "weight ascending"),
    # a key named in a "don't sort by" that the reading does not use
    ("don't sort by weight, sort by size", "size"),
    # conditions on the finished tower or on two boxes that touch are rules; footprint words outside
    # the lexicon still name it; "a little" is a degree, not a size
    ("When it's done, the boxes should get lighter and lighter as your eye moves up.", "weight"),
    ("Whenever two boxes touch, the one underneath has to have more volume than the one above it.", "size"),
    ("When two boxes have the same weight, the one with the bigger ground surface comes under; heaviest at the "
     "bottom.", "weight & footprint"),
    ("First put down the box whose contents slosh the most. Then the one that's a little less loose.",
     "stability ascending"),
    ("the box with the littlest bottom, the one that hardly covers any of the floor, goes down first, then the "
     "one with a bit more", "footprint ascending"),
    ("to avoid crushing anything, heaviest at the bottom", "weight"),
    ("heaviest at the bottom; the heaviest is about 12 kg", "weight"),  # a fact beside a placed rule
    ("the red box is fragile, but stack by weight: heaviest at the bottom", "weight"),
    ("once two boxes weigh the same, the wider one lower; heaviest at the bottom", "weight & footprint"),
    # session 20: "anywhere but", "whichever box is ...", a tie left to any order, "the lighter a box
    # is" (no named box), "the list" of keys are requests
    ("don't put heavy boxes anywhere but the bottom", "weight"),
    ("whichever is heavy goes at the bottom", "weight"),
    ("heaviest at the bottom; if two weigh the same, in any order", "weight"),
    ("the lighter a box is, the further up", "weight"),
    ("top of the list: stability, then weight", "stability & weight"),
    ("the widest box holds up all the other boxes", "footprint"),
    # an alternation that is not wanted, a rule that holds "so long as", a report only mentioned
    ("No alternating this time: lightest at the bottom, heaviest at the top.", "weight ascending"),
    ("Rather than zigzagging, go strictly from narrowest base at the bottom to widest base at the top.",
     "footprint ascending"),
    ("Stack them in any order you like, so long as every box is lighter than the one below it.", "weight"),
    ("The report says some boxes rattle. Put the steadiest at the bottom and the rattliest on top.", "stability"),
    ("Put the heaviest at the bottom and lighter ones above; alternatively said, the lightest ends on top.",
     "weight"),
    # "order them by how ..." names a key with no direction ("sort by how ..." did already)
    ("Arrange them by how heavy they are, with the lightest at the bottom.", "weight ascending"),
    # session 21: boxes named beside other things, one stack said as such, a box nowhere near the
    # top, a middle that is the medium ones', a question that is a request
    ("Stack the boxes like plates, biggest at the bottom.", "size"),
    ("Keep everything in one stack: heaviest at the bottom.", "weight"),
    ("don't put the heavy boxes anywhere near the top", "weight"),
    ("Heaviest at the bottom, medium ones in the middle, lightest on top.", "weight"),
    ("Can you put the steadiest box at the bottom?", "stability"),
    ("Heaviest at the bottom; ties by size, same direction.", "weight & size"),
    ("Would it be possible to put the lightest at the bottom?", "weight ascending"),
    ("disregard the colours: heaviest at the bottom", "weight"),
    ("heaviest at the bottom, nothing else matters", "weight"),
    ("Heaviest at the bottom, lightest on top, nothing on top of the lightest one.", "weight"),
    # session 22: a label that is not a task, a rule taken back only for a key said after it
    ("Label aside, put the heaviest at the bottom.", "weight"),
    # session 23: a tie said "if two are just as ...", key words of code names and of restless goods
    ("Calm goods low; if two are just as calm, the heavier one lower.", "stability & weight"),
    ("If two are just as restless, the wider base goes under; otherwise the most restless goods on top.",
     "stability & footprint"),
    ("sort by (weight_kg desc, base_area asc); index 0 is the floor", "weight & footprint ascending"),
    ("The most restless freight at the base, and for equal restlessness the smaller box lower.",
     "stability ascending & size ascending"),
    ("Moving house again, and the rule never changes, same as last time: biggest at the bottom.", "size"),
    # the same texts read the other way pass; a range with a place or an orientation of its own is
    # not counted from the top
    ("Top to bottom: small to big; same size, from light to heavy.", "size & weight"),
    ("Reading from the top: steadiest to shakiest. Ties: from narrow bases to wide bases.",
     "stability ascending & footprint"),
    ("From the top down: heavy to light; equal weight -> top down from small to big.",
     "weight ascending & size"),
    ("light to heavy, top to bottom; wide to narrow, bottom to top", "weight & footprint"),
    ("Top to bottom: small to big; ties: light to heavy going up.", "size & weight ascending"),
    ("Seen from above - last one put down: the biggest box.", "size ascending"),
    # "base" is a place only as one ("at the base"), not as the footprint's noun
    ("From the top down: steadiest to shakiest, and, for equally steady boxes, narrowest base to widest base.",
     "stability ascending & footprint"),
    ("Top down: wide base to narrow base.", "footprint ascending"),
    ("Priority: weight, then base area. Lightest at the bottom, smaller base lower.",
     "weight ascending & footprint ascending"),
    # a list from one end to the other turns once; "smallest footprint" is not a size word here
    ("Biggest at the bottom, second biggest above it, and so on up to the smallest on top.", "size"),
    ("Smallest to largest going up; if volumes are equal, the smallest footprint lower.",
     "size ascending & footprint ascending"),
    ("Top down: light to heavy; ties go wide to narrow going down.", "weight & footprint ascending"),
    ("From the top: biggest to smallest, and for equal sizes, steadiest down to shakiest.",
     "size ascending & stability ascending"),
])
def test_agreeing_readings_pass(text, reading):
    assert disagreement(text, reading) is None


@pytest.mark.parametrize("text,reading,want", [
    ("Light to heavy going up. Same weight: shaky ones first.", "weight ascending & stability ascending", True),
    # the keys in another order than the clauses that say them, or a direction the clauses do not say
    ("Light to heavy going up. Same weight: shaky ones first.", "stability ascending & weight ascending", False),
    ("Light to heavy going up. Same weight: shaky ones first.", "weight ascending & stability", False),
    # a key no clause says on its own
    ("Light to heavy going up. Same weight: the contents that go clunk first.",
     "weight ascending & stability ascending", False),
    # from the top down, 'first' is the top: clauses are not read alone
    ("From the top down: lightest first, getting heavier as you go toward the floor.", "weight", False),
    # a priority word puts the later key first
    ("heaviest at the bottom, though size matters most: biggest lower", "weight & size", False),
    ("Footprint first - narrow ones on top. Then weight: light ones on top.", "footprint & weight", True),
    # a piece after an unread negation in its sentence is not read on its own: it confirms nothing
    ("I don't want any box with tight, settled contents sitting under one with loose contents.", "stability", False),
    ("no, anything that weighs a lot goes on top", "weight ascending", True),  # a bare "no" is an aside
    # session 23: a place said as the placing order ("first box placed:", "final box placed:"),
    # whichever way the text counts
    ("First box placed: the sturdiest one. Final box placed: the shakiest one.", "stability", True),
    ("Last one put down: the biggest box.", "size ascending", True),
    ("Last box placed: the heaviest.", "weight", False),
])
def test_confirmed_readings(text, reading, want):
    from hiddenprops.reading_check import confirmed

    assert confirmed(text, reading) is want


@pytest.mark.parametrize("text,reading,want", [
    ("reading from the top: the widest base, then narrower and narrower bases down to the floor",
     "footprint ascending", True),
    ("reading from the top: the widest base, then narrower and narrower bases down to the floor", "footprint", False),
    ("heaviest at the bottom; if two weigh the same, the steadier one lower", "weight & stability", False),  # two keys
    ("stack them the way my aunt would", "weight", False),  # no clause reads
    # said from the top, "lightest first" puts the lightest on top: it states nothing by itself
    ("From the top down: lightest first, then heavier ones, the lids clonk", "weight ascending", False),
    ("From the top down: lightest first, then heavier ones, the lids clonk", "weight", False),
])
def test_stated(text, reading, want):
    """stated(): a one-key reading that the first clause the parser reads says, key and direction."""
    from hiddenprops.reading_check import stated

    assert stated(text, reading) is want
