import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hiddenprops.errors import PlannerOutputError
from hiddenprops.prompt import box_fragment, messages, parse_actions, user_prompt
from hiddenprops.records import Action, BoxObservation
from hiddenprops.stacking import apply, moves, new_state

NAMES = [f"box{i}" for i in range(1, 6)]


def spell(action, rng):
    """Render an action the way a model might write it."""
    if action.kind == "wait":
        return rng.choice(["wait", "Wait", "WAIT"])
    verb = rng.choice([action.kind, action.kind.upper(), action.kind.capitalize()])
    n = action.box[3:]
    box = rng.choice([f"box{n}", f"Box {n}", f"box {n}", f"box-{n}", f"BOX{n}", f"box #{n}",
                      f"the box {n}", f"box_{n}"])
    return f"{verb}{rng.choice([' ', '  ', ': ', ' '])}{box}"


@settings(max_examples=200, deadline=None)
@given(st.permutations(NAMES), st.lists(st.sampled_from(NAMES), unique=True, max_size=3),
       st.randoms(use_true_random=False), st.sampled_from([", ", ",", "; ", "\n", " then ", ". "]),
       st.booleans(), st.booleans())
def test_parser_reads_formatted_legal_plans(target, current, rng, sep, numbered, prose):
    state = new_state(NAMES, current)
    acts = moves(current, list(target))
    parts = [spell(a, rng) for a in acts]
    if numbered:
        parts = [f"{i + 1}. {p}" for i, p in enumerate(parts)]
    text = sep.join(parts)
    if prose:
        text = f"Sure! Here is the plan:\n{text}.\nThis puts the heavy boxes lower."
    assert parse_actions(text, state) == acts


def test_wait():
    assert parse_actions("I will wait.", new_state(NAMES)) == [Action("wait")]


@pytest.mark.parametrize("text,msg", [
    ("stack box7", "unknown box"),
    ("stack boxN, stack box1", "unknown box"),
    ("stack box1, stack box1", "already in the stack"),
    ("unstack box2", "stack is empty"),
    ("stack box1, stack box2, unstack box1", "top of the stack is box2"),
    ("I don't know.", "no action"),
    ("wait, stack box1", "mixes wait"),
])
def test_parser_rejects(text, msg):
    with pytest.raises(PlannerOutputError, match=msg):
        parse_actions(text, new_state(NAMES))


def test_prose_stack_noun_is_not_an_action():
    state = new_state(NAMES)
    assert parse_actions("The stack is empty, so: stack box3", state) == [Action("stack", "box3")]


def test_prompt_contents():
    boxes = [BoxObservation("box1", weight_kg=2.0, stability=0.9, size_m=(0.3, 0.2, 0.1)),
             BoxObservation("box2", size_m=(0.2, 0.2, 0.2))]
    text = user_prompt(boxes, ["box2"], "heaviest at the bottom", online=True)
    assert "box1: weight 2.00 kg, stability 0.90, size 0.30 x 0.20 x 0.10 m" in text
    assert "box2: weight unknown, stability unknown" in text
    assert "Current stack (bottom to top): [box2]" in text
    assert "Preference: heaviest at the bottom" in text
    assert "comma-separated" in text
    chat = messages(boxes, [], "x", example=True)
    assert [m["role"] for m in chat] == ["system", "user", "assistant", "user"]
    assert [m["role"] for m in messages(boxes, [], "x", example=False)] == ["system", "user"]
    # the worked example's answer is legal and follows its own preference
    state = new_state(["box1", "box2", "box3"])
    ex = parse_actions(chat[2]["content"], state)
    assert [a.box for a in ex] == ["box3", "box1", "box2"]


def test_fragment_matches_measure_output():
    assert box_fragment(BoxObservation("b", weight_kg=1.234, stability=0.5)) == \
        "b: weight 1.23 kg, stability 0.50"


def test_ranked_lines_order_boxes_by_each_property():
    from hiddenprops.prompt import messages, ranked_lines

    boxes = [BoxObservation("box1", weight_kg=4.7, stability=0.1, size_m=(0.3, 0.2, 0.25)),
             BoxObservation("box2", size_m=(0.1, 0.2, 0.3)),
             BoxObservation("box3", weight_kg=6.8, stability=0.4, size_m=(0.2, 0.3, 0.3))]
    lines = ranked_lines(boxes)
    assert lines[0] == "heaviest first: box3 box1; not measured: box2"
    assert lines[1] == "most stable first: box3 box1; not measured: box2"
    # volumes 0.015 (box1), 0.006 (box2), 0.018 (box3); footprints 0.06, 0.02, 0.06 (tie: table order)
    assert lines[2] == "largest first: box3 box1 box2"
    assert lines[3] == "widest base first: box1 box3 box2"
    m = messages(boxes, ["box3"], "heaviest at the bottom", online=True, example=False, fmt="ranked")
    assert m[-1]["content"].splitlines()[0] == "Preference: heaviest at the bottom"
    assert m[-1]["content"].splitlines()[-1] == "Stack (bottom to top): box3"
    assert "Not measured yet" in m[0]["content"]
    assert "Not measured yet" not in messages(boxes, [], "x", fmt="ranked", example=False)[0]["content"]


def test_sample_cache_key_follows_the_prompt_wording(monkeypatch):
    """Cached dataset samples are keyed by a hash of the prompt text: an edit of the wording
    must not reuse samples written before it."""
    import hiddenprops.prompt as prompt
    from hiddenprops.sim.dataset import _format_fingerprint

    before = _format_fingerprint("ranked")
    assert before != _format_fingerprint("compact")
    monkeypatch.setattr(prompt, "RANKED_INSTRUCTION", prompt.RANKED_INSTRUCTION + " Be careful.")
    assert _format_fingerprint("ranked") != before


def test_plain_wording_reads_back_as_the_preference_it_words():
    """Every one of the 248 readings (1-3 keys, each either way) gets a fixed sentence that the rule
    parser reads back as exactly that reading, so showing a model the wording loses nothing."""
    from hiddenprops.preferences import all_readings, from_canonical, parse_preference
    from hiddenprops.prompt import plain_wording

    names = all_readings()
    assert len(names) == 248
    worded = {name: plain_wording(name) for name in names}
    assert len(set(worded.values())) == len(names)  # no two readings share a sentence
    for name, sentence in worded.items():
        assert parse_preference(sentence).name == name, sentence
        assert plain_wording(from_canonical(name)) == sentence  # a JointPreference words the same
    assert plain_wording("weight & stability") == "heaviest and most stable at the bottom"
    assert plain_wording("size & footprint ascending") == "largest volume and narrowest footprint at the bottom"
