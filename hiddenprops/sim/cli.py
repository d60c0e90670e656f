"""``hiddenprops sim scenes|orders|record`` and ``hiddenprops dataset build``.

Only click is imported here; numpy, pybullet and ray load when a command runs.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..cli_options import llm_option_values, llm_options
from ..prompt import PROMPT_FORMATS

EXECUTORS = click.Choice(["process", "ray"])


def parse_box_counts(text: str) -> list[int]:
    """``"3-6"`` -> [3, 4, 5, 6]; ``"4"`` -> [4]; ``"3,5"`` -> [3, 5]."""
    out: list[int] = []
    try:
        for part in text.split(","):
            a, _, b = part.strip().partition("-")
            lo, hi = int(a), int(b or a)
            if lo > hi:
                raise ValueError
            out.extend(range(lo, hi + 1))
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a box count or range (e.g. 4 or 3-6)") from None
    if not out or min(out) < 1 or max(out) > 8:
        raise click.BadParameter(f"{text!r}: box counts must be between 1 and 8 (8! orders is the most "
                                 f"this simulates)")
    return out


def _boxes(ctx, param, value):
    return parse_box_counts(value) if value is not None else None


@click.group("sim")
def sim() -> None:
    """PyBullet simulation: sample scenes, simulate every stacking order, write sensor recordings.

    Needs the [sim] extra (pybullet); --executor ray needs the [ray] extra.
    """


@sim.command("scenes")
@click.option("--boxes", "-k", type=click.IntRange(1, 8), required=True, help="Boxes in the scene.")
@click.option("--seed", "-s", type=int, default=0, show_default=True, help="Scene seed.")
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True, help="Scene JSON to write.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def scenes_cmd(boxes, seed, out, force):
    """Sample one scene of BOXES closed boxes with contents and write it as JSON."""
    from .scene import sample_scene, save_scene

    scene = sample_scene(boxes, seed)
    save_scene(scene, out, overwrite=force)
    for b in scene.boxes:
        w, d, h = b.size_m
        n = len(b.objects)
        click.echo(f"{b.name}: {w:.2f} x {d:.2f} x {h:.2f} m {b.material}, {n} object{'s' if n != 1 else ''}, "
                   f"{b.weight_kg:.2f} kg, geometric stability score {b.stability_score:.2f} (the "
                   f"paper's min(w,d)/h, unbounded), prompt stability {b.stability:.2f} (0-1)")
    click.echo(f"wrote {out}")


@sim.command("orders")
@click.argument("scene_file", type=click.Path(path_type=Path))
@click.option("--naive", is_flag=True, help="Replay every order from scratch (reference mode).")
@click.option("--json", "as_json", is_flag=True, help="Print every order as JSON.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: one per CPU core).")
@click.option("--executor", type=EXECUTORS, default="process", show_default=True,
              help="Run the work in local processes or on a Ray cluster ($RAY_ADDRESS, else local).")
@click.option("--cache", type=click.Path(path_type=Path), default=None,
              help="Folder for finished results (reused on the next run).")
def orders_cmd(scene_file, naive, as_json, jobs, executor, cache):
    """Simulate all K! stacking orders of SCENE_FILE (prefix sharing unless --naive)."""
    from .orders import simulate_scenes
    from .scene import load_scene

    scene = load_scene(scene_file)
    res = simulate_scenes([scene], naive=naive, jobs=jobs, executor=executor, cache_dir=cache,
                          progress=not as_json)[0]
    if as_json:
        click.echo(json.dumps({"placements": res.placements, "naive": res.naive,
                               "orders": [o.to_dict() for o in res.orders]}))
        return
    stood = len(res.stable_orders)
    click.echo(f"{scene_file}: {stood} of {len(res.orders)} orders stood; {res.placements} placements "
               f"({'naive' if naive else 'prefix-shared'}), {res.wall_s:.1f} s")
    for o in res.orders:
        if o.stood:
            click.echo("  stood: " + " ".join(o.order))
        else:
            at = o.fell_at
            click.echo(f"  fell:  {' '.join(o.order)}  (at placement {at + 1}: "
                       f"{o.order[at]} on {' '.join(o.order[:at]) or 'the table'})")


@sim.command("record")
@click.argument("scene_file", type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True,
              help="Folder for one recording folder per box.")
@click.option("--seed", "-s", type=int, default=0, show_default=True, help="Sensor noise seed.")
@click.option("--force", is_flag=True, help="Replace existing recording folders.")
@click.option("--measure/--no-measure", default=True, show_default=True,
              help="Measure the recordings and compare with the simulated truth.")
def record_cmd(scene_file, out, seed, force, measure):
    """Write sensor recordings (ATI CAN lift log, tilt audio) for every box of SCENE_FILE."""
    from .record import compare, record_scene
    from .scene import load_scene

    scene = load_scene(scene_file)
    paths = record_scene(scene, out, seed=seed, overwrite=force)
    click.echo(f"wrote {len(paths)} recordings under {out}")
    if measure:
        rows, rho = compare(scene, paths)
        for r in rows:
            click.echo(f"{r['box']}: weight {r['weight_kg']:.3f} kg (true {r['true_weight_kg']:.3f}), "
                       f"stability {r['stability']:.2f} (geometric score {r['stability_score']:.2f})")
        click.echo(f"Spearman rank correlation, measured stability vs geometric score: {rho:.2f}")


@click.group("dataset")
def dataset() -> None:
    """The fine-tuning dataset built from simulated stacking orders."""


@dataset.command("build")
@click.option("--scenes", "-n", "n_scenes", type=click.IntRange(min=1), required=True,
              help="Number of scenes.")
@click.option("--boxes", "-k", default="3-6", show_default=True, callback=_boxes,
              help="Boxes per scene: a count or a range; scenes cycle through it.")
@click.option("--seed", "-s", type=int, default=0, show_default=True,
              help="Run seed (scene i has seed SEED*100000+i).")
@click.option("--preference", "-p", "preferences", multiple=True,
              help="A preference to include (repeatable; default: every one with paraphrases).")
@click.option("--split", type=click.Choice(["train", "heldout", "all", "plain"]), default="train",
              show_default=True, help="Paraphrase set for the preference texts (plain: the one fixed "
                                      "sentence the fine-tuned planner is shown for a read preference).")
@click.option("--episodes", type=click.IntRange(min=0), default=2, show_default=True,
              help="Online episodes (random reveal orders) per scene and preference.")
@click.option("--offline/--no-offline", default=True, show_default=True,
              help="Also one offline sample per scene and preference.")
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True, help="JSONL file to write.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: one per CPU core).")
@click.option("--executor", type=EXECUTORS, default="process", show_default=True)
@click.option("--cache", type=click.Path(path_type=Path), default=None,
              help="Simulation results folder (default: OUT's name + .cache); a rerun resumes from it.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--prompt-format", type=click.Choice(list(PROMPT_FORMATS)), default="compact",
              show_default=True, help="Prompt format of the samples (the fine-tuned planner uses the "
                                      "one its adapter was trained on).")
@click.option("--exhaustive", is_flag=True,
              help="Simulate all K! orders of every scene first (the old way; slow at 6 boxes) "
                   "instead of simulating best first until a stack stands.")
@click.option("--text-per-step", is_flag=True,
              help="Give each online step's sample its own phrasing of the preference (default: one "
                   "phrasing per episode); same scenes and answers, more varied language.")
def build_cmd(n_scenes, boxes, seed, preferences, split, episodes, offline, out, jobs, executor,
              cache, force, prompt_format, exhaustive, text_per_step):
    """Simulate scenes and write chat samples (JSONL) plus a dataset card."""
    from .dataset import build_dataset, build_dataset_best_first, card_path, scene_seeds
    from .orders import simulate_scenes
    from .paraphrases import canonical, known_preferences
    from .scene import SceneError, check_output, sample_scene

    prefs = [canonical(p) for p in preferences] if preferences else known_preferences()
    check_output(out, force)  # before minutes of simulation, not after
    if episodes == 0 and not offline:
        raise click.BadParameter("nothing to write: --episodes 0 with --no-offline")
    cache = cache or out.with_name(out.name + ".cache")
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError(f"{cache}: cannot create the cache folder ({exc.strerror or exc})") from None
    boxes = boxes or [3, 4, 5, 6]
    scenes = [sample_scene(boxes[i % len(boxes)], s) for i, s in enumerate(scene_seeds(n_scenes, seed))]
    if exhaustive:
        results = simulate_scenes(scenes, jobs=jobs, executor=executor, cache_dir=cache)
        card = build_dataset(scenes, results, prefs, out, split=split, seed=seed, episodes=episodes,
                             offline=offline, overwrite=force, prompt_format=prompt_format,
                             text_per_step=text_per_step)
    else:
        if executor != "process":
            raise click.BadParameter("best-first builds run in local processes; use --exhaustive "
                                     "for --executor ray", param_hint="--executor")
        card = build_dataset_best_first(scenes, prefs, out, split=split, seed=seed, episodes=episodes,
                                        offline=offline, overwrite=force, prompt_format=prompt_format,
                                        jobs=jobs, cache_dir=cache, text_per_step=text_per_step)
    took = f" in {card.wall_s:.0f} s" if card.wall_s else ""
    click.echo(f"wrote {card.samples} samples from {card.scenes} scenes to {out}{took} "
               f"(card: {card_path(out)})")


@dataset.command("readings")
@click.option("--samples", "-n", type=click.IntRange(min=1), default=8000, show_default=True,
              help="Number of (text, reading) samples.")
@click.option("--seed", "-s", type=int, default=0, show_default=True)
@click.option("--split", type=click.Choice(["train", "heldout", "all"]), default="train",
              show_default=True, help="Phrasing set (train: no held-out template or word).")
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True, help="JSONL file to write.")
@click.option("--texts", multiple=True, type=click.Path(path_type=Path),
              help="Labelled phrasings (a JSON list of {\"text\", \"preference\"}, as evaluate "
                   "--phrasings takes; null preferences are left out) to add; repeatable.")
@click.option("--exclude", multiple=True, type=click.Path(path_type=Path),
              help="Phrasing files whose texts must not be trained on (the sets the reader is "
                   "measured on); repeatable.")
@click.option("--repeat", type=click.IntRange(min=1), default=1, show_default=True,
              help="Copies of each --texts phrasing.")
@click.option("--surface", "surface_share", type=click.FloatRange(0, 1), default=0.0, show_default=True,
              help="Share of texts given sentence case and punctuation, as people type them.")
@click.option("--composed", type=click.IntRange(min=0), default=0, show_default=True,
              help="More samples from the clause-by-clause generator (orientations, relations, "
                   "negated relations, placing order, trends, rules on the box below, lists of "
                   "places, specifications, tie-break clauses, typos).")
@click.option("--unclear", is_flag=True,
              help="Keep the --texts entries with no single reading, with the answer 'unclear' (the "
                   "reader learns to refuse them).")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def readings_cmd(samples, seed, split, out, texts, exclude, repeat, surface_share, composed, unclear, force):
    """Write reading samples (a preference text in, its canonical name out) for training the
    llm-sort planner's reader: `hiddenprops finetune OUT -o ADAPTER`."""
    from .readings import write_readings

    card = write_readings(out, samples, seed, split, overwrite=force, texts=texts, exclude=exclude,
                          repeat=repeat, surface_share=surface_share, composed=composed, unclear=unclear)
    click.echo(f"wrote {card['samples']} reading samples ({card['distinct_texts']} distinct texts, "
               f"{card['distinct_readings']} readings) to {out}")


