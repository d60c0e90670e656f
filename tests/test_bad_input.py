"""Bad input: a clear one-line error naming the file and the problem, exit status 1, no traceback,
and nothing the user gave is overwritten or lost.

Every bad recording is built in ``tmp_path`` (a copy of a sample recording with one file damaged, or
a recording written from scratch); the shipped samples are never touched.
"""

from __future__ import annotations

import json
import re
import shutil
import tomllib
import uuid
from pathlib import Path

import numpy as np
import pytest
import soundfile
import tomli_w
from click.testing import CliRunner, Result

from hiddenprops.calibration import load_calibration
from hiddenprops.cli import main
from hiddenprops.errors import CalibrationError, HiddenPropsError, RecordingError
from hiddenprops.io import read_audio, read_ft_csv, read_wrench
from hiddenprops.io.ati_sim import example_calibration
from hiddenprops.io.can import ati_messages, read_can_log, write_can_log
from hiddenprops.io.decoders import OP_SG0, OP_SG1, decode_ati
from hiddenprops.recording import load_recording, measure
from hiddenprops.synthetic import synthesize_lift

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "sample_recordings"
CALIBRATION = ROOT / "calibration" / "sample.toml"
REFERENCES = ROOT / "calibration" / "references"
ATI = example_calibration()
LIFT_KG = 1.0


# --- helpers -------------------------------------------------------------------------------------

