"""Cached Butterworth designs (scipy.signal), shared by the weight and stability code.

Designing a filter costs more than running it on a short recording, and a batch uses the same few
designs over and over.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=32)
def _design(order: int, cutoff_hz: float | tuple[float, float], fs: float, btype: str) -> np.ndarray:
    from scipy.signal import butter

    return butter(order, cutoff_hz, btype=btype, fs=fs, output="sos")


def butter_sos(order: int, cutoff_hz: float | tuple[float, float], fs: float, btype: str) -> np.ndarray:
    """Second-order sections of a Butterworth filter (a fresh copy: scipy's filters need a
    writable array)."""
    return _design(order, cutoff_hz, fs, btype).copy()
