"""Mending misspelt words before reading (hiddenprops.spelling) and how llm-sort uses it: only a
word that is no English word and has exactly one nearest word of the grammar is changed, and
llm-sort acts on a mended text only when the rule parser and the model read it the same way."""

from __future__ import annotations

import pytest

from hiddenprops.preferences import PreferenceError, parse_preference, reading
from hiddenprops.spelling import correct, english_word, nearest_known, tokenizer_is_word

NO_WORD = lambda w: False  # noqa: E731  (no second judge)


@pytest.mark.parametrize("typed, mended, reads_as", [
    ("pls heavist on botom, ligthest on top", "pls heaviest on bottom, lightest on top", "weight"),
    ("the shakey ones on the botom, steady ones on top", "the shaky ones on the bottom, steady ones on top",
     "stability ascending"),
    ("Smal footprint on botom, big footprint at the tpo", "small footprint on bottom, big footprint at the tpo", None),
    ("voluem largest at botom", "volume largest at bottom", None),
    ("put the wieght on the flooor, heavy first", "put the weight on the floor, heavy first", None),
])
def test_misspelt_words_are_mended_to_the_one_nearest_word(typed, mended, reads_as):
    got, changes = correct(typed, NO_WORD)
    assert got.lower() == mended.lower()
    assert all(a.lower() != b for a, b in changes) and changes
    if reads_as is not None:
        with pytest.raises(PreferenceError):
            parse_preference(typed)  # the parser itself never guesses
        assert reading(got).name == reads_as


@pytest.mark.parametrize("text", [
    "the wise choice is heavy ones low",     # 'wise' is one letter from 'wide'
    "heavy boxes tend to end up low",        # 'tend' from 'end'
    "boxes where the contents slosh go up",  # 'slosh' from 'sloshy'
    "the ones that wobble go on top",        # 'wobble' from 'wobbly'
    "ask Dave which box is heaviest",        # 'dave' from 'have'
    "smelliest box at the top",              # 'smelliest' two letters from 'smallest'
    "wide-basd ones low, don't botom-load",  # hyphenated and apostrophe words are left alone
    "the top box",                           # short and known words
])
def test_english_words_and_written_forms_are_left_alone(text):
    got, changes = correct(text, NO_WORD)
    assert changes == [] and got == text


def test_a_word_with_two_nearest_words_is_left_alone():
    # 'lowr' is one edit from 'low' and from 'lower', 'lighte' from 'light' and 'lighter',
    # 'lighest' from 'lightest' and 'highest'
    for w in ("lowr", "lighte", "lighest"):
        assert not english_word(w) and nearest_known(w) is None
        assert correct(f"{w} ones", NO_WORD) == (f"{w} ones", [])
    assert nearest_known("ligt") == "light"


def test_the_second_judge_can_keep_a_word():
    assert correct("botom", NO_WORD)[0] == "bottom"
    assert correct("botom", lambda w: w == "botom") == ("botom", [])


class _WordTokenizer:
    """A tokenizer that knows whole the words it is given, and writes others letter by letter."""

    def __init__(self, words):
        self.words = set(words)

    def tokenize(self, text):
        out = []
        for w in text.split():
            out += [w] if w in self.words or w == "a" else list(w)
        return out


def test_a_word_the_tokenizer_has_whole_is_a_word():
    is_word = tokenizer_is_word(_WordTokenizer({"flor"}))
    assert is_word("flor") and not is_word("botom")
    assert correct("on the flor", is_word) == ("on the flor", [])
