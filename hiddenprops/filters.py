"""Butterworth filters for the weight and stability code, without ``scipy.signal``.

:func:`butter_gain` is the exact magnitude response of ``scipy.signal.butter``'s design, and
:func:`fft_filter` applies it in the frequency domain with numpy's FFT, zero-phase.
``hiddenprops measure`` uses these instead of ``sosfilt`` / ``sosfiltfilt``: importing
``scipy.signal`` takes 0.6 s (it loads scipy.stats, interpolate, optimize ...), three quarters of
a cold ``hiddenprops measure``, while the analysis needs only a magnitude response.
``fft_filter(x, fs, order, cutoff, btype, power=2)`` is ``sosfiltfilt`` (the filter run forwards
and backwards is its squared magnitude at zero phase); ``power=1`` has the energy per frequency
of ``sosfilt`` without its phase delay.  ``tests/test_filters.py`` checks both against scipy.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def butter_gain(freqs_hz: np.ndarray, order: int, cutoff_hz: float | tuple[float, float], fs: float,
                btype: str) -> np.ndarray:
    """Magnitude response |H(f)| of the digital Butterworth filter ``scipy.signal.butter(order,
    cutoff_hz, btype, fs=fs)`` (bilinear transform with pre-warped edges) at ``freqs_hz``.

    btype: "lowpass", "highpass" or "bandpass" (cutoff_hz = (low, high) in hertz; the digital
    order is then 2 x order, as in scipy)."""
    f = np.asarray(freqs_hz, dtype=float)
    nyq = fs / 2.0
    w = np.tan(np.pi * np.clip(f, 0.0, nyq * (1 - 1e-12)) / fs)  # pre-warped analog frequency
    with np.errstate(divide="ignore", invalid="ignore"):
        if btype == "lowpass":
            ratio = w / np.tan(np.pi * float(cutoff_hz) / fs)
        elif btype == "highpass":
            ratio = np.tan(np.pi * float(cutoff_hz) / fs) / w
        elif btype == "bandpass":
            lo, hi = (float(c) for c in cutoff_hz)
            wl, wh = np.tan(np.pi * lo / fs), np.tan(np.pi * hi / fs)
            ratio = (w ** 2 - wl * wh) / (w * (wh - wl))
        else:
            raise ValueError(f"unknown filter type {btype!r}")
    ratio = np.nan_to_num(np.abs(ratio), nan=np.inf, posinf=np.inf)
    gain = 1.0 / np.sqrt(1.0 + ratio ** (2 * order))
    gain[f >= nyq] = 0.0 if btype != "highpass" else 1.0
    return gain


def _fast_len(n: int) -> int:
    """The smallest 2^a 3^b 5^c at or above n (numpy's FFT is fastest on those lengths)."""
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


@lru_cache(maxsize=32)
def _fft_gain(m: int, fs: float, order: int, cutoff_hz, btype: str, power: int) -> np.ndarray:
    gain = butter_gain(np.fft.rfftfreq(m, 1.0 / fs), order, cutoff_hz, fs, btype) ** power
    gain.setflags(write=False)
    return gain


def fft_filter(x: np.ndarray, fs: float, order: int, cutoff_hz: float | tuple[float, float],
               btype: str, power: int = 1, axis: int = 0, padlen: int | None = None) -> np.ndarray:
    """``x`` filtered along ``axis`` by the Butterworth filter's magnitude response raised to
    ``power`` (1: the filter's energy response; 2: forwards and backwards, as ``sosfiltfilt``),
    at zero phase, through numpy's real FFT.

    The FFT filters a periodic signal, so the ends must not wrap into each other: the signal is
    extended at both ends by its odd reflection (``padlen`` samples; default: about two periods
    of the lowest cutoff, at least ``sosfiltfilt``'s 3 x (2 x sections + 1)), and the straight
    line from its first to its last sample is taken out before the FFT (a zero-phase low-pass
    passes a straight line unchanged, so it is added back; high- and band-pass filters remove
    it)."""
    x = np.asarray(x, dtype=float)
    x = np.moveaxis(x, axis, 0)
    n = x.shape[0]
    if isinstance(cutoff_hz, (list, np.ndarray)):
        cutoff_hz = tuple(float(c) for c in cutoff_hz)
    if n < 2:
        raise ValueError("fft_filter needs at least 2 samples")
    sections = order if btype == "bandpass" else (order + 1) // 2
    low = min(np.atleast_1d(np.asarray(cutoff_hz, dtype=float)))
    pad = max(3 * (2 * sections + 1), int(np.ceil(2 * fs / low))) if padlen is None else int(padlen)
    pad = min(pad, n - 1)
    if pad > 0:
        left = 2 * x[:1] - x[pad:0:-1]
        right = 2 * x[-1:] - x[-2:-pad - 2:-1]
        ext = np.concatenate([left, x, right])
    else:
        ext = x
    shape = (-1,) + (1,) * (ext.ndim - 1)
    ramp = np.linspace(0.0, 1.0, len(ext)).reshape(shape)
    line = ext[:1] + (ext[-1:] - ext[:1]) * ramp
    m = _fast_len(len(ext))
    spec = np.fft.rfft(ext - line, n=m, axis=0)
    spec *= _fft_gain(m, float(fs), order, cutoff_hz, btype, power).reshape(shape)
    y = np.fft.irfft(spec, n=m, axis=0)[:len(ext)]
    if btype == "lowpass":
        y += line
    return np.moveaxis(y[pad:pad + n], 0, axis)
