"""Calibration files (TOML): F/T scale and bias, the ATI matrix, the audio normalisation.

```toml
[ft]                      # weight_kg = scale * |dF| / g + offset_kg
scale = 1.0
offset_kg = 0.0
[ati]                     # only needed when a CAN log lacks the sensor's start-up replies
matrix = [[...], ...]     # 6 x 6
counts_per_force = 1000000
counts_per_torque = 1000000
sg_bias = [0, 0, 0, 0, 0, 0]
[audio]
excess_floor = 1e-5       # E0, full-scale^2 * s
excess_loud = 0.1         # E1
band_hz = [300.0, 6000.0]
tilt_duration_s = 3.0     # median tilt of the references: shorter windows are refused
noise_freq_hz = [...]     # motor-noise PSD from rigid reference tilts
noise_psd = [...]
```
Every section is optional; a missing one means the defaults (no F/T correction, built-in audio
normalisation).  Fitting lives in :func:`fit_ft` and :func:`fit_audio`.
"""

from __future__ import annotations

import os
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CalibrationError, HiddenPropsError, ParameterError
from .io.decoders import AtiCalibration
from .stability import AudioCalibration
from .order_stats import median


@dataclass
class FtCalibration:
    """weight_kg = scale * |dF| / g + offset_kg; residuals_kg of the fit, for the record."""

    scale: float = 1.0
    offset_kg: float = 0.0
    residuals_kg: list[float] = field(default_factory=list)


@dataclass
class Calibration:
    ft: FtCalibration = field(default_factory=FtCalibration)
    ati: AtiCalibration | None = None
    audio: AudioCalibration = field(default_factory=AudioCalibration)
    source: str = "built-in defaults"
    #: number of sections read from the file (0 for the built-in defaults)
    usable: int = 0


def _num(table: dict, key: str, where: str, default=None):
    if key not in table:
        if default is None:
            raise CalibrationError(f"{where}: missing key '{key}'")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CalibrationError(f"{where}: '{key}' must be a number, got {type(v).__name__}")
    if not np.isfinite(v):
        raise CalibrationError(f"{where}: '{key}' must be finite")
    return float(v)


def _numlist(table: dict, key: str, where: str, length: int | None = None, default=None):
    if key not in table:
        if default is None:
            raise CalibrationError(f"{where}: missing key '{key}'")
        return default
    v = table[key]
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                           for x in v):
        raise CalibrationError(f"{where}: '{key}' must be a list of numbers")
    if length is not None and len(v) != length:
        raise CalibrationError(f"{where}: '{key}' must have {length} values, got {len(v)}")
    return [float(x) for x in v]


def load_calibration(path: str | Path | None) -> Calibration:
    """Read a calibration file; ``None`` gives the built-in defaults."""
    if path is None:
        return Calibration()
    cal = _load(path)
    if cal.usable == 0:
        raise CalibrationError(f"{path}: has no [ft], [ati] or [audio] section; nothing to calibrate "
                               "with (leave out -c for the built-in defaults)")
    return cal


