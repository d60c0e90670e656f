"""Stability of a box's contents from contact-microphone audio recorded during a tilt.

Method (docs/sensing.md):

1. band-pass each channel (default 300-6000 Hz) to reject mains hum and low-frequency handling
   noise: the power of each short-time spectrum's bins in the band (step 3), weighted by the
   squared magnitude of an 8th-order Butterworth band-pass (:func:`hiddenprops.filters.butter_gain`).
   This is what filtering the audio first would give, less the Hann window's leakage from below
   the band (a tone 150-250 Hz below the band edge leaks 57-63 dB down), without filtering the
   whole recording;
2. find the tilt window (given, or detected as the longest stretch where the motor noise lifts the
   band level 6 dB above the recording's quiet level);
3. short-time power spectra (Hann, 32 ms frames, 50 % overlap) inside the window;
4. the stationary noise of *this* recording: its spectral shape is the per-bin median of the
   level-normalised spectra (or, with a calibration, the calibrated motor-noise spectrum scaled to
   this recording), and its level per frame a running median (0.12 s) of the whitened frame level,
   which follows the motor speed while one impact does not move it (rattles are sparse);
5. per frame, the band energy above that spectrum (spectral subtraction); an event starts at a frame
   whose whitened level is GATE_SIGMA robust standard deviations above the floor and extends over
   neighbouring frames above EXTEND_SIGMA (hysteresis); the excess energy of event frames is
   accumulated (full-scale^2 * s), then averaged over the channels;
6. stability = 1 - log(1 + E/E0) / log(1 + E1/E0), clipped to [0, 1], with E0 (rigid box) and E1
   (loose spheres) from ``hiddenprops calibrate audio``.  1 = nothing moves inside.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, RecordingError
from .order_stats import median, percentile, row_medians, uniform_indices
from .records import StabilityEstimate


@dataclass
class AudioCalibration:
    """Normalisation of accumulated excess energy to stability, and the motor-noise spectrum.

    excess_floor: E0, energy of a rigid box's tilt (full-scale^2 * s).  excess_loud: E1, energy of a
    box of loose spheres.  band_hz: band-pass edges in hertz.  noise_freq_hz / noise_psd: the motor
    and handling noise power spectral density (full-scale^2 / Hz) seen with rigid boxes; empty = use
    the recording's own spectrum only.
    """

    excess_floor: float = 1e-5
    excess_loud: float = 1e-1
    band_hz: tuple[float, float] = (300.0, 6000.0)
    noise_freq_hz: list[float] = field(default_factory=list)
    noise_psd: list[float] = field(default_factory=list)
    #: median tilt duration of the reference recordings (s); None for the built-in defaults
    tilt_duration_s: float | None = None

    def __post_init__(self) -> None:
        if not (self.excess_floor > 0 and self.excess_loud > self.excess_floor):
            raise ParameterError("audio calibration needs 0 < excess_floor < excess_loud")
        lo, hi = self.band_hz
        if not 0 < lo < hi:
            raise ParameterError(f"band_hz must be 0 < low < high, got {self.band_hz}")
        if len(self.noise_freq_hz) != len(self.noise_psd):
            raise ParameterError("noise_freq_hz and noise_psd must have the same length")
        if self.tilt_duration_s is not None and not self.tilt_duration_s > 0:
            raise ParameterError(f"tilt_duration_s must be positive, got {self.tilt_duration_s}")


FRAME_S = 0.032
#: Butterworth band-pass order (8: handling noise at 90 Hz is 80 dB down at a 300 Hz edge)
BAND_ORDER = 8
#: an event starts where a frame's whitened level is GATE_SIGMA robust deviations above the floor,
#: and extends over neighbouring frames above EXTEND_SIGMA (hysteresis, as in edge detection)
GATE_SIGMA = 6.0
EXTEND_SIGMA = 2.0
#: motor on = band level this many times (power) above the quiet level
TILT_CONTRAST = 4.0
#: the noise level is a running median of per-frame levels over LEVEL_WINDOW_S seconds
LEVEL_WINDOW_S = 0.12
#: audio above this rate is resampled to it before the analysis (the band ends at 6 kHz), so the
#: frames, the bins and the statistics are the same whatever rate the microphones ran at
ANALYSIS_RATE = 16000.0
#: a tilt window shorter than this (s), or than TILT_FRACTION of the calibration's reference
#: tilts, is damaged audio, not a measurement (unless allow_short)
MIN_TILT_S = 1.0
TILT_FRACTION = 0.8
#: continuous content: bins whose stationary level is CONTENT_RATIO (power) above the motor's
#: envelope over at least CONTENT_MIN_HZ; the envelope is an opening over OPENING_OCTAVES (or the
#: calibrated motor spectrum scaled by the REFERENCE_PERCENTILE of the ratio); at most
#: 1 - MIN_REFERENCE_FRACTION of the band counts as content (the rest sets the motor level)
CONTENT_RATIO = 2.0
CONTENT_MIN_HZ = 200.0
OPENING_OCTAVES = 3.5
REFERENCE_PERCENTILE = 25.0
MIN_REFERENCE_FRACTION = 0.15
#: content is looked for from EDGE_FACTOR times the low band edge to the high edge / EDGE_FACTOR
EDGE_FACTOR = 1.5
#: bootstrap resamples and block length (s) for the stability's standard deviation
BOOTSTRAP = 200
BLOCK_S = 0.25


@dataclass
class ExcessEnergy:
    """Result of :func:`excess_energy` (per recording)."""

    energy: float               # mean over channels, full-scale^2 * s
    per_channel: list[float]
    tilt_s: tuple[float, float]
    tilt_detected: bool
    events: int
    freq_hz: np.ndarray         # band bins
    noise_psd: np.ndarray       # this recording's stationary noise PSD, mean over channels
    #: per channel: (per-frame excess energy of the gated frames, full-scale^2 * s; 0 elsewhere)
    frame_energy: list = field(default_factory=list)
    warnings: list = field(default_factory=list)


def _frames_power(x: np.ndarray, fs: float, band_hz: tuple[float, float] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """One-sided power per bin (sum over bins = frame mean square) of Hann frames of each channel
    of x (n, channels): (channels, frames, bins), bin frequencies, hop and frame length (s).
    With ``band_hz`` (low, high) only the bins in that band are returned (the power of the
    others is never formed: most of an analysis frame's bins lie outside the band)."""
    nfft = 1 << max(6, int(round(np.log2(FRAME_S * fs))))
    hop = nfft // 2
    if len(x) < nfft:
        raise RecordingError("audio shorter than one analysis frame")
    xt = np.ascontiguousarray(x.T)  # (ch, n): each frame contiguous in memory
    frames = np.lib.stride_tricks.sliding_window_view(xt, nfft, axis=1)[:, ::hop]  # (ch, frames, nfft)
    win = np.hanning(nfft)
    # unit mean-square window, with the one-sided power scale 2 / nfft^2 folded in (sqrt)
    win = win * (np.sqrt(2.0) / nfft / np.sqrt(np.mean(win ** 2)))
    spec = np.fft.rfft(frames * win, axis=-1)
    freqs = np.fft.rfftfreq(nfft, 1.0 / fs)
    if band_hz is not None:
        keep = (freqs >= band_hz[0]) & (freqs <= band_hz[1])
        lo_bin, hi_bin = (int(np.argmax(keep)), int(len(keep) - np.argmax(keep[::-1]))) if keep.any() else (0, 0)
        spec, freqs = spec[..., lo_bin:hi_bin], freqs[lo_bin:hi_bin]
    else:
        lo_bin = 0
    power = spec.real ** 2 + spec.imag ** 2
    if lo_bin == 0 and power.shape[-1]:
        power[..., 0] /= 2
    return power, freqs, hop / fs, nfft / fs


def _running_median(g: np.ndarray, k: int) -> np.ndarray:
    """Median of ``g`` over a centred window of ``k`` samples, the ends padded with the edge
    values.  For odd ``k`` (every caller) the median is the middle order statistic, which
    np.partition finds without sorting each window (and without importing scipy.ndimage, 0.16 s
    of a cold start)."""
    g = np.asarray(g, dtype=float)
    windows = np.lib.stride_tricks.sliding_window_view(np.pad(g, k // 2, mode="edge"), k)
    if k % 2 == 0:
        return np.median(windows, axis=1)
    return np.partition(windows, k // 2, axis=1)[:, k // 2]


def detect_tilt(band_power: np.ndarray, hop_s: float, frame_s: float) -> tuple[float, float] | None:
    """Tilt window (s) from per-frame band power: the longest stretch where the median-smoothed
    level is ``TILT_CONTRAST`` times the quiet level.  None when there is no such contrast."""
    n = len(band_power)
    k = max(1, int(round(0.25 / hop_s)) | 1)
    if n > k:
        smooth = _running_median(band_power, k)
    else:
        smooth = band_power
    quiet = percentile(smooth, 5)
    active = smooth > TILT_CONTRAST * max(quiet, 1e-20)
    if not active.any() or active.all():
        return None
    gap = int(round(0.3 / hop_s))
    idx = np.nonzero(active)[0]
    runs = [[idx[0], idx[0]]]
    for i in idx[1:]:
        if i - runs[-1][1] <= gap:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    a, b = max(runs, key=lambda r: r[1] - r[0])
    if (b - a + 1) * hop_s < 0.5:
        return None
    return a * hop_s, b * hop_s + frame_s


def _hysteresis(core: np.ndarray, weak: np.ndarray) -> np.ndarray:
    """Frames in runs of ``weak`` that contain at least one ``core`` frame."""
    weak = weak | core
    edges = np.diff(np.concatenate([[0], weak.astype(int), [0]]))
    out = np.zeros_like(weak)
    for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
        if core[a:b].any():
            out[a:b] = True
    return out


def _noise_level(g: np.ndarray, hop_s: float) -> np.ndarray:
    """Running median of the per-frame whitened level ``g`` over LEVEL_WINDOW_S seconds: follows the
    motor speed, and an impact (one or two frames) does not move it."""
    k = max(3, int(round(LEVEL_WINDOW_S / hop_s)) | 1)
    if len(g) <= k:
        return np.full_like(g, median(g))
    return _running_median(g, k)


def excess_energy(samples: np.ndarray, fs: float, tilt_s: tuple[float, float] | None = None,
                  calibration: AudioCalibration | None = None, source: str = "",
                  allow_short: bool = False) -> ExcessEnergy:
    """Accumulated content-motion energy above the stationary noise floor during the tilt.

    samples: (n,) or (n, channels) full-scale float audio.  fs: sample rate in hertz (above
    :data:`ANALYSIS_RATE` it is resampled to it first).  tilt_s: (start, end) seconds, or None to
    detect it.  A tilt window that is too short (under :data:`MIN_TILT_S`, under
    :data:`TILT_FRACTION` of the calibration's reference tilts, running past the end of the audio,
    or still going when the audio ends) is a :class:`RecordingError` unless ``allow_short``.
    Returns an :class:`ExcessEnergy`.
    """
    from .filters import butter_gain

    cal = calibration or AudioCalibration()
    x = np.asarray(samples, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if not np.all(np.isfinite(x)):
        raise RecordingError(f"{source}: audio holds NaN or inf samples")
    x, fs = resample_for_analysis(x, float(fs))
    lo, hi = cal.band_hz
    hi = min(hi, 0.45 * fs)
    if hi <= 1.5 * lo:
        raise RecordingError(f"{source}: sample rate {fs:g} Hz is too low for the "
                             f"{lo:g}-{cal.band_hz[1]:g} Hz band")
    try:
        power, freqs, hop_s, frame_s = _frames_power(x, fs, (lo, hi))
    except RecordingError as exc:
        raise RecordingError(f"{source}: {exc}") from None
    # the band-pass, as a weight per frequency bin of each frame: |H(f)|^2 of the Butterworth
    gain2 = butter_gain(freqs, BAND_ORDER, (float(lo), float(hi)), float(fs), "bandpass") ** 2
    duration = len(x) / fs
    level = np.mean(power @ gain2, axis=0)  # band power per frame, mean over channels
    detected = tilt_s is None
    if tilt_s is None:
        found = detect_tilt(level, hop_s, frame_s)
        tilt = found if found is not None else (0.0, duration)
        detected = found is not None
    else:
        tilt = (float(tilt_s[0]), float(tilt_s[1]))
        if not 0 <= tilt[0] < tilt[1]:
            raise RecordingError(f"{source}: tilt_s must be [start, end] with 0 <= start < end")
        if tilt[0] >= duration:
            raise RecordingError(f"{source}: tilt_s starts at {tilt[0]:g} s but the audio lasts "
                                 f"{duration:.2f} s")
    short = _short_tilt(tilt, detected, level, hop_s, frame_s, duration, tilt_s is not None, cal)
    warnings = []
    if short:
        if not allow_short:
            raise RecordingError(f"{source}: {short} (use --allow-short to measure it anyway)")
        warnings.append(f"{source}: {short}; measured anyway (--allow-short)")
    starts = np.arange(len(level)) * hop_s
    sel = (starts >= tilt[0]) & (starts + frame_s <= tilt[1] + 1e-9)
    if sel.sum() < 10:
        raise RecordingError(f"{source}: tilt window {tilt[0]:.2f}-{tilt[1]:.2f} s is too short "
                             "to analyse")
    df = freqs[1] - freqs[0] if len(freqs) > 1 else fs / 2
    cal_psd = None
    if cal.noise_psd:
        cal_psd = np.interp(freqs, cal.noise_freq_hz, cal.noise_psd)
        cal_psd = np.maximum(cal_psd, 1e-30)
    energies, noise, per_frame = [], [], []
    events = 0
    for p in power:
        p = p[sel] * gain2  # the band-passed spectra of the tilt's frames
        # spectral shape of the stationary noise: per-bin median of the level-normalised spectra
        # (the motor level follows the joint speed), as a mean (/ ln 2 for exponential bins)
        frame_total = p.sum(axis=1)
        total = _noise_level(frame_total, hop_s)
        per_bin = np.ascontiguousarray((p / total[:, None]).T)  # (bins, frames): a bin a row
        stationary = np.maximum(row_medians(per_bin) / np.log(2) * median(total), 1e-30)
        # the motor's own spectrum: the calibrated one scaled to this recording through its
        # lower bins, or the recording's spectrum with broad bumps opened away
        if cal_psd is not None:
            ratio = stationary / (cal_psd * df)
            envelope = cal_psd * df * percentile(ratio, REFERENCE_PERCENTILE)
        else:
            envelope = _opening(stationary, freqs)
        content = _content_bins(stationary, envelope, freqs)
        # inside the band where contents ring continuously the floor is the motor's envelope;
        # elsewhere the recording's stationary spectrum (motor tones included)
        shape = np.where(content, np.minimum(envelope, stationary), stationary)
        shape = np.maximum(shape, 1e-30)
        ref = ~content  # bins the contents' noise cannot raise: the level comes from them
        # whitened levels as products with the inverse shape (no frames x bins temporaries)
        inverse = 1.0 / shape
        g_ref = p @ np.where(ref, inverse, 0.0) / ref.sum()
        level = _noise_level(g_ref, hop_s)
        g = p @ inverse / len(shape)             # whitened level of each frame
        d = g / np.maximum(level, 1e-30) - 1.0   # relative excess, ~0 for motor noise alone
        if content.any():
            # the spread of the whole band's statistic, from the reference bins (fewer bins
            # average less: scale by the square root of the counts)
            d_ref = g_ref / np.maximum(level, 1e-30) - 1.0
            med = median(d_ref)
            sigma = max(1.4826 * median(np.abs(d_ref - med)) * np.sqrt(ref.sum() / ref.size), 1e-3)
        else:
            med = median(d)
            sigma = max(1.4826 * median(np.abs(d - med)), 1e-3)
        # the floor is level (per frame) x shape (per bin): its sums over bins are level x sums
        shape_content, shape_ref = float(shape[content].sum()), float(shape[ref].sum())
        e = frame_total - level * (shape_content + shape_ref)
        gated = _hysteresis(d > med + GATE_SIGMA * sigma, d > med + EXTEND_SIGMA * sigma) & (e > 0)
        # sparse impacts: the energy of the event frames (low variance); a dense rattle raises
        # every frame, so the signed excess of all frames over the floor counts it (the floor
        # does not follow the contents: its level comes from the reference bins)
        frames_gated = np.where(gated, e, 0.0) * hop_s
        p_content = p @ content.astype(float)
        frames_dense = (p_content - level * shape_content) * hop_s + \
            np.where(gated, frame_total - p_content - level * shape_ref, 0.0) * hop_s
        use = frames_dense if content.any() and frames_dense.sum() > frames_gated.sum() else frames_gated
        energies.append(float(max(use.sum(), 0.0)))
        per_frame.append(use)
        events += int(np.sum(np.diff(np.concatenate([[0], gated.astype(int)])) == 1))
        # the per-bin median of the floor over frames: level * shape, shape fixed per bin
        noise.append(shape * median(level) / df)
    return ExcessEnergy(
        energy=float(np.mean(energies)), per_channel=energies, tilt_s=tilt, tilt_detected=detected,
        events=events, freq_hz=freqs, noise_psd=np.mean(noise, axis=0), frame_energy=per_frame,
        warnings=warnings)


def _opening(spectrum: np.ndarray, freqs: np.ndarray) -> np.ndarray:
    """Morphological opening (a running minimum, then a running maximum) of ``spectrum`` over
    windows of OPENING_OCTAVES on a log-frequency axis: bumps narrower than that are removed,
    slopes and cliffs (the motor's band edges) are kept."""
    f = np.maximum(freqs, 1.0)
    half = 2.0 ** (OPENING_OCTAVES / 2)
    lo = np.searchsorted(f, f / half, side="left")
    hi = np.searchsorted(f, f * half, side="right")
    eroded = np.array([spectrum[a:b].min() for a, b in zip(lo, hi)])
    return np.array([eroded[a:b].max() for a, b in zip(lo, hi)])


def _content_bins(stationary: np.ndarray, envelope: np.ndarray, freqs: np.ndarray) -> np.ndarray:
    """Bins where the recording's stationary spectrum stands CONTENT_RATIO above the motor's
    envelope over at least CONTENT_MIN_HZ: contents that ring all through the tilt (continuous
    rattle, granular hiss).  Narrower peaks are motor tones and stay in the floor."""
    raised = stationary > CONTENT_RATIO * envelope
    # near the band edges the band-pass roll-off bends the spectrum: no content detected there
    raised &= (freqs >= freqs[0] * EDGE_FACTOR) & (freqs <= freqs[-1] / EDGE_FACTOR)
    out = np.zeros_like(raised)
    df = freqs[1] - freqs[0] if len(freqs) > 1 else 1.0
    edges = np.diff(np.concatenate([[0], raised.astype(int), [0]]))
    for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
        if (b - a) * df >= CONTENT_MIN_HZ:
            out[a:b] = True
    keep = int(np.ceil(MIN_REFERENCE_FRACTION * len(out)))
    if (~out).sum() < keep:  # the level needs reference bins: the least raised ones
        ratio = stationary / envelope
        out[np.argsort(ratio)[:keep]] = False
    return out


def resample_for_analysis(x: np.ndarray, fs: float) -> tuple[np.ndarray, float]:
    """(samples, rate): audio above :data:`ANALYSIS_RATE` resampled to it (polyphase, with its
    anti-alias filter); lower rates unchanged."""
    if fs <= ANALYSIS_RATE * 1.0001:
        return x, fs
    from fractions import Fraction

    from scipy.signal import resample_poly

    ratio = Fraction(ANALYSIS_RATE / fs).limit_denominator(2000)
    y = resample_poly(x, ratio.numerator, ratio.denominator, axis=0)
    return y, fs * ratio.numerator / ratio.denominator


def _short_tilt(tilt, detected, level, hop_s, frame_s, duration, given, cal) -> str:
    """Why the tilt window cannot be a whole tilt ("" when it can)."""
    length = min(tilt[1], duration) - tilt[0]
    if given and tilt[1] > duration + frame_s:
        return (f"the audio ends at {duration:.2f} s, before the end of the tilt "
                f"({tilt[1]:g} s in recording.toml): truncated?")
    if detected and tilt[1] >= duration - 2 * hop_s and level[-1] > TILT_CONTRAST * percentile(level, 5):
        return f"the motor is still running when the audio ends at {duration:.2f} s: truncated?"
    need = MIN_TILT_S
    what = f"{MIN_TILT_S:g} s"
    if cal.tilt_duration_s is not None and TILT_FRACTION * cal.tilt_duration_s > need:
        need = TILT_FRACTION * cal.tilt_duration_s
        what = f"the calibration's {cal.tilt_duration_s:.2f} s reference tilts"
    if length < need:
        return f"the tilt window lasts {length:.2f} s, shorter than {what}"
    return ""


def _bootstrap_std(ex: ExcessEnergy, calibration, seed: int = 0) -> float:
    """Standard deviation of the stability over a block bootstrap of the tilt's frames."""
    if not ex.frame_energy or len(ex.frame_energy[0]) == 0:
        return 0.0
    frames = np.vstack(ex.frame_energy)  # (channels, frames)
    n = frames.shape[1]
    hop = (ex.tilt_s[1] - ex.tilt_s[0]) / max(n, 1)
    block = max(1, min(n, int(round(BLOCK_S / max(hop, 1e-9)))))
    starts = np.arange(0, n - block + 1)
    k = int(np.ceil(n / block))
    picks = starts[uniform_indices(seed, (BOOTSTRAP, k), len(starts))]
    # each resample is k blocks laid end to end and cut to n frames: k - 1 whole blocks and the
    # first ``last`` frames of the k-th, summed through the cumulative sum of each channel
    last = n - (k - 1) * block
    csum = np.concatenate([np.zeros((frames.shape[0], 1)), np.cumsum(frames, axis=1)], axis=1)
    whole = (csum[:, picks[:, :-1] + block] - csum[:, picks[:, :-1]]).sum(axis=2)
    part = csum[:, picks[:, -1] + last] - csum[:, picks[:, -1]]
    energy = (whole + part).mean(axis=0)  # (BOOTSTRAP,)
    return float(np.std(_stability_array(np.maximum(energy, 0.0), calibration)))


#: the last SOFT_END of the scale bends into an exponential tail instead of clipping at 0
SOFT_END = 0.1


def stability_from_energy(energy: float, calibration: AudioCalibration | None = None) -> float:
    """Map accumulated excess energy E (full-scale^2 * s) to (0, 1], 1 = nothing moves:
    ``1 - x`` with ``x = log(1 + E/E0) / log(1 + E1/E0)`` down to 0.1, then an exponential tail
    ``0.1 exp(-(x - 0.9) / 0.1)`` (0.037 at the loose-sphere reference E1), so it falls strictly
    with the energy over any range."""
    cal = calibration or AudioCalibration()
    if energy < 0 or not np.isfinite(energy):
        raise ParameterError(f"excess energy must be finite and >= 0, got {energy}")
    e0, e1 = cal.excess_floor, cal.excess_loud
    x = np.log1p(energy / e0) / np.log1p(e1 / e0)
    if x <= 1.0 - SOFT_END:
        return float(1.0 - x)
    # past the loud end the value keeps falling towards 0 without reaching it, so a box that
    # rattles more than the loose-sphere reference still reads less stable than one that rattles
    # like it (continuous with the straight part, and with its slope)
    return float(SOFT_END * np.exp(-(x - (1.0 - SOFT_END)) / SOFT_END))


def _stability_array(energy: np.ndarray, calibration: AudioCalibration | None = None) -> np.ndarray:
    """:func:`stability_from_energy` of every value of ``energy`` (finite, >= 0) at once."""
    cal = calibration or AudioCalibration()
    x = np.log1p(energy / cal.excess_floor) / np.log1p(cal.excess_loud / cal.excess_floor)
    tail = SOFT_END * np.exp(-(np.maximum(x, 1.0 - SOFT_END) - (1.0 - SOFT_END)) / SOFT_END)
    return np.where(x <= 1.0 - SOFT_END, 1.0 - x, tail)


def estimate_stability(samples: np.ndarray, fs: float, tilt_s: tuple[float, float] | None = None,
                       calibration: AudioCalibration | None = None, source: str = "",
                       allow_short: bool = False) -> StabilityEstimate:
    """Stability in [0, 1] of the box whose tilt audio is ``samples`` (see module docstring), with
    its standard deviation from a block bootstrap of the tilt's frames."""
    ex = excess_energy(samples, fs, tilt_s, calibration, source, allow_short)
    return StabilityEstimate(stability=stability_from_energy(ex.energy, calibration),
                             excess_energy=ex.energy, tilt_s=ex.tilt_s, events=ex.events,
                             std=_bootstrap_std(ex, calibration), warnings=list(ex.warnings))
