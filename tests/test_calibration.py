import numpy as np
import pytest

from hiddenprops.calibration import (Calibration, FtCalibration, fit_ft, load_calibration,
                                     save_section)
from hiddenprops.errors import CalibrationError
from hiddenprops.io.ati_sim import example_calibration


def test_fit_ft_recovers_scale_and_offset():
    known = np.array([0.2, 0.5, 1.0, 2.0, 5.0])
    rng = np.random.default_rng(0)
    raw = (known - 0.015) / 0.97 + rng.normal(0, 0.001, known.size)
    fit = fit_ft(raw.tolist(), known.tolist())
    assert fit.scale == pytest.approx(0.97, rel=5e-3)
    assert fit.offset_kg == pytest.approx(0.015, abs=3e-3)
    assert np.max(np.abs(fit.residuals_kg)) < 0.005


def test_fit_ft_needs_two_different_masses_from_different_recordings():
    with pytest.raises(CalibrationError, match="two different masses"):
        fit_ft([1.03], [1.0])
    with pytest.raises(CalibrationError, match="two different masses"):
        fit_ft([1.4, 0.8], [1.0, 1.0], ["a", "b"])  # both labelled 1 kg
    with pytest.raises(CalibrationError, match="same F/T reading"):
        fit_ft([1.03, 1.03], [1.0, 2.0], ["a", "b"])  # the same recording twice
    with pytest.raises(CalibrationError, match="a: the same reference"):
        fit_ft([1.03, 2.0], [1.0, 2.0], ["a", "a"])
    fit = fit_ft([1.03, 2.06], [1.0, 2.0])
    assert fit.scale == pytest.approx(1 / 1.03) and fit.offset_kg == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("wrong", [0, 2, 4])
def test_fit_ft_names_a_mislabelled_reference(wrong):
    """Five lifts, one labelled 3 % off its true mass: the fit is refused, naming that one."""
    true = np.array([0.5, 1.0, 2.0, 3.0, 5.0])
    rng = np.random.default_rng(1)
    raw = (true - 0.02) / 0.98 + rng.normal(0, 0.0005, true.size)  # 0.5 g sensor noise
    labels = true.copy()
    labels[wrong] *= 1.03
    names = [f"ref{i}" for i in range(5)]
    with pytest.raises(CalibrationError, match=f"ref{wrong}: labelled"):
        fit_ft(raw.tolist(), labels.tolist(), names)
    fit_ft(raw.tolist(), true.tolist(), names)  # the right labels fit


def test_fit_ft_refuses_three_standard_errors_on_a_good_sensor():
    """A residual of 1.2 % (under 2 %) is still refused when the other lifts agree to 1 g."""
    true = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    raw = (true - 0.02) / 0.98 + np.random.default_rng(2).normal(0, 0.001, true.size)
    labels = true.copy()
    labels[3] += 0.05  # 50 g on 4 kg
    with pytest.raises(CalibrationError, match="r3: labelled 4.05"):
        fit_ft(raw.tolist(), labels.tolist(), [f"r{i}" for i in range(6)])


def test_fit_ft_rejects_nonsense():
    with pytest.raises(CalibrationError):
        fit_ft([], [])
    with pytest.raises(CalibrationError):
        fit_ft([1.0], [-1.0])


def test_save_and_load_round_trip(tmp_path):
    cal = Calibration(ft=FtCalibration(0.98, 0.01, [0.001]), ati=example_calibration())
    path = tmp_path / "cal.toml"
    save_section(path, cal, "ft")
    save_section(path, cal, "ati")
    save_section(path, cal, "audio")
    back = load_calibration(path)
    assert back.ft.scale == 0.98 and back.ft.offset_kg == 0.01
    assert np.allclose(back.ati.matrix, cal.ati.matrix)
    assert back.audio.excess_floor == cal.audio.excess_floor
    assert back.source == str(path)


def test_defaults_without_file():
    cal = load_calibration(None)
    assert cal.ft.scale == 1.0 and cal.ati is None
