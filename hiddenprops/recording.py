"""Recording folders (``recording.toml`` + F/T stream + tilt audio) and measuring them.

```toml
box = "box1"
size_m = [0.30, 0.25, 0.20]     # optional: width, depth, height in metres
[ft]
file = "ft.log"                 # CAN log (.log .asc .blf .csv .trc, via python-can) or F/T CSV
decoder = "ati"                 # "ati" | "dbc:<file.dbc>" | "csv"
base_id = 0x20                  # optional, ATI base id
[audio]
file = "tilt.wav"               # 1 or 2 channels, any sample rate
tilt_s = [1.0, 4.0]             # optional; detected when absent
```
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .calibration import Calibration
from .errors import RecordingError
from .io import read_audio, read_wrench
from .io.decoders import DEFAULT_BASE_ID
from .prompt import box_fragment
from .records import BoxObservation
from .stability import estimate_stability
from .weight import estimate_weight

RECORDING_FILE = "recording.toml"
#: `measure` uses all CPU cores from this many recordings on
PARALLEL_FROM = 8


@dataclass
class Recording:
    """A parsed recording folder.  Paths are absolute or relative to the working directory."""

    folder: Path
    box: str
    size_m: tuple[float, float, float] | None
    ft_file: Path | None
    decoder: str
    base_id: int
    audio_file: Path | None
    tilt_s: tuple[float, float] | None
    #: ROS 2 bags: the F/T topic, the audio topic and the AudioInfo topic (None: not a bag)
    ft_topic: str | None = None
    audio_topic: str | None = None
    audio_info_topic: str | None = None


def _type_error(where: str, key: str, want: str, value) -> RecordingError:
    return RecordingError(f"{where}: '{key}' must be {want}, got {type(value).__name__} {value!r}")


def _known_keys(where: str, table: dict, known: set[str], prefix: str) -> None:
    """Unknown keys are errors, not ignored: a misspelt ``tilt_sec`` would silently be lost."""
    import difflib

    for key in table:
        if key not in known:
            near = difflib.get_close_matches(key, sorted(known), n=1, cutoff=0.5)
            hint = f" (did you mean '{prefix}{near[0]}'?)" if near else f" (known: {', '.join(sorted(known))})"
            raise RecordingError(f"{where}: unknown key '{prefix}{key}'{hint}")


def load_recording(folder: str | Path) -> Recording:
    """Parse ``folder/recording.toml``; errors name the file and the key."""
    folder = Path(folder)
    toml_path = folder / RECORDING_FILE
    if not folder.is_dir():
        raise RecordingError(f"{folder}: not a folder")
    if not toml_path.is_file():
        raise RecordingError(f"{folder}: no {RECORDING_FILE} (not a recording folder)")
    try:
        data = tomllib.loads(toml_path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{toml_path}: not valid TOML ({exc})") from None
    w = str(toml_path)
    _known_keys(w, data, {"box", "size_m", "ft", "audio"}, "")
    if isinstance(data.get("ft"), dict):
        _known_keys(w, data["ft"], {"file", "decoder", "base_id", "topic"}, "ft.")
    if isinstance(data.get("audio"), dict):
        _known_keys(w, data["audio"], {"file", "tilt_s", "topic", "info_topic"}, "audio.")
    box = data.get("box", folder.name)
    if not isinstance(box, str) or not box.strip():
        raise _type_error(w, "box", "a non-empty string", box)
    size = data.get("size_m")
    if size is not None:
        if (not isinstance(size, list) or len(size) != 3 or
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in size)):
            raise _type_error(w, "size_m", "three positive numbers [width, depth, height]", size)
        size = tuple(float(v) for v in size)
    ft = data.get("ft")
    audio = data.get("audio")
    if ft is None and audio is None:
        raise RecordingError(f"{w}: needs an [ft] or an [audio] section")
    ft_file, decoder, base_id, ft_topic = None, "ati", DEFAULT_BASE_ID, None
    if ft is not None:
        if not isinstance(ft, dict):
            raise _type_error(w, "ft", "a table", ft)
        f = ft.get("file")
        if not isinstance(f, str):
            raise _type_error(w, "ft.file", "a file name", f)
        ft_file = folder / f
        decoder = ft.get("decoder", "csv" if f.lower().endswith(".csv") else "ati")
        if not isinstance(decoder, str):
            raise _type_error(w, "ft.decoder", "a string", decoder)
        if decoder not in ("ati", "csv", "ros2") and not decoder.startswith("dbc:"):
            raise RecordingError(f"{w}: unknown ft.decoder {decoder!r} (use 'ati', 'dbc:<file.dbc>', "
                                 "'csv' or 'ros2')")
        ft_topic = _topic(w, ft, "ft.topic")
        if decoder == "ros2" and ft_topic is None:
            raise RecordingError(f"{w}: ft.decoder 'ros2' needs ft.topic (a geometry_msgs/msg/WrenchStamped topic)")
        if decoder != "ros2" and ft_topic is not None:
            raise RecordingError(f"{w}: ft.topic is for ROS 2 bags (ft.decoder = 'ros2')")
        base_id = ft.get("base_id", DEFAULT_BASE_ID)
        if isinstance(base_id, bool) or not isinstance(base_id, int) or not 0 <= base_id < 128:
            raise _type_error(w, "ft.base_id", "an integer 0-127", base_id)
    audio_file, tilt, audio_topic, info_topic = None, None, None, None
    if audio is not None:
        if not isinstance(audio, dict):
            raise _type_error(w, "audio", "a table", audio)
        f = audio.get("file")
        if not isinstance(f, str):
            raise _type_error(w, "audio.file", "a file name", f)
        audio_file = folder / f
        audio_topic = _topic(w, audio, "audio.topic")
        info_topic = _topic(w, audio, "audio.info_topic")
        if info_topic is not None and audio_topic is None:
            raise RecordingError(f"{w}: audio.info_topic needs audio.topic (audio from a ROS 2 bag)")
        tilt = audio.get("tilt_s")
        if tilt is not None:
            if (not isinstance(tilt, list) or len(tilt) != 2 or
                    not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in tilt) or
                    not 0 <= tilt[0] < tilt[1]):
                raise _type_error(w, "audio.tilt_s", "[start, end] seconds with 0 <= start < end", tilt)
            tilt = (float(tilt[0]), float(tilt[1]))
    return Recording(folder, box.strip(), size, ft_file, decoder, base_id, audio_file, tilt,
                     ft_topic, audio_topic, info_topic)


def _topic(where: str, table: dict, key: str) -> str | None:
    v = table.get(key.split(".")[1])
    if v is None:
        return None
    if not isinstance(v, str) or not v.startswith("/") or len(v) < 2:
        raise _type_error(where, key, "a ROS topic name such as '/ft_sensor/wrench'", v)
    return v


def find_recordings(paths: list[str | Path]) -> list[Path]:
    """Expand the given paths: a recording folder stays, a folder of recording folders becomes
    its sorted sub-folders that hold a recording.toml."""
    out: list[Path] = []
    for p in map(Path, paths):
        if (p / RECORDING_FILE).is_file() or not p.is_dir():
            out.append(p)
            continue
        subs = sorted(d for d in p.iterdir() if (d / RECORDING_FILE).is_file())
        if not subs:
            raise RecordingError(f"{p}: no {RECORDING_FILE} in it or in its sub-folders")
        out.extend(subs)
    return out


def measure_recording(rec: Recording, calibration: Calibration | None = None,
                      allow_short: bool = False) -> BoxObservation:
    """Weight (F/T) and stability (audio) of one recording, with the box's prompt fragment.
    ``allow_short`` measures a tilt window that is too short instead of refusing it
    (:func:`hiddenprops.stability.excess_energy`); the observation's ``warnings`` say so."""
    cal = calibration or Calibration()
    obs = BoxObservation(box=rec.box, size_m=rec.size_m)
    details: dict = {}
    if rec.ft_file is not None:
        series = read_wrench(rec.ft_file, rec.decoder, rec.base_id, cal.ati, root=rec.folder,
                             topic=rec.ft_topic)
        try:
            w = estimate_weight(series, cal.ft.scale, cal.ft.offset_kg)
        except RecordingError as exc:
            live = _short_hold(series, cal) if "no static" in str(exc) else None
            if live is None:
                raise
            obs.weight_kg, obs.weight_std_kg = live.weight_kg, live.std_kg
            obs.warnings.append(f"{rec.ft_file}: the hold lasts {live.hold_s:.2f} s, too short for "
                                "the static-window method; weight from the running estimate "
                                "(record --live --until-std)")
            details.update(hold_s=[round(live.t - live.hold_s, 3), round(live.t, 3)])
        else:
            obs.weight_kg, obs.weight_std_kg = w.weight_kg, w.std_kg
            details.update(baseline_s=[round(v, 3) for v in w.baseline_s],
                           hold_s=[round(v, 3) for v in w.hold_s])
    if rec.audio_file is not None:
        notes: list[str] = []
        if rec.audio_topic is not None:
            from .io.audio import check_channels
            from .io.ros2 import read_ros2_audio

            samples, fs = read_ros2_audio(rec.audio_file, rec.audio_topic, rec.audio_info_topic)
            samples = check_channels(samples, f"{rec.audio_file} ({rec.audio_topic})", notes)
        else:
            samples, fs = read_audio(rec.audio_file, warnings=notes)
        s = estimate_stability(samples, fs, rec.tilt_s, cal.audio, str(rec.audio_file), allow_short)
        obs.stability, obs.stability_std = s.stability, round(s.std, 4)
        obs.warnings += notes + s.warnings
        details.update(tilt_s=[round(v, 3) for v in s.tilt_s], excess_energy=s.excess_energy,
                       events=s.events)
    obs.details = details
    obs.prompt = box_fragment(obs)
    return obs


