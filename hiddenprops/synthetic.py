"""Synthetic sensor data with known ground truth, from a stated physical model.

Used by the tests, by ``scripts/make_sample_recordings.py`` and by anyone who wants to check the
pipeline against a truth.  The models (docs/sensing.md, "Synthetic data"):

Lift (:func:`synthesize_lift`): the wrist sensor carries a tool of ``tool_mass_kg``; the sensor is
tilted by ``tilt_deg`` about a random horizontal axis.  Timeline: free hang, grasp (a short contact
transient while the box still rests on the table), a minimum-jerk lift of 0.15 m in 0.6 s during
which the table releases the load, a damped arm/box oscillation after lift-off, a static hold, and a
minimum-jerk put-down.  Force in the sensor frame = R^T (m_tool + m_load(t)) (g + a(t)) plus a
constant sensor bias, plus white noise ``noise_n`` per axis; torque = r x F plus noise.

Tilt audio (:func:`synthesize_tilt`): background noise, 50 Hz mains hum with harmonics, low-frequency
handling bumps, motor noise during the tilt (band noise plus a gear whine, at a per-recording level,
following the joint speed),
and content motion: once the tilt angle passes the contents' friction angle, impacts arrive as a
Poisson process of rate ``40 * motion`` per second with log-normal amplitudes scaled by
``0.3 + 0.7 * motion``, each a click exciting two damped wall resonances (1.2-3.5 kHz).
``motion`` in [0, 1] is the ground truth: 0 = nothing moves, 1 = loose spheres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .records import WrenchSeries
from .weight import G


@dataclass
class LiftTruth:
    mass_kg: float
    tool_mass_kg: float
    tilt_deg: float
    hold_s: tuple[float, float]


def _min_jerk_acc(t: np.ndarray, t0: float, duration: float, height: float) -> np.ndarray:
    tau = np.clip((t - t0) / duration, 0.0, 1.0)
    inside = (t >= t0) & (t <= t0 + duration)
    return np.where(inside, height / duration ** 2 * (60 * tau - 180 * tau ** 2 + 120 * tau ** 3), 0.0)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def synthesize_lift(mass_kg: float, fs: float = 250.0, tool_mass_kg: float = 1.2, tilt_deg: float = 0.0,
                    noise_n: float = 0.3, oscillation_n: float = 2.0, seed: int = 0,
                    duration_s: float = 6.0, put_down: bool = True) -> tuple[WrenchSeries, LiftTruth]:
    """A lift of a box of ``mass_kg`` seen by a wrist F/T sensor (see module docstring)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / fs)
    t_grasp, t_lift, t_down = 1.0, 1.8, 4.8
    lift_T, height = 0.6, 0.15
    acc = _min_jerk_acc(t, t_lift, lift_T, height)
    if put_down:
        acc -= _min_jerk_acc(t, t_down, lift_T, height)
    # the table releases the box over the first 0.12 s of the lift and takes it back at landing
    load = np.clip((t - t_lift) / 0.12, 0, 1)
    if put_down:
        load *= 1 - np.clip((t - (t_down + lift_T - 0.12)) / 0.12, 0, 1)
    m_load = mass_kg * load
    mag = (tool_mass_kg + m_load) * (G + acc)
    f_world = np.zeros((len(t), 3))
    f_world[:, 2] = -mag
    # oscillation of arm and box after lift-off: damped, mostly vertical, some lateral sway
    f_osc = rng.uniform(3.0, 6.0)
    dt = t - (t_lift + 0.3)
    env = np.where(dt > 0, np.exp(-np.maximum(dt, 0) / 0.3), 0.0) * (oscillation_n * (0.5 + mass_kg / 4))
    phase = 2 * np.pi * f_osc * dt
    f_world[:, 2] += env * np.sin(phase)
    f_world[:, 0] += 0.4 * env * np.cos(phase)
    f_world[:, 1] += 0.3 * env * np.sin(1.3 * phase)
    # grasp: a contact transient that leaves no static change (the box still rests on the table)
    gt = t - t_grasp
    bump = np.where((gt > 0) & (gt < 0.4), np.sin(np.pi * np.clip(gt, 0, 0.4) / 0.4) ** 2, 0.0)
    f_world += np.outer(bump, rng.normal(0, 1.5, 3))
    axis = np.array([*rng.normal(size=2), 0.0])
    R = _rotation(axis, np.radians(tilt_deg))
    force = f_world @ R  # R^T f for each row
    force += rng.normal(0, 3.0, 3)  # sensor bias
    force += rng.normal(0, noise_n, force.shape)
    r_tool = np.array([0.0, 0.0, -0.08])
    r_box = np.array([0.01, -0.005, -0.16])
    com = (tool_mass_kg * r_tool + m_load[:, None] * r_box) / (tool_mass_kg + m_load[:, None])
    torque = np.cross(com, force) + rng.normal(0, 0.005, force.shape)
    truth = LiftTruth(mass_kg, tool_mass_kg, tilt_deg, (t_lift + lift_T + 1.0, t_down))
    return WrenchSeries(t, force, torque, source="synthetic"), truth


@dataclass
class TiltTruth:
    motion: float
    tilt_s: tuple[float, float]
    motor_level: float
    events: int


