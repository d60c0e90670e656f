"""Damaged audio is named, not measured; any sample rate gives the same stability; measure --json
carries stability_std and warnings."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import soundfile
from click.testing import CliRunner
from scipy.signal import resample_poly

from hiddenprops.calibration import load_calibration
from hiddenprops.cli import main
from hiddenprops.errors import RecordingError
from hiddenprops.io.audio import read_audio
from hiddenprops.stability import estimate_stability
from hiddenprops.synthetic import synthesize_tilt

ROOT = Path(__file__).resolve().parents[1]
CAL = ROOT / "calibration" / "sample.toml"


def _recording(tmp_path: Path, x: np.ndarray, fs: int, tilt=None) -> Path:
    rec = tmp_path / "rec"
    rec.mkdir()
    soundfile.write(str(rec / "tilt.wav"), x, fs, subtype="PCM_16")
    extra = f"tilt_s = [{tilt[0]}, {tilt[1]}]\n" if tilt else ""
    (rec / "recording.toml").write_text(f'box = "b"\nsize_m = [0.2, 0.2, 0.2]\n[audio]\nfile = "tilt.wav"\n{extra}')
    return rec


def _measure(*args):
    return CliRunner().invoke(main, ["measure", *[str(a) for a in args]])


def _one_error_line(result, pattern):
    import re

    assert result.exit_code == 1, (result.exit_code, result.output, result.exception)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in result.output, result.stderr
    assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


@pytest.mark.parametrize("motion", [0.2, 0.6, 1.0])
def test_the_same_tilt_at_any_sample_rate(motion):
    """One 48 kHz tilt resampled to 16, 22.05 and 44.1 kHz: stability within 0.03 (16 kHz calibration)."""
    cal = load_calibration(CAL).audio
    x, _ = synthesize_tilt(motion, fs=48000, seed=7)
    values = [estimate_stability(resample_poly(x, u, d, axis=0), fs, calibration=cal).stability
              for fs, (u, d) in ((16000, (1, 3)), (22050, (147, 320)), (44100, (147, 160)), (48000, (1, 1)))]
    assert max(values) - min(values) <= 0.03, values


@pytest.mark.parametrize("keep", [1 / 3, 0.5])
def test_a_cut_wav_is_an_error_unless_allowed(tmp_path, keep):
    x, _ = synthesize_tilt(0.8, fs=16000, seed=3)
    rec = _recording(tmp_path, x[: int(len(x) * keep)], 16000)
    _one_error_line(_measure(rec, "-c", CAL), r"tilt\.wav: .*(truncated|shorter).*--allow-short")
    ok = _measure(rec, "-c", CAL, "--allow-short", "--json")
    assert ok.exit_code == 0, ok.output
    out = json.loads(ok.stdout)[0]
    assert out["warnings"] and "--allow-short" in out["warnings"][0]


def test_a_tilt_past_the_end_of_the_audio_is_an_error(tmp_path):
    x, _ = synthesize_tilt(0.8, fs=16000, seed=3)
    rec = _recording(tmp_path, x[: int(len(x) * 0.6)], 16000, tilt=(1.0, 4.0))
    _one_error_line(_measure(rec, "-c", CAL), r"tilt\.wav: the audio ends at 3\.00 s, before the end of the tilt")


def test_a_tilt_shorter_than_the_calibrations_is_an_error(tmp_path):
    """The sample calibration's references tilt for about 3 s; a 1.5 s tilt is refused."""
    assert load_calibration(CAL).audio.tilt_duration_s == pytest.approx(3.0, abs=0.1)
    x, _ = synthesize_tilt(0.5, fs=16000, seed=5, duration_s=4.0, tilt_s=(1.0, 2.5))
    rec = _recording(tmp_path, x, 16000)
    _one_error_line(_measure(rec, "-c", CAL), r"lasts 1\.\d\d s, shorter than the calibration's")
    assert _measure(rec).exit_code == 0  # the built-in defaults only need 1 s


def test_a_dead_channel_is_left_out_with_one_warning(tmp_path):
    x, _ = synthesize_tilt(0.7, fs=16000, seed=11)
    dead = x.copy()
    dead[:, 1] = 0.0
    rec = _recording(tmp_path, dead, 16000)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy RuntimeWarning on the way
        result = _measure(rec, "-c", CAL, "--json")
    assert result.exit_code == 0, result.output
    lines = [ln for ln in result.stderr.splitlines() if "warning" in ln]
    assert len(lines) == 1 and "channel 2 is silent" in lines[0] and "tilt.wav" in lines[0]
    got = json.loads(result.stdout)[0]
    # the same as measuring the live channel alone (after the same 16-bit write)
    live, fs = soundfile.read(str(rec / "tilt.wav"), always_2d=True)
    alone = estimate_stability(live[:, :1], fs, calibration=load_calibration(CAL).audio)
    assert got["stability"] == pytest.approx(alone.stability, abs=1e-9)
    assert got["warnings"] == [lines[0].split("warning: ", 1)[1]]


def test_a_clipped_channel_is_left_out_and_all_dead_is_an_error(tmp_path):
    x, _ = synthesize_tilt(0.7, fs=16000, seed=12)
    x[:, 0] = np.clip(x[:, 0] * 40, -1, 1)
    notes = []
    path = tmp_path / "a.wav"
    soundfile.write(str(path), x, 16000, subtype="PCM_16")
    data, _ = read_audio(path, warnings=notes)
    assert data.shape[1] == 1 and len(notes) == 1 and "channel 1 is clipped" in notes[0]
    soundfile.write(str(path), np.zeros((16000 * 3, 2)), 16000, subtype="PCM_16")
    with pytest.raises(RecordingError, match=r"a\.wav: no usable channel: channel 1 is silent.*channel 2 is silent"):
        read_audio(path)


def test_one_sample_and_nan_audio_are_named(tmp_path):
    path = tmp_path / "one.wav"
    soundfile.write(str(path), np.array([0.1]), 16000, subtype="FLOAT")
    with pytest.raises(RecordingError, match=r"one\.wav: audio holds only 1 sample"):
        read_audio(path)
    x, _ = synthesize_tilt(0.3, fs=16000, seed=2)
    x[1000, 0] = np.nan
    soundfile.write(str(path), x, 16000, subtype="FLOAT")
    with pytest.raises(RecordingError, match=r"one\.wav: audio holds NaN or inf"):
        read_audio(path)


@pytest.mark.parametrize("motion", [0.3, 0.5, 0.8])
def test_stability_std_matches_the_spread_over_repeated_tilts(motion):
    """The bootstrap std of one tilt is within a factor 3 of the spread of the estimate over ten
    tilts of the same box (different impacts, same motor)."""
    cal = load_calibration(CAL).audio
    runs = [estimate_stability(synthesize_tilt(motion, seed=s, motor_level=0.006)[0], 16000, calibration=cal)
            for s in range(10)]
    spread = float(np.std([r.stability for r in runs]))
    reported = float(np.mean([r.std for r in runs]))
    assert spread / 3 < reported < spread * 3, (spread, reported)


def test_measure_json_has_stability_std_and_warnings():
    result = _measure(ROOT / "sample_recordings" / "box1", "-c", CAL, "--json")
    got = json.loads(result.stdout)[0]
    assert 0 <= got["stability_std"] < 0.3 and got["warnings"] == []
