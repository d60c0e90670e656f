"""Reading samples: a preference text in, its canonical name out (the llm-sort planner's task).

Texts come from the phrasing generator (:mod:`hiddenprops.sim.phrasings`), whose meaning is known by
construction.  The training split uses neither held-out templates nor held-out words, so a model
trained here is evaluated on phrasings whose templates and words it never saw.

Which preferences: half of the samples are the fine-tuning data's preferences
(:data:`~hiddenprops.sim.phrasings.DATASET_PREFERENCES`), the rest are drawn uniformly from every
reading of one to three keys (:func:`hiddenprops.preferences.all_readings`), so no key order or
direction is missing; a few samples give the canonical name itself as the text.
"""

from __future__ import annotations

import hashlib
import json
import random
import re
from collections import Counter
from pathlib import Path

from ..errors import ParameterError
from ..preferences import all_readings
from ..prompt import READING_FORMAT, UNCLEAR, reading_messages
from .phrasings import DATASET_PREFERENCES, SPLITS, phrasings

#: share of samples whose text is the canonical name itself
CANONICAL_SHARE = 0.03


def reading_pairs(n: int, seed: int = 0, split: str = "train",
                  names: list[str] | None = None) -> list[tuple[str, str]]:
    """``n`` (text, canonical name) pairs of ``split`` (train, heldout or all), reproducible from
    ``seed``.  ``names`` limits the readings drawn (default: see the module docstring)."""
    if split not in SPLITS:
        raise ParameterError(f"unknown split {split!r} (use {', '.join(SPLITS)})")
    if n < 1:
        raise ParameterError(f"need at least one sample, got {n}")
    rng = random.Random(seed)
    every = names or all_readings(3)
    common = [p for p in DATASET_PREFERENCES if p in every] if names is None else every
    out = []
    while len(out) < n:
        name = rng.choice(common if rng.random() < 0.5 else every)
        if rng.random() < CANONICAL_SHARE:
            out.append((name, name))
            continue
        texts = phrasings(name, split)
        if texts:
            out.append((rng.choice(texts), name))
    return out


def _norm(text: str) -> str:
    """A text's words, lower case: two texts that differ only in case and punctuation match."""
    return " ".join(re.findall(r"[a-z0-9']+", text.lower()))


def surface(text: str, rng: random.Random) -> str:
    """``text`` as a person might type it: sentence case, a full stop or "please" (the
    generator writes lower case without punctuation)."""
    t = text[:1].upper() + text[1:] if rng.random() < 0.7 else text
    return t + rng.choice([".", ".", "!", ", please.", " please", "", " - thanks"])


def _banned(exclude) -> set[str]:
    """The texts of the ``exclude`` files, up to case and punctuation (:func:`_norm`)."""
    from .evaluate import read_json_list

    banned = set()
    for path in exclude:
        banned |= {_norm(e["text"]) for e in read_json_list(path) if isinstance(e, dict)
                   and isinstance(e.get("text"), str)}
    return banned


def _no_reading(e) -> bool:
    """A labelled entry whose only right answer is a refusal: no preference, and no reading
    among its "acceptable" ones (or a preference its "acceptable" list leaves out)."""
    if not isinstance(e, dict) or not isinstance(e.get("text"), str) or not e["text"].strip():
        return False
    acc = e.get("acceptable")
    if isinstance(acc, list):
        return not any(isinstance(a, str) for a in acc)
    return e.get("preference") is None


