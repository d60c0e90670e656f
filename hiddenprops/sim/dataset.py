"""The fine-tuning dataset: chat samples built from every scene's simulated stacking orders.

For a scene and a joint preference P (paper, "Dataset Generation with Preferences"):

- the **target** is the stable complete stack with the best preference score (lowest phi(a, P))
  among the orders that stood in simulation; ties go to the first in lexicographic order.
  Pairs whose best score is below ``MIN_BEST_SCORE`` (0.4) are skipped, as the paper's evaluation
  resamples such scenes;
- an **offline** sample shows every box with its weight, stability and size and an empty stack;
  the answer stacks the target bottom first;
- an **online** episode reveals the boxes' weight and stability in a random order (sizes are visible
  from the start).  After each reveal the boxes whose values P needs are "known"; with fewer than two
  known and more to come the answer is ``wait`` (as the rule-based planner does); otherwise the
  answer moves the current stack to the best *stable* partial stack of the known boxes (a partial
  stack that stood in simulation, scored with phi under the full P), preferring fewer moves on
  ties: when a better partial stack than the current one exists, the answer unstacks and restacks
  to reach it (the paper's "switch to a better partial stack"); when nothing needs to change, or no
  stable arrangement of the known boxes exists, it is ``wait``.  After the last reveal the stack is
  the target (or one of equal score).

Each decision is one chat sample in ``messages`` form, built by :func:`hiddenprops.prompt.messages`
without the worked example (what the fine-tuned planner sends), with the preference written in a
training (or held-out) paraphrase.  No visual observations are included.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from ..preferences import JointPreference, known_boxes, parse_preference, phi
from ..prompt import messages
from ..records import BoxObservation
from ..stacking import moves
from .orders import OrdersResult
from .paraphrases import canonical, paraphrases
from .scene import Scene, SceneError, atomic_write_text, check_output

MIN_BEST_SCORE = 0.4


@dataclass
class Sample:
    messages: list[dict]
    meta: dict

    def to_json(self) -> str:
        return json.dumps({"messages": self.messages, "meta": self.meta}, ensure_ascii=False)


def best_stable(orders: OrdersResult, pref: JointPreference, boxes: dict[str, BoxObservation]
                ) -> tuple[tuple[str, ...], float] | None:
    """The stable complete stack with the best score under ``pref``, and that score (None when no
    order stood)."""
    best = None
    for order in sorted(orders.stable_orders):
        s = 1.0 - phi(order, pref, boxes)
        if best is None or s > best[1] + 1e-12:
            best = (order, s)
    return best


def _choose(candidates: Iterable[tuple[str, ...]], pref, boxes, current: list[str]):
    key = lambda s: (round(phi(s, pref, boxes), 9), len(moves(current, s)), s)  # noqa: E731
    return min(candidates, key=key, default=None)


def online_episode(orders: OrdersResult, pref: JointPreference, boxes: dict[str, BoxObservation],
                   reveal: list[str]) -> list[tuple[list[BoxObservation], list[str], list[str]]]:
    """The decisions of one online episode: per reveal (observations as the robot knows them,
    current stack, answer actions as text).  See the module docstring for the rule."""
    by_set: dict[frozenset, list[tuple[str, ...]]] = {}
    for s in orders.stood:
        by_set.setdefault(frozenset(s), []).append(s)
    order_names = list(boxes)
    current: list[str] = []
    revealed: set[str] = set()
    steps = []
    for j, name in enumerate(reveal):
        revealed.add(name)
        obs = [boxes[b] if b in revealed else BoxObservation(b, None, None, None, boxes[b].size_m)
               for b in order_names]
        known = known_boxes(obs, pref)
        pending = j < len(reveal) - 1
        before = list(current)
        actions = ["wait"]
        if not (pending and len(known) < 2):
            best = _choose(by_set.get(frozenset(known) | frozenset(current), []), pref, boxes, current)
            if best is not None and list(best) != current:
                actions = [str(a) for a in moves(current, list(best))]
                current = list(best)
        steps.append((obs, before, actions))
    return steps


def scene_samples(scene: Scene, orders: OrdersResult, preferences: list[str], split: str,
                  rng: np.random.Generator, episodes: int = 2, offline: bool = True,
                  prompt_format: str = "compact") -> tuple[list[Sample], Counter]:
    """Samples of one scene for every preference; also counts of skipped pairs."""
    truth = scene.observations()
    samples: list[Sample] = []
    skipped: Counter = Counter()
    for name in preferences:
        pref = parse_preference(name)
        best = best_stable(orders, pref, truth)
        if best is None:
            skipped["no stable stack"] += 1
            continue
        target, score = best
        if score < MIN_BEST_SCORE:
            skipped["best score < 0.4"] += 1
            continue
        texts = paraphrases(name, split)
        meta = {"scene": scene.key(), "seed": scene.seed, "boxes": len(scene.boxes), "preference": pref.name,
                "target": list(target), "best_score": round(score, 4), "prompt_format": prompt_format}
        if offline:
            text = texts[int(rng.integers(len(texts)))]
            answer = ", ".join(f"stack {b}" for b in target)
            samples.append(Sample(messages(list(truth.values()), [], text, online=False, example=False,
                                           fmt=prompt_format)
                                  + [{"role": "assistant", "content": answer}],
                                  {**meta, "mode": "offline", "step": 0, "preference_text": text}))
        for e in range(episodes):
            reveal = [scene.names[i] for i in rng.permutation(len(scene.names))]
            text = texts[int(rng.integers(len(texts)))]
            for j, (obs, current, actions) in enumerate(online_episode(orders, pref, truth, reveal)):
                samples.append(Sample(messages(obs, current, text, online=True, example=False, fmt=prompt_format)
                                      + [{"role": "assistant", "content": ", ".join(actions)}],
                                      {**meta, "mode": "online", "episode": e, "step": j,
                                       "revealed": reveal[:j + 1], "stack": current,
                                       "preference_text": text}))
    return samples, skipped


@dataclass
class DatasetCard:
    """What a dataset holds: counts per preference, box count, mode and answer action."""

    scenes: int = 0
    samples: int = 0
    split: str = "train"
    prompt_format: str = "compact"
    per_preference: Counter = field(default_factory=Counter)
    per_boxes: Counter = field(default_factory=Counter)
    per_mode: Counter = field(default_factory=Counter)
    actions: Counter = field(default_factory=Counter)
    answers: Counter = field(default_factory=Counter)
    skipped: Counter = field(default_factory=Counter)

    def add(self, sample: Sample) -> None:
        m = sample.meta
        self.samples += 1
        self.per_preference[m["preference"]] += 1
        self.per_boxes[str(m["boxes"])] += 1
        self.per_mode[m["mode"]] += 1
        acts = [a.strip().split(" ")[0] for a in sample.messages[-1]["content"].split(",")]
        self.actions.update(acts)
        kinds = set(acts)
        self.answers["wait" if kinds == {"wait"} else "restack" if "unstack" in kinds else "stack only"] += 1

    def to_dict(self) -> dict:
        return {"scenes": self.scenes, "samples": self.samples, "split": self.split,
                "prompt_format": self.prompt_format,
                **{k: dict(sorted(getattr(self, k).items())) for k in
                   ("per_preference", "per_boxes", "per_mode", "actions", "answers", "skipped")}}

    def markdown(self, source: str) -> str:
        def table(title, counter):
            rows = [f"| {k} | {v} |" for k, v in sorted(counter.items())]
            return [f"### {title}", "", "| | count |", "|---|---:|", *rows, ""]

        lines = [f"# Dataset card: {source}", "",
                 "Chat samples (`messages`: system, user, assistant) for fine-tuning a stacking planner, "
                 "generated by `hiddenprops dataset build` from PyBullet simulations of every stacking "
                 "order (see docs/simulation.md). One JSON object per line: `messages` and `meta` "
                 "(scene key, box count, preference, mode, step, target).", "",
                 f"- scenes: {self.scenes}", f"- samples: {self.samples}",
                 f"- preference paraphrases: {self.split} split",
                 f"- prompt format: {self.prompt_format} (`hiddenprops.prompt.messages`)", ""]
        lines += table("Samples per preference", self.per_preference)
        lines += table("Samples per box count", self.per_boxes)
        lines += table("Samples per mode", self.per_mode)
        lines += table("Answers (an answer with an unstack is a restack)", self.answers)
        lines += table("Actions in answers", self.actions)
        if self.skipped:
            lines += table("Scene-preference pairs skipped", self.skipped)
        return "\n".join(lines)


def card_path(out: Path) -> Path:
    return out.with_name(out.stem + ".card.md")


def write_dataset(samples_by_scene: Iterable[list[Sample]], out: str | Path, card: DatasetCard,
                  overwrite: bool = False) -> DatasetCard:
    """Write samples as JSONL through ``<out>.partial`` (renamed when complete) and the card next to
    it (``<stem>.card.md`` and ``<stem>.card.json``).  A failed write (full disk, unwritable folder)
    removes the partial file and raises :class:`SceneError`; nothing complete-looking is left."""
    out = check_output(out, overwrite)
    tmp = out.with_name(out.name + ".partial")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            for samples in samples_by_scene:
                for s in samples:
                    f.write(s.to_json() + "\n")
                    card.add(s)
            f.flush()
            os.fsync(f.fileno())
        atomic_write_text(out.with_name(out.stem + ".card.json"), json.dumps(card.to_dict(), indent=1) + "\n")
        atomic_write_text(card_path(out), card.markdown(out.name) + "\n")
        os.replace(tmp, out)
    except OSError as exc:
        for p in (tmp, card_path(out), out.with_name(out.stem + ".card.json")):
            try:
                p.unlink()
            except OSError:
                pass
        raise SceneError(f"{out}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    return card


def build_dataset(scenes: list[Scene], results: list[OrdersResult], preferences: list[str], out,
                  split: str = "train", seed: int = 0, episodes: int = 2, offline: bool = True,
                  overwrite: bool = False, prompt_format: str = "compact") -> DatasetCard:
    """Samples for every scene and preference (see the module docstring), written to ``out``."""
    prefs = [canonical(p) for p in preferences]
    paraphrases(prefs[0], split)  # checks the split name before any work
    card = DatasetCard(scenes=len(scenes), split=split, prompt_format=prompt_format)

    def gen():
        for i, (scene, res) in enumerate(zip(scenes, results)):
            rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, i, 104729])
            samples, skipped = scene_samples(scene, res, prefs, split, rng, episodes, offline,
                                             prompt_format)
            card.skipped.update(skipped)
            yield samples

    return write_dataset(gen(), out, card, overwrite)


def scene_seeds(n: int, seed: int) -> list[int]:
    """Seeds of the n scenes of a run: ``seed * 100_000 + i``."""
    return [int(seed) * 100_000 + i for i in range(n)]
