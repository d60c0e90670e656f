"""Contact-microphone audio through soundfile (WAV, FLAC, OGG, ... any sample rate)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RecordingError
from ._files import existing_file

#: a sample at or above this fraction of full scale counts as clipped
CLIP_LEVEL = 0.999
#: more than this fraction of clipped samples is an error
MAX_CLIPPED_FRACTION = 1e-3
#: peak amplitude (full scale = 1) below which a file counts as silent
SILENCE_PEAK = 1e-6


def read_audio(path: str | Path, max_channels: int = 2) -> tuple[np.ndarray, float]:
    """Read an audio file as float64 samples in full-scale units.

    Returns ``(samples, sample_rate_hz)`` with ``samples`` of shape (n, channels).  Raises
    :class:`RecordingError` for a missing, empty, non-audio, silent or clipped file, or one with more
    than ``max_channels`` channels.
    """
    import soundfile

    path = existing_file(path)
    try:
        data, fs = soundfile.read(str(path), dtype="float64", always_2d=True)
    except Exception as exc:  # soundfile.LibsndfileError, RuntimeError, TypeError
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RecordingError(f"{path}: not a readable audio file ({msg})") from None
    if data.shape[0] == 0:
        raise RecordingError(f"{path}: audio file holds no samples (truncated?)")
    if data.shape[1] > max_channels:
        raise RecordingError(f"{path}: {data.shape[1]} channels; expected 1 or {max_channels} "
                             "(one contact microphone per finger)")
    if not np.all(np.isfinite(data)):
        raise RecordingError(f"{path}: audio holds NaN or inf samples")
    peak = float(np.max(np.abs(data)))
    if peak < SILENCE_PEAK:
        raise RecordingError(f"{path}: audio is silent (peak {peak:.1e} of full scale); is the "
                             "microphone connected?")
    clipped = float(np.mean(np.abs(data) >= CLIP_LEVEL))
    if clipped > MAX_CLIPPED_FRACTION:
        raise RecordingError(f"{path}: audio is clipped ({clipped:.2%} of samples at full scale); "
                             "lower the microphone gain")
    return data, float(fs)


def write_audio(path: str | Path, samples: np.ndarray, sample_rate: float) -> None:
    """Write float samples (full scale = 1) as 16-bit PCM."""
    import soundfile

    soundfile.write(str(path), np.asarray(samples), int(sample_rate), subtype="PCM_16")
