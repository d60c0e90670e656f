"""Evaluate a planner in the simulator, as the paper's "Quantitative Simulation Evaluation".

Scenes: episode ``i`` asks for preference ``PAPER_PREFERENCES[i % 5]`` on a scene of
``boxes[(i // 5) % len(boxes)]`` boxes, so every preference gets the same number of episodes and
every (preference, box count) pair too when the count is a multiple of ``5 * len(boxes)``.  The
scene seed is ``EVAL_SEED_BASE + seed * 1_000_000 + i * 100 + attempt`` (training scenes use
``seed * 100_000 + i`` with small seeds, so the two never meet).  A scene whose best stable stack
scores below 0.4 under the preference (or where nothing stands) is resampled with the next attempt.

Best achievable score (design.md): the orders are ranked by their preference score on the true
values and simulated best first until one stands; its score is the scene's best.

Episode (online, design.md "Actions and the online loop"): sizes are visible from the start; weight
and stability are revealed one box at a time in a seeded random order; the planner is asked after
each reveal (then up to K more times while the stack is incomplete), with a held-out paraphrase of
the preference.  Its actions are validated against the state; an answer that cannot be parsed or
is illegal counts as an invalid decision and nothing moves.  ``stack`` places the box physically in
PyBullet with the same placement noise and impulse as data generation (noise per scene and partial
stack, :func:`hiddenprops.sim.orders.placement_rng`); ``unstack`` lifts the top box off and the
boxes below stay as they rested.  The episode ends when a placement makes the stack fall, when the
step bound (:func:`max_actions`, K(K + 3) actions) is exceeded, or when questions run out.

Metrics per (preference, K): success rate (a complete stack of every box stands at the end);
preference score of the final stack relative to the scene's best, over successful episodes; their
product, the success-scaled score; mean actions per episode; mean decision latency.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import HiddenPropsError, PlannerError
from ..preferences import from_canonical, preference_score, reading
from ..records import BoxObservation, PlanRequest
from ..stacking import apply, new_state
from .paraphrases import PAPER_PREFERENCES, canonical, paraphrases
from .scene import Scene, atomic_write_text, sample_scene
from .dataset import MIN_BEST_SCORE, best_first
from .orders import Oracle

EVAL_SEED_BASE = 1_000_000_000


def max_actions(k: int) -> int:
    """The step bound: ``K * (K + 3)`` actions.  Online, a planner that re-sorts after each reveal
    can need up to about K(K + 1) moves (all of them restacks), so this leaves room for that and
    stops only runaway answers."""
    return k * (k + 3)

MAX_ATTEMPTS = 50
EPISODES_FILE = "episodes.jsonl"


class EvaluationError(HiddenPropsError):
    """An evaluation folder or setting that cannot be used."""


def best_achievable(scene: Scene, pref, oracle: Oracle) -> tuple[tuple[str, ...], float] | None:
    """The best-scoring order that stands, and its score (None when no order stands)."""
    return best_first(scene.names, pref, scene.observations(), oracle)


@dataclass
class EpisodeSpec:
    index: int
    preference: str
    boxes: int
    seed: int  # run seed
    text: str | None = None  # the phrasing (None: a held-out generated one, drawn per episode)
    sensing: str = "true"  # "measured": the planner sees values measured from synthetic recordings


def episode_specs(n: int, boxes: list[int], seed: int, preferences=PAPER_PREFERENCES,
                  phrasings: list[dict] | None = None, sensing: str = "true") -> list[EpisodeSpec]:
    """Episode i: preference ``preferences[i % 5]`` and a held-out phrasing; with ``phrasings``
    (see :func:`load_phrasings`) entry ``i mod N`` gives both.  Box counts cycle every
    ``len(preferences)`` episodes either way."""
    p = len(preferences)
    if phrasings:
        return [EpisodeSpec(i, phrasings[i % len(phrasings)]["preference"], boxes[(i // p) % len(boxes)],
                            seed, phrasings[i % len(phrasings)]["text"], sensing) for i in range(n)]
    return [EpisodeSpec(i, preferences[i % p], boxes[(i // p) % len(boxes)], seed, None, sensing)
            for i in range(n)]


SENSING = ("true", "measured")


def measured_view(scene: Scene, name: str, seed: int, index: int) -> BoxObservation:
    """What the robot measures of box ``name``: its synthetic ATI lift log and tilt audio
    (:func:`hiddenprops.sim.record.write_recording`, recording seed from the episode) through
    :func:`hiddenprops.recording.measure_recording`, with the built-in calibration."""
    import tempfile

    from ..recording import load_recording, measure_recording
    from .record import write_recording

    k = scene.names.index(name)
    with tempfile.TemporaryDirectory(prefix="hiddenprops-eval-") as tmp:
        folder = write_recording(scene.box(name), Path(tmp) / "rec", seed=(seed * 1_000_003 + index * 101 + k) % 2**31)
        obs = measure_recording(load_recording(folder))
    return BoxObservation(name, obs.weight_kg, obs.weight_std_kg, obs.stability, scene.box(name).size_m)


def load_phrasings(path) -> list[dict]:
    """A ``--phrasings`` file: a JSON list of ``{"text": ..., "preference": <canonical name>}``.
    Errors name the file and the entry."""
    return check_phrasings(path, read_json_list(path))


def read_json_list(path) -> list:
    """The non-empty JSON list in the phrasings file ``path`` (errors name the file)."""
    path = Path(path)
    if not path.is_file():
        raise EvaluationError(f"{path}: phrasings file not found")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise EvaluationError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, list) or not data:
        raise EvaluationError(f"{path}: expected a non-empty JSON list of {{\"text\", \"preference\"}}")
    return data


def check_phrasings(path, data: list, skip_unread: bool = False) -> list[dict]:
    """Each entry of ``data`` (from ``path``) as ``{"text", "preference": canonical name}``;
    errors name the file and the entry.  skip_unread: leave out entries whose preference is
    null (a text with no single reading) instead of refusing them."""
    out = []
    for i, e in enumerate(data):
        if not isinstance(e, dict):
            raise EvaluationError(f"{path}: entry {i} is not an object")
        text, name = e.get("text"), e.get("preference")
        if skip_unread and name is None:
            continue
        if not isinstance(text, str) or not text.strip():
            raise EvaluationError(f"{path}: entry {i} has an empty or missing 'text'")
        if len(text) > 500:
            raise EvaluationError(f"{path}: entry {i}: 'text' is over 500 characters")
        try:
            name = from_canonical(name if isinstance(name, str) else "").name
        except HiddenPropsError:
            raise EvaluationError(f"{path}: entry {i}: unknown preference {e.get('preference')!r} (a "
                                  "canonical name such as 'weight & stability' or 'weight ascending')") from None
        out.append({"text": " ".join(text.split()), "preference": name})
    return out


def pick_scene(spec: EpisodeSpec) -> tuple[Scene, Oracle, tuple[str, ...], float, int]:
    """The episode's scene (resampled while its best score is < 0.4), its oracle, best order and
    score, and the attempt number."""
    pref = from_canonical(canonical(spec.preference))
    for attempt in range(MAX_ATTEMPTS):
        scene = sample_scene(spec.boxes, EVAL_SEED_BASE + spec.seed * 1_000_000 + spec.index * 100 + attempt)
        oracle = Oracle(scene)
        best = best_achievable(scene, pref, oracle)
        if best is not None and best[1] >= MIN_BEST_SCORE:
            return scene, oracle, best[0], best[1], attempt
    raise EvaluationError(f"episode {spec.index}: no scene with a stable stack scoring >= "
                          f"{MIN_BEST_SCORE} in {MAX_ATTEMPTS} attempts")


def run_episode(planner, spec: EpisodeSpec) -> dict:
    """One online episode (see the module docstring); a JSON-ready record."""
    scene, oracle, best_order, best, attempt = pick_scene(spec)
    rng = np.random.default_rng([spec.seed & 0xFFFFFFFF, spec.index, 15485863])
    texts = paraphrases(spec.preference, "heldout")
    text = texts[int(rng.integers(len(texts)))]
    if spec.text is not None:
        text = spec.text
    pref = from_canonical(canonical(spec.preference))  # what the episode is scored on
    read = reading(text)  # what a planner is given: the rule parser's reading, or None
    truth = scene.observations()
    reveal = [scene.names[i] for i in rng.permutation(len(scene.names))]
    k = len(scene.names)
    view = {n: BoxObservation(n, None, None, None, truth[n].size_m) for n in scene.names}
    state = new_state(scene.names)
    bound = max_actions(k)
    actions = invalid = 0
    latencies: list[float] = []
    log = []
    end = "questions ran out"
    questions = reveal + [None] * k  # after each reveal, then up to K more while incomplete
    for q in questions:
        if q is not None:
            view[q] = truth[q] if spec.sensing == "true" else measured_view(scene, q, spec.seed, spec.index)
        elif len(state.stack) == k:
            end = "complete"
            break
        request = PlanRequest([view[n] for n in scene.names], list(state.stack), read, online=True,
                              preference_text=text)
        t0 = time.perf_counter()
        try:
            plan = planner.plan(request)
            moves_ = [a for a in plan.actions if a.kind != "wait"]
            s = state
            for a in moves_:
                s = apply(s, a)  # validate the whole answer before anything moves
        except PlannerError as exc:  # an illegal answer, or a refusal to read the text
            latencies.append(time.perf_counter() - t0)
            invalid += 1
            log.append({"revealed": q, "invalid": str(exc)[:200]})
            continue
        latencies.append(time.perf_counter() - t0)
        log.append({"revealed": q, "actions": [str(a) for a in plan.actions]})
        for a in moves_:
            actions += 1
            if actions > bound:
                end = "step bound"
                break
            if a.kind == "stack" and not oracle.stands(state.stack + (a.box,)):
                state = apply(state, a)
                end = "fell"
                break
            state = apply(state, a)
        if end in ("fell", "step bound"):
            break
    if end not in ("fell", "step bound") and len(state.stack) == k:
        end = "complete"
    success = end == "complete"
    score = preference_score(state.stack, pref, truth) if success else None
    return {"episode": spec.index, "preference": spec.preference, "boxes": k, "scene": scene.key(),
            "scene_seed": scene.seed, "attempt": attempt, "preference_text": text, "reveal": reveal,
            "best_order": list(best_order), "best_score": round(best, 6), "final_stack": list(state.stack),
            "end": end, "success": success,
            "preference_score": None if score is None else round(score, 6),
            "relative_score": None if score is None else round(min(score / best, 1.0), 6),
            "sensing": spec.sensing,
            "measured": ({n: [v.weight_kg, v.stability] for n, v in view.items() if v.weight_kg is not None}
                         if spec.sensing == "measured" else None),
            "actions": actions, "decisions": len(latencies), "invalid_answers": invalid,
            "latency_s": round(float(np.mean(latencies)), 6) if latencies else None,
            "placements": oracle.placements, "log": log}


# --- metrics -------------------------------------------------------------------------------------

def summarize(episodes: list[dict]) -> dict:
    """``{preference: {K: {success_rate, preference_score, success_scaled, episodes, mean_actions,
    latency_s, invalid_answers}}}``, plus ``"all"`` per preference over every K."""
    out: dict[str, dict] = {}
    groups: dict[tuple[str, str], list[dict]] = {}
    for e in episodes:
        groups.setdefault((e["preference"], str(e["boxes"])), []).append(e)
        groups.setdefault((e["preference"], "all"), []).append(e)
    for (pref, k), eps in sorted(groups.items()):
        ok = [e for e in eps if e["success"]]
        sr = len(ok) / len(eps)
        ps = float(np.mean([e["relative_score"] for e in ok])) if ok else None
        lat = [e["latency_s"] for e in eps if e["latency_s"] is not None]
        out.setdefault(pref, {})[k] = {
            "success_rate": round(sr, 4), "preference_score": None if ps is None else round(ps, 4),
            "success_scaled": round(sr * (ps or 0.0), 4), "episodes": len(eps),
            "mean_actions": round(float(np.mean([e["actions"] for e in eps])), 3),
            "latency_s": round(float(np.mean(lat)), 4) if lat else None,
            "invalid_answers": int(sum(e["invalid_answers"] for e in eps))}
    return out


def _cell(m: dict | None) -> str:
    if not m:
        return "-"
    ps = "-" if m["preference_score"] is None else f"{m['preference_score']:.2f}"
    ss = "-" if m["preference_score"] is None else f"{m['success_scaled']:.2f}"
    return f"{m['success_rate']:.2f} / {ps} / {ss}"


def markdown_table(summaries: dict[str, dict], boxes: list[int]) -> str:
    """A table laid out like the paper's: rows preference x planner, columns box counts, cells
    ``success rate / preference score / success-scaled score``."""
    cols = [str(k) for k in boxes]
    lines = ["Each cell: success rate / preference score (relative to the scene's best stable stack, "
             "over successful episodes) / success-scaled score (their product); \"-\": no episode "
             "succeeded. Columns: boxes per scene.", "",
             "| Preference | Planner | " + " | ".join(cols) + " | all |",
             "|---|---|" + "---|" * (len(cols) + 1)]
    prefs = [p for p in PAPER_PREFERENCES if any(p in s for s in summaries.values())]
    prefs += sorted({p for s in summaries.values() for p in s} - set(prefs))
    for p in prefs:
        for name, s in summaries.items():
            if p in s:
                lines.append(f"| {p} | {name} | " + " | ".join(_cell(s[p].get(k)) for k in cols)
                             + f" | {_cell(s[p].get('all'))} |")
    return "\n".join(lines)


def csv_table(summary: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["preference", "boxes", "success_rate", "preference_score", "success_scaled", "episodes",
                "mean_actions", "latency_s", "invalid_answers"])
    for p, per in summary.items():
        for k, m in per.items():
            w.writerow([p, k, m["success_rate"], m["preference_score"], m["success_scaled"], m["episodes"],
                        m["mean_actions"], m["latency_s"], m["invalid_answers"]])
    return buf.getvalue()


def plot(summaries: dict[str, dict], path: Path) -> Path:
    """Per-preference bars of success rate, preference score and success-scaled score, one group
    per planner (like the paper's per-preference figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = [("success_rate", "success rate"), ("preference_score", "preference score"),
               ("success_scaled", "success-scaled score")]
    prefs = [p for p in PAPER_PREFERENCES if any(p in s for s in summaries.values())]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), sharey=True)
    width = 0.8 / max(1, len(summaries))
    for ax, (key, title) in zip(axes, metrics):
        for j, (name, s) in enumerate(summaries.items()):
            vals = [(s.get(p, {}).get("all") or {}).get(key) or 0.0 for p in prefs]
            ax.bar(np.arange(len(prefs)) + j * width, vals, width, label=name)
        ax.set_xticks(np.arange(len(prefs)) + width * (len(summaries) - 1) / 2)
        ax.set_xticklabels([p.replace(" & ", "\n& ") for p in prefs], fontsize=8)
        ax.set_title(title)
        ax.set_ylim(0, 1.05)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".partial" + path.suffix)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return path


