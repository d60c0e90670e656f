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

import functools
import hashlib
import json
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from ..preferences import JointPreference, from_canonical, known_boxes, needed_keys, phi, reading
from ..prompt import messages, whole_stack_answer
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


class Recorded:
    """``stands(stack)`` from a finished all-orders simulation (:class:`OrdersResult`): a partial
    stack stands when some simulated order reached it and it stood."""

    def __init__(self, orders: OrdersResult):
        self.stood = set(orders.stood)

    def stands(self, stack) -> bool:
        return not stack or tuple(stack) in self.stood


def _physics(orders):
    """An object with ``stands(stack)``: an :class:`~hiddenprops.sim.orders.Oracle` (simulating
    lazily) as it is, an :class:`OrdersResult` through :class:`Recorded`."""
    return Recorded(orders) if isinstance(orders, OrdersResult) else orders


def best_first(names, pref: JointPreference, boxes: dict[str, BoxObservation], physics,
               current: list[str] | None = None) -> tuple[tuple[str, ...], float] | None:
    """The best-scoring arrangement of ``names`` that stands, and its score: every order ranked by
    (phi under ``pref``, moves from ``current``, the order itself) and simulated best first until
    one stands.  Only what is needed is simulated, and an :class:`Oracle` shares every placement
    between the calls of a scene."""
    import itertools

    physics = _physics(physics)
    current = list(current or [])
    ranked = sorted(itertools.permutations(sorted(names)),
                    key=lambda o: (round(phi(o, pref, boxes), 9), len(moves(current, o)), o))
    for order in ranked:
        if physics.stands(order):
            return order, 1.0 - phi(order, pref, boxes)
    return None


def best_stable(orders, pref: JointPreference, boxes: dict[str, BoxObservation]
                ) -> tuple[tuple[str, ...], float] | None:
    """The stable complete stack with the best score under ``pref``, and that score (None when no
    order stands); ties go to the first in lexicographic order."""
    return best_first(list(boxes), pref, boxes, orders)


def online_episode(orders, pref: JointPreference, boxes: dict[str, BoxObservation],
                   reveal: list[str], text: str | None = None, reasons: list | None = None
                   ) -> list[tuple[list[BoxObservation], list[str], list[str]]]:
    """The decisions of one online episode: per reveal (observations as the robot knows them,
    current stack, answer actions as text).  See the module docstring for the rule.  "Known" is
    what a planner reading ``text`` would count (:func:`reading`; default: ``pref``'s keys)."""
    physics = _physics(orders)
    read = pref if text is None else reading(text)
    order_names = list(boxes)
    current: list[str] = []
    revealed: set[str] = set()
    steps = []
    for j, name in enumerate(reveal):
        revealed.add(name)
        obs = [boxes[b] if b in revealed else BoxObservation(b, None, None, None, boxes[b].size_m)
               for b in order_names]
        known = known_boxes(obs, read)
        pending = j < len(reveal) - 1
        before = list(current)
        actions = ["wait"]
        why = "wait: fewer than two boxes known"
        if not (pending and len(known) < 2):
            best = best_first(set(known) | set(current), pref, boxes, physics, current)
            why = "wait: no stable arrangement" if best is None else "wait: nothing to change"
            if best is not None and list(best[0]) != current:
                actions = [str(a) for a in moves(current, list(best[0]))]
                current = list(best[0])
                why = "restack" if any(a.startswith("unstack") for a in actions) else "stack"
        if reasons is not None:
            reasons.append(why)
        steps.append((obs, before, actions))
    return steps


def scene_samples(scene: Scene, orders: OrdersResult, preferences: list[str], split: str,
                  rng: np.random.Generator, episodes: int = 2, offline: bool = True,
                  prompt_format: str = "compact", text_per_step: bool = False
                  ) -> tuple[list[Sample], Counter]:
    """Samples of one scene for every preference; also counts of skipped pairs.

    ``text_per_step``: each online step's sample gets its own phrasing, drawn among those that need
    the same properties as the episode's (so which boxes count as known does not change); by
    default one phrasing serves the whole episode.  Training sees about four times as many
    phrasings for the same scenes and answers."""
    truth = scene.observations()
    redraw = np.random.default_rng(int(rng.integers(2**62))) if text_per_step else None
    physics = _physics(orders)
    samples: list[Sample] = []
    skipped: Counter = Counter()
    for name in preferences:
        pref = from_canonical(canonical(name))
        best = best_stable(physics, pref, truth)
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
            reasons: list[str] = []
            steps = online_episode(physics, pref, truth, reveal, text, reasons)
            for j, ((obs, current, actions), why) in enumerate(zip(steps, reasons)):
                if whole_stack_answer(prompt_format) and actions != ["wait"]:
                    actions = [f"stack {b}" for b in _after(current, actions)]
                said = text if redraw is None or j == 0 else _same_needs(texts, text, redraw)
                samples.append(Sample(messages(obs, current, said, online=True, example=False, fmt=prompt_format)
                                      + [{"role": "assistant", "content": ", ".join(actions)}],
                                      {**meta, "mode": "online", "episode": e, "step": j, "answer": why,
                                       "revealed": reveal[:j + 1], "stack": current,
                                       "preference_text": said}))
    return samples, skipped


