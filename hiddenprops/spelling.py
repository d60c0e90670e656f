"""Mend misspelt words of a preference text before it is read ("heavist on botom" -> "heaviest on
bottom").

People type preferences fast: blind sets written for llm-sort have a typo in about one text in
eight, and the rule parser refuses every one of them (it names the unknown word and suggests the
nearest it knows, but never reads a text as the nearest word: a real word one letter from a known
one, "wise" or "tend", must not become "wide" or "end").  :func:`correct` makes that guess only
where it is safe to:

- the word is not one the grammar knows, and has four letters or more;
- it is not a word of English: not in pyspellchecker's dictionary ("wise", "tend", "slosh",
  "wobble", "dave" are; "botom", "volum", "stabel" are not), nor, for llm-sort, one token of the
  model's vocabulary (``is_word``: "flor" is one token of SmolLM2's, "botom" two, "bot" + "om");
- exactly one word the grammar knows is nearest to it, one edit away (a letter added, dropped,
  changed, or two neighbours swapped; two edits from eight letters on).

The mended text is a hypothesis, not a reading: llm-sort acts on it only when the rule parser reads
the mended text and the model, reading it too, agrees (:mod:`planners.llm_sort`).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable

#: shortest word that is mended (three-letter words are too often one edit from several others)
MIN_LETTERS = 4


@functools.lru_cache(maxsize=1)
def known_words() -> frozenset[str]:
    """The words the rule parser's lexicon knows: adjectives, key nouns, places, degrees,
    carrying verbs, negations, the words of a tie ("equally") and the neutral words ("please",
    "boxes")."""
    from . import preference_parser as p

    words = set(p.ADJECTIVES) | set(p.NOUNS) | p.BOTTOM | p.TOP | set(p.DEGREE) | p.NEUTRAL | p.CARRY \
        | p.NEGATION | p.BOX_NOUNS | p._TIE_WORDS
    return frozenset(words)


@functools.lru_cache(maxsize=1)
def _targets() -> tuple[str, ...]:
    """The words a misspelling may be mended to: known words of plain letters, three or more."""
    return tuple(sorted(w for w in known_words() if len(w) >= 3 and w.isalpha()))


def nearest_known(word: str) -> str | None:
    """The one known word nearest to ``word`` (lower case) within one edit (two from eight
    letters on), or None when there is none or several are equally near."""
    from rapidfuzz.distance import OSA  # a swap of two neighbouring letters is one edit

    limit = 1 if len(word) < 8 else 2
    close = {}
    for w in _targets():
        if abs(len(w) - len(word)) <= limit:
            d = OSA.distance(word, w, score_cutoff=limit)
            if d <= limit:
                close[w] = d
    if not close:
        return None
    best = min(close.values())
    nearest = [w for w, d in close.items() if d == best]
    return nearest[0] if len(nearest) == 1 else None


@functools.lru_cache(maxsize=1)
def _dictionary():
    """pyspellchecker's English word list (about 160,000 words with their frequencies)."""
    from spellchecker import SpellChecker

    return SpellChecker(language="en", distance=1)


def english_word(word: str) -> bool:
    """Whether the lower-case ``word`` is in pyspellchecker's English dictionary ("slosh", "wobble",
    "dave" and "smelliest" are; "botom", "volum" and "stabel" are not)."""
    return word in _dictionary()


def correct(text: str, is_word: Callable[[str], bool] | None = None) -> tuple[str, list[tuple[str, str]]]:
    """(``text`` with its misspelt words mended, [(word as typed, mended word)]).

    A word is left alone when it is known to the grammar, shorter than four letters, written with a
    hyphen, an apostrophe or a digit, in the English dictionary (:func:`english_word`), or when
    ``is_word`` (for example :func:`tokenizer_is_word`) says it is a word.  A mended word is written
    in lower case; the rest of the text is kept as it is."""
    known = known_words()
    changes: list[tuple[str, str]] = []

    def mend(m: re.Match) -> str:
        typed = m.group(0)
        low = typed.lower()
        if len(low) < MIN_LETTERS or low in known or english_word(low) or (is_word is not None and is_word(low)):
            return typed
        near = nearest_known(low)
        if near is None:
            return typed
        changes.append((typed, near))
        return near

    return re.sub(r"(?<![\w'-])[A-Za-z]+(?![\w'-])", mend, text), changes


def tokenizer_is_word(tokenizer) -> Callable[[str], bool]:
    """``is_word`` for :func:`correct` from a language model's tokenizer: a word is a word of the
    language when the tokenizer writes it, after a space, as one token (its vocabulary has it
    whole).  Memoised per word."""

    base = len(tokenizer.tokenize("a"))

    @functools.lru_cache(maxsize=4096)
    def is_word(word: str) -> bool:
        return len(tokenizer.tokenize("a " + word)) - base <= 1

    return is_word