# --- a run: resumable, parallel ------------------------------------------------------------------

def read_episodes(path: Path) -> list[dict]:
    """Finished episodes of an earlier run.  A last line cut short by an interruption is dropped
    (and rewritten away), any other damaged line is an error naming the file and line."""
    if not path.is_file():
        return []
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    out = []
    for i, line in enumerate(lines):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                atomic_write_text(path, "".join(lines[:-1]))
                break
            raise EvaluationError(f"{path} line {i + 1}: not a JSON episode record") from None
    return out


_PLANNER = None


def _init_worker(name: str, options: dict) -> None:
    global _PLANNER
    from ..planning import get_planner

    _PLANNER = get_planner(name, **options)


def _worker_episode(spec: EpisodeSpec) -> dict:
    return run_episode(_PLANNER, spec)


def evaluate(planner_name: str, out: str | Path, scenes: int, boxes: list[int], seed: int = 0,
             options: dict | None = None, jobs: int = 1, progress: bool = True,
             phrasings: list[dict] | None = None, force: bool = False, sensing: str = "true") -> dict:
    """Run (or resume) an evaluation into ``out``; returns the summary.  Writes
    ``episodes.jsonl``, ``summary.json``, ``table.md``, ``table.csv`` and ``preferences.png``."""
    from ..planning import get_planner

    out = Path(out)
    options = options or {}
    if sensing not in SENSING:
        raise EvaluationError(f"unknown sensing {sensing!r} (use {', '.join(SENSING)})")
    config = {"planner": planner_name, "options": {k: str(v) for k, v in options.items()},
              "scenes": scenes, "boxes": boxes, "seed": seed}
    if sensing != "true":
        config["sensing"] = sensing
    if phrasings:
        import hashlib

        config["phrasings_sha256"] = hashlib.sha256(json.dumps(phrasings).encode()).hexdigest()
    cfg_path = out / "config.json"
    if out.exists() and not out.is_dir():
        raise EvaluationError(f"{out}: is a file, not a folder")
    if cfg_path.is_file() and not force:
        try:
            old = json.loads(cfg_path.read_text())
        except json.JSONDecodeError:
            raise EvaluationError(f"{cfg_path}: not valid JSON") from None
        same = ("planner", "options", "boxes", "seed", "phrasings_sha256", "sensing")
        if {k: old.get(k) for k in same} != {k: config.get(k) for k in same}:
            raise EvaluationError(f"{out}: holds an evaluation with other settings ({cfg_path}); "
                                  "use another --out, or --force to start over")
    ep_path = out / EPISODES_FILE
    done = {e["episode"]: e for e in read_episodes(ep_path)}
    specs = [s for s in episode_specs(scenes, boxes, seed, phrasings=phrasings, sensing=sensing)
             if s.index not in done]
    # the planner is made (and its options, model and device checked) before anything is written,
    # so a failed start leaves no folder that a corrected rerun would refuse
    if force:  # start over: only the files an evaluation writes are removed
        done, specs = {}, episode_specs(scenes, boxes, seed, phrasings=phrasings, sensing=sensing)
    planner = get_planner(planner_name, **options) if specs else None
    if force:
        for name in (EPISODES_FILE, "config.json", "summary.json", "table.md", "table.csv", "preferences.png"):
            (out / name).unlink(missing_ok=True)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise EvaluationError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    atomic_write_text(cfg_path, json.dumps(config, indent=1) + "\n")
    from ..progress import Progress

    bar = Progress(scenes, "evaluate", "episodes", initial=scenes - len(specs), enabled=progress)
    try:
        with open(ep_path, "a", encoding="utf-8") as f:
            def record(ep):
                done[ep["episode"]] = ep
                f.write(json.dumps(ep) + "\n")
                f.flush()
                os.fsync(f.fileno())
                bar.set_postfix(f"success {np.mean([e['success'] for e in done.values()]):.2f}")
                bar.update(1)

            if jobs <= 1 or len(specs) <= 1:
                for s in specs:
                    record(run_episode(planner, s))
            else:
                from concurrent.futures import ProcessPoolExecutor, as_completed

                from .orders import pool_context

                del planner  # each worker makes its own
                with ProcessPoolExecutor(jobs, mp_context=pool_context(), initializer=_init_worker,
                                         initargs=(planner_name, options)) as pool:
                    for fut in as_completed([pool.submit(_worker_episode, s) for s in specs]):
                        record(fut.result())
    except OSError as exc:
        raise EvaluationError(f"{ep_path}: cannot write ({exc.strerror or exc})") from None
    finally:
        bar.close()
    episodes = [done[i] for i in sorted(done) if i < scenes]
    summary = summarize(episodes)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    atomic_write_text(out / "table.md", markdown_table({planner_name: summary}, boxes) + "\n")
    atomic_write_text(out / "table.csv", csv_table(summary))
    try:
        plot({planner_name: summary}, out / "preferences.png")
    except ImportError:
        pass  # matplotlib missing: the table and JSON are still there
    return summary


def load_summary(folder: str | Path) -> dict:
    path = Path(folder) / "summary.json"
    if not path.is_file():
        raise EvaluationError(f"{path}: not found (run `hiddenprops evaluate` into {folder} first)")
    return json.loads(path.read_text())

