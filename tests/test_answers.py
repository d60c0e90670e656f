"""The legal-answer state machine behind constrained decoding (no model needed)."""

from hypothesis import given, settings
from hypothesis import strategies as st

from hiddenprops.answers import AnswerRules, answer_text
from hiddenprops.errors import PlannerOutputError
from hiddenprops.prompt import parse_actions
from hiddenprops.records import Action
from hiddenprops.stacking import apply_all, moves, new_state

BOXES = ["box1", "box2", "box3"]


def kinds(actions):
    return [str(a) for a in actions]


def test_offline_empty_stack_only_stacks_and_ends_when_complete():
    r = AnswerRules.for_question(BOXES, [], BOXES, online=False)
    assert kinds(r.next_actions(())) == ["stack box1", "stack box2", "stack box3"]  # no wait, no unstack
    two = (Action("stack", "box2"), Action("stack", "box1"))
    assert not r.can_end(two) and kinds(r.next_actions(two)) == ["stack box3"]
    assert r.can_end(two + (Action("stack", "box3"),))
    assert not r.can_end(())


def test_unstack_only_the_top_and_never_right_after_stacking_it():
    r = AnswerRules.for_question(BOXES, ["box1", "box2"], BOXES, online=False)
    assert "unstack box2" in kinds(r.next_actions(())) and "unstack box1" not in kinds(r.next_actions(()))
    after = (Action("unstack", "box2"), Action("stack", "box3"))
    assert "unstack box3" not in kinds(r.next_actions(after))  # stack box3, unstack box3 is a no-op


def test_answers_are_shortest_move_sequences():
    r = AnswerRules.for_question(BOXES, ["box1", "box2"], BOXES, online=False)
    after_unstack = (Action("unstack", "box2"),)
    assert kinds(r.next_actions(after_unstack)) == ["stack box3", "unstack box1"]  # not box2 again
    after_stack = after_unstack + (Action("stack", "box3"),)
    assert kinds(r.next_actions(after_stack)) == ["stack box2"]  # no unstack once stacking began


def test_wait_rules():
    # online with a box still unknown: wait is allowed, and only as the whole answer
    r = AnswerRules.for_question(BOXES, [], ["box1"], online=True)
    assert kinds(r.next_actions(())) == ["wait", "stack box1"]
    assert r.can_end((Action("wait"),)) and r.next_actions((Action("wait"),)) == []
    # online, every box known but the stack incomplete: no wait
    r = AnswerRules.for_question(BOXES, ["box1"], BOXES, online=True)
    assert "wait" not in kinds(r.next_actions(()))
    # every box known and the stack complete: wait is the way to say "nothing to do"
    r = AnswerRules.for_question(BOXES, ["box3", "box1", "box2"], BOXES, online=False)
    assert "wait" in kinds(r.next_actions(()))
    # online, the known boxes are all stacked: unstacking box2 could only put it back, so wait
    r = AnswerRules.for_question(BOXES, ["box2"], ["box2"], online=True)
    assert kinds(r.next_actions(())) == ["wait"]  # box1, box3 are not known yet


def test_unknown_boxes_are_never_stacked_online():
    r = AnswerRules.for_question(BOXES, [], ["box2", "box3"], online=True)
    seen = set()
    frontier = [()]
    while frontier:
        acts = frontier.pop()
        for a in r.next_actions(acts):
            seen.add(str(a))
            frontier.append(acts + (a,))
    assert "stack box1" not in seen and "stack box2" in seen


@st.composite
def questions(draw):
    n = draw(st.integers(1, 7))
    boxes = [f"box{i + 1}" for i in range(n)]
    stack = draw(st.permutations(boxes))[:draw(st.integers(0, n))]
    online = draw(st.booleans())
    known = [b for b in boxes if draw(st.booleans())] if online else boxes
    return boxes, list(stack), known, online


@settings(max_examples=300, deadline=None)
@given(questions(), st.randoms(use_true_random=False))
def test_every_walk_ends_in_a_legal_complete_answer(q, rnd):
    """Any sequence of allowed choices reaches an allowed end within the bound: no dead ends and
    no endless loops, and the answer is legal for the parser and complete."""
    boxes, stack, known, online = q
    r = AnswerRules.for_question(boxes, stack, known, online)
    acts: tuple = ()
    while True:
        options = r.next_actions(acts)
        if r.can_end(acts) and (not options or rnd.random() < 0.3):
            break
        assert options, f"dead end after {acts}"
        acts = acts + (rnd.choice(options),)
        assert len(acts) <= r.max_actions
    assert r.is_legal(acts)
    if acts[0].kind != "wait":  # the answer is the shortest way to the stack it builds
        assert list(acts) == moves(stack, list(r.after(acts).stack))
    state = new_state(boxes, stack)
    parsed = parse_actions(answer_text(acts), state)
    final = apply_all(state, [a for a in parsed if a.kind != "wait"]).stack
    if parsed[0].kind == "wait":
        assert r.wait_ok  # online with a box unknown, or nothing left to do
        assert (online and set(known) != set(boxes)) or set(r.targets) <= set(stack)
    else:
        assert (set(known) if online else set(boxes)) <= set(final)


def test_is_legal_rejects_what_the_parser_rejects():
    r = AnswerRules.for_question(BOXES, ["box1"], BOXES, online=False)
    bad = [(Action("unstack", "box2"),), (Action("stack", "box1"),),
           (Action("stack", "box2"),),  # incomplete: box3 is left out
           (Action("wait"), Action("stack", "box2"))]
    for acts in bad:
        assert not r.is_legal(acts)
    state = new_state(BOXES, ["box1"])
    for text in ("unstack box2", "stack box1"):
        try:
            parse_actions(text, state)
        except PlannerOutputError:
            continue
        raise AssertionError(text)
