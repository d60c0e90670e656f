"""The ``hiddenprops`` command line.  Logic lives in the library; this only parses and prints.

Expected failures (a :class:`~hiddenprops.errors.HiddenPropsError`) print one line on stderr and
exit with status 1; usage errors exit with click's status 2.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click

from .cli_options import llm_option_values, llm_options, read_preference
from .errors import HiddenPropsError


class _Group(click.Group):
    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except HiddenPropsError as exc:
            click.echo(f"hiddenprops: error: {exc}", err=True)
            ctx.exit(1)
        except KeyboardInterrupt:
            click.echo("hiddenprops: interrupted", err=True)
            ctx.exit(130)


@click.group(cls=_Group)
@click.version_option(package_name="hiddenprops")
def main() -> None:
    """Measure hidden properties of boxes (weight, stability) and plan how to stack them."""


def _parse_int(value: str) -> int:
    try:
        return int(value, 0)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not an integer (e.g. 32 or 0x20)") from None


# --- measure -------------------------------------------------------------------------------------

@main.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--calibration", "-c", type=click.Path(path_type=Path),
              help="Calibration TOML (from `hiddenprops calibrate`).")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list, one object per box.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: one per CPU core from 8 recordings on).")
@click.option("--allow-short", is_flag=True,
              help="Measure a tilt window that is too short (truncated audio) instead of refusing it.")
def measure(paths, calibration, as_json, jobs, allow_short):
    """Weight and stability of each recording folder in PATHS.

    A PATH is a folder with recording.toml, or a folder of such folders.
    """
    from .calibration import load_calibration
    from .recording import measure as measure_all

    cal = load_calibration(calibration)
    obs = measure_all(list(paths), cal, jobs, allow_short)
    for o in obs:
        for w in o.warnings:
            click.echo(f"hiddenprops: warning: {w}", err=True)
    if as_json:
        click.echo(json.dumps([o.to_dict() for o in obs], indent=2))
        return
    rows = [("box", "weight [kg]", "stability", "prompt fragment")]
    for o in obs:
        w = "-" if o.weight_kg is None else f"{o.weight_kg:.3f} ± {o.weight_std_kg:.3f}"
        s = "-" if o.stability is None else f"{o.stability:.2f}"
        rows.append((o.box, w, s, o.prompt))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    for k, r in enumerate(rows):
        click.echo("  ".join(v.ljust(widths[i]) for i, v in enumerate(r[:3])) + "  " + r[3])
        if k == 0:
            click.echo("  ".join("-" * w for w in widths) + "  " + "-" * len(r[3]))
    click.echo(f"calibration: {cal.source}", err=True)


# --- calibrate -----------------------------------------------------------------------------------

@main.group()
def calibrate():
    """Fit calibration from reference recordings into a TOML file."""


def _base_calibration(out: Path):
    """The calibration already in ``out`` (its other sections are kept), or the defaults when
    there is none or it is an empty file."""
    from .calibration import _load, load_calibration

    if out.exists() and out.stat().st_size > 0:
        return _load(out)
    return load_calibration(None)


@calibrate.command("ft")
@click.option("--ref", "refs", nargs=2, multiple=True, required=True,
              type=(click.Path(path_type=Path), float), metavar="RECORDING MASS_KG",
              help="A reference lift and its true mass in kg (repeat, two or more for scale and bias).")
@click.option("--out", "-o", required=True, type=click.Path(path_type=Path),
              help="Calibration TOML to write; other sections in it are kept.")
@click.option("--force", is_flag=True, help="Replace an existing [ft] section.")
def calibrate_ft(refs, out, force):
    """Fit weight = scale * |dF|/g + offset from lifts of known masses (least squares)."""
    from .calibration import check_section_free, check_writable, fit_ft, save_section
    from .io import read_wrench
    from .recording import load_recording
    from .weight import estimate_weight

    check_writable(out)  # before any recording is read
    check_section_free(out, "ft", force)
    seen = {}
    for path, _ in refs:
        key = os.path.realpath(path)
        if key in seen:
            raise HiddenPropsError(f"{path}: given twice as a reference (also as {seen[key]}); "
                                   "each reference needs its own recording")
        seen[key] = path
    base = _base_calibration(out)
    raw, known = [], []
    for path, mass in refs:
        rec = load_recording(path)
        if rec.ft_file is None:
            raise HiddenPropsError(f"{path}: reference recording has no [ft] section")
        series = read_wrench(rec.ft_file, rec.decoder, rec.base_id, base.ati, root=rec.folder)
        raw.append(estimate_weight(series).weight_kg)
        known.append(mass)
    base.ft = fit_ft(raw, known, [str(p) for p, _ in refs])
    save_section(out, base, "ft", force)
    click.echo(f"scale {base.ft.scale:.5f}, offset {base.ft.offset_kg * 1000:+.1f} g")
    for (path, mass), r in zip(refs, base.ft.residuals_kg):
        click.echo(f"  {path}: {mass:.3f} kg, residual {r * 1000:+.1f} g")
    click.echo(f"wrote [ft] to {out}")


@calibrate.command("audio")
@click.option("--rigid", multiple=True, required=True, type=click.Path(path_type=Path),
              help="Tilt of an empty or rigidly packed box (repeatable): the noise floor.")
@click.option("--loose", multiple=True, required=True, type=click.Path(path_type=Path),
              help="Tilt of a box of loose spheres (repeatable): the loud end.")
@click.option("--band", nargs=2, type=float, default=(300.0, 6000.0), show_default=True,
              help="Band-pass edges in Hz.")
@click.option("--out", "-o", required=True, type=click.Path(path_type=Path),
              help="Calibration TOML to write; other sections in it are kept.")
@click.option("--force", is_flag=True, help="Replace an existing [audio] section.")
def calibrate_audio(rigid, loose, band, out, force):
    """Fit the stability normalisation and the motor-noise spectrum from reference tilts."""
    from .calibration import check_section_free, check_writable, fit_audio, save_section
    from .io import read_audio
    from .recording import load_recording
    from .stability import AudioCalibration, excess_energy

    check_writable(out)  # before any recording is read
    check_section_free(out, "audio", force)
    base = _base_calibration(out)
    try:
        probe = AudioCalibration(band_hz=(band[0], band[1]))
    except ValueError as exc:
        raise HiddenPropsError(f"--band: {exc}") from None

    def energies(paths):
        out_ = []
        for p in paths:
            rec = load_recording(p)
            if rec.audio_file is None:
                raise HiddenPropsError(f"{p}: reference recording has no [audio] section")
            x, fs = read_audio(rec.audio_file)
            out_.append(excess_energy(x, fs, rec.tilt_s, probe, str(rec.audio_file)))
        return out_

    er, el = energies(rigid), energies(loose)
    base.audio = fit_audio(er, el, probe.band_hz)
    save_section(out, base, "audio", force)
    click.echo(f"excess energy: rigid {', '.join(f'{e.energy:.3g}' for e in er)}; "
               f"loose {', '.join(f'{e.energy:.3g}' for e in el)}")
    click.echo(f"E0 = {base.audio.excess_floor:.3g}, E1 = {base.audio.excess_loud:.3g}; wrote [audio] to {out}")


# --- planners and plan ---------------------------------------------------------------------------

@main.command("planners")
def planners_cmd():
    """List the registered planners and whether each can run here."""
    from .planning import list_planners

    for info in list_planners():
        if info.available:
            state = "ready"
        elif info.missing:
            state = f"needs {', '.join(info.missing)}" + (f" (pip install 'hiddenprops[{info.extra}]')"
                                                          if info.extra else "")
        else:
            state = f"broken: {info.error}"
        click.echo(f"{info.name:14} {state:12}  {info.description}" if info.available else
                   f"{info.name:14} {state}  {info.description}")


@main.command()
@click.argument("inputs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--preference", "-p", required=True, help='e.g. "heaviest at the bottom".')
@click.option("--planner", "planner_name", default="rule-based", show_default=True)
@click.option("--stack", default="", help="Current stack, bottom to top: box1,box2.")
@click.option("--online/--offline", default=False, show_default=True,
              help="Reveal weight and stability one box at a time (input order), or all at once.")
@llm_options
@click.option("--calibration", "-c", type=click.Path(path_type=Path),
              help="Calibration for recording folders given as INPUTS.")
@click.option("--json", "as_json", is_flag=True, help="Print the plan as JSON.")
def plan(inputs, preference, planner_name, stack, online, model, adapter, device, dtype,
         prompt_format, min_p, endpoint, api_key_env, server, wording, unconstrained, calibration, as_json):
    """Plan the stacking order for INPUTS: a `measure --json` file or recording folders.

    The rule-based planner needs a preference its parser can read; the LLM planners get the text
    as written."""
    import time

    from .planning import get_planner, load_observations, plan_offline, plan_online, planner_class
    from .preferences import HIDDEN_KEYS, is_known, needed_keys

    cls = planner_class(planner_name)
    pref = read_preference(preference, cls)
    options = llm_option_values(model, adapter, device, dtype, prompt_format, unconstrained, min_p,
                                endpoint, api_key_env, server, wording)  # option errors before any work
    if len(inputs) == 1 and str(inputs[0]) == "-":
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:  # `measure --json | plan -`
            stdin = Path(tmp) / "stdin.json"
            stdin.write_text(sys.stdin.read(), encoding="utf-8")
            try:
                boxes = load_observations(stdin)
            except HiddenPropsError as exc:
                raise HiddenPropsError(str(exc).replace(str(stdin), "<stdin>")) from None
    elif len(inputs) == 1 and inputs[0].is_file():
        boxes = load_observations(inputs[0])
    elif len(inputs) == 1 and not inputs[0].exists():
        raise HiddenPropsError(f"{inputs[0]}: not found (give a `measure --json` file, recording "
                               "folders, or - for standard input)")
    else:
        from .calibration import load_calibration
        from .recording import measure as measure_all

        boxes = measure_all(list(inputs), load_calibration(calibration))
    names = {b.box for b in boxes}
    current = [s.strip() for s in stack.split(",") if s.strip()]
    unknown = [b for b in current if b not in names]
    if unknown:
        raise click.BadParameter(f"unknown box {unknown[0]!r} (boxes: {', '.join(sorted(names))})",
                                 param_hint="--stack")
    # offline every value the preference needs must be there; online the hidden ones come later
    keys = [k for k in needed_keys(pref) if not online or k not in HIDDEN_KEYS]
    missing = [f"{b.box} ({k})" for b in boxes for k in keys if not is_known(b, k)]
    if missing:
        why = ("the preference needs" if pref is not None else
               "the preference text could not be read, so every key is needed, and")
        where = "<stdin>" if str(inputs[0]) == "-" else ", ".join(str(i) for i in inputs)
        raise HiddenPropsError(f"{where}: {why} values that are missing: {', '.join(missing[:4])}"
                               + (" ..." if len(missing) > 4 else ""))
    if online and current:
        first = boxes[0].box
        later = [b for b in current if b != first]
        if later:
            raise click.BadParameter(
                f"online, the stack may only hold boxes revealed so far: the first reveal is {first}, "
                f"and {', '.join(later)} {'is' if len(later) == 1 else 'are'} revealed later "
                "(list stacked boxes first in the input, or plan --offline)", param_hint="--stack")
    reading = (f"read as: {pref.describe()}" if pref is not None else
               "read as: (not a phrasing the rule parser knows) passed to the model as written")

    def model_reading(d: dict) -> str:
        """The read-as line of a planner that reads the text itself (llm-sort)."""
        from .preferences import from_canonical

        if d.get("reading") is None:
            return reading
        extra["preference"] = d["reading"]
        who = {"parser": "the rule parser", "reader": "the llm-sort reader",
               "spelling": f"the rule parser and the {planner_name} model"}
        by = "by " + who.get(d.get("reading_by"), f"the {planner_name} model")
        if d.get("reading_by") != "parser":
            by += f", p = {d['reading_p']:.2f}"
        if d.get("reading_text"):
            by += f", of the text with its spelling mended: {d['reading_text']!r}"
        return f"read as: {from_canonical(d['reading']).describe()} ({by})"
    t0 = time.perf_counter()
    planner = get_planner(planner_name, **options)
    load_s = round(time.perf_counter() - t0, 4)
    extra = {"preference": pref.name if pref is not None else None, "load_s": load_s}
    if online:
        steps = plan_online(planner, boxes, pref, current, text=preference)
        click.echo(model_reading(steps[0]), err=True)  # how the text was read, before the plan (one line on errors)
        if as_json:
            click.echo(json.dumps([{**s, **extra} for s in steps], indent=2))
        else:
            for s in steps:
                click.echo(f"revealed {s['revealed']}: {', '.join(s['actions'])}  -> "
                           f"stack {s['final_stack']}")
        return
    result = plan_offline(planner, boxes, pref, current, text=preference)
    click.echo(model_reading(result.to_dict()), err=True)
    if as_json:
        click.echo(json.dumps({**result.to_dict(), **extra, "decide_s": round(result.decide_s, 4)},
                              indent=2))
    else:
        click.echo(", ".join(str(a) for a in result.actions))
        click.echo(f"final stack (bottom to top): {', '.join(result.final_stack) or '(empty)'}", err=True)


# --- record --------------------------------------------------------------------------------------

@main.command()
@click.option("--interface", "-i", default="socketcan", show_default=True,
              help="python-can interface: socketcan, pcan, kvaser, vector, virtual, ...")
@click.option("--channel", "-C", default="can0", show_default=True, help="CAN channel.")
@click.option("--bitrate", type=int, default=None, help="Bit rate, where the interface needs it.")
@click.option("--base-id", default="0x20", show_default=True, help="ATI sensor base id (7 bits).")
@click.option("--duration", default=6.0, show_default=True, type=float, help="Seconds to record.")
@click.option("--rate", default=250.0, show_default=True, type=float, help="Readings per second.")
@click.option("--timeout", default=0.1, show_default=True, type=float,
              help="Seconds to wait for each reply.")
@click.option("--out", "-o", required=True, type=click.Path(path_type=Path),
              help="CAN log to write (.log, .asc, .blf, .csv, .trc); never overwritten.")
@click.option("--simulate", type=float, default=None, metavar="MASS_KG",
              help="Answer on the bus with a simulated ATI sensor lifting MASS_KG (virtual bus demo).")
@click.option("--live", is_flag=True,
              help="Print the running weight estimate of the held box (Kalman filter) while recording.")
@click.option("--until-std", type=click.FloatRange(min=0, min_open=True), default=None, metavar="KG",
              help="With --live: stop once the weight's standard deviation is below KG during a hold.")
@click.option("--calibration", "-c", type=click.Path(path_type=Path), default=None,
              help="With --live: the [ft] scale and offset for the running estimate.")
def record(interface, channel, bitrate, base_id, duration, rate, timeout, out, simulate, live,
           until_std, calibration):
    """Poll a live ATI F/T sensor over CAN and write a log that `measure` reads."""
    from .io.can import RECORD_SUFFIXES, record_ati

    if until_std is not None and not live:
        raise click.BadParameter("--until-std needs --live", param_hint="--until-std")
    if calibration is not None and not live:
        raise click.BadParameter("--calibration is for the running estimate of --live",
                                 param_hint="--calibration")
    on_wrench = None
    if live:
        from .calibration import load_calibration
        from .weight_live import HoldWeightEstimator

        ft = load_calibration(calibration).ft
        estimator = HoldWeightEstimator(ft.scale, ft.offset_kg)
        state = {"next": 0.0, "stopped": None}

        def on_wrench(t, wrench):
            est = estimator.update(t, wrench[:3])
            done = (until_std is not None and est.phase == "hold" and est.std_kg is not None
                    and est.std_kg <= until_std)
            if t >= state["next"] or done:
                state["next"] = t + 0.1
                if est.phase == "hold":
                    click.echo(f"{t:6.2f} s  hold {est.hold_s:4.2f} s  weight {est.weight_kg:.3f} ± "
                               f"{est.std_kg:.3f} kg", err=True)
                else:
                    click.echo(f"{t:6.2f} s  {est.phase}", err=True)
            if done:
                state["stopped"] = est
            return done

    bid = _parse_int(base_id)
    if not 0 <= bid < 128:
        raise click.BadParameter("base id must be 0-127", param_hint="--base-id")
    if not (duration > 0 and rate > 0 and timeout > 0):
        raise click.BadParameter("--duration, --rate and --timeout must be positive")
    if simulate is not None and not (simulate >= 0 and simulate < 1000):
        raise click.BadParameter(f"{simulate} kg: a simulated mass must be between 0 and 1000 kg",
                                 param_hint="--simulate")
    if out.suffix.lower() not in RECORD_SUFFIXES:
        raise HiddenPropsError(f"{out}: cannot record to a {out.suffix or 'suffix-less'} file; use one "
                               f"that `measure` reads: {', '.join(RECORD_SUFFIXES)}")
    if out.exists():
        raise HiddenPropsError(f"{out}: already exists; not overwriting it")
    if not out.parent.is_dir() or not os.access(out.parent, os.W_OK):
        raise HiddenPropsError(f"{out}: folder {out.parent} does not exist or is not writable")
    sensor = None
    if simulate is not None:
        import can

        from .io.ati_sim import SimulatedATISensor, lift_wrench_fn

        if interface != "virtual":
            raise click.BadParameter("--simulate needs --interface virtual", param_hint="--simulate")
        sensor = SimulatedATISensor(can.Bus(interface="virtual", channel=channel),
                                    lift_wrench_fn(simulate, duration_s=max(duration, 6.0)),
                                    base_id=bid).start()
    try:
        from tqdm import tqdm

        with tqdm(total=int(duration * rate), unit="reading", disable=not sys.stderr.isatty()) as bar:
            n = record_ati(out, interface, channel, duration, rate, bid, bitrate, timeout,
                           progress=None if live else bar.update, on_wrench=on_wrench)
    finally:
        if sensor is not None:
            sensor.stop()
            sensor.bus.shutdown()
    if live and state["stopped"] is not None:
        e = state["stopped"]
        click.echo(f"stopped after {e.t:.2f} s: weight {e.weight_kg:.3f} ± {e.std_kg:.3f} kg "
                   f"(below --until-std {until_std:g} kg after {e.hold_s:.2f} s of hold)")
    elif live and until_std is not None:
        click.echo(f"the weight's standard deviation never fell below {until_std:g} kg in "
                   f"{duration:g} s (no still hold?)", err=True)
    click.echo(f"wrote {n} readings to {out}")


# --- simulation and dataset (hiddenprops.sim; pybullet loads only when a command runs) -----------

from .sim.cli import dataset, evaluate_cmd, sim  # noqa: E402
from .training.cli import finetune  # noqa: E402

@main.command("run")
@click.argument("scene_file", type=click.Path(path_type=Path))
@click.option("--preference", "-p", required=True, help='e.g. "heaviest at the bottom".')
@click.option("--planner", "planner_name", default="rule-based", show_default=True)
@click.option("--executor", "executor_name", default="simulated", show_default=True,
              help="The robot (entry-point group hiddenprops.executors).")
@click.option("--seed", type=int, default=0, show_default=True, help="Recording seed (box i: seed + i).")
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Keep the recordings in this folder (new or empty).")
@llm_options
@click.option("--calibration", "-c", type=click.Path(path_type=Path),
              help="Calibration for the recordings (the simulated robot's logs carry their own).")
@click.option("--json", "as_json", is_flag=True, help="Print the run as JSON.")
def run_cmd(scene_file, preference, planner_name, executor_name, seed, out, model, adapter, device,
            dtype, prompt_format, min_p, endpoint, api_key_env, server, wording, unconstrained, calibration,
            as_json):
    """The closed loop on SCENE_FILE (from `sim scenes`): the robot lifts and tilts each box,
    `measure` turns its recordings into numbers, the planner decides online from the measured
    values, and the robot executes each action."""
    from .calibration import load_calibration
    from .executors import executor_class, run_loop
    from .planning import get_planner, planner_class
    from .sim.scene import load_scene

    cls = planner_class(planner_name)
    read_preference(preference, cls)  # a text no planner of this kind can read fails here
    scene = load_scene(scene_file)
    if out is not None and out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise HiddenPropsError(f"{out}: exists and is not empty (give a new folder)")
    cal = load_calibration(calibration)
    robot_cls = executor_class(executor_name)
    planner = get_planner(planner_name, **llm_option_values(model, adapter, device, dtype, prompt_format,
                                                            unconstrained, min_p, endpoint, api_key_env,
                                                            server, wording))
    robot = robot_cls(scene, seed=seed) if executor_name == "simulated" else robot_cls()
    res = run_loop(robot, planner, preference, cal, out)
    if as_json:
        click.echo(json.dumps(res.to_dict(), indent=2))
        return
    for name, o in res.observations.items():
        truth = scene.box(name) if executor_name == "simulated" else None
        t = f"  (true {truth.weight_kg:.2f} kg, {truth.stability:.2f})" if truth else ""
        click.echo(f"measured {name}: {o.weight_kg:.2f} kg, stability {o.stability:.2f}{t}", err=True)
    for st in res.steps:
        what = st.get("invalid") or ", ".join(st.get("actions", []))
        tail = f"  FELL at {st['fell']}" if "fell" in st else f"  -> stack {st.get('stack', [])}"
        click.echo(f"{'revealed ' + st['revealed'] if st['revealed'] else 'asked again'}: {what}{tail}")
    click.echo(f"{res.end}: final stack (bottom to top) {', '.join(res.final_stack) or '(empty)'}")
    if res.end != "complete":
        sys.exit(1)


main.add_command(sim)
main.add_command(dataset)
main.add_command(finetune)
main.add_command(evaluate_cmd)


if __name__ == "__main__":  # pragma: no cover
    main()