@click.command("evaluate")
@click.option("--planner", "planner_name", default="rule-based", show_default=True,
              help="Registered planner (see `hiddenprops planners`).")
@click.option("--scenes", "-n", type=click.IntRange(min=1), default=200, show_default=True,
              help="Episodes (one scene each), spread equally over the paper's five preferences.")
@click.option("--boxes", "-k", default="3-6", show_default=True, callback=_boxes,
              help="Boxes per scene: a count or a range.")
@click.option("--seed", "-s", type=int, default=0, show_default=True, help="Run seed.")
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True,
              help="Folder for episodes.jsonl, summary.json, table.md/csv and the plot; reruns resume.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: one per CPU core for rule-based, 1 for LLMs).")
@click.option("--phrasings", type=click.Path(path_type=Path), default=None,
              help='JSON list of {"text": ..., "preference": "<canonical name>"}: episode i uses '
                   "entry i mod N (default: the generator's held-out phrasings of the paper's five).")
@click.option("--force", is_flag=True,
              help="Start over in --out (removes the earlier run's episodes, summary and tables).")
@click.option("--sensing", type=click.Choice(["true", "measured"]), default="true", show_default=True,
              help="measured: the planner sees weight and stability measured from each box's "
                   "synthetic lift log and tilt audio (the closed loop), not the simulator's truth.")
