"""ROS 2 bags as recordings: the shipped bag twin of box3 measures exactly like its CSV/WAV
original; a bag is read from its folder, its .mcap or a .db3; other topics are ignored; bad bags
give one line naming the file."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.errors import RecordingError
from hiddenprops.io import read_ft_csv
from hiddenprops.io.ros2 import read_ros2_audio, read_ros2_wrench, write_ros2_bag
from hiddenprops.synthetic import synthesize_lift, synthesize_tilt

ROOT = Path(__file__).resolve().parents[1]
CAL = ROOT / "calibration" / "sample.toml"
TWIN = ROOT / "sample_recordings" / "bags" / "box3"


def measure(*paths):
    r = CliRunner().invoke(main, ["measure", *map(str, paths), "-c", str(CAL), "--json"])
    return r


def test_the_bag_twin_measures_like_its_original():
    r = measure(ROOT / "sample_recordings" / "box3", TWIN)
    assert r.exit_code == 0, r.output
    a, b = json.loads(r.stdout)
    assert b["box"] == "box3-bag"
    for key in ("weight_kg", "weight_std_kg", "stability", "stability_std"):
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12), key


def _bag(tmp_path, storage="mcap", **kw):
    series, _ = synthesize_lift(1.0, fs=200.0, seed=5)
    audio, _ = synthesize_tilt(0.4, fs=16000.0, seed=5)
    path = write_ros2_bag(tmp_path / f"bag_{storage}", wrench=series, audio=audio, storage=storage, **kw)
    return path, series, audio


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_folder_and_file_read_the_same(tmp_path, storage):
    path, series, audio = _bag(tmp_path, storage)
    files = list(path.glob("*.mcap")) + list(path.glob("*.db3"))
    assert len(files) == 1
    for where in (path, files[0]):
        w = read_ros2_wrench(where, "/ft_sensor/wrench")
        assert np.allclose(w.t, series.t, atol=1e-9) and np.allclose(w.force, series.force)
        x, fs = read_ros2_audio(where, "/audio/audio")
        assert fs == 16000.0 and x.shape == audio.shape
        assert np.max(np.abs(x - audio)) <= 1 / 32768 + 1e-12  # 16-bit PCM


def test_bad_bags_are_one_line(tmp_path):
    path, _, _ = _bag(tmp_path)
    with pytest.raises(RecordingError, match=r"bag_mcap: no topic '/wrench' in the bag \(topics: .*/ft_sensor/wrench"):
        read_ros2_wrench(path, "/wrench")
    with pytest.raises(RecordingError, match=r"topic '/audio/audio' is audio_common_msgs/msg/AudioDataStamped, not geometry"):
        read_ros2_wrench(path, "/audio/audio")
    with pytest.raises(RecordingError, match="no metadata.yaml"):
        read_ros2_wrench(tmp_path, "/ft_sensor/wrench")
    bad, _, _ = _bag(tmp_path / "b", info_fields={"channels": 3})
    with pytest.raises(RecordingError, match="AudioInfo disagrees with the data"):
        read_ros2_audio(bad, "/audio/audio")
    mp3, _, _ = _bag(tmp_path / "c", info_fields={"coding_format": "mp3"})
    with pytest.raises(RecordingError, match="only raw PCM"):
        read_ros2_audio(mp3, "/audio/audio")


def test_recording_toml_for_a_bag_and_its_errors(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(TWIN, rec)
    toml = (rec / "recording.toml").read_text()
    (rec / "recording.toml").write_text(toml.replace('topic = "/ft_sensor/wrench"', 'topic = "/nope"'))
    r = measure(rec)
    assert r.exit_code == 1 and "no topic '/nope'" in r.stderr and "Traceback" not in r.output
    (rec / "recording.toml").write_text(toml.replace('topic = "/ft_sensor/wrench"\n', ""))
    r = measure(rec)
    assert r.exit_code == 1 and "needs ft.topic" in r.stderr
