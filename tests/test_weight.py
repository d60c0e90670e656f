"""Weight from synthetic lifts with known mass: noise 0.3 N, tool mass, sensor tilt, oscillation."""

import numpy as np
import pytest

from hiddenprops.errors import RecordingError
from hiddenprops.records import WrenchSeries
from hiddenprops.synthetic import synthesize_lift
from hiddenprops.weight import G, estimate_weight


def tolerance(mass):
    """The requirement: within 1 % or 10 g, whichever is larger."""
    return max(0.01 * mass, 0.010)


@pytest.mark.parametrize("mass", [0.1, 0.25, 0.8, 2.0, 3.5, 5.0])
@pytest.mark.parametrize("tilt", [0.0, 15.0, 30.0])
def test_weight_within_tolerance(mass, tilt):
    seed = int(mass * 100 + tilt)
    series, truth = synthesize_lift(mass, fs=250.0, tool_mass_kg=1.2, tilt_deg=tilt, noise_n=0.3,
                                    oscillation_n=2.0, seed=seed)
    w = estimate_weight(series)
    assert abs(w.weight_kg - mass) <= tolerance(mass)
    # the hold window lies inside the true static hold (not in the transient or the oscillation)
    assert w.hold_s[0] >= truth.hold_s[0] - 1.0
    assert w.hold_s[1] <= truth.hold_s[1] + 1e-9


@pytest.mark.parametrize("fs", [100.0, 1000.0])
def test_weight_other_sample_rates(fs):
    series, _ = synthesize_lift(1.7, fs=fs, tilt_deg=20.0, seed=3)
    assert abs(estimate_weight(series).weight_kg - 1.7) <= tolerance(1.7)


def test_heavy_tool_does_not_bias():
    series, _ = synthesize_lift(0.5, tool_mass_kg=4.0, tilt_deg=25.0, seed=11)
    assert abs(estimate_weight(series).weight_kg - 0.5) <= tolerance(0.5)


def test_reported_std_matches_spread():
    """The reported standard deviation is the real scatter of the estimate (within a factor 2)."""
    est, stds = [], []
    for seed in range(24):
        series, _ = synthesize_lift(2.0, seed=1000 + seed, tilt_deg=10.0)
        w = estimate_weight(series)
        est.append(w.weight_kg)
        stds.append(w.std_kg)
    spread = np.std(est, ddof=1)
    assert 0.5 < np.mean(stds) / spread < 2.0


def test_irregular_sampling_jitter():
    series, _ = synthesize_lift(1.2, fs=250.0, seed=5)
    rng = np.random.default_rng(0)
    t = series.t + rng.uniform(-0.3, 0.3, len(series.t)) / 250.0
    jittered = WrenchSeries(t, series.force, series.torque, "jitter")
    assert abs(estimate_weight(jittered).weight_kg - 1.2) <= tolerance(1.2)


def test_calibration_scale_and_offset_applied():
    series, _ = synthesize_lift(2.0, seed=8)
    raw = estimate_weight(series)
    cal = estimate_weight(series, scale=0.97, offset_kg=0.02)
    assert cal.weight_kg == pytest.approx(0.97 * raw.weight_kg + 0.02, rel=1e-9)
    assert cal.std_kg == pytest.approx(0.97 * raw.std_kg, rel=1e-9)


def test_delta_force_is_box_weight_vector():
    series, _ = synthesize_lift(3.0, tilt_deg=30.0, seed=9)
    w = estimate_weight(series)
    assert np.linalg.norm(w.delta_force_n) / G == pytest.approx(w.weight_kg, rel=1e-9)


def test_no_static_hold_is_an_error():
    t = np.arange(0, 6, 1 / 250)
    force = np.column_stack([np.sin(2 * np.pi * 1.3 * t) * 5, np.cos(2 * np.pi * 0.7 * t) * 5,
                             -12 + 3 * np.sin(2 * np.pi * 2.1 * t)])
    with pytest.raises(RecordingError, match="no static"):
        estimate_weight(WrenchSeries(t, force, np.zeros_like(force), "moving.csv"))


def test_never_lifted_is_an_error():
    series, _ = synthesize_lift(0.0, oscillation_n=0.0, seed=2)
    with pytest.raises(RecordingError, match="no static hold"):
        estimate_weight(series)
