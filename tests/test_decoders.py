"""CAN log formats through python-can and the ATI / DBC decoders, against known wrenches."""

import numpy as np
import pytest

from hiddenprops.errors import CalibrationError
from hiddenprops.io import read_wrench
from hiddenprops.io.ati_sim import example_calibration
from hiddenprops.io.can import ati_messages, read_can_log, write_can_log
from hiddenprops.io.decoders import AtiCalibration, decode_ati

CAL = example_calibration()
# quantisation of the example calibration: about 0.01 N and 0.001 Nm per count (x matrix mixing)
FORCE_TOL, TORQUE_TOL = 0.03, 0.003


def known_wrench(n=50, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.004 + 100.0
    w = np.column_stack([rng.uniform(-60, 60, (n, 3)), rng.uniform(-3, 3, (n, 3))])
    return t, w


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".csv", ".trc"])
def test_ati_round_trip_every_python_can_format(tmp_path, suffix):
    t, w = known_wrench()
    path = tmp_path / f"ft{suffix}"
    write_can_log(path, ati_messages(t, w, CAL))
    series = read_wrench(path, "ati")
    assert len(series) == len(t)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)
    assert np.allclose(series.torque, w[:, 3:], atol=TORQUE_TOL)
    # timestamps survive (some formats store them relative to the start)
    assert np.allclose(np.diff(series.t), np.diff(t), atol=1e-4)


def test_matrix_from_the_log_beats_the_calibration_file(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL))
    wrong = AtiCalibration(CAL.matrix * 2, CAL.counts_per_force, CAL.counts_per_torque)
    series = read_wrench(tmp_path / "ft.log", "ati", ati=wrong)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_matrix_from_calibration_when_the_log_lacks_it(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL, include_calibration=False))
    with pytest.raises(CalibrationError, match="matrix"):
        read_wrench(tmp_path / "ft.log", "ati")
    series = read_wrench(tmp_path / "ft.log", "ati", ati=CAL)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_sg_bias_is_subtracted(tmp_path):
    t, w = known_wrench()
    bias = np.array([100, -50, 20, 0, 10, -30], dtype=float)
    biased = AtiCalibration(CAL.matrix, CAL.counts_per_force, CAL.counts_per_torque, bias)
    msgs = ati_messages(t, w, biased, include_calibration=False)
    series = decode_ati(msgs, "mem", calibration=biased)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_other_base_id(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL, base_id=0x31))
    series = read_wrench(tmp_path / "ft.log", "ati", base_id=0x31)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_dbc_decoder_matches_sample(samples):
    """box5 is a generic F/T sensor described by a DBC file (0.01 N, 0.001 Nm resolution)."""
    series = read_wrench(samples / "box5" / "ft.log", "dbc:ft.dbc", root=samples / "box5")
    assert len(series) > 1000
    assert np.all(np.diff(series.t) > 0)
    frames = read_can_log(samples / "box5" / "ft.log")
    assert len(frames) == 2 * len(series)  # one force and one torque frame per sample
