"""Stability from synthetic tilt audio whose content motion is known (0 = rigid, 1 = loose)."""

import numpy as np
import pytest

from hiddenprops.calibration import fit_audio
from hiddenprops.stability import (AudioCalibration, estimate_stability, excess_energy,
                                   stability_from_energy)
from hiddenprops.synthetic import synthesize_tilt

FS = 16000.0


@pytest.fixture(scope="module")
def calibration():
    """Fitted on reference tilts (seeds disjoint from the test boxes)."""
    rigid = [excess_energy(synthesize_tilt(0.0, fs=FS, tilt_s=(1.0, 4.0), seed=s)[0], FS)
             for s in (900, 901, 902)]
    loose = [excess_energy(synthesize_tilt(1.0, fs=FS, tilt_s=(1.0, 4.0), seed=s)[0], FS)
             for s in (910, 911, 912)]
    return fit_audio(rigid, loose, (300.0, 6000.0))


def stability(motion, cal, seed, **kw):
    kw.setdefault("tilt_s", (1.0, 4.0))
    fs = kw.pop("fs", FS)
    x, _ = synthesize_tilt(motion, fs=fs, seed=seed, **kw)
    return estimate_stability(x, fs, calibration=cal).stability


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_ranks_boxes_in_true_order_of_motion(calibration, seed):
    motions = [0.0, 0.1, 0.35, 1.0]
    s = [stability(m, calibration, seed * 10 + k) for k, m in enumerate(motions)]
    assert s == sorted(s, reverse=True), s
    assert s[0] >= 0.8
    assert s[-1] <= 0.3


@pytest.mark.parametrize("motor_level", [0.003, 0.006, 0.012])
def test_rigid_high_and_loose_low_whatever_the_motor_noise(calibration, motor_level):
    """The per-recording noise floor: over the 4x range of motor noise levels of the synthetic
    robot (0.003-0.012 rms), a louder motor must not make a rigid box look loose."""
    for seed in (21, 22):
        assert stability(0.0, calibration, seed, motor_level=motor_level) >= 0.8
        assert stability(1.0, calibration, seed + 100, motor_level=motor_level) <= 0.3


@pytest.mark.parametrize("fs,channels", [(44100.0, 2), (22050.0, 1), (16000.0, 2)])
def test_any_sample_rate_and_channel_count(calibration, fs, channels):
    rigid = stability(0.0, calibration, 31, fs=fs, channels=channels)
    loose = stability(1.0, calibration, 32, fs=fs, channels=channels)
    assert rigid >= 0.8 and loose <= 0.3


def test_mains_hum_is_rejected(calibration):
    quiet = stability(0.1, calibration, 41, hum_level=0.0)
    humming = stability(0.1, calibration, 41, hum_level=0.2)
    assert abs(quiet - humming) <= 0.05


def test_tilt_window_is_detected():
    x, truth = synthesize_tilt(0.3, fs=FS, tilt_s=(1.3, 4.1), duration_s=5.5, seed=51)
    ex = excess_energy(x, FS)
    assert ex.tilt_detected
    assert ex.tilt_s[0] == pytest.approx(1.3, abs=0.15)
    assert ex.tilt_s[1] == pytest.approx(4.1, abs=0.15)


def test_given_tilt_window_is_used():
    x, _ = synthesize_tilt(0.3, fs=FS, tilt_s=(1.0, 4.0), seed=52)
    ex = excess_energy(x, FS, tilt_s=(2.0, 3.0))
    assert ex.tilt_s == (2.0, 3.0) and not ex.tilt_detected


def test_rattles_outside_the_tilt_do_not_count():
    x, _ = synthesize_tilt(0.0, fs=FS, tilt_s=(1.0, 4.0), duration_s=6.0, seed=53)
    loud, _ = synthesize_tilt(1.0, fs=FS, tilt_s=(1.0, 4.0), duration_s=6.0, seed=54)
    mixed = x.copy()
    after = int(4.6 * FS)
    mixed[after:] += loud[int(2.0 * FS):int(2.0 * FS) + len(x) - after]  # rattle after the tilt
    e_clean = excess_energy(x, FS, tilt_s=(1.0, 4.0)).energy
    e_mixed = excess_energy(mixed, FS, tilt_s=(1.0, 4.0)).energy
    assert e_mixed == pytest.approx(e_clean, abs=1e-9)


def test_calibrated_noise_spectrum_is_used(calibration):
    """The calibrated motor spectrum is the envelope under a continuous rattle (the recording's own
    opened spectrum is used without one): the floors differ, the verdict does not."""
    assert len(calibration.noise_psd) > 10
    x, _ = synthesize_tilt(0.8, fs=FS, tilt_s=(1.0, 4.0), seed=61, rate_hz=320)
    with_spec = estimate_stability(x, FS, calibration=calibration).stability
    plain = AudioCalibration(calibration.excess_floor, calibration.excess_loud, calibration.band_hz)
    without = estimate_stability(x, FS, calibration=plain).stability
    assert with_spec != without            # the spectrum changes the floor estimate ...
    assert max(with_spec, without) < 0.1   # ... but not the verdict: the box is loose


def test_mapping_endpoints_and_monotonic():
    cal = AudioCalibration(excess_floor=1e-6, excess_loud=1e-3)
    assert stability_from_energy(0.0, cal) == 1.0
    # the straight part ends at 0.1, then an exponential tail: 0.1 / e at the loud reference E1
    x09 = np.expm1(0.9 * np.log1p(1e3)) * 1e-6
    assert stability_from_energy(x09, cal) == pytest.approx(0.1, abs=1e-9)
    assert stability_from_energy(1e-3, cal) == pytest.approx(0.1 / np.e, abs=1e-9)
    assert 0.0 < stability_from_energy(1.0, cal) < 1e-5
    es = np.logspace(-8, 0, 60)
    s = [stability_from_energy(e, cal) for e in es]
    assert all(a > b for a, b in zip(s, s[1:])) and s[-1] > 0  # strictly, also past E1


