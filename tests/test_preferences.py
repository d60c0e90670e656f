import pytest

from hiddenprops.preferences import (JointPreference, Preference, PreferenceError, parse_preference,
                                     phi, preference_score, sort_p)
from hiddenprops.records import BoxObservation

W, S, Z, F = "weight", "stability", "size", "footprint"

PHRASES = [
    ("heaviest at the bottom", [(W, True)]),
    ("lightest on top", [(W, True)]),
    ("lightest at the bottom", [(W, False)]),
    ("heaviest on top", [(W, False)]),
    ("put the bigger boxes underneath", [(Z, True)]),
    ("smallest boxes at the bottom", [(Z, False)]),
    ("the smallest on top", [(Z, True)]),
    ("most stable first, then by weight", [(S, True), (W, True)]),
    ("least stable on top", [(S, True)]),
    ("rattling boxes on top", [(S, True)]),
    ("unstable boxes at the bottom", [(S, False)]),
    ("largest base area at the bottom", [(F, True)]),
    ("wide boxes first", [(F, True)]),
    ("narrow boxes below", [(F, False)]),
    ("stack by weight", [(W, True)]),
    ("weight & stability", [(W, True), (S, True)]),
    ("weight & size", [(W, True), (Z, True)]),
    ("footprint", [(F, True)]),
    ("size", [(Z, True)]),
    ("heaviest to lightest", [(W, True)]),
    ("from lightest to heaviest", [(W, False)]),
    ("sort the boxes by size, then by weight", [(Z, True), (W, True)]),
    ("unstable boxes at the top and heavy boxes at the bottom", [(S, True), (W, True)]),
    ("heavy ones down, light ones up", [(W, True)]),
    ("Biggest first.", [(Z, True)]),
    ("solid boxes underneath followed by the lighter ones on top", [(S, True), (W, True)]),
    # a clause without a position takes the next clause's
    ("light and small boxes on top", [(W, True), (Z, True)]),
    ("heavy and stable boxes at the bottom", [(W, True), (S, True)]),
    ("light and wobbly boxes at the bottom", [(W, False), (S, False)]),
    ("largest footprint first", [(F, True)]),
]


@pytest.mark.parametrize("text,expected", PHRASES)
def test_everyday_phrasings(text, expected):
    p = parse_preference(text)
    assert [(q.key, q.descending) for q in p.parts] == expected
    assert p.text == text


@pytest.mark.parametrize("text", ["", "   ", "make it pretty", "blue boxes first",
                                  "heavy boxes on top and at the bottom", "heaviest at the bottom, lightest at the bottom"])
def test_unreadable_preferences_raise(text):
    with pytest.raises(PreferenceError, match="preference"):
        parse_preference(text)


def test_canonical_name():
    assert parse_preference("weight & stability").name == "weight & stability"
    assert parse_preference("lightest at the bottom").name == "weight ascending"


BOXES = {
    "a": BoxObservation("a", weight_kg=3.0, stability=0.2, size_m=(0.3, 0.3, 0.3)),
    "b": BoxObservation("b", weight_kg=1.0, stability=0.9, size_m=(0.5, 0.4, 0.1)),
    "c": BoxObservation("c", weight_kg=2.0, stability=0.5, size_m=(0.2, 0.2, 0.2)),
    "d": BoxObservation("d", weight_kg=2.0, stability=0.5, size_m=(0.2, 0.2, 0.2)),
}


def test_sort_p_bottom_first_and_stable():
    assert sort_p(["b", "c", "a"], Preference(W), BOXES) == ["a", "c", "b"]
    assert sort_p(["b", "c", "a"], Preference(W, False), BOXES) == ["b", "c", "a"]
    # ties keep the input order (stable sort)
    assert sort_p(["d", "c"], Preference(W), BOXES) == ["d", "c"]
    assert sort_p(["c", "d"], Preference(W), BOXES) == ["c", "d"]
    # volume vs footprint
    assert sort_p(["a", "b"], Preference(Z), BOXES) == ["a", "b"]       # 0.027 > 0.02 m^3
    assert sort_p(["a", "b"], Preference(F), BOXES) == ["b", "a"]       # 0.2 > 0.09 m^2


def test_phi_paper_properties():
    w = Preference(W)
    assert phi(["a", "c", "b"], w, BOXES) == 0.0          # already sorted
    assert phi(["b", "a"], w, BOXES) == 1.0               # every position differs
    assert phi(["c", "a", "b"], w, BOXES) == pytest.approx(2 / 3)
    joint = JointPreference((Preference(W), Preference(S)))
    expect = (phi(["a", "b", "c"], Preference(W), BOXES) + phi(["a", "b", "c"], Preference(S), BOXES)) / 2
    assert phi(["a", "b", "c"], joint, BOXES) == pytest.approx(expect)
    assert preference_score(["a", "b", "c"], joint, BOXES) == pytest.approx(1 - expect)


def test_phi_is_over_names_not_characters():
    boxes = {n: BoxObservation(n, weight_kg=w) for n, w in (("box10", 3.0), ("box1", 2.0), ("box2", 1.0))}
    assert phi(["box1", "box10", "box2"], Preference(W), boxes) == pytest.approx(2 / 3)


def test_unknown_value_is_an_error():
    with pytest.raises(PreferenceError, match="no known weight"):
        sort_p(["x"], Preference(W), {"x": BoxObservation("x")})


@pytest.mark.parametrize("text, hints", [
    ("heavist at the botom", ["'heavist' (did you mean 'heaviest'?)", "'botom' (did you mean 'bottom'?)"]),
    ("the lightst boxes on top", ["'lightst' (did you mean 'lightest'?)"]),
    ("the stablest box at the bottum", ["'bottum' (did you mean 'bottom'?)"]),
])
def test_a_misspelt_word_is_refused_with_a_hint(text, hints):
    with pytest.raises(PreferenceError) as err:
        parse_preference(text)
    message = str(err.value)
    assert all(h in message for h in hints), message
    assert len(message.splitlines()) == 1


def test_no_hint_for_a_word_far_from_every_known_one():
    with pytest.raises(PreferenceError) as err:
        parse_preference("put the purple boxes at the bottom")
    assert "'purple'" in str(err.value) and "did you mean" not in str(err.value)
    with pytest.raises(PreferenceError) as err:  # two letters from "bottom": no hint, and no reading
        parse_preference("put the bottle at the bottom")
    assert "'bottle'" in str(err.value) and "did you mean" not in str(err.value)


def test_a_property_the_robot_does_not_measure_is_named_in_the_refusal():
    with pytest.raises(PreferenceError) as err:
        parse_preference("put the fragile boxes on top")
    message = str(err.value)
    assert "'fragile' is not something the robot measures" in message and "stability" in message
    assert len(message.splitlines()) == 1