def written_pairs(paths, exclude=(), unclear: bool = False) -> tuple[list[tuple[str, str]], dict]:
    """(text, canonical name) of each labelled phrasing in the JSON files ``paths`` (a list of
    ``{"text": ..., "preference": <canonical name>}``, as ``evaluate --phrasings`` takes; an
    entry whose preference is null, a text with no single reading, is left out, and so is one
    whose "acceptable" list leaves its preference out; with ``unclear`` those with no reading at
    all are kept with the answer "unclear"), less any text
    that also appears, up to case and punctuation, in a file of ``exclude`` (the sets a reader
    is evaluated on).  Returns the pairs and per-file counts for the card."""
    from .evaluate import check_phrasings, read_json_list

    banned = _banned(exclude)
    pairs, stats = [], {}
    for path in paths:
        data = read_json_list(path)
        # an entry whose "acceptable" readings leave its preference out (only a refusal is right)
        # is not a text to learn a reading from
        data = [{**e, "preference": None} if isinstance(e, dict) and isinstance(e.get("acceptable"), list)
                and e.get("preference") not in e["acceptable"] else e for e in data]
        refuse = [e for e in data if _no_reading(e)] if unclear else []
        checked = check_phrasings(path, data, skip_unread=True)
        kept = [(e["text"], e["preference"]) for e in checked if _norm(e["text"]) not in banned]
        refused = [(e["text"], UNCLEAR) for e in refuse if _norm(e["text"]) not in banned]
        kept += refused
        stats[Path(path).name] = {"entries": len(data), "no single reading": len(data) - len(checked),
                                  "excluded": len(checked) + len(refuse) - len(kept), "used": len(kept),
                                  **({"unclear": len(refused)} if unclear else {}),
                                  "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()}
        pairs += kept
    return pairs, stats


def _composed(n: int, seed: int, exclude=()) -> list[tuple[str, str]]:
    """``n`` composed (text, name) pairs: none in an ``exclude`` file (up to case and
    punctuation), none the rule parser reads as another preference."""
    from ..preferences import reading
    from .compose import composed_pairs

    banned = _banned(exclude)
    out: list[tuple[str, str]] = []
    want = n
    while len(out) < n:
        out = []
        for text, name in composed_pairs(want, seed):
            r = reading(text)
            if _norm(text) not in banned and (r is None or r.name == name):
                out.append((text, name))
        want += n - len(out)
    return out[:n]


def reading_sample(text: str, name: str, split: str) -> dict:
    """One JSONL row: the chat messages with the canonical name as the answer, and meta."""
    return {"messages": reading_messages(text) + [{"role": "assistant", "content": name}],
            "meta": {"prompt_format": READING_FORMAT, "preference": name, "text": text, "split": split}}


def write_readings(out, n: int, seed: int = 0, split: str = "train", overwrite: bool = False,
                   texts=(), exclude=(), repeat: int = 1, surface_share: float = 0.0,
                   composed: int = 0, unclear: bool = False) -> dict:
    """Write ``n`` reading samples to the JSONL file ``out`` (never over an existing file unless
    ``overwrite``) and its card ``<out>.card.json``; returns the card.

    texts: labelled phrasing files (:func:`written_pairs`) whose texts join the generator's,
    each ``repeat`` times, less those in the ``exclude`` files.  surface_share: the share of
    generator texts (and of written texts after their first copy) given sentence case and
    punctuation (:func:`surface`).  composed: this many more samples from the clause-by-clause
    generator (:func:`hiddenprops.sim.compose.composed_pairs`, seed ``seed``), less any text in
    the ``exclude`` files or that the rule parser reads otherwise.  With none of these, the
    output is the generator's alone, as before (older readers' recipes reproduce).  unclear: the
    written texts with no single reading join with the answer "unclear", which a reader trained
    on them gives to refuse."""
    if repeat < 1:
        raise ParameterError(f"repeat must be at least 1, got {repeat}")
    if not 0.0 <= surface_share <= 1.0:
        raise ParameterError(f"surface share must be in [0, 1], got {surface_share}")
    out = Path(out)
    if out.exists() and not overwrite:
        raise ParameterError(f"{out}: already exists (use --force to replace it)")
    if out.suffix != ".jsonl":
        raise ParameterError(f"{out}: a reading dataset is a .jsonl file")
    if not out.parent.is_dir():
        raise ParameterError(f"{out.parent}: no such folder")
    pairs = reading_pairs(n, seed, split)
    written, stats = written_pairs(texts, exclude, unclear=unclear) if texts else ([], {})
    if composed < 0:
        raise ParameterError(f"composed must be at least 0, got {composed}")
    if composed:
        pairs += _composed(composed, seed, exclude)
    if written or surface_share > 0 or composed:
        rng = random.Random(f"readings-{seed}")
        pairs = [(surface(t, rng) if rng.random() < surface_share else t, p) for t, p in pairs]
        for k in range(repeat):
            pairs += [(surface(t, rng) if k and rng.random() < surface_share else t, p) for t, p in written]
        rng.shuffle(pairs)
    tmp = out.with_name(out.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        for text, name in pairs:
            f.write(json.dumps(reading_sample(text, name, split)) + "\n")
    tmp.replace(out)
    keys = Counter(name.count("&") + 1 for _, name in pairs)
    card = {"samples": len(pairs), "seed": seed, "split": split, "prompt_format": READING_FORMAT,
            "distinct_texts": len({t for t, _ in pairs}), "distinct_readings": len({p for _, p in pairs}),
            "samples_by_key_count": {str(k): keys[k] for k in sorted(keys)},
            "command": (f"hiddenprops dataset readings --samples {n} --seed {seed} --split {split}"
                        + "".join(f" --texts {t}" for t in texts) + "".join(f" --exclude {e}" for e in exclude)
                        + (f" --repeat {repeat}" if texts and repeat != 1 else "")
                        + (f" --surface {surface_share:g}" if surface_share else "")
                        + (f" --composed {composed}" if composed else "")
                        + (" --unclear" if unclear else "") + f" -o {out.name}")}
    if composed:
        card["composed_samples"] = composed
    if unclear:
        card["unclear_samples"] = sum(name == UNCLEAR for _, name in pairs)
    if texts:
        card["written"] = stats
        card["written_samples"] = len(written) * repeat
    Path(str(out) + ".card.json").write_text(json.dumps(card, indent=1) + "\n", encoding="utf-8")
    return card


#: phenomenon of each single-key template (the rows of the accuracy tables in docs/planning.md)
PHENOMENA = {
    "bottom": "an end and a position", "top": "an end and a position", "both": "an end and a position",
    "under": "relations", "up-down": "relations", "no-on": "negation", "never-on-top": "negation",
    "dont-top": "negation", "keep-away": "negation", "range": "ranges", "bottom-to-top": "ranges",
    "top-to-bottom": "ranges", "noun-phrase": "noun phrases", "sort": "sort orders",
    "first-last": "first and last", "carry": "carry / hold up", "hold-up": "carry / hold up",
    "more-lower": "comparatives",
}


def heldout_cases(n_mixed: int = 200, seed: int = 0) -> list[tuple[str, str, str]]:
    """(phenomenon, text, canonical name) for held-out phrasings: every held-out single-key
    phrasing (a held-out template or word), tagged by its template's phenomenon (and "held-out
    words" where only a word is new), plus ``n_mixed`` held-out phrasings of two- and three-key
    readings drawn from every reading."""
    from .phrasings import HELDOUT_TEMPLATES, TEMPLATES, _is_heldout_text, _single

    out = []
    for key in ("weight", "stability", "size", "footprint"):
        for desc in (True, False):
            name = key if desc else f"{key} ascending"
            for tid, text in _single(key, desc, TEMPLATES):
                if tid in HELDOUT_TEMPLATES:
                    out.append((PHENOMENA[tid] + " (held-out template)", text, name))
                elif _is_heldout_text(text):
                    out.append(("held-out words", text, name))
    multi = [n for n in all_readings(3) if "&" in n]
    rng = random.Random(seed)
    for _ in range(n_mixed):
        name = rng.choice(multi)
        texts = phrasings(name, "heldout")
        out.append((f"mixed ({name.count('&') + 1} keys)", rng.choice(texts), name))
    return list(dict.fromkeys(out))
