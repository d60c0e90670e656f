"""Synthetic recordings of simulated boxes (hiddenprops.sim.record) measured by `hiddenprops measure`."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.recording import load_recording, measure_recording
from hiddenprops.sim import record
from hiddenprops.sim.record import (TiltContacts, compare, record_scene, simulate_tilt, tilt_audio,
                                    write_recording)
from hiddenprops.sim.scene import Scene, SceneError, SimBox, SimObject, check_scene

# a 20 x 20 x 10 cm cavity (6 mm cardboard walls)
OUTER = (0.212, 0.212, 0.112)
FLOOR_Z = -0.05


def spheres_box() -> SimBox:
    """Four loose 3 cm steel spheres: roll as soon as the box tilts and hit the wall."""
    return SimBox("spheres", OUTER, 0.006, 690.0,
                  [SimObject("sphere", (0.03,) * 3, 7800.0, (x, y, FLOOR_Z + 0.015))
                   for x in (-0.05, 0.05) for y in (-0.05, 0.05)])


def plate_box() -> SimBox:
    """One flat aluminium plate (score 19/3) filling the floor, flush with the +x wall (the wall
    that goes down in the tilt): it has nowhere to slide."""
    return SimBox("plate", OUTER, 0.006, 690.0,
                  [SimObject("box", (0.19, 0.19, 0.03), 2700.0, (0.005, 0.0, FLOOR_Z + 0.015))])


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim_rec")
    boxes = [spheres_box(), plate_box()]
    check_scene(Scene(boxes))
    return boxes, [write_recording(b, out / b.name, seed=3) for b in boxes]


def test_recording_measures_the_true_weight(written):
    boxes, folders = written
    for box, folder in zip(boxes, folders):
        assert sorted(p.name for p in folder.iterdir()) == ["ft.log", "recording.toml", "tilt.wav",
                                                            "truth.json"]
        assert not folder.with_name(folder.name + ".partial").exists()
        rec = load_recording(folder)
        assert rec.box == box.name and rec.tilt_s == record.TILT_S
        obs = measure_recording(rec)
        assert abs(obs.weight_kg - box.weight_kg) <= max(0.01 * box.weight_kg, 0.010), box.name
        truth = json.loads((folder / "truth.json").read_text())
        assert truth["weight_kg"] == pytest.approx(box.weight_kg, abs=1e-6)
        assert truth["stability_score"] == pytest.approx(box.stability_score, abs=1e-6)
        assert len(truth["objects"]) == len(box.objects)


def test_cli_measures_a_written_folder(written):
    boxes, folders = written
    r = CliRunner().invoke(main, ["measure", str(folders[0]), "--json"])
    assert r.exit_code == 0, r.output
    obs = json.loads(r.output[r.output.index("["):])[0]
    assert obs["box"] == "spheres"
    assert abs(obs["weight_kg"] - boxes[0].weight_kg) <= max(0.01 * boxes[0].weight_kg, 0.010)


def test_loose_spheres_rattle_and_a_snug_plate_does_not(written):
    boxes, folders = written
    sph, plate = (json.loads((f / "truth.json").read_text()) for f in folders)
    # physics: the spheres roll about 7 cm each and hit the wall; the plate has nowhere to go
    assert sph["travel_m"] > 0.2 and plate["travel_m"] < 0.005
    assert sph["impulse_Ns"] > 3 * plate["impulse_Ns"]
    rows, rho = compare(boxes, folders)
    s_sph, s_plate = (r["stability"] for r in rows)
    # measured on 4 seeds x 3 audio seeds: spheres 0.40-0.62, plate 0.99-1.0
    assert s_plate > 0.9 and s_sph < 0.75
    assert rho == pytest.approx(1.0)  # spheres score 0, the plate 19/3
    assert [r["true_weight_kg"] for r in rows] == [b.weight_kg for b in boxes]


def test_gain_is_one_constant_and_the_audio_never_clips():
    quiet = TiltContacts(np.array([]), np.array([]), (1.0, 4.0), 5.0, 0.0)
    times = np.linspace(1.5, 3.5, 20)
    soft = TiltContacts(times, np.full(20, 0.01), (1.0, 4.0), 5.0, 0.0)
    loud = TiltContacts(times, np.full(20, 0.02), (1.0, 4.0), 5.0, 0.0)
    huge = TiltContacts(times, np.full(20, 50.0), (1.0, 4.0), 5.0, 0.0)
    a0, a1, a2, a3 = (tilt_audio(c, seed=1) for c in (quiet, soft, loud, huge))
    assert a0.shape == (80000, 2)
    # the rattle (audio minus background) doubles with the impulse, to within the soft limiter
    r1, r2 = np.abs(a1 - a0).max(), np.abs(a2 - a0).max()
    assert r2 / r1 == pytest.approx(2.0, rel=0.05)
    assert r1 == pytest.approx(0.01 * record.GAIN_FS_PER_NS, rel=0.2)
    assert np.abs(a3).max() <= record.LIMIT_FS


def test_refuses_to_overwrite_and_overwrites_when_asked(tmp_path):
    box = plate_box()
    folder = tmp_path / "plate"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    with pytest.raises(SceneError) as exc:
        write_recording(box, folder)
    msg = str(exc.value)
    assert str(folder) in msg and "\n" not in msg
    assert (folder / "notes.txt").read_text() == "keep me"
    assert not (tmp_path / "plate.partial").exists()
    (tmp_path / "plate.partial").mkdir()  # left by an interrupted run
    (tmp_path / "plate.partial" / "junk").write_text("x")
    [out] = record_scene(Scene([box]), tmp_path, overwrite=True)
    assert out == folder and not (folder / "notes.txt").exists() and (folder / "tilt.wav").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate"]


def test_an_interrupted_write_leaves_no_folder(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(record, "simulate_tilt", boom)
    with pytest.raises(KeyboardInterrupt):
        write_recording(plate_box(), tmp_path / "plate")
    assert list(tmp_path.iterdir()) == []


def test_sim_record_command(tmp_path):
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(Scene([plate_box()]).to_dict()))
    r = CliRunner().invoke(main, ["sim", "record", str(scene_file), "-o", str(tmp_path / "rec")])
    assert r.exit_code == 0, r.output
    assert "wrote 1 recordings" in r.output and "plate: weight" in r.output
    assert (tmp_path / "rec" / "plate" / "recording.toml").is_file()


def test_record_scene_rejects_a_box_name_that_is_not_a_folder_name(tmp_path):
    box = plate_box()
    box.name = "../escape"
    with pytest.raises(SceneError, match="folder name"):
        record_scene(Scene([box]), tmp_path)


def test_simulate_tilt_rejects_a_bad_window():
    with pytest.raises(SceneError, match="tilt_s"):
        simulate_tilt(plate_box(), tilt_s=(4.0, 1.0))


def test_importing_the_module_loads_no_pybullet():
    code = ("import sys, hiddenprops.sim.record\n"
            "print(sorted(m for m in ('pybullet', 'scipy', 'can', 'soundfile') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
