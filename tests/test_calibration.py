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


def test_fit_ft_single_reference_fits_scale_only():
    fit = fit_ft([1.03], [1.0])
    assert fit.scale == pytest.approx(1 / 1.03) and fit.offset_kg == 0.0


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