@llm_options
def evaluate_cmd(planner_name, scenes, boxes, seed, out, jobs, phrasings, force, sensing, model, adapter,
                 device, dtype, prompt_format, min_p, endpoint, api_key_env, server, wording, unconstrained):
    """Run online stacking episodes in PyBullet and report the paper's metrics per preference and
    box count."""
    import os

    from .evaluate import evaluate, load_phrasings, markdown_table

    options = llm_option_values(model, adapter, device, dtype, prompt_format, unconstrained, min_p,
                                endpoint, api_key_env, server, wording)
    if jobs is None:
        jobs = (os.cpu_count() or 1) if planner_name == "rule-based" else 1
    boxes = boxes or [3, 4, 5, 6]
    entries = load_phrasings(phrasings) if phrasings is not None else None
    summary = evaluate(planner_name, out, scenes, boxes, seed=seed, options=options, jobs=jobs,
                       phrasings=entries, force=force, sensing=sensing)
    click.echo(markdown_table({planner_name: summary}, boxes))
    from .paraphrases import PAPER_PREFERENCES

    if entries is None and scenes < len(PAPER_PREFERENCES) * len(boxes):
        covered = sorted({PAPER_PREFERENCES[i % 5] for i in range(scenes)})
        click.echo(f"note: {scenes} episodes cover {len(covered)} of the {len(PAPER_PREFERENCES)} preferences "
                   f"({', '.join(covered)}) and not every box count; use --scenes "
                   f"{len(PAPER_PREFERENCES) * len(boxes)} or more for every cell", err=True)
    click.echo(f"wrote {out}/episodes.jsonl, summary.json, table.md, table.csv, preferences.png", err=True)
