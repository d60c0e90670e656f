"""The FFT filters of hiddenprops.filters against scipy.signal's Butterworth filters."""

import numpy as np
import pytest
from scipy.signal import butter, sosfilt, sosfiltfilt, sosfreqz

from hiddenprops.filters import butter_gain, fft_filter


@pytest.mark.parametrize("args", [(4, 10.0, 500.0, "lowpass"), (2, 3.0, 1000.0, "lowpass"),
                                  (8, (250.0, 5000.0), 16000.0, "bandpass"),
                                  (3, (300.0, 6000.0), 22050.0, "bandpass"),
                                  (4, 30.0, 1000.0, "highpass")])
def test_gain_is_scipys_magnitude_response(args):
    order, cutoff, fs, btype = args
    sos = butter(order, cutoff, btype=btype, fs=fs, output="sos")
    f, h = sosfreqz(sos, worN=4096, fs=fs)
    np.testing.assert_allclose(butter_gain(f, order, cutoff, fs, btype), np.abs(h), atol=1e-9)


def test_lowpass_power_2_is_sosfiltfilt():
    """A drifting force with a 1 Hz swing and noise: away from the ends the FFT filter and
    sosfiltfilt agree to 0.1 % of the signal's spread."""
    rng = np.random.default_rng(3)
    t = np.arange(4000) / 1000.0
    x = np.cumsum(rng.normal(size=(4000, 3)), axis=0) * 0.05 + 5 * np.sin(2 * np.pi * t)[:, None]
    ref = sosfiltfilt(butter(4, 10.0, btype="lowpass", fs=1000.0, output="sos"), x, axis=0)
    got = fft_filter(x, 1000.0, 4, 10.0, "lowpass", power=2)
    assert got.shape == x.shape
    mid = slice(200, -200)
    assert np.max(np.abs(got[mid] - ref[mid])) < 1e-3 * np.std(x)
    # a constant and a straight line pass a zero-phase low-pass unchanged, to the ends
    line = np.linspace(-2.0, 7.0, 500)
    np.testing.assert_allclose(fft_filter(line, 200.0, 4, 10.0, "lowpass", power=2), line, atol=1e-9)


def test_bandpass_energy_is_sosfilts():
    """White noise through the band-pass: the energy per channel matches sosfilt's within 1 %,
    and the energy in each part of the spectrum within 2 % or 0.1 % of the total (the stop bands
    hold about 1e-4 of it; only the phase differs)."""
    rng = np.random.default_rng(4)
    fs = 16000.0
    x = rng.normal(size=(64000, 2))
    ref = sosfilt(butter(8, (250.0, 5000.0), btype="bandpass", fs=fs, output="sos"), x, axis=0)
    got = fft_filter(x, fs, 8, (250.0, 5000.0), "bandpass")
    np.testing.assert_allclose((got ** 2).sum(axis=0), (ref ** 2).sum(axis=0), rtol=0.01)
    f = np.fft.rfftfreq(len(x), 1 / fs)
    for lo, hi in [(0, 200), (250, 2000), (2000, 5000), (6000, 8000)]:
        b = (f >= lo) & (f < hi)
        e_ref = (np.abs(np.fft.rfft(ref[:, 0])[b]) ** 2).sum()
        e_got = (np.abs(np.fft.rfft(got[:, 0])[b]) ** 2).sum()
        assert e_got == pytest.approx(e_ref, rel=0.02, abs=1e-3 * (np.abs(np.fft.rfft(ref[:, 0])) ** 2).sum())


def test_one_dimensional_and_axis():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(3, 2000))
    a = fft_filter(x, 500.0, 4, 20.0, "lowpass", axis=1)
    b = np.stack([fft_filter(row, 500.0, 4, 20.0, "lowpass") for row in x])
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_measure_does_not_import_scipy_signal(tmp_path):
    """scipy.signal takes 0.6 s to import: measure on the shipped 16 kHz samples must not need it."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    code = ("import sys\nfrom hiddenprops.cli import main\n"
            "try:\n    main(['measure', sys.argv[1], '-c', sys.argv[2], '--json'])\n"
            "except SystemExit:\n    pass\n"
            "print('scipy.signal' in sys.modules, 'can' in sys.modules, file=sys.stderr)\n")
    res = subprocess.run([sys.executable, "-c", code, str(root / "sample_recordings" / "box2"),
                          str(root / "calibration" / "sample.toml")], capture_output=True, text=True,
                         cwd=root)
    assert res.returncode == 0, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "False False"
