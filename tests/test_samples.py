"""The shipped sample recordings, measured with the shipped calibration, against their ground truth."""

import json

import pytest
from click.testing import CliRunner

from hiddenprops.cli import main


@pytest.fixture(scope="module")
def measured(request):
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    result = CliRunner().invoke(main, ["measure", str(root / "sample_recordings"), "--calibration",
                                       str(root / "calibration" / "sample.toml"), "--json"])
    assert result.exit_code == 0, result.output
    truth = json.loads((root / "sample_recordings" / "truth.json").read_text())
    return {o["box"]: o for o in json.loads(result.stdout)}, truth


def test_every_sample_is_measured(measured):
    obs, truth = measured
    assert sorted(obs) == sorted(truth)
    assert len(obs) >= 4


def test_json_has_the_documented_fields(measured):
    obs, truth = measured
    for box, o in obs.items():
        for key in ("box", "weight_kg", "weight_std_kg", "stability", "prompt", "size_m"):
            assert key in o
        assert o["size_m"] == pytest.approx(truth[box]["size_m"])
        assert o["prompt"].startswith(f"{box}: weight ")


def test_weights_match_truth(measured):
    obs, truth = measured
    for box, o in obs.items():
        m = truth[box]["mass_kg"]
        assert abs(o["weight_kg"] - m) <= max(0.01 * m, 0.010), box
        assert 0 < o["weight_std_kg"] < 0.01


def test_stability_ranks_like_content_motion(measured):
    obs, truth = measured
    by_motion = sorted(obs, key=lambda b: truth[b]["motion"])
    stabilities = [obs[b]["stability"] for b in by_motion]
    assert stabilities == sorted(stabilities, reverse=True)
    for box in obs:
        if truth[box]["motion"] == 0:
            assert obs[box]["stability"] >= 0.8
        if truth[box]["motion"] >= 0.9:
            assert obs[box]["stability"] <= 0.3


def test_table_output_lists_every_box(samples, sample_calibration):
    result = CliRunner().invoke(main, ["measure", str(samples), "-c", str(sample_calibration)])
    assert result.exit_code == 0
    for box in ("box1", "box2", "box3", "box4", "box5"):
        assert f"{box}: weight" in result.stdout


def test_calibration_reproduces_from_references(tmp_path, root):
    """`hiddenprops calibrate` on the shipped references gives the shipped calibration."""
    import tomllib

    refs = root / "calibration" / "references"
    out = tmp_path / "cal.toml"
    shipped = tomllib.loads((root / "calibration" / "sample.toml").read_text())
    out.write_text("[ati]\n" + "\n".join(
        f"{k} = {v!r}" for k, v in shipped["ati"].items()) + "\n")
    runner = CliRunner()
    args = ["calibrate", "ft", "-o", str(out)]
    for m in ("0.5", "1", "2", "5"):
        args += ["--ref", str(refs / f"mass_{m}kg"), m]
    r = runner.invoke(main, args)
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["calibrate", "audio", "-o", str(out),
                             "--rigid", str(refs / "rigid_1"), "--rigid", str(refs / "rigid_2"),
                             "--loose", str(refs / "loose_1"), "--loose", str(refs / "loose_2")])
    assert r.exit_code == 0, r.output
    mine = tomllib.loads(out.read_text())
    assert mine["ft"]["scale"] == pytest.approx(shipped["ft"]["scale"], rel=1e-9)
    assert mine["ft"]["scale"] == pytest.approx(1 / 1.03, rel=2e-3)  # the sensor reads 3 % high
    assert mine["audio"]["excess_loud"] == pytest.approx(shipped["audio"]["excess_loud"], rel=1e-9)
    assert mine["audio"]["excess_floor"] == pytest.approx(shipped["audio"]["excess_floor"], rel=1e-9)


def test_parallel_measure_gives_the_same_result(samples, sample_calibration):
    from hiddenprops.calibration import load_calibration
    from hiddenprops.recording import measure

    cal = load_calibration(sample_calibration)
    serial = [o.to_dict() for o in measure([samples], cal, jobs=1)]
    parallel = [o.to_dict() for o in measure([samples], cal, jobs=2)]
    assert serial == parallel


def test_parallel_measure_reports_the_failing_recording(tmp_path, samples):
    import shutil

    from hiddenprops.errors import RecordingError
    from hiddenprops.recording import measure

    for i in range(9):
        dst = tmp_path / f"r{i}"
        shutil.copytree(samples / "box3", dst)
        toml = dst / "recording.toml"
        toml.write_text(toml.read_text().replace('box = "box3"', f'box = "b{i}"'))
    (tmp_path / "r5" / "ft.csv").write_text("t,fx\n0,1\n")
    with pytest.raises(RecordingError, match=r"r5/ft.csv: header lacks column"):
        measure([tmp_path], jobs=2)