def _short_hold(series, cal):
    """The last hold estimate of :class:`~hiddenprops.weight_live.HoldWeightEstimator` over
    ``series`` (a recording stopped early by ``record --live --until-std``), or None."""
    from .weight_live import estimate_stream

    try:
        steps = estimate_stream(series.t, series.force, scale=cal.ft.scale, offset_kg=cal.ft.offset_kg)
    except (ValueError, ArithmeticError):
        return None
    holds = [s for s in steps if s.phase == "hold"]
    return holds[-1] if holds else None


def measure(paths: list[str | Path], calibration: Calibration | None = None,
            jobs: int | None = None, allow_short: bool = False) -> list[BoxObservation]:
    """Measure every recording under ``paths`` (see :func:`find_recordings`), in input order.

    jobs: worker processes; ``None`` = one per CPU core when there are at least
    ``PARALLEL_FROM`` recordings, else 1.  The first failing recording's error is raised.
    """
    recs = [load_recording(p) for p in find_recordings(paths)]
    seen: dict[str, Path] = {}
    for r in recs:
        if r.box in seen:
            raise RecordingError(f"{r.folder}: box name {r.box!r} is also used by {seen[r.box]}")
        seen[r.box] = r.folder
    if jobs is None:
        jobs = (os.cpu_count() or 1) if len(recs) >= PARALLEL_FROM else 1
    if jobs <= 1 or len(recs) < 2:
        return [measure_recording(r, calibration, allow_short) for r in recs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                      else None)
    with ProcessPoolExecutor(max_workers=min(jobs, len(recs)), mp_context=ctx) as pool:
        chunk = max(1, len(recs) // (4 * jobs))
        return list(pool.map(measure_recording, recs, [calibration] * len(recs),
                             [allow_short] * len(recs), chunksize=chunk))
