"""Preference paraphrases for the dataset, split into training and held-out sets.

Each preference the dataset builder knows has templates that all read back (with
:func:`hiddenprops.preferences.parse_preference`) as that preference; the last ``HELD_OUT`` of each
list are never used in training, so the evaluation can ask in words the fine-tuned model has not
seen (paper: "semantically equivalent descriptions of the preferences that were not seen during
training").
"""

from __future__ import annotations

from ..preferences import PreferenceError, parse_preference

HELD_OUT = 3
#: "plain": the one fixed sentence an LLM planner is shown for a read preference
#: (:func:`hiddenprops.prompt.plain_wording`), for adapters trained on readings, not on words
SPLITS = ("train", "heldout", "all", "plain")

#: canonical name (JointPreference.name) -> paraphrases; the last HELD_OUT are held out
TEMPLATES: dict[str, list[str]] = {
    "weight": [
        "heaviest at the bottom",
        "stack the boxes heaviest to lightest",
        "put the heavy boxes underneath",
        "sort by weight, heaviest first",
        "lightest boxes on top",
        "heavier boxes lower in the stack",
        "order them from heavy to light",
        "heavy ones at the base",
        "place the heaviest box on the floor and the lightest at the top",
        "weight: most massive box at the bottom",
        "I want the light boxes up high and the heavy ones down low",
    ],
    "stability": [
        "most stable boxes at the bottom",
        "stack from most stable to least stable",
        "put the steady boxes underneath",
        "sort by stability, most stable first",
        "the boxes whose contents rattle go on top",
        "wobbly boxes at the top",
        "order them from stable to unstable",
        "stable ones at the base",
        "the steadiest box goes at the bottom",
        "loose contents up high, rigid contents down low",
        "stability: the firmest box first",
    ],
    "size": [
        "biggest boxes at the bottom",
        "stack the boxes largest to smallest",
        "put the large boxes underneath",
        "sort by size, biggest first",
        "smallest boxes on top",
        "order them from big to small",
        "the bulkiest box goes at the bottom",
        "large ones at the base",
        "place the largest box first and the smallest last",
        "size: the bigger boxes lower down",
        "tiny boxes on the top",
    ],
    "footprint": [
        "widest footprint at the bottom",
        "stack the boxes from widest to narrowest",
        "put the boxes with the largest base area underneath",
        "sort by footprint, widest first",
        "narrow boxes on top",
        "order them from wide to narrow",
        "the broadest box goes at the bottom",
        "largest footprint first",
        "the box with the biggest base area on the floor",
        "footprint: broad boxes lower down",
        "narrowest boxes at the top",
    ],
    "weight & size": [
        "heaviest and biggest at the bottom",
        "stack by weight and size, heavy and large boxes first",
        "put the heavy boxes underneath, and the big boxes underneath too",
        "sort by weight, then by size",
        "light and small boxes on top",
        "heavy ones down, and large ones down",
        "heaviest and largest boxes first",
        "heavier and bigger boxes lower in the stack",
        "heavy boxes at the base and bulky boxes at the base",
        "lightest and smallest at the top",
        "put massive boxes low and large boxes low",
    ],
    "weight & stability": [
        "heaviest and most stable at the bottom",
        "stack by weight and stability, heavy and stable boxes first",
        "put the heavy boxes underneath, and the steady boxes underneath too",
        "sort by weight, then by stability",
        "light and wobbly boxes on top",
        "heavy ones down, and stable ones down",
        "heaviest and most stable boxes first",
        "heavier and steadier boxes lower in the stack",
        "heavy boxes at the base and rigid boxes at the base",
        "lightest and least stable at the top",
        "put massive boxes low and firm boxes low",
    ],
    "size & stability": [
        "biggest and most stable at the bottom",
        "stack by size and stability, large and stable boxes first",
        "put the big boxes underneath, and the steady boxes underneath too",
        "sort by size, then by stability",
        "small and wobbly boxes on top",
        "large ones down, and stable ones down",
        "largest and most stable boxes first",
        "bigger and steadier boxes lower in the stack",
        "bulky boxes at the base and rigid boxes at the base",
        "smallest and least stable at the top",
        "put large boxes low and firm boxes low",
    ],
}

#: the preferences of the paper's results table
PAPER_PREFERENCES = ("footprint", "size", "weight", "weight & size", "weight & stability")


def known_preferences() -> list[str]:
    """The preferences the dataset covers by default (:data:`phrasings.DATASET_PREFERENCES`)."""
    from .phrasings import DATASET_PREFERENCES

    return list(DATASET_PREFERENCES)


def canonical(name: str) -> str:
    """The canonical name of a preference ("weight and size" -> "weight & size", "weight
    ascending" stays).  Raises :class:`PreferenceError` for text that names no preference."""
    from ..preferences import from_canonical

    try:
        return from_canonical(name).name
    except PreferenceError:
        pass
    try:
        return parse_preference(name).name
    except PreferenceError:
        raise PreferenceError(f"not a preference the dataset builder can phrase: {name!r} (use a "
                              "canonical name such as 'weight & stability' or 'size ascending')") from None


def paraphrases(name: str, split: str = "train") -> list[str]:
    """Phrasings of preference ``name`` in ``split`` (train, heldout, all, or plain: the one fixed
    sentence of :func:`hiddenprops.prompt.plain_wording`), from the generator
    :mod:`hiddenprops.sim.phrasings` (the hand-written :data:`TEMPLATES` above are kept as the
    rule parser's test set)."""
    from .phrasings import phrasings

    if split not in SPLITS:
        raise PreferenceError(f"unknown paraphrase split {split!r} (use {', '.join(SPLITS)})")
    if split == "plain":
        from ..prompt import plain_wording

        return [plain_wording(canonical(name))]
    texts = list(phrasings(canonical(name), split))
    if not texts:
        raise PreferenceError(f"no {split} phrasings for preference {name!r}")
    return texts
