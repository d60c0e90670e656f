#!/usr/bin/env python3
"""Make the shipped sample recordings and the calibration that matches them, reproducibly.

    python scripts/make_sample_recordings.py          # rewrites sample_recordings/ and calibration/
    python scripts/make_sample_recordings.py --bag-only   # only sample_recordings/bags/box3

Physical model: :mod:`hiddenprops.synthetic` (lift dynamics with tool mass, sensor tilt, lift-off
oscillation and 0.3 N sensor noise; tilt audio with motor noise, 50 Hz hum, handling bumps and
contact-microphone rattle impulses).  The simulated ATI sensor reads 3 % high (its factory matrix is
off), which `hiddenprops calibrate ft` corrects from reference lifts of known masses.

Ground truth goes to sample_recordings/truth.json; tests/test_samples.py checks `measure` against it.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hiddenprops.calibration import Calibration, fit_audio, fit_ft, save_section  # noqa: E402
from hiddenprops.io import read_audio, read_wrench  # noqa: E402
from hiddenprops.io.ati_sim import example_calibration  # noqa: E402
from hiddenprops.io.audio import write_audio  # noqa: E402
from hiddenprops.io.can import ati_messages, write_can_log  # noqa: E402
from hiddenprops.io.csv import write_ft_csv  # noqa: E402
from hiddenprops.recording import load_recording  # noqa: E402
from hiddenprops.records import WrenchSeries  # noqa: E402
from hiddenprops.stability import AudioCalibration, excess_energy  # noqa: E402
from hiddenprops.synthetic import synthesize_lift, synthesize_tilt  # noqa: E402
from hiddenprops.weight import estimate_weight  # noqa: E402

SENSOR_GAIN = 1.03        # the sensor reads 3 % high
FT_RATE = 200.0           # Hz
AUDIO_RATE = 16000.0      # Hz
T0 = 1765670400.0         # log timestamps start here (2025-12-14), for reproducible files
ATI = example_calibration()

DBC_TEXT = """VERSION ""

NS_ :

BS_:

BU_: FT

BO_ 416 FT_FORCE: 6 FT
 SG_ Fx : 0|16@1- (0.01,0) [-327.68|327.67] "N" Vector__XXX
 SG_ Fy : 16|16@1- (0.01,0) [-327.68|327.67] "N" Vector__XXX
 SG_ Fz : 32|16@1- (0.01,0) [-327.68|327.67] "N" Vector__XXX

BO_ 417 FT_TORQUE: 6 FT
 SG_ Tx : 0|16@1- (0.001,0) [-32.768|32.767] "Nm" Vector__XXX
 SG_ Ty : 16|16@1- (0.001,0) [-32.768|32.767] "Nm" Vector__XXX
 SG_ Tz : 32|16@1- (0.001,0) [-32.768|32.767] "Nm" Vector__XXX
