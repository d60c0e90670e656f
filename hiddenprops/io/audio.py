"""Contact-microphone audio through soundfile (WAV, FLAC, OGG, ... any sample rate)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RecordingError, first_line
from ._files import existing_file

#: a sample at or above this fraction of full scale counts as clipped
CLIP_LEVEL = 0.999
#: more than this fraction of clipped samples is an error
MAX_CLIPPED_FRACTION = 1e-3
#: peak amplitude (full scale = 1) below which a file counts as silent
SILENCE_PEAK = 1e-6


#: fewer samples than this (0.1 s at 16 kHz) cannot hold a tilt
MIN_SAMPLES = 1600


def read_audio(path: str | Path, max_channels: int = 2, warnings: list | None = None
               ) -> tuple[np.ndarray, float]:
    """Read an audio file as float64 samples in full-scale units.

    Returns ``(samples, sample_rate_hz)`` with ``samples`` of shape (n, channels).  A dead channel
    (silent or constant) or a clipped one is left out, with a one-line note appended to
    ``warnings``; the file is an error (:class:`RecordingError`) when it is missing, empty, not
    audio, too short, holds NaN or inf, has more than ``max_channels`` channels, or has no usable
    channel left.
    """
    import soundfile

    path = existing_file(path)
    try:
        data, fs = soundfile.read(str(path), dtype="float64", always_2d=True)
    except Exception as exc:  # soundfile.LibsndfileError, RuntimeError, TypeError
        msg = first_line(exc)
        raise RecordingError(f"{path}: not a readable audio file ({msg})") from None
    if data.shape[0] == 0:
        raise RecordingError(f"{path}: audio file holds no samples (truncated?)")
    if data.shape[0] < MIN_SAMPLES:
        raise RecordingError(f"{path}: audio holds only {data.shape[0]} sample"
                             f"{'' if data.shape[0] == 1 else 's'} ({data.shape[0] / fs:.3g} s); "
                             "a tilt recording lasts seconds (truncated?)")
    if data.shape[1] > max_channels:
        raise RecordingError(f"{path}: {data.shape[1]} channels; expected 1 or {max_channels} "
                             "(one contact microphone per finger)")
    return check_channels(data, str(path), warnings), float(fs)


def check_channels(data: np.ndarray, path: str, warnings: list | None = None) -> np.ndarray:
    """``data`` (n, channels) without its dead or clipped channels (a note for each in
    ``warnings``); RecordingError for NaN or inf, or when no usable channel is left."""
    if not np.all(np.isfinite(data)):
        raise RecordingError(f"{path}: audio holds NaN or inf samples")
    keep, problems = [], []
    for c in range(data.shape[1]):
        x = data[:, c]
        peak = float(np.max(np.abs(x)))
        spread = float(np.std(x))
        clipped = float(np.mean(np.abs(x) >= CLIP_LEVEL))
        if peak < SILENCE_PEAK or spread < SILENCE_PEAK:
            problems.append(f"channel {c + 1} is silent or constant (peak {peak:.1e}, spread {spread:.1e} of full "
                            "scale); is its microphone connected?")
        elif clipped > MAX_CLIPPED_FRACTION:
            problems.append(f"channel {c + 1} is clipped ({clipped:.2%} of samples at full scale); "
                            "lower the microphone gain")
        else:
            keep.append(c)
    if not keep:
        if len(problems) == 1:
            raise RecordingError(f"{path}: audio {problems[0].replace('channel 1 is', 'is', 1)}")
        raise RecordingError(f"{path}: no usable channel: " + "; ".join(problems))
    if problems:
        for p in problems:
            note = f"{path}: {p}; left out, stability from channel{'s' if len(keep) > 1 else ''} " \
                   f"{', '.join(str(c + 1) for c in keep)}"
            if warnings is not None:
                warnings.append(note)
        data = data[:, keep]
    return data


def write_audio(path: str | Path, samples: np.ndarray, sample_rate: float) -> None:
    """Write float samples (full scale = 1) as 16-bit PCM."""
    import soundfile

    soundfile.write(str(path), np.asarray(samples), int(sample_rate), subtype="PCM_16")