def snapshot(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (relative path -> bytes)."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def run_cli(*args) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_clean_error(result, names, problem: str, tmp_path: Path) -> str:
    """Exit 1 through the CLI's error handler, no traceback, exactly one stderr line
    ``hiddenprops: error: ...`` that contains every name in ``names`` and matches ``problem``.

    ``problem`` is matched with ``tmp_path`` taken out of the line: the folder pytest makes is named
    after the test (``.../test_truncated_blf0/``), which would match words like "truncated"."""
    if isinstance(names, str):
        names = [names]
    detail = f"exit {result.exit_code}, exception {result.exception!r}\nstdout: {result.stdout!r}\n" \
             f"stderr: {result.stderr!r}"
    # an unhandled exception also gives exit code 1 in CliRunner: require a deliberate exit
    assert isinstance(result.exception, SystemExit), f"unhandled exception (traceback): {detail}"
    assert result.exit_code == 1, detail
    assert "Traceback" not in result.output, detail
    assert "Traceback" not in result.stderr, detail
    assert result.stdout == "", f"output besides the error: {detail}"
    lines = result.stderr.strip("\n").splitlines()
    assert len(lines) == 1, f"error is not one line: {detail}"
    line = lines[0]
    assert line.startswith("hiddenprops: error:"), detail
    for name in names:
        assert name in line, f"error does not name {name!r}: {line}"
    text = line.replace(str(tmp_path), "<tmp>")
    assert re.search(problem, text, re.IGNORECASE), f"error does not mention /{problem}/: {line}"
    return line


def measure_fails(tmp_path: Path, args, names, problem: str) -> str:
    """Run ``hiddenprops measure *args``; it must fail cleanly and leave tmp_path untouched."""
    before = snapshot(tmp_path)
    result = run_cli("measure", *args)
    line = assert_clean_error(result, names, problem, tmp_path)
    assert snapshot(tmp_path) == before, "measure changed, added or removed files"
    return line


def copy_sample(tmp_path: Path, box: str, name: str | None = None) -> Path:
    dst = tmp_path / (name or box)
    shutil.copytree(SAMPLES / box, dst)
    return dst


def lift_messages(base_id: int = 0x20, status: int = 0, include_calibration: bool = True) -> list:
    series, _ = synthesize_lift(LIFT_KG, fs=200.0, seed=0)
    wrench = np.column_stack([series.force, series.torque])
    return ati_messages(series.t, wrench, ATI, base_id=base_id, include_calibration=include_calibration,
                        status=status, t0=1000.0)


def ati_recording(tmp_path: Path, messages: list, name: str = "rec", file: str = "ft.log",
                  extra: str = "") -> Path:
    folder = tmp_path / name
    folder.mkdir()
    write_can_log(folder / file, messages)
    (folder / "recording.toml").write_text(f'box = "{name}"\n[ft]\nfile = "{file}"\ndecoder = "ati"\n{extra}')
    return folder


def measured_weight(*args) -> float:
    result = run_cli("measure", "--json", *args)
    assert result.exit_code == 0, (result.exception, result.stderr)
    assert "Traceback" not in result.output
    return json.loads(result.stdout)[0]["weight_kg"]


def sine(fs: float = 16000.0, seconds: float = 5.0, amplitude: float = 0.3) -> np.ndarray:
    t = np.arange(int(fs * seconds)) / fs
    return amplitude * np.sin(2 * np.pi * 440.0 * t)


# --- 1. missing and empty files ------------------------------------------------------------------

@pytest.mark.parametrize("box, ft", [("box1", "ft.blf"), ("box2", "ft.log"), ("box3", "ft.csv"),
                                     ("box4", "ft.asc")])
def test_missing_ft_file(tmp_path, box, ft):
    rec = copy_sample(tmp_path, box)
    (rec / ft).unlink()
    measure_fails(tmp_path, [rec, "-c", CALIBRATION], ft, r"not found")


@pytest.mark.parametrize("box, ft", [("box1", "ft.blf"), ("box2", "ft.log"), ("box3", "ft.csv"),
                                     ("box4", "ft.asc")])
def test_empty_ft_file(tmp_path, box, ft):
    rec = copy_sample(tmp_path, box)
    (rec / ft).write_bytes(b"")
    measure_fails(tmp_path, [rec, "-c", CALIBRATION], ft, r"empty")


def test_missing_audio_file(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    (rec / "tilt.wav").unlink()
    measure_fails(tmp_path, [rec], "tilt.wav", r"not found")


def test_empty_audio_file(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    (rec / "tilt.wav").write_bytes(b"")
    measure_fails(tmp_path, [rec], "tilt.wav", r"empty")


def test_folder_without_recording_toml(tmp_path):
    rec = copy_sample(tmp_path, "box3", "no_toml")
    (rec / "recording.toml").unlink()
    measure_fails(tmp_path, [rec], ["no_toml", "recording.toml"], r"no recording\.toml")


def test_recording_folder_does_not_exist(tmp_path):
    measure_fails(tmp_path, [tmp_path / "nowhere"], "nowhere", r"not a folder|not found|does not exist")


# --- 2. truncated files --------------------------------------------------------------------------

def _line_at_middle(data: bytes) -> tuple[int, int]:
    """Start and end offset of a strain-gauge reply line (``200#`` with data) near the middle."""
    i = data.index(b"200#", len(data) // 2)
    while data[i + 4:i + 5] == b" ":  # a request (no data): take the next one
        i = data.index(b"200#", i + 4)
    return data.rindex(b"\n", 0, i) + 1, data.index(b"\n", i)


@pytest.mark.parametrize("where", ["half line", "timestamp", "channel", "data"])
def test_truncated_candump_log(tmp_path, where):
    rec = copy_sample(tmp_path, "box2")
    data = (rec / "ft.log").read_bytes()
    start, end = _line_at_middle(data)
    hash_pos = data.index(b"#", start)
    cut = {"half line": start + (end - start) // 2, "timestamp": start + 6, "channel": start + 22,
           "data": hash_pos + 5}[where]
    (rec / "ft.log").write_bytes(data[:cut])
    measure_fails(tmp_path, [rec], "ft.log", r"cannot parse|truncat|damaged|bytes, expected")
    with pytest.raises(RecordingError, match=r"ft\.log"):
        read_wrench(rec / "ft.log", "ati")


def test_truncated_blf_half_size(tmp_path):
    """python-can reads a truncated BLF silently (it stops at the last complete container); the
    error must still name the file and say that it is truncated (not just that no hold was found)."""
    rec = copy_sample(tmp_path, "box1")
    data = (rec / "ft.blf").read_bytes()
    (rec / "ft.blf").write_bytes(data[:len(data) // 2])
    measure_fails(tmp_path, [rec, "-c", CALIBRATION], "ft.blf", r"truncat")


def test_truncated_blf_90_percent_does_not_crash(tmp_path):
    """Cut at 90 % the BLF still holds the whole lift: python-can reads it without complaint.  It must
    not crash: either it measures the same weight as the whole file, or it fails cleanly and says the
    file is truncated."""
    rec = copy_sample(tmp_path, "box1")
    full = measured_weight(rec, "-c", CALIBRATION)
    data = (rec / "ft.blf").read_bytes()
    (rec / "ft.blf").write_bytes(data[:int(len(data) * 0.9)])
    before = snapshot(tmp_path)
    result = run_cli("measure", "--json", rec, "-c", CALIBRATION)
    if result.exit_code == 0:
        assert json.loads(result.stdout)[0]["weight_kg"] == pytest.approx(full, abs=0.01)
    else:
        assert_clean_error(result, "ft.blf", r"truncat", tmp_path)
    assert snapshot(tmp_path) == before


def test_truncated_ft_csv(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    lines = (rec / "ft.csv").read_text().splitlines()
    lines[-1] = ",".join(lines[-1].split(",")[:4])
    (rec / "ft.csv").write_text("\n".join(lines) + "\n")
    line = measure_fails(tmp_path, [rec], "ft.csv", r"truncat|columns")
    assert f"line {len(lines)}" in line
    with pytest.raises(RecordingError, match=r"ft\.csv: line \d+ has 4 of 7 columns"):
        read_ft_csv(rec / "ft.csv")


def test_wav_cut_to_header(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    (rec / "tilt.wav").write_bytes((SAMPLES / "box3" / "tilt.wav").read_bytes()[:44])
    measure_fails(tmp_path, [rec], "tilt.wav", r"no samples|truncat")
    with pytest.raises(RecordingError, match=r"tilt\.wav"):
        read_audio(rec / "tilt.wav")


# --- 3. bad audio --------------------------------------------------------------------------------

def test_wav_that_is_not_audio(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    (rec / "tilt.wav").write_text("t,fx,fy,fz\n0.0,1.0,2.0,3.0\nthis is not audio\n")
    measure_fails(tmp_path, [rec], "tilt.wav", r"not a readable audio file|not audio")


def test_silent_audio(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    soundfile.write(str(rec / "tilt.wav"), np.zeros(16000 * 5), 16000, subtype="PCM_16")
    measure_fails(tmp_path, [rec], "tilt.wav", r"silent")
    with pytest.raises(RecordingError, match=r"tilt\.wav: audio is silent"):
        read_audio(rec / "tilt.wav")


def test_clipped_audio(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    soundfile.write(str(rec / "tilt.wav"), np.clip(sine(amplitude=1.5), -1.0, 1.0), 16000, subtype="PCM_16")
    measure_fails(tmp_path, [rec], "tilt.wav", r"clipped")
    with pytest.raises(RecordingError, match=r"tilt\.wav: audio is clipped"):
        read_audio(rec / "tilt.wav")


# --- 4. bad numbers in the F/T CSV ---------------------------------------------------------------

@pytest.mark.parametrize("value, problem", [("nan", r"\bnan\b"), ("inf", r"\binf\b"), ("-inf", r"inf"),
                                            ("abc", r"not a number"), ("", r"not a number")])
def test_bad_number_in_ft_csv(tmp_path, value, problem):
    rec = copy_sample(tmp_path, "box3")
    lines = (rec / "ft.csv").read_text().splitlines()
    fields = lines[100].split(",")
    fields[3] = value  # fz
    lines[100] = ",".join(fields)
    (rec / "ft.csv").write_text("\n".join(lines) + "\n")
    line = measure_fails(tmp_path, [rec], "ft.csv", problem)
    assert "line 101" in line and "fz" in line
    with pytest.raises(RecordingError, match=r"ft\.csv: line 101"):
        read_ft_csv(rec / "ft.csv")


# --- 5. unknown and unrelated CAN ids ------------------------------------------------------------

def test_unknown_can_ids(tmp_path):
    rec = ati_recording(tmp_path, lift_messages(base_id=0x31))
    line = measure_fails(tmp_path, [rec], "ft.log", r"unknown CAN ids")
    assert "0x310" in line and "0x20" in line
    with pytest.raises(RecordingError, match=r"ft\.log: .*unknown CAN ids 0x310"):
        read_wrench(rec / "ft.log", "ati")


def test_unknown_can_ids_read_with_the_right_base_id(tmp_path):
    rec = ati_recording(tmp_path, lift_messages(base_id=0x31), extra="base_id = 0x31\n")
    assert measured_weight(rec) == pytest.approx(LIFT_KG, abs=0.03)


def test_unrelated_frames_are_ignored(tmp_path):
    import can

    msgs = lift_messages()
    clean = ati_recording(tmp_path, msgs, name="clean")
    mixed = []
    for k, m in enumerate(msgs):
        mixed.append(m)
        if k % 3 == 0:  # other nodes on the bus: standard ids, and an extended id whose low bits look ATI
            for aid, ext in ((0x123, False), (0x7FF, False), (0x200, True), (0x18FF0020, True)):
                mixed.append(can.Message(timestamp=m.timestamp + 0.00005, arbitration_id=aid,
                                         is_extended_id=ext, data=bytes([k % 256] * 8), channel="can0"))
    noisy = ati_recording(tmp_path, mixed, name="noisy")
    w_clean, w_noisy = measured_weight(clean), measured_weight(noisy)
    assert w_clean == pytest.approx(LIFT_KG, abs=0.03)
    assert w_noisy == pytest.approx(w_clean, abs=1e-9)


# --- 6.-9. broken ATI logs -----------------------------------------------------------------------

def test_log_without_strain_gauge_frames(tmp_path):
    msgs = [m for m in lift_messages() if m.arbitration_id & 0xF not in (OP_SG0, OP_SG1)]
    rec = ati_recording(tmp_path, msgs)
    measure_fails(tmp_path, [rec], "ft.log", r"no strain-gauge frames")


def test_ati_status_error_bits(tmp_path):
    rec = ati_recording(tmp_path, lift_messages(status=0x8000))
    measure_fails(tmp_path, [rec], "ft.log", r"sensor reported an error.*0x8000")
    with pytest.raises(RecordingError, match=r"status 0x8000"):
        decode_ati(read_can_log(rec / "ft.log"), str(rec / "ft.log"))


def test_reply_half_missing(tmp_path):
    msgs = lift_messages()
    second = [i for i, m in enumerate(msgs) if m.arbitration_id == 0x201]
    dropped = msgs.pop(second[len(second) // 2])
    rec = ati_recording(tmp_path, msgs)
    line = measure_fails(tmp_path, [rec], "ft.log", r"missing its second half")
    assert f"{dropped.timestamp - 0.0002:.6f}" in line  # the reading whose reply is missing


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf"])
def test_can_timestamps_going_backwards(tmp_path, suffix):
    msgs = lift_messages()
    msgs[600].timestamp -= 1.0
    rec = ati_recording(tmp_path, msgs, file=f"ft{suffix}")
    measure_fails(tmp_path, [rec], f"ft{suffix}", r"timestamps go backwards")


def test_csv_timestamps_going_backwards(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    lines = (rec / "ft.csv").read_text().splitlines()
    fields = lines[300].split(",")
    fields[0] = "0.100000"
    lines[300] = ",".join(fields)
    (rec / "ft.csv").write_text("\n".join(lines) + "\n")
    line = measure_fails(tmp_path, [rec], "ft.csv", r"timestamps do not increase")
    assert "line 301" in line


# --- 10. bad calibration files -------------------------------------------------------------------

def _calibration_without(tmp_path: Path, section: str, key: str) -> Path:
    data = tomllib.loads(CALIBRATION.read_text())
    del data[section][key]
    path = tmp_path / "cal.toml"
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize("section, key", [("audio", "excess_loud"), ("ft", "scale"), ("ati", "matrix"),
                                          ("ati", "counts_per_force")])
def test_calibration_missing_key(tmp_path, section, key):
    cal = _calibration_without(tmp_path, section, key)
    rec = copy_sample(tmp_path, "box3")
    line = measure_fails(tmp_path, [rec, "-c", cal], "cal.toml", rf"missing key '{key}'")
    assert f"[{section}]" in line
    with pytest.raises(CalibrationError, match=rf"cal\.toml \[{section}\]: missing key '{key}'"):
        load_calibration(cal)


@pytest.mark.parametrize("text, problem", [
    ("[ft\nscale = 1.0\n", r"not valid TOML"),
    ("[ft]\nscale = \n", r"not valid TOML"),
    ('[ft]\nscale = "big"\n', r"'scale' must be a number"),
    ("[ft]\nscale = -1.0\n", r"'scale' must be positive"),
    ("[ft]\nscale = nan\n", r"'scale' must be finite"),
    ('[ati]\nmatrix = "identity"\ncounts_per_force = 1\ncounts_per_torque = 1\n', r"'matrix' must be a 6 x 6"),
    ("[audio]\nexcess_floor = 0.5\nexcess_loud = 0.1\n", r"excess_floor < excess_loud"),
    ("[wrong]\nscale = 1.0\n", r"unknown section \[wrong\]"),
    ("ft = 3\n", r"'ft' must be a table"),
], ids=["toml-syntax", "toml-no-value", "scale-str", "scale-negative", "scale-nan", "matrix-str",
        "audio-order", "unknown-section", "ft-not-table"])
def test_bad_calibration_file(tmp_path, text, problem):
    cal = tmp_path / "cal.toml"
    cal.write_text(text)
    rec = copy_sample(tmp_path, "box3")
    measure_fails(tmp_path, [rec, "-c", cal], "cal.toml", problem)
    with pytest.raises(CalibrationError, match=r"cal\.toml"):
        load_calibration(cal)


def test_calibration_file_not_found(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    measure_fails(tmp_path, [rec, "-c", tmp_path / "nope.toml"], "nope.toml", r"not found")


# --- 11. bad recording.toml ----------------------------------------------------------------------

BOX3_TOML = """box = "box3"
size_m = [0.3, 0.25, 0.2]
[ft]
file = "ft.csv"
decoder = "csv"
[audio]
file = "tilt.wav"
tilt_s = [1.0, 4.0]
"""


@pytest.mark.parametrize("old, new, problem", [
    ("size_m = [0.3, 0.25, 0.2]", 'size_m = "big"', r"'size_m' must be three positive numbers"),
    ("size_m = [0.3, 0.25, 0.2]", "size_m = [0.3, 0.25]", r"'size_m' must be three positive numbers"),
    ("size_m = [0.3, 0.25, 0.2]", "size_m = [0.3, -0.25, 0.2]", r"'size_m' must be three positive"),
    ('file = "ft.csv"', "file = 3", r"'ft\.file' must be a file name"),
    ("tilt_s = [1.0, 4.0]", "tilt_s = [4, 1]", r"'audio\.tilt_s' must be \[start, end\]"),
    ("tilt_s = [1.0, 4.0]", 'tilt_s = ["a", "b"]', r"'audio\.tilt_s' must be"),
    ('box = "box3"', "box = 5", r"'box' must be a non-empty string"),
    ('box = "box3"', 'box = "  "', r"'box' must be a non-empty string"),
    ('decoder = "csv"', 'decoder = "xyz"', r"unknown ft\.decoder 'xyz'"),
    ('decoder = "csv"', 'decoder = "csv"\nbase_id = 300', r"'ft\.base_id' must be an integer 0-127"),
    ('decoder = "csv"', 'decoder = "csv"\nbase_id = "0x20"', r"'ft\.base_id' must be an integer"),
    ('box = "box3"', 'box = "box3', r"not valid TOML"),
    ('size_m = [0.3, 0.25, 0.2]', "size_m = [0.3, 0.25, 0.2", r"not valid TOML"),
], ids=["size-str", "size-2", "size-negative", "ft-file-int", "tilt-reversed", "tilt-str", "box-int",
        "box-blank", "decoder-xyz", "base-id-range", "base-id-str", "toml-string", "toml-array"])
def test_bad_recording_toml(tmp_path, old, new, problem):
    rec = copy_sample(tmp_path, "box3")
    assert (rec / "recording.toml").read_text().count(old) == 1
    (rec / "recording.toml").write_text(BOX3_TOML.replace(old, new))
    measure_fails(tmp_path, [rec], "recording.toml", problem)
    with pytest.raises(RecordingError, match=r"recording\.toml"):
        load_recording(rec)


def test_recording_toml_without_sections(tmp_path):
    rec = copy_sample(tmp_path, "box3")
    (rec / "recording.toml").write_text('box = "box3"\n')
    measure_fails(tmp_path, [rec], "recording.toml", r"needs an \[ft\] or an \[audio\] section")


def test_the_sample_recording_toml_matches_the_template():
    """The template above is box3's recording.toml without its comment (so the cases test one change)."""
    text = (SAMPLES / "box3" / "recording.toml").read_text()
    assert tomllib.loads(text) == tomllib.loads(BOX3_TOML)


# --- 12. ATI log without matrix and no [ati] in the calibration ----------------------------------

def test_ati_log_without_matrix_no_calibration(tmp_path):
    rec = copy_sample(tmp_path, "box4")
    measure_fails(tmp_path, [rec], "ft.asc", r"matrix")
    with pytest.raises(CalibrationError, match=r"ft\.asc: no ATI calibration matrix"):
        read_wrench(rec / "ft.asc", "ati", ati=None)


def test_ati_log_without_matrix_calibration_lacks_ati(tmp_path):
    data = tomllib.loads(CALIBRATION.read_text())
    del data["ati"]
    cal = tmp_path / "cal.toml"
    cal.write_text(tomli_w.dumps(data))
    rec = copy_sample(tmp_path, "box4")
    measure_fails(tmp_path, [rec, "-c", cal], "ft.asc", r"matrix")


def test_ati_log_without_matrix_measures_with_calibration(tmp_path):
    rec = copy_sample(tmp_path, "box4")
    truth = json.loads((SAMPLES / "truth.json").read_text())["box4"]["mass_kg"]
    assert measured_weight(rec, "-c", CALIBRATION) == pytest.approx(truth, abs=0.05)


# --- 13. calibrate ft into an existing file ------------------------------------------------------

def test_calibrate_ft_refuses_to_replace_ft_section(tmp_path):
    out = tmp_path / "cal.toml"
    shutil.copy(CALIBRATION, out)
    before = snapshot(tmp_path)
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0", "--out", out)
    assert_clean_error(result, "cal.toml", r"already has a \[ft\] section.*--force", tmp_path)
    assert snapshot(tmp_path) == before  # byte for byte, and no temporary file left


def test_calibrate_ft_force_replaces_only_ft(tmp_path):
    out = tmp_path / "cal.toml"
    shutil.copy(CALIBRATION, out)
    old = tomllib.loads(out.read_text())
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0",
                     "--ref", REFERENCES / "mass_2kg", "2.0", "--out", out, "--force")
    assert result.exit_code == 0, (result.exception, result.stderr)
    new = tomllib.loads(out.read_text())
    assert set(new) == set(old)
    assert new["ati"] == old["ati"] and new["audio"] == old["audio"]
    assert len(new["ft"]["residuals_kg"]) == 2 != len(old["ft"]["residuals_kg"])
    assert new["ft"]["scale"] == pytest.approx(1 / 1.03, rel=0.01)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal.toml"]


def test_calibrate_ft_into_missing_folder(tmp_path):
    out = tmp_path / "missing" / "cal.toml"
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0", "--out", out)
    assert_clean_error(result, ["cal.toml", "missing"], r"does not exist", tmp_path)
    assert not (tmp_path / "missing").exists()


def test_calibrate_ft_into_invalid_toml_leaves_it_alone(tmp_path):
    out = tmp_path / "cal.toml"
    out.write_text("[ft\nmy notes, not TOML\n")
    before = snapshot(tmp_path)
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0", "--out", out, "--force")
    assert_clean_error(result, "cal.toml", r"not valid TOML", tmp_path)
    assert snapshot(tmp_path) == before


def test_calibrate_ft_refuses_one_reference_the_same_twice_and_one_mass(tmp_path):
    out = tmp_path / "cal.toml"
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0", "--out", out)
    assert_clean_error(result, [], r"two different masses", tmp_path)
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0",
                     "--ref", str(REFERENCES / "mass_1kg") + "/", "2.0", "--out", out)
    assert_clean_error(result, "mass_1kg", r"given twice", tmp_path)
    result = run_cli("calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0",
                     "--ref", REFERENCES / "mass_2kg", "1.0", "--out", out)
    assert_clean_error(result, [], r"two different masses", tmp_path)
    assert not out.exists()


def test_calibrate_ft_names_a_mislabelled_reference(tmp_path):
    out = tmp_path / "cal.toml"
    args = ["calibrate", "ft", "--out", out]
    for m, label in (("0.5", "0.5"), ("1", "1"), ("2", "2.2"), ("5", "5")):  # mass_2kg said to be 2.2 kg
        args += ["--ref", REFERENCES / f"mass_{m}kg", label]
    assert_clean_error(run_cli(*args), "mass_2kg", r"labelled 2.2 kg.*other references", tmp_path)
    assert not out.exists()


def test_a_calibration_without_a_usable_section_is_an_error(tmp_path):
    for text in ("", "# my notes\n"):
        cal = tmp_path / "empty.toml"
        cal.write_text(text)
        result = run_cli("measure", SAMPLES / "box1", "-c", cal)
        assert_clean_error(result, "empty.toml", r"no \[ft\], \[ati\] or \[audio\] section", tmp_path)


# --- 14. record ----------------------------------------------------------------------------------

def _channel() -> str:
    return f"hiddenprops-test-{uuid.uuid4().hex[:8]}"


def test_record_refuses_to_overwrite(tmp_path):
    out = tmp_path / "ft.log"
    out.write_text("precious data\n")
    before = snapshot(tmp_path)
    result = run_cli("record", "--out", out, "--interface", "virtual", "--channel", _channel(),
                     "--simulate", "1.0", "--duration", "0.2")
    assert_clean_error(result, "ft.log", r"already exists", tmp_path)
    assert snapshot(tmp_path) == before


def test_record_without_sensor(tmp_path):
    out = tmp_path / "ft.log"
    result = run_cli("record", "--out", out, "--interface", "virtual", "--channel", _channel(),
                     "--timeout", "0.05", "--duration", "0.2")
    assert_clean_error(result, [], r"sensor.*did not answer", tmp_path)
    assert list(tmp_path.iterdir()) == []  # neither ft.log nor a partial file


# --- 15. duplicate box names ---------------------------------------------------------------------

def test_duplicate_box_names(tmp_path):
    a = copy_sample(tmp_path, "box3", "first")
    b = copy_sample(tmp_path, "box3", "second")
    measure_fails(tmp_path, [a, b], ["first", "second", "'box3'"], r"also used by")
    with pytest.raises(RecordingError, match=r"box name 'box3' is also used by"):
        measure([a, b])


def test_duplicate_box_names_in_a_folder_of_recordings(tmp_path):
    copy_sample(tmp_path / "all", "box2", "a")
    b = copy_sample(tmp_path / "all", "box3", "b")
    (b / "recording.toml").write_text(BOX3_TOML.replace('"box3"', '"box2"'))
    measure_fails(tmp_path, [tmp_path / "all"], ["'box2'"], r"also used by")


# --- every error is a HiddenPropsError -----------------------------------------------------------

def test_library_errors_are_hiddenprops_errors():
    assert issubclass(RecordingError, HiddenPropsError)
    assert issubclass(CalibrationError, HiddenPropsError)


# --- planning: options, incomplete plans ----------------------------------------------------------

class HalfPlanner:
    """A third-party planner that stacks only the first box (an incomplete offline plan)."""

    reads_text = False

    def plan(self, request):
        from hiddenprops.records import Action, Plan

        return Plan([Action("stack", request.boxes[0].box)], [])


def _obs(tmp_path) -> Path:
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([{"box": "box1", "weight_kg": 1.0, "stability": 0.5},
                               {"box": "box2", "weight_kg": 2.0, "stability": 0.9}]))
    return obs


def test_incomplete_offline_plan_is_an_error(tmp_path, monkeypatch):
    from importlib.metadata import EntryPoint

    import hiddenprops.planning as planning

    eps = [EntryPoint("half", "tests.test_bad_input:HalfPlanner", planning.GROUP)]
    monkeypatch.setattr("importlib.metadata.entry_points", lambda group=None: eps if group == planning.GROUP else [])
    obs = _obs(tmp_path)
    before = snapshot(tmp_path)
    r = run_cli("plan", obs, "-p", "weight", "--planner", "half")
    assert_clean_error(r, "box2", "leaves box2 off the stack", tmp_path)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("option,value", [("--model", "smollm2"), ("--adapter", "adapter/"),
                                          ("--device", "cpu"), ("--unconstrained", None),
                                          ("--wording", "text")])
def test_llm_option_with_the_rule_based_planner(tmp_path, option, value):
    args = ["plan", _obs(tmp_path), "-p", "weight", option] + ([value] if value else [])
    r = run_cli(*args)
    line = assert_clean_error(r, ["rule-based", option], "takes no --", tmp_path)
    assert "fine-tuned" in line  # names the planners that take it


def test_free_text_with_the_rule_based_planner(tmp_path):
    r = run_cli("plan", _obs(tmp_path), "-p", "boxes that clink when shaken go near the top")
    assert_clean_error(r, "clink", "cannot read preference", tmp_path)


@pytest.mark.parametrize("text,problem", [("", "empty"), ("x" * 501, "at most 500"),
                                          ("\x00\x01 heavy", "plain English"),
                                          ("最重的在下面", "plain English")])
@pytest.mark.parametrize("planner", ["rule-based", "prompt-tuned"])
def test_unusable_preference_text_for_every_planner(tmp_path, text, problem, planner):
    """Empty, over-long, binary or non-English text is refused before any model loads."""
    r = run_cli("plan", _obs(tmp_path), "-p", text, "--planner", planner, "--model", tmp_path / "none") \
        if planner != "rule-based" else run_cli("plan", _obs(tmp_path), "-p", text)
    assert_clean_error(r, [], problem, tmp_path)


def test_a_refused_text_on_several_lines_is_refused_in_one_line(tmp_path):
    """Line breaks are text (an e-mail, a list), not bad input; a refusal of such a text is still
    one line naming the words, with the breaks read as sentence breaks."""
    r = run_cli("plan", _obs(tmp_path), "-p", "Dear team,\nboxes that clink when shaken go near the top\nThanks")
    line = assert_clean_error(r, "clink", "cannot read preference", tmp_path)
    assert "\n" not in line.rstrip("\n")


def test_a_text_on_several_lines_is_planned(tmp_path):
    r = run_cli("plan", _obs(tmp_path), "-p", "Hello,\n- heaviest at the bottom\n- lightest on top\nThanks", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["preference"] == "weight"


@pytest.mark.parametrize("text,words", [
    ("sorted(boxes, key=lambda b: b.weight_kg)", "which end of the sorted list is the floor"),
    ("ORDER BY price DESC -- first row = floor", "'price' is not something the robot measures"),
    ("sorted(boxes, key=lambda b: b.weight)  # [0] = floor, maybe", "the comment '[0] = floor, maybe'"),
    ("sorted(boxes, key=lambda b: b.weight, reverse=True)  # ascending, [0] = floor", "does not fit the code"),
])
def test_a_sort_in_code_that_cannot_be_read_says_what_it_lacks(tmp_path, text, words):
    """A preference written as code is read exactly or refused with what it lacks, in one line."""
    r = run_cli("plan", _obs(tmp_path), "-p", text)
    assert_clean_error(r, words, "cannot read preference", tmp_path)


def test_a_sort_in_code_is_planned(tmp_path):
    r = run_cli("plan", _obs(tmp_path), "-p", "sorted(boxes, key=lambda b: b.weight_kg, reverse=True)  # [0] = floor",
                "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["preference"] == "weight"


def test_missing_values_for_a_free_text_name_the_file(tmp_path):
    """A text the parser cannot read needs every key: a box without a size is refused offline."""
    obs = _obs(tmp_path)
    r = run_cli("plan", obs, "-p", "whatever clinks goes low", "--planner", "prompt-tuned")
    assert_clean_error(r, ["obs.json", "box1 (size)"], "every key is needed", tmp_path)


def test_missing_weight_names_the_file(tmp_path):
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([{"box": "box1", "weight_kg": 1.0}, {"box": "box2", "stability": 0.5}]))
    r = run_cli("plan", obs, "-p", "heaviest at the bottom")
    assert_clean_error(r, ["obs.json", "box2 (weight)"], "needs values that are missing", tmp_path)


def test_plan_input_not_found_and_stdin(tmp_path):
    r = run_cli("plan", tmp_path / "nothere.json", "-p", "weight")
    assert_clean_error(r, "nothere.json", "not found", tmp_path)
    obs = _obs(tmp_path)
    r = CliRunner().invoke(main, ["plan", "-", "-p", "weight", "--json"], input=obs.read_text())
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["final_stack"] == ["box2", "box1"]
    r = CliRunner().invoke(main, ["plan", "-", "-p", "weight"], input="not json")
    assert_clean_error(r, "<stdin>", "not valid JSON", tmp_path)


def test_calibration_that_is_a_folder(tmp_path):
    r = run_cli("measure", SAMPLES / "box1", "-c", tmp_path)
    assert_clean_error(r, str(tmp_path), "is a folder, not a calibration file", tmp_path)


def test_online_stack_of_boxes_not_revealed_yet(tmp_path):
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([{"box": f"box{i}", "weight_kg": float(i), "stability": 0.5} for i in range(1, 5)]))
    r = run_cli("plan", obs, "-p", "weight", "--online", "--stack", "box1,box4")
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "may only hold boxes revealed so far" in r.stderr and "box4" in r.stderr


def test_evaluate_with_a_bad_device_writes_nothing(tmp_path):
    """The planner is made before the output folder: a failed start leaves nothing that would
    block the corrected rerun."""
    out = tmp_path / "eval"
    r = run_cli("evaluate", "--planner", "prompt-tuned", "--device", "tpu", "--scenes", "1",
                "--boxes", "3", "--out", out)
    assert_clean_error(r, "tpu", "not a device", tmp_path)
    assert not out.exists()
    r = run_cli("evaluate", "--planner", "rule-based", "--model", "x", "--scenes", "1", "--boxes", "3",
                "--out", out)
    assert_clean_error(r, "rule-based", "takes no --model", tmp_path)
    assert not out.exists()


@pytest.mark.parametrize("where", ["missing/cal.toml", "afile/cal.toml", "."])
@pytest.mark.parametrize("command", ["ft", "audio"])
def test_calibrate_output_checked_before_any_work(tmp_path, where, command):
    (tmp_path / "afile").write_text("a file, not a folder")
    out = tmp_path / where
    if command == "ft":
        args = ["calibrate", "ft", "--ref", REFERENCES / "mass_1kg", "1.0", "--ref", REFERENCES / "mass_2kg", "2.0"]
    else:
        args = ["calibrate", "audio", "--rigid", REFERENCES / "rigid_1", "--loose", REFERENCES / "loose_1"]
    before = snapshot(tmp_path)
    r = run_cli(*args, "-o", out)
    assert_clean_error(r, [], "does not exist|is a folder", tmp_path)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("args,problem", [
    (["-o", "{tmp}/x.txt"], "cannot record to a .txt file"),
    (["-o", "{tmp}/x"], "suffix-less"),
    (["-o", "{tmp}/missing/x.log"], "does not exist"),
])
def test_record_refuses_unusable_outputs_up_front(tmp_path, args, problem):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    r = run_cli("record", "-i", "virtual", "--simulate", "1.0", "--duration", "0.2", *args)
    assert_clean_error(r, [], problem, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_record_refuses_a_negative_mass(tmp_path):
    r = run_cli("record", "-i", "virtual", "--simulate", "-5", "-o", tmp_path / "x.log")
    assert r.exit_code == 2 and "between 0 and 1000 kg" in r.stderr and list(tmp_path.iterdir()) == []


def test_garbage_line_in_a_candump_log_names_the_line(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(SAMPLES / "box2", rec)
    toml = tomllib.loads((rec / "recording.toml").read_text())
    log = rec / toml["ft"]["file"]
    if log.suffix != ".log":
        pytest.fail(f"box2's F/T file is {log.name}, expected a candump .log")
    lines = log.read_text().splitlines()
    lines.insert(5, "this is not a frame at all")
    log.write_text("\n".join(lines) + "\n")
    measure_fails(tmp_path, [rec], [log.name, "line 6"], "not a candump frame")


@pytest.mark.parametrize("old,new,problem", [
    ('tilt_s = ', 'tilt_sec = ', r"unknown key 'audio.tilt_sec' \(did you mean 'audio.tilt_s'\?\)"),
    ('file = "ft', 'fiel = "ft', r"unknown key 'ft.fiel' \(did you mean 'ft.file'\?\)"),
    ('box = ', 'bxo = ', r"unknown key 'bxo'"),
])
def test_misspelt_keys_in_recording_toml(tmp_path, old, new, problem):
    rec = tmp_path / "rec"
    shutil.copytree(SAMPLES / "box1", rec)
    text = (rec / "recording.toml").read_text()
    if old not in text:
        text = text.replace("[audio]\n", "[audio]\ntilt_s = [1.0, 4.0]\n") if "tilt_s" in old else text
    assert old in text
    (rec / "recording.toml").write_text(text.replace(old, new, 1))
    measure_fails(tmp_path, [rec], "recording.toml", problem)