def _band_noise(rng, n: int, fs: float, lo: float, hi: float) -> np.ndarray:
    spec = np.fft.rfft(rng.normal(size=n))
    f = np.fft.rfftfreq(n, 1 / fs)
    spec[(f < lo) | (f > hi)] = 0
    spec[(f >= lo) & (f <= hi)] /= np.sqrt(np.maximum(f[(f >= lo) & (f <= hi)], 1) / lo)  # pinkish
    x = np.fft.irfft(spec, n)
    return x / (np.std(x) + 1e-20)


def synthesize_tilt(motion: float, fs: float = 16000.0, channels: int = 2, duration_s: float = 5.0,
                    tilt_s: tuple[float, float] = (1.0, 4.0), motor_level: float | None = None,
                    hum_level: float = 0.02, seed: int = 0, rate_hz: float | None = None,
                    hiss: float = 0.0) -> tuple[np.ndarray, TiltTruth]:
    """Contact-microphone audio of a 90 degree tilt (see module docstring); (n, channels) samples.

    rate_hz: impacts per second while the contents slide (default 40 * motion); hundreds per
    second is a continuous rattle.  hiss: RMS (full scale) of band-limited noise in the band where
    the contents ring, while they slide (granular contents)."""
    if not 0 <= motion <= 1:
        raise ValueError("motion must be in [0, 1]")
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * fs))
    t = np.arange(n) / fs
    if motor_level is None:
        motor_level = float(rng.uniform(0.003, 0.012))
    a, b = tilt_s
    ramp = np.clip((t - a) / 0.15, 0, 1) * np.clip((b - t) / 0.15, 0, 1)
    motor = _band_noise(rng, n, fs, 250.0, 5000.0)
    whine_f = rng.uniform(700, 1100)
    whine = sum(np.sin(2 * np.pi * k * whine_f * t + rng.uniform(0, 6.3)) / k for k in (1, 2, 3))
    # motor noise follows the joint speed (minimum-jerk tilt) and wobbles a little
    tau_m = np.clip((t - a) / (b - a), 0, 1)
    speed = 30 * tau_m ** 2 - 60 * tau_m ** 3 + 30 * tau_m ** 4
    am = (0.4 + 0.6 * speed / 1.875) * (1 + 0.15 * np.sin(2 * np.pi * rng.uniform(0.5, 2) * t))
    motor_sig = motor_level * ramp * am * (motor + 0.3 * whine)
    hum = hum_level * sum(np.sin(2 * np.pi * 50 * k * t + rng.uniform(0, 6.3)) / k ** 1.5
                          for k in range(1, 6))
    handling = np.zeros(n)
    for tb in (0.4, a - 0.05, b + 0.2):
        env = np.exp(-((t - tb) / 0.08) ** 2)
        handling += 0.08 * env * _band_noise(rng, n, fs, 5.0, 90.0)
    # content motion: angle follows a minimum-jerk profile 0 -> 90 degrees over the tilt
    tau = np.clip((t - a) / (b - a), 0, 1)
    angle = 90 * (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5)
    friction = rng.uniform(8, 25) if motion > 0.7 else rng.uniform(20, 40)
    sliding = (angle > friction) & (t < b)
    rate = (40.0 * motion if rate_hz is None else float(rate_hz)) * sliding
    lam = rate / fs
    hits = np.nonzero(rng.random(n) < lam)[0]
    impulse = np.zeros(n)
    impulse[hits] = rng.lognormal(0, 0.6, len(hits)) * 0.04 * (0.3 + 0.7 * motion)
    kt = np.arange(int(0.03 * fs)) / fs
    kernel = np.zeros(len(kt))
    # with rate_hz the contents' ring-down is drawn apart from the impacts, so one seed is the same
    # box at every impact rate
    krng = rng if rate_hz is None else np.random.default_rng([seed, 1])
    for _ in range(2):
        kernel += np.exp(-kt / krng.uniform(0.002, 0.006)) * np.sin(2 * np.pi * krng.uniform(1200, 3500) * kt)
    kernel[: max(1, int(0.0003 * fs))] += krng.normal(0, 1, max(1, int(0.0003 * fs)))
    rattle = np.convolve(impulse, kernel)[:n]
    if hiss > 0:
        edge = np.clip(np.minimum(t - t[np.argmax(sliding)] if sliding.any() else 0, b - t) / 0.1, 0, 1)
        rattle = rattle + hiss * sliding * edge * _band_noise(np.random.default_rng([seed, 2]), n, fs,
                                                              1200.0, 3500.0)
    if rate_hz is not None or hiss > 0:  # the microphones do not depend on how the contents move
        rng = np.random.default_rng([seed, 3])
    out = np.empty((n, channels))
    for c in range(channels):
        gain = rng.uniform(0.6, 1.0)
        delay = int(rng.integers(0, int(0.0005 * fs) + 1))
        r = np.roll(rattle, delay) * gain
        out[:, c] = (2e-4 * rng.normal(size=n) + hum + handling + motor_sig * rng.uniform(0.8, 1.2) + r)
    peak = np.max(np.abs(out))
    if peak > 0.9:
        out *= 0.9 / peak
    return out, TiltTruth(motion, (a, b), motor_level, len(hits))