RATES = (0, 2, 5, 10, 20, 40, 80, 160, 320)


@pytest.mark.parametrize("which", ["built-in", "sample"])
def test_stability_falls_strictly_from_sparse_impacts_to_continuous_rattle(which):
    """Impact rates 0-320 per second, then band-limited hiss on top (granular contents), at three
    motor levels: the estimate falls strictly with the rate (mean of four boxes per rate, the same
    boxes at every rate: rate_hz keeps the contents' ring-down fixed), and every continuous rattle
    reads below every box that rattles 20 times a second or less."""
    from pathlib import Path

    from hiddenprops.calibration import load_calibration

    cal = None if which == "built-in" else load_calibration(
        Path(__file__).resolve().parents[1] / "calibration" / "sample.toml").audio
    for motor in (0.003, 0.006, 0.012):
        rows = []
        for seed in (1, 2, 3, 4):
            row = [estimate_stability(synthesize_tilt(0.8, seed=seed, motor_level=motor, rate_hz=r)[0],
                                      FS, calibration=cal).stability for r in RATES]
            row += [estimate_stability(synthesize_tilt(0.8, seed=seed, motor_level=motor, rate_hz=320,
                                                       hiss=h)[0], FS, calibration=cal).stability
                    for h in (0.02, 0.05)]
            rows.append(row)
            assert row[0] >= 0.95, row  # nothing moves: stable whatever the motor
            assert max(row[-5:]) < min(row[:5]), row  # no rise again at high rates
        mean = np.mean(rows, axis=0)
        assert all(a > b for a, b in zip(mean, mean[1:])), (motor, mean.round(4))


def test_stability_array_is_the_scalar_mapping():
    """The bootstrap's vectorised mapping gives stability_from_energy's value for every energy,
    on both sides of the soft end and past the loud reference."""
    from hiddenprops.stability import AudioCalibration, _stability_array, stability_from_energy

    cal = AudioCalibration()
    energies = np.concatenate([[0.0], np.geomspace(cal.excess_floor * 1e-3, cal.excess_loud * 100, 200)])
    want = [stability_from_energy(float(e), cal) for e in energies]
    np.testing.assert_allclose(_stability_array(energies, cal), want, rtol=1e-12, atol=1e-15)


# --- the fast paths of the analysis give the direct computation's numbers --------------------------

def test_running_median_is_the_edge_padded_sliding_median():
    """_running_median (np.partition) against np.median of the sliding window over an
    edge-padded copy, exactly, for odd windows shorter and longer than the signal."""
    from hiddenprops.stability import _running_median

    rng = np.random.default_rng(3)
    for n, k in ((40, 3), (40, 9), (301, 7), (5, 9)):
        g = rng.exponential(size=n)
        padded = np.pad(g, k // 2, mode="edge")
        direct = np.median(np.lib.stride_tricks.sliding_window_view(padded, k), axis=1)
        np.testing.assert_array_equal(_running_median(g, k), direct)


def test_band_power_is_the_full_spectrum_cut_to_the_band():
    """_frames_power with a band returns exactly the full spectrum's bins in that band."""
    from hiddenprops.stability import _frames_power

    rng = np.random.default_rng(4)
    for fs in (16000.0, 8000.0):
        x = rng.normal(size=(int(fs), 2))
        full, freqs, hop, frame = _frames_power(x, fs)
        cut, cut_freqs, hop2, frame2 = _frames_power(x, fs, (300.0, 6000.0))
        keep = (freqs >= 300.0) & (freqs <= 6000.0)
        np.testing.assert_array_equal(cut_freqs, freqs[keep])
        np.testing.assert_allclose(cut, full[:, :, keep], rtol=1e-12, atol=0)
        assert (hop, frame) == (hop2, frame2)


def test_bootstrap_std_matches_resampling_the_frames_directly():
    """The block bootstrap through cumulative sums equals drawing the frames themselves (blocks of
    BLOCK_S laid end to end, cut to the tilt's frame count) with the same random picks."""
    from hiddenprops import stability as S
    from hiddenprops.order_stats import uniform_indices

    rng = np.random.default_rng(5)
    for n in (37, 120, 301):
        frames = [rng.exponential(1e-6, size=n), rng.exponential(2e-6, size=n)]
        ex = S.ExcessEnergy(energy=0.0, per_channel=[0.0, 0.0], tilt_s=(1.0, 1.0 + n * 0.016),
                            tilt_detected=True, events=0, freq_hz=np.zeros(1), noise_psd=np.zeros(1),
                            frame_energy=frames)
        got = S._bootstrap_std(ex, None, seed=2)
        f = np.vstack(frames)
        block = max(1, min(n, int(round(S.BLOCK_S / 0.016))))
        k = int(np.ceil(n / block))
        starts = np.arange(0, n - block + 1)
        picks = starts[uniform_indices(2, (S.BOOTSTRAP, k), len(starts))]
        idx = (picks[:, :, None] + np.arange(block)[None, None, :]).reshape(S.BOOTSTRAP, -1)[:, :n]
        energy = f[:, idx].sum(axis=2).mean(axis=0)
        want = float(np.std(S._stability_array(np.maximum(energy, 0.0), None)))
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
        assert got > 0
