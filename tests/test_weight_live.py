"""The running weight estimate (Kalman filter over streaming F/T samples): it reaches the true
mass early in the hold, its reported uncertainty shrinks with the hold, a grasp transient or the
table is never reported as a hold, and record --live --until-std stops early on a simulated bus."""

from __future__ import annotations

import json
import uuid

import numpy as np
import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.errors import ParameterError
from hiddenprops.synthetic import synthesize_lift
from hiddenprops.weight_live import HoldWeightEstimator, estimate_stream


def _settled(mass):
    """When the synthetic lift's oscillation has decayed below the 0.3 N noise (s)."""
    return 2.1 + 0.3 * np.log(2 * (0.5 + mass / 4) / 0.3)


@pytest.mark.parametrize("mass", [0.1, 0.5, 2.0, 6.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_hold_estimate_reaches_10_g_within_0_3_s(mass, seed):
    series, truth = synthesize_lift(mass, fs=1000.0, noise_n=0.3, seed=seed)
    steps = estimate_stream(series.t, series.force)
    holds = [s for s in steps if s.phase == "hold"]
    assert holds, "no hold found"
    first = holds[0]
    assert first.t > 2.4  # not during the grasp or the lift (which ends at 2.4 s)
    # 0.3 s after the oscillation has settled the estimate is within 10 g and says so
    at = next(s for s in holds if s.t >= _settled(mass) + 0.3)
    assert abs(at.weight_kg - mass) <= 0.010 and at.std_kg <= 0.010, (at, mass)
    # and at the end of the hold (before the put-down at 4.8 s) within 5 g or 3.5 std, std shrinking
    end = [s for s in holds if s.t < 4.8][-1]
    assert abs(end.weight_kg - mass) <= max(0.005, 3.5 * end.std_kg) and end.std_kg < at.std_kg


def test_the_reported_std_matches_the_error_spread():
    errors, stds = [], []
    for seed in range(20):
        series, _ = synthesize_lift(1.0, fs=1000.0, noise_n=0.3, seed=100 + seed, put_down=False)
        steps = estimate_stream(series.t, series.force)
        end = [s for s in steps if s.phase == "hold"][-1]
        errors.append(end.weight_kg - 1.0)
        stds.append(end.std_kg)
    assert np.std(errors) < 3 * np.mean(stds)  # the estimate is not overconfident by more than 3x
    assert np.mean(stds) < 0.002


def test_no_hold_before_the_lift_or_on_the_table():
    series, _ = synthesize_lift(0.0, fs=1000.0, noise_n=0.3, seed=3)  # nothing is lifted
    assert not [s for s in estimate_stream(series.t, series.force) if s.phase == "hold"]


@pytest.mark.parametrize("seed", [100, 104, 106])
def test_a_grasp_at_twice_the_noise_is_not_a_hold(seed):
    # at 0.6 N noise the top of these lifts' grasp transient (1.0-1.4 s, on the table) passed the
    # still test and was reported as a hold of a few grams; the load never stays off the baseline
    # for AWAY_S during a grasp
    series, _ = synthesize_lift(2.0, fs=1000.0, noise_n=0.6, seed=seed)
    holds = [s for s in estimate_stream(series.t, series.force) if s.phase == "hold"]
    assert holds and holds[0].t > 2.4, holds[:1]


@pytest.mark.parametrize("noise,fs,tilt", [(0.3, 1000.0, 0.0), (0.3, 500.0, 0.0), (0.6, 1000.0, 0.0),
                                          (0.3, 1000.0, 25.0)])
def test_no_hold_sample_is_confidently_wrong(noise, fs, tilt):
    # every hold sample of lifts the estimator was not tuned on is within 10 g or 4 reported std
    # of the truth (the loosened still test's window trend counts in the std)
    for mass, seed in ((0.2, 214), (0.8, 200), (1.5, 211), (3.0, 214), (5.0, 216)):
        series, _ = synthesize_lift(mass, fs=fs, noise_n=noise, seed=seed, tilt_deg=tilt)
        for s in estimate_stream(series.t, series.force):
            if s.phase == "hold":
                err = abs(s.weight_kg - mass)
                assert err <= max(0.010, 4 * s.std_kg), (mass, seed, s)


def test_bad_samples_are_one_error():
    est = HoldWeightEstimator()
    est.update(0.0, [0.0, 0.0, -10.0])
    with pytest.raises(ParameterError, match="back in time"):
        est.update(-1.0, [0.0, 0.0, -10.0])
    with pytest.raises(ParameterError, match="not finite"):
        est.update(1.0, [np.nan, 0.0, -10.0])


def test_record_live_until_std_stops_early_and_measure_reads_the_log(tmp_path):
    out = tmp_path / "ft.log"
    channel = f"hp-live-{uuid.uuid4().hex[:8]}"
    result = CliRunner().invoke(main, ["record", "-i", "virtual", "-C", channel, "--simulate", "1.5",
                                       "--duration", "6", "--rate", "250", "-o", str(out), "--live",
                                       "--until-std", "0.005"])
    assert result.exit_code == 0, (result.output, result.exception)
    assert "stopped after" in result.stdout and "hold" in result.stderr
    stopped = float(result.stdout.split("stopped after ")[1].split(" s")[0])
    assert stopped < 4.0  # well before the 6 s it was asked for
    weight = float(result.stdout.split("weight ")[1].split(" ")[0])
    assert weight == pytest.approx(1.5, abs=0.03)  # uncalibrated: the tool and the sensor bias cancel
    (tmp_path / "recording.toml").write_text('box = "b"\n[ft]\nfile = "ft.log"\n')
    measured = CliRunner().invoke(main, ["measure", str(tmp_path), "--json"])
    assert measured.exit_code == 0, measured.output
    # the log ends about 0.4 s into the hold: the static-window method or, when that is too
    # short for it, the running estimate (with a warning) reads it
    assert json.loads(measured.stdout)[0]["weight_kg"] == pytest.approx(1.5, abs=0.03)


def test_measure_reads_a_hold_too_short_for_the_static_window(tmp_path):
    # a lift cut 0.3 s after its oscillation settled: the batch method needs 0.4 s of hold, the
    # running estimate has the weight to 10 g, and the warning says which method was used
    from hiddenprops.io.csv import write_ft_csv
    from hiddenprops.records import WrenchSeries

    series, _ = synthesize_lift(2.0, fs=1000.0, noise_n=0.3, seed=0)
    keep = series.t <= _settled(2.0) + 0.3
    write_ft_csv(tmp_path / "ft.csv", WrenchSeries(series.t[keep], series.force[keep],
                                                  series.torque[keep], "cut"))
    (tmp_path / "recording.toml").write_text('box = "b"\n[ft]\nfile = "ft.csv"\n')
    measured = CliRunner().invoke(main, ["measure", str(tmp_path), "--json"])
    assert measured.exit_code == 0, measured.output
    assert "too short for the static-window method" in measured.stderr
    assert json.loads(measured.stdout)[0]["weight_kg"] == pytest.approx(2.0, abs=0.010)


def test_until_std_needs_live(tmp_path):
    result = CliRunner().invoke(main, ["record", "-i", "virtual", "--simulate", "1", "-o",
                                       str(tmp_path / "x.log"), "--until-std", "0.01"])
    assert result.exit_code == 2 and "--until-std needs --live" in result.output