def _load(path) -> Calibration:
    path = Path(path)
    if path.is_dir():
        raise CalibrationError(f"{path}: is a folder, not a calibration file (give the .toml file)")
    if not path.is_file():
        raise CalibrationError(f"{path}: calibration file not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CalibrationError(f"{path}: not valid TOML ({exc})") from None
    cal = Calibration(source=str(path))
    for name, section in data.items():
        if name not in ("ft", "ati", "audio"):
            raise CalibrationError(f"{path}: unknown section [{name}] (expected ft, ati, audio)")
        if not isinstance(section, dict):
            raise CalibrationError(f"{path}: '{name}' must be a table")
    try:
        if "ft" in data:
            t, w = data["ft"], f"{path} [ft]"
            cal.ft = FtCalibration(_num(t, "scale", w), _num(t, "offset_kg", w, 0.0),
                                   _numlist(t, "residuals_kg", w, default=[]))
            if cal.ft.scale <= 0:
                raise CalibrationError(f"{w}: 'scale' must be positive")
        if "ati" in data:
            t, w = data["ati"], f"{path} [ati]"
            m = t.get("matrix")
            if (not isinstance(m, list) or len(m) != 6 or
                    not all(isinstance(r, list) and len(r) == 6 for r in m)):
                raise CalibrationError(f"{w}: 'matrix' must be a 6 x 6 list of numbers"
                                       if "matrix" in t else f"{w}: missing key 'matrix'")
            rows = [_numlist({"r": r}, "r", w, 6) for r in m]
            cal.ati = AtiCalibration(np.array(rows), _num(t, "counts_per_force", w),
                                     _num(t, "counts_per_torque", w),
                                     np.array(_numlist(t, "sg_bias", w, 6, [0.0] * 6)))
        if "audio" in data:
            t, w = data["audio"], f"{path} [audio]"
            band = _numlist(t, "band_hz", w, 2, [300.0, 6000.0])
            cal.audio = AudioCalibration(_num(t, "excess_floor", w), _num(t, "excess_loud", w),
                                         (band[0], band[1]), _numlist(t, "noise_freq_hz", w, default=[]),
                                         _numlist(t, "noise_psd", w, default=[]),
                                         _num(t, "tilt_duration_s", w, 0.0) or None)
    except ParameterError as exc:
        raise CalibrationError(f"{path}: {exc}") from None
    except CalibrationError as exc:
        msg = str(exc)
        raise CalibrationError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None
    cal.usable = sum(name in data for name in ("ft", "ati", "audio"))
    return cal


def _section_dict(cal: Calibration, name: str) -> dict:
    if name == "ft":
        return {"scale": cal.ft.scale, "offset_kg": cal.ft.offset_kg,
                "residuals_kg": [round(r, 6) for r in cal.ft.residuals_kg]}
    if name == "ati":
        a = cal.ati
        return {"matrix": a.matrix.tolist(), "counts_per_force": int(a.counts_per_force),
                "counts_per_torque": int(a.counts_per_torque), "sg_bias": a.sg_bias.tolist()}
    a = cal.audio
    return {"excess_floor": a.excess_floor, "excess_loud": a.excess_loud, "band_hz": list(a.band_hz),
            "noise_freq_hz": [round(f, 3) for f in a.noise_freq_hz],
            "noise_psd": [float(f"{p:.5g}") for p in a.noise_psd],
            **({"tilt_duration_s": round(a.tilt_duration_s, 3)} if a.tilt_duration_s else {})}


def check_writable(path: str | Path) -> Path:
    """``path`` if a file can be written there (its folder exists and is writable, and it is not a
    folder itself); :class:`CalibrationError` otherwise.  Called before any work is done."""
    path = Path(path)
    if path.is_dir():
        raise CalibrationError(f"{path}: is a folder; give a file name such as {path / 'calibration.toml'}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise CalibrationError(f"{path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise CalibrationError(f"{path}: folder {parent} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise CalibrationError(f"{path}: is not writable")
    return path


def check_section_free(path: str | Path, name: str, force: bool = False) -> None:
    """Raise before any work when ``path`` already has section ``name`` and ``force`` is not
    given (or is not valid TOML): :func:`save_section` would refuse at the end anyway."""
    _existing_sections(Path(path), name, force)


def _existing_sections(path: Path, name: str, force: bool) -> dict:
    """The sections already in the TOML file ``path`` ({} when there is none); CalibrationError
    when it is not valid TOML, or already has section ``name`` and ``force`` is not given."""
    if not path.exists():
        return {}
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CalibrationError(f"{path}: exists and is not valid TOML ({exc}); not touching it") from None
    if name in data and not force:
        raise CalibrationError(f"{path}: already has a [{name}] section; use --force to replace it")
    return data


def save_section(path: str | Path, cal: Calibration, name: str, force: bool = False) -> None:
    """Write section ``name`` ("ft", "ati", "audio") of ``cal`` into the TOML file at ``path``.

    Other sections already in the file are kept.  An existing section of the same name is replaced
    only with ``force``.  The file is replaced atomically, so a failure leaves the old one intact.
    """
    import tomli_w

    path = Path(path)
    data = _existing_sections(path, name, force)
    if not path.parent.is_dir():
        raise CalibrationError(f"{path}: folder {path.parent} does not exist")
    data[name] = _section_dict(cal, name)
    text = tomli_w.dumps(data)
    try:
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot write ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise HiddenPropsError(f"{path}: cannot write calibration ({exc.strerror})") from None


#: a reference whose residual exceeds both this fraction of its mass ...
MAX_RESIDUAL_FRACTION = 0.02
#: ... and this many standard errors of the fit is refused
MAX_RESIDUAL_SE = 3.0
#: the smallest residual a fit is refused for (kg): noise of a good F/T sensor
MIN_REFUSED_RESIDUAL_KG = 0.005


def _line(raw: np.ndarray, known: np.ndarray) -> tuple[float, float]:
    A = np.column_stack([raw, np.ones_like(raw)])
    (scale, offset), *_ = np.linalg.lstsq(A, known, rcond=None)
    return float(scale), float(offset)


def fit_ft(raw_kg: list[float], known_kg: list[float], names: list[str] | None = None) -> FtCalibration:
    """Least-squares fit of ``known = scale * raw + offset`` over reference lifts.

    raw_kg: uncalibrated |dF|/g of each reference lift.  known_kg: its true mass (kg).  names: the
    reference recordings (for the errors).  Needs at least two different masses from different
    recordings (one mass cannot separate the scale from the offset).  With three or more, each
    reference is predicted from the fit of the others (leave one out, so a bad one cannot hide by
    pulling the fit towards itself); one whose residual exceeds 2 % of its mass, or 3 standard
    errors of the others' fit (and 5 g), is refused by name: a mislabelled mass or a bad lift would
    otherwise bend every later weight.  Two references fit exactly; a scale that is not positive or
    an offset over half the lighter mass is refused.
    """
    raw = np.asarray(raw_kg, dtype=float)
    known = np.asarray(known_kg, dtype=float)
    names = list(names) if names is not None else [f"reference {i + 1}" for i in range(len(raw))]
    if len(raw) != len(known) or len(raw) == 0:
        raise CalibrationError("F/T calibration needs at least two reference lifts of known, different masses")
    if np.any(known <= 0):
        bad = names[int(np.argmax(known <= 0))]
        raise CalibrationError(f"{bad}: reference masses must be positive")
    dup = [n for i, n in enumerate(names) if n in names[:i]]
    if dup:
        raise CalibrationError(f"{dup[0]}: the same reference recording is given twice")
    same_raw = [names[j] for i in range(len(raw)) for j in range(i + 1, len(raw))
                if raw[i] == raw[j]]
    if same_raw:
        raise CalibrationError(f"{same_raw[0]}: gives exactly the same F/T reading as another "
                               "reference (the same recording twice?)")
    if len(raw) < 2 or np.unique(known).size < 2:
        raise CalibrationError(f"F/T calibration needs at least two different masses from different "
                               f"recordings (got {', '.join(f'{m:g} kg' for m in np.unique(known))}): "
                               "one mass cannot separate the scale from the offset")
    scale, offset = _line(raw, known)
    if not scale > 0:
        raise CalibrationError("F/T calibration fit gives a non-positive scale; check the references' "
                               "masses (" + ", ".join(f"{n}: {m:g} kg" for n, m in zip(names, known)) + ")")
    residuals = known - (scale * raw + offset)
    worst = None  # (relative residual, index, residual, predicted)
    for i in range(len(raw) if len(raw) >= 3 else 0):
        keep = np.arange(len(raw)) != i
        if np.unique(known[keep]).size < 2:
            continue
        s_i, o_i = _line(raw[keep], known[keep])
        pred = s_i * raw[i] + o_i
        r = known[i] - pred
        dof = int(keep.sum()) - 2
        sigma = (float(np.sqrt(np.sum((known[keep] - s_i * raw[keep] - o_i) ** 2) / dof))
                 if dof > 0 else None)
        bad = abs(r) > MAX_RESIDUAL_FRACTION * known[i] or (
            sigma is not None and abs(r) > MAX_RESIDUAL_SE * sigma and abs(r) > MIN_REFUSED_RESIDUAL_KG)
        # the culprit is the one whose removal leaves the others most consistent (smallest
        # standard error of their fit); with three references, the largest relative residual
        rank = (sigma, -abs(r) / known[i]) if sigma is not None else (0.0, -abs(r) / known[i])
        if bad and (worst is None or rank < worst[0]):
            worst = (rank, i, r, pred)
    if worst is not None:
        _, i, r, pred = worst
        raise CalibrationError(
            f"{names[i]}: labelled {known[i]:g} kg, but the other references put it at {pred:.3f} kg "
            f"(residual {r * 1000:+.0f} g, over 2 % of the mass or 3 standard errors of their fit); "
            "check its mass or record it again")
    if len(raw) == 2 and abs(offset) > 0.5 * float(np.min(known)):
        i = int(np.argmin(known))
        raise CalibrationError(f"{names[i]}: the two references give an offset of {offset * 1000:+.0f} g, "
                               "more than half the lighter mass; check their masses or add a third")
    return FtCalibration(float(scale), float(offset), residuals.tolist())


def fit_audio(rigid: list, loose: list, band_hz: tuple[float, float]) -> AudioCalibration:
    """Audio normalisation from reference tilts.

    rigid, loose: :class:`~hiddenprops.stability.ExcessEnergy` of tilts of an empty or rigid box and
    of a box of loose spheres.  E0 = mean + 3 std of the rigid energies (at least 3e-3 of the loud
    end: a 25 dB range); E1 = median of the loose energies.  The stored noise spectrum is the mean rigid one.
    """
    if not rigid or not loose:
        raise CalibrationError("audio calibration needs at least one rigid and one loose reference")
    er = np.array([r.energy for r in rigid])
    el = np.array([r.energy for r in loose])
    e1 = float(median(el))
    e0 = max(float(er.mean() + 3 * er.std()), 3e-3 * e1, 1e-12)
    if not e1 > 4 * e0:
        raise CalibrationError(f"loose references (median excess energy {e1:.3g}) are not clearly "
                               f"louder than rigid ones ({e0:.3g}); check the reference recordings")
    freqs = rigid[0].freq_hz
    psd = np.mean([np.interp(freqs, r.freq_hz, r.noise_psd) for r in rigid], axis=0)
    tilt = float(median([r.tilt_s[1] - r.tilt_s[0] for r in list(rigid) + list(loose)]))
    return AudioCalibration(e0, e1, band_hz, freqs.tolist(), psd.tolist(), tilt)