@functools.lru_cache(maxsize=None)
def _needs(text: str) -> tuple[str, ...]:
    """The properties a planner given ``text`` needs (cached: the rule parser reads each once)."""
    return needed_keys(reading(text))


def _same_needs(texts, text: str, rng: np.random.Generator, tries: int = 8) -> str:
    """A phrasing drawn from ``texts`` that needs the same properties as ``text`` (``text`` itself
    when ``tries`` draws find none)."""
    want = _needs(text)
    for _ in range(tries):
        t = texts[int(rng.integers(len(texts)))]
        if _needs(t) == want:
            return t
    return text


def _after(stack: list[str], actions: list[str]) -> list[str]:
    """The stack (bottom to top) after answer ``actions`` ("stack B" / "unstack B") on ``stack``."""
    from ..records import Action
    from ..stacking import apply_all, new_state

    acts = [Action(*a.split()) for a in actions]
    return list(apply_all(new_state({*stack, *(a.box for a in acts)}, stack), acts).stack)


@dataclass
class DatasetCard:
    """What a dataset holds: counts per preference, box count, mode and answer action."""

    scenes: int = 0
    samples: int = 0
    split: str = "train"
    prompt_format: str = "compact"
    wall_s: float = 0.0
    per_reveal: Counter = field(default_factory=Counter)
    per_preference: Counter = field(default_factory=Counter)
    per_boxes: Counter = field(default_factory=Counter)
    per_mode: Counter = field(default_factory=Counter)
    actions: Counter = field(default_factory=Counter)
    answers: Counter = field(default_factory=Counter)
    skipped: Counter = field(default_factory=Counter)

    def add(self, sample: Sample) -> None:
        m = sample.meta
        self.samples += 1
        if m.get("mode") == "online" and "answer" in m:
            self.per_reveal[(int(m["step"]) + 1, m["answer"])] += 1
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
                "per_reveal": {f"{j}": {k: v for (jj, k), v in sorted(self.per_reveal.items()) if jj == j}
                               for j in sorted({j for j, _ in self.per_reveal})},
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
        if self.per_reveal:
            kinds = ["stack", "restack", "wait: fewer than two boxes known", "wait: nothing to change",
                     "wait: no stable arrangement"]
            lines += ["### Online answers per reveal", "",
                      "`wait` is the answer where fewer than two boxes are known (the paper's policy "
                      "waits there), and where the best stable stack of the known boxes is the "
                      "current one (nothing to change) or none stands.", "",
                      "| reveal | " + " | ".join(kinds) + " |", "|---" * (len(kinds) + 1) + "|"]
            for j in sorted({j for j, _ in self.per_reveal}):
                lines.append(f"| {j} | " + " | ".join(str(self.per_reveal.get((j, k), 0)) for k in kinds) + " |")
            lines.append("")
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
                  overwrite: bool = False, prompt_format: str = "compact",
                  text_per_step: bool = False) -> DatasetCard:
    """Samples for every scene and preference (see the module docstring), written to ``out``."""
    prefs = [canonical(p) for p in preferences]
    paraphrases(prefs[0], split)  # checks the split name before any work
    card = DatasetCard(scenes=len(scenes), split=split, prompt_format=prompt_format)

    def gen():
        for i, (scene, res) in enumerate(zip(scenes, results)):
            rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, i, 104729])
            samples, skipped = scene_samples(scene, res, prefs, split, rng, episodes, offline,
                                             prompt_format, text_per_step)
            card.skipped.update(skipped)
            yield samples

    return write_dataset(gen(), out, card, overwrite)


# --- best first, scene by scene, in parallel, resumable ---------------------------------------------

SAMPLES_VERSION = 1


def _format_fingerprint(prompt_format: str) -> str:
    """A hash of the prompt text ``prompt_format`` writes (offline and online, on the worked
    example), so that cached samples from before an edit of the prompt wording are not reused."""
    from ..prompt import EXAMPLE

    boxes, stack, text, _ = EXAMPLE
    rendered = [messages(boxes, stack, text, online=o, example=False, fmt=prompt_format)
                for o in (False, True)]
    return hashlib.sha256(json.dumps(rendered).encode()).hexdigest()[:12]