"""

# name, mass kg, content motion (0 rigid .. 1 loose), size m, F/T format, audio channels, tilt given
BOXES = [
    ("box1", 4.20, 0.00, (0.40, 0.30, 0.25), "blf", 2, False, "books packed tight"),
    ("box2", 0.35, 0.90, (0.25, 0.20, 0.15), "log", 2, False, "a few loose marbles"),
    ("box3", 1.60, 0.30, (0.30, 0.25, 0.20), "csv", 1, True, "bottles with a little play"),
    ("box4", 2.50, 0.55, (0.35, 0.30, 0.20), "asc", 1, False, "tins that slide"),
    ("box5", 0.90, 0.10, (0.30, 0.20, 0.20), "dbc", 1, False, "wrapped glasses"),
]


def write_ft(folder: Path, fmt: str, series: WrenchSeries) -> dict:
    t = series.t
    wrench = SENSOR_GAIN * np.column_stack([series.force, series.torque])
    if fmt == "csv":
        write_ft_csv(folder / "ft.csv", WrenchSeries(t, wrench[:, :3], wrench[:, 3:]))
        return {"file": "ft.csv", "decoder": "csv"}
    if fmt == "dbc":
        import can
        import cantools

        (folder / "ft.dbc").write_text(DBC_TEXT)
        db = cantools.database.load_string(DBC_TEXT, "dbc")
        fm, tm = db.get_message_by_name("FT_FORCE"), db.get_message_by_name("FT_TORQUE")
        msgs = []
        for ti, w in zip(t, wrench):
            f = fm.encode({"Fx": w[0], "Fy": w[1], "Fz": w[2]}, scaling=True, strict=False)
            q = tm.encode({"Tx": w[3], "Ty": w[4], "Tz": w[5]}, scaling=True, strict=False)
            msgs.append(can.Message(timestamp=float(T0 + ti), arbitration_id=fm.frame_id, data=f,
                                    is_extended_id=False, channel="can0"))
            msgs.append(can.Message(timestamp=float(T0 + ti + 0.0002), arbitration_id=tm.frame_id, data=q,
                                    is_extended_id=False, channel="can0"))
        write_can_log(folder / "ft.log", msgs)
        return {"file": "ft.log", "decoder": "dbc:ft.dbc"}
    # box4's log starts after the driver's start-up reads: its matrix comes from the calibration file
    msgs = ati_messages(t, wrench, ATI, include_calibration=(fmt != "asc"), t0=T0)
    path = folder / f"ft.{fmt}"
    write_can_log(path, msgs)
    if fmt == "asc":  # python-can stamps the header with the time of writing: keep files reproducible
        lines = path.read_text().splitlines(keepends=True)
        if lines and lines[0].startswith("date "):
            lines[0] = "date Sun Dec 14 00:00:00.000 2025\n"
            path.write_text("".join(lines))
    return {"file": f"ft.{fmt}", "decoder": "ati"}


def toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


def write_recording(folder: Path, box: str, size, ft: dict | None, audio: dict | None, note: str) -> None:
    lines = [f"# {note}", f"box = {toml_value(box)}"]
    if size is not None:
        lines.append(f"size_m = {toml_value(list(size))}")
    for name, table in (("ft", ft), ("audio", audio)):
        if table:
            lines.append(f"\n[{name}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in table.items()]
    (folder / "recording.toml").write_text("\n".join(lines) + "\n")


def fresh(folder: Path) -> Path:
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    return folder


def write_bag_twin(samples: Path) -> Path:
    """sample_recordings/bags/box3: box3's lift and tilt as one ROS 2 bag (MCAP, written with
    rosbags): WrenchStamped on /ft_sensor/wrench, S16LE AudioDataStamped on /audio/audio with an
    AudioInfo on /audio/audio_info, and other topics ignored.  The same samples as box3's CSV and
    WAV, so `measure` gives the same numbers (tests/test_ros2.py)."""
    from hiddenprops.io import read_ft_csv
    from hiddenprops.io.ros2 import write_ros2_bag

    src = samples / "box3"
    folder = fresh(samples / "bags" / "box3")
    series = read_ft_csv(src / "ft.csv")
    audio, fs = read_audio(src / "tilt.wav")  # 16-bit samples / 32768: written back exactly
    t0 = float(series.t[0])
    write_ros2_bag(folder / "box3_bag", wrench=series, audio=audio, rate_hz=fs, t0=t0)
    toml = (src / "recording.toml").read_text()
    toml = toml.replace('box = "box3"', 'box = "box3-bag"').replace(
        'file = "ft.csv"\ndecoder = "csv"', 'file = "box3_bag"\ndecoder = "ros2"\ntopic = "/ft_sensor/wrench"').replace(
        'file = "tilt.wav"', 'file = "box3_bag"\ntopic = "/audio/audio"\ninfo_topic = "/audio/audio_info"')
    tilt = json.loads((samples / "truth.json").read_text())["box3"]["tilt_s"]
    # the audio's time axis starts at t0 in the bag as in the WAV file: tilt_s stays as it is
    (folder / "recording.toml").write_text(toml.replace("# ", "# ROS 2 bag twin of box3: ", 1))
    assert tilt
    return folder


def main() -> None:
    if "--bag-only" in sys.argv:
        print(f"wrote {write_bag_twin(ROOT / 'sample_recordings').relative_to(ROOT)}")
        return
    samples = ROOT / "sample_recordings"
    refs = ROOT / "calibration" / "references"
    truth = {}
    samples.mkdir(exist_ok=True)
    for i, (box, mass, motion, size, fmt, ch, give_tilt, note) in enumerate(BOXES):
        folder = fresh(samples / box)
        series, lt = synthesize_lift(mass, fs=FT_RATE, tilt_deg=8.0 * i, seed=100 + i)
        ft = write_ft(folder, fmt, series)
        tilt = (0.8 + 0.1 * i, 3.8 + 0.1 * i)  # the same 3 s tilt motion, started at different times
        audio, tt = synthesize_tilt(motion, fs=AUDIO_RATE, channels=ch, duration_s=tilt[1] + 1.0,
                                    tilt_s=tilt, seed=200 + i)
        write_audio(folder / "tilt.wav", audio, AUDIO_RATE)
        at = {"file": "tilt.wav"}
        if give_tilt:
            at["tilt_s"] = list(tilt)
        write_recording(folder, box, size, ft, at, f"{note}; made by scripts/make_sample_recordings.py")
        truth[box] = {"mass_kg": mass, "motion": motion, "tilt_s": list(tilt), "sensor_tilt_deg": lt.tilt_deg,
                      "size_m": list(size), "contents": note, "rattle_events": tt.events}
    (samples / "truth.json").write_text(json.dumps(truth, indent=2) + "\n")

    # reference recordings for calibration
    ref_masses = [0.5, 1.0, 2.0, 5.0]
    ft_refs = []
    for k, m in enumerate(ref_masses):
        folder = fresh(refs / f"mass_{m:g}kg")
        series, _ = synthesize_lift(m, fs=FT_RATE, tilt_deg=5.0, seed=300 + k)
        ft = write_ft(folder, "blf", series)
        write_recording(folder, f"ref_{m:g}kg", None, ft, None, f"reference lift of {m:g} kg")
        ft_refs.append((folder, m))
    audio_refs = {"rigid": [], "loose": []}
    for kind, motion in (("rigid", 0.0), ("loose", 1.0)):
        for k in range(2):
            folder = fresh(refs / f"{kind}_{k + 1}")
            audio, _ = synthesize_tilt(motion, fs=AUDIO_RATE, channels=1, duration_s=5.0,
                                       tilt_s=(1.0, 4.0), seed=400 + 10 * k + int(motion))
            write_audio(folder / "tilt.wav", audio, AUDIO_RATE)
            write_recording(folder, f"{kind}_{k + 1}", None, None, {"file": "tilt.wav"},
                            f"reference tilt: {'empty box' if kind == 'rigid' else 'box of loose spheres'}")
            audio_refs[kind].append(folder)

    # calibration (the same steps as `hiddenprops calibrate ft|audio`, see README)
    out = ROOT / "calibration" / "sample.toml"
    if out.exists():
        out.unlink()
    cal = Calibration(ati=ATI)
    raw = []
    for folder, _ in ft_refs:
        rec = load_recording(folder)
        raw.append(estimate_weight(read_wrench(rec.ft_file, rec.decoder, rec.base_id, ATI)).weight_kg)
    cal.ft = fit_ft(raw, [m for _, m in ft_refs])
    probe = AudioCalibration()

    def energies(folders):
        res = []
        for f in folders:
            rec = load_recording(f)
            x, fs = read_audio(rec.audio_file)
            res.append(excess_energy(x, fs, rec.tilt_s, probe, str(rec.audio_file)))
        return res

    cal.audio = fit_audio(energies(audio_refs["rigid"]), energies(audio_refs["loose"]), probe.band_hz)
    for section in ("ati", "ft", "audio"):
        save_section(out, cal, section)
    write_bag_twin(samples)
    print(f"wrote {len(BOXES)} sample recordings (and a ROS 2 bag twin of box3), {len(ft_refs) + 4} "
          f"references and {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