def _scene_job(args) -> tuple[int, list[dict], dict, int]:
    """One scene's samples with a lazy :class:`Oracle` (worker process)."""
    from .orders import Oracle

    i, scene, prefs, split, seed, episodes, offline, fmt, per_step = args
    oracle = Oracle(scene)
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, i, 104729])
    samples, skipped = scene_samples(scene, oracle, prefs, split, rng, episodes, offline, fmt, per_step)
    return i, [{"messages": x.messages, "meta": x.meta} for x in samples], dict(skipped), oracle.placements


def _sample_cache(cache_dir: Path, scene: Scene, i: int, key: str) -> Path:
    from .physics import PHYSICS_VERSION

    return cache_dir / f"samples-{i}-{scene.key()}-{key}-p{PHYSICS_VERSION}-v{SAMPLES_VERSION}.json"


def build_dataset_best_first(scenes: list[Scene], preferences: list[str], out, split: str = "train",
                             seed: int = 0, episodes: int = 2, offline: bool = True,
                             overwrite: bool = False, prompt_format: str = "compact",
                             jobs: int | None = None, cache_dir=None, progress: bool = True,
                             text_per_step: bool = False) -> DatasetCard:
    """:func:`build_dataset` without simulating all K! orders: each target is found by simulating
    orders best first until one stands (:func:`best_first`), placements shared through a
    per-scene :class:`~hiddenprops.sim.orders.Oracle`.  Scenes run in ``jobs`` worker processes;
    each finished scene's samples are kept in ``cache_dir``, so an interrupted build resumes."""
    import time
    from concurrent.futures import ProcessPoolExecutor

    from .orders import pool_context

    prefs = [canonical(p) for p in preferences]
    paraphrases(prefs[0], split)  # checks the split name before any work
    out = check_output(out, overwrite)
    settings = [prefs, split, int(seed), episodes, offline, prompt_format, _format_fingerprint(prompt_format)]
    if text_per_step:  # (absent otherwise, so earlier caches keep their keys)
        settings.append("text-per-step")
    key = hashlib.sha256(json.dumps(settings).encode()).hexdigest()[:12]
    cache = Path(cache_dir) if cache_dir is not None else None
    if cache is not None:
        try:
            cache.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SceneError(f"{cache}: cannot create the cache folder ({exc.strerror or exc})") from None
    results: dict[int, tuple[list[dict], dict]] = {}
    for i, sc in enumerate(scenes):
        path = _sample_cache(cache, sc, i, key) if cache is not None else None
        if path is not None and path.is_file():
            try:
                d = json.loads(path.read_text(encoding="utf-8"))
                results[i] = (d["samples"], d["skipped"])
            except (ValueError, KeyError, TypeError):
                pass  # a damaged entry is recomputed
    todo = [(i, sc, prefs, split, seed, episodes, offline, prompt_format, text_per_step)
            for i, sc in enumerate(scenes) if i not in results]
    card = DatasetCard(scenes=len(scenes), split=split, prompt_format=prompt_format)
    from ..progress import Progress

    bar = Progress(len(scenes), "dataset build", "scenes", initial=len(scenes) - len(todo),
                   enabled=progress)
    t0 = time.perf_counter()

    def done(i, samples, skipped, placements):
        results[i] = (samples, skipped)
        if cache is not None:
            atomic_write_text(_sample_cache(cache, scenes[i], i, key),
                              json.dumps({"samples": samples, "skipped": skipped}))
        bar.update(1)

    try:
        jobs = jobs or os.cpu_count() or 1
        if jobs <= 1 or len(todo) <= 1:
            for t in todo:
                done(*_scene_job(t))
        else:
            with ProcessPoolExecutor(jobs, mp_context=pool_context()) as pool:
                for r in pool.map(_scene_job, todo, chunksize=1):
                    done(*r)
    finally:
        bar.close()
    card.wall_s = time.perf_counter() - t0

    def gen():
        for i in range(len(scenes)):
            samples, skipped = results[i]
            card.skipped.update(skipped)
            yield [Sample(x["messages"], x["meta"]) for x in samples]

    return write_dataset(gen(), out, card, overwrite)


def scene_seeds(n: int, seed: int) -> list[int]:
    """Seeds of the n scenes of a run: ``seed * 100_000 + i``."""
    return [int(seed) * 100_000 + i for i in range(n)]
