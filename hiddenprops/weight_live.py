"""Weight while the hold goes on: a recursive estimate of the held mass and its uncertainty from
streaming force/torque samples (``hiddenprops record --live``).

The batch method (:mod:`hiddenprops.weight`) needs the whole recording.  Here each sample updates:

1. **baseline**: the tool hanging free before the grasp.  Its force is a constant-state Kalman
   filter (filterpy ``KalmanFilter``: state = the 3 force components, F = H = I) started on the
   first BASELINE_S of samples, whose spread also gives the sensor noise (newtons) unless it is
   given;
2. **moving**: a sample more than MOTION_SIGMA noise deviations from the current filter (grasp,
   lift, swing, put-down) stops the estimate;
3. **hold**: once HOLD_WINDOW_S of samples lie within the noise again, their mean differs from
   the baseline by more than the noise, and the load has stayed off the baseline for AWAY_S (a
   grasp on the table is shorter), a new filter of the same kind tracks the held force.  Each
   sample shrinks its covariance, so the uncertainty falls as 1/sqrt(samples).  Once the load
   has been carried for LOOSE_AWAY_S the still test tolerates what is left of the oscillation
   after lift-off, and counts it in the reported std.

weight_kg = scale * |F_hold - F_baseline| / g + offset_kg, the standard deviation from both
filters' covariances projected on the direction of the difference.  A constant-state filter is a
running mean with its variance; filterpy keeps the bookkeeping of P, Q and R explicit, and a small
process noise (PROCESS_N newtons per sqrt(second)) lets the estimate follow slow drift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .weight import G

BASELINE_S = 0.2
HOLD_WINDOW_S = 0.2
#: ... and at least this many samples (a slow stream: 100 samples at 250 Hz is 0.4 s), so the
#: slope and curvature tests can see the top of a transient
HOLD_MIN_SAMPLES = 100
MOTION_SIGMA = 5.0
#: random-walk process noise of the held force, N per sqrt(s)
PROCESS_N = 0.01
#: the noise estimate never goes below this (N): a quantised or simulated stream can be exact
MIN_NOISE_N = 1e-4
#: a hold: the window's spread at most STILL_RATIO times the noise, no slope or curvature beyond
#: TREND_SE standard errors (:func:`_still`), and a load of at least MIN_HOLD_KG over the
#: baseline (the grasp alone moves the force a little)
STILL_RATIO = 1.3
TREND_SE = 3.5
MIN_HOLD_KG = 0.05
#: a hold needs the load to have stayed at least MIN_HOLD_KG away from the free-hanging baseline
#: (a mean over AWAY_TAU_S, so noise does not break it) for AWAY_S seconds: longer than the
#: above-the-load part of a contact transient on the table (the grasp)
AWAY_S = 0.3
AWAY_TAU_S = 0.02
#: once the load has been carried for LOOSE_AWAY_S (counted from when it first stayed off the
#: baseline for AWAY_S; a swing through the baseline while a light box decelerates does not
#: restart it), the lift itself is over and the trend test allows LOOSE_TREND_SE standard errors:
#: what is left of the oscillation after lift-off, not a transient.  The window's fitted trend
#: then counts in the reported std (TREND_STD times its RMS, fading as the hold filter takes in
#: more samples), so a hold started on it is not overconfident.
LOOSE_AWAY_S = 0.6
LOOSE_TREND_SE = 6.0
TREND_STD = 0.5


@dataclass
class LiveWeight:
    """The running estimate after a sample: ``weight_kg`` and ``std_kg`` (None before a hold),
    ``phase`` ("baseline", "moving" or "hold"), ``hold_s`` (seconds of hold so far)."""

    t: float
    phase: str
    weight_kg: float | None = None
    std_kg: float | None = None
    hold_s: float = 0.0


def _quadratic(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A constant, a slope and a (mean-free) curvature fitted over the window ``w`` (n, 3), on
    time scaled to [-1, 1]: (the design matrix (n, 3), the coefficients (3, 3) in newtons)."""
    n = len(w)
    tau = np.linspace(-1.0, 1.0, n)
    A = np.column_stack([np.ones(n), tau, tau ** 2 - np.mean(tau ** 2)])
    coef, *_ = np.linalg.lstsq(A, w, rcond=None)
    return A, coef


def _trend_rms(w: np.ndarray) -> np.ndarray:
    """Per axis, the RMS (newtons) of the slope and curvature of a quadratic fitted over the
    window ``w`` (n, 3): how far what is left of a transient can bias the window's mean."""
    A, coef = _quadratic(w)
    return np.sqrt(coef[1] ** 2 * np.mean(A[:, 1] ** 2) + coef[2] ** 2 * np.mean(A[:, 2] ** 2))


def _still(w: np.ndarray, noise_n: float, trend_se: float = TREND_SE) -> bool:
    """Whether the samples ``w`` (n, 3) are a constant force plus noise: their spread is at most
    STILL_RATIO times the noise, and a quadratic fitted over the window has no slope or curvature
    beyond ``trend_se`` standard errors (the top of a transient is flat, but curved)."""
    if float(np.sqrt(np.mean(np.var(w, axis=0)))) > STILL_RATIO * noise_n:
        return False
    A, coef = _quadratic(w)
    se_slope = noise_n * np.sqrt(1.0 / np.sum(A[:, 1] ** 2))
    se_curve = noise_n * np.sqrt(1.0 / np.sum(A[:, 2] ** 2))
    return bool(np.all(np.abs(coef[1]) <= trend_se * se_slope) and
                np.all(np.abs(coef[2]) <= trend_se * se_curve))


def _filter(x0: np.ndarray, var0: float, noise_n: float):
    from filterpy.kalman import KalmanFilter

    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x = np.asarray(x0, dtype=float).reshape(3, 1)
    kf.F = np.eye(3)
    kf.H = np.eye(3)
    kf.P = np.eye(3) * var0
    kf.R = np.eye(3) * noise_n ** 2
    kf.Q = np.zeros((3, 3))
    return kf


class HoldWeightEstimator:
    """Feed samples with :meth:`update` (time in seconds, force in newtons, sensor frame).

    scale, offset_kg: the F/T calibration (``[ft]``).  noise_n: the sensor's force noise per
    axis in newtons (default: measured on the baseline).
    """

    def __init__(self, scale: float = 1.0, offset_kg: float = 0.0, noise_n: float | None = None):
        if not scale > 0:
            raise ParameterError(f"scale must be positive, got {scale}")
        if noise_n is not None and not noise_n > 0:
            raise ParameterError(f"noise_n must be positive, got {noise_n}")
        self.scale, self.offset_kg, self.noise_n = float(scale), float(offset_kg), noise_n
        self.phase = "baseline"
        self._first: list[np.ndarray] = []
        self._t0: float | None = None
        self._last_t: float | None = None
        self.base = None
        self.hold = None
        self._window: list[np.ndarray] = []
        self._times: list[float] = []
        self._window_t0 = None
        self._hold_t0 = None
        self._pending: list[tuple[float, np.ndarray]] = []
        self._base_t = None
        self._away_since: float | None = None
        self._ema = None
        self._carry_since: float | None = None
        self._back_since: float | None = None

    # --- the two filters -------------------------------------------------------------------------
    def _start_baseline(self) -> None:
        first = np.array(self._first)
        if self.noise_n is None:
            self.noise_n = max(float(np.sqrt(np.mean(np.var(first, axis=0)))), MIN_NOISE_N)
        self.base = _filter(first.mean(axis=0), self.noise_n ** 2 / len(first), self.noise_n)
        self._base_t = self._last_t

    def _step(self, kf, z: np.ndarray, dt: float) -> float:
        """Predict and update ``kf`` with ``z``; returns the sample's normalised deviation."""
        kf.Q = np.eye(3) * (PROCESS_N ** 2) * max(dt, 0.0)
        kf.predict()
        dev = float(np.max(np.abs(z - kf.x[:, 0]))) / self.noise_n
        kf.update(z.reshape(3, 1))
        return dev

    def update(self, t: float, force) -> LiveWeight:
        """One sample: ``t`` seconds, ``force`` (3,) newtons.  Returns the running estimate."""
        z = np.asarray(force, dtype=float).reshape(3)
        if not np.all(np.isfinite(z)) or not np.isfinite(t):
            raise ParameterError(f"F/T sample at {t} s is not finite")
        dt = 0.0 if self._last_t is None else float(t) - self._last_t
        if dt < 0:
            raise ParameterError(f"F/T samples go back in time ({t} s after {self._last_t} s)")
        self._last_t = float(t)
        if self.base is None:
            if self._t0 is None:
                self._t0 = float(t)
            self._first.append(z)
            if float(t) - self._t0 >= BASELINE_S and len(self._first) >= 5:
                self._start_baseline()
                self.phase = "baseline"
            return LiveWeight(float(t), "baseline")
        if self.phase == "baseline":
            # samples join the baseline once HOLD_WINDOW_S of them around it were still: the slow
            # start of the grasp must not leak into it
            self._pending.append((float(t), z))
            recent = np.array([p[1] for p in self._pending])
            if (float(np.max(np.abs(z - self.base.x[:, 0]))) / self.noise_n > MOTION_SIGMA or
                    (len(recent) >= 6 and float(t) - self._pending[0][0] >= HOLD_WINDOW_S
                     and not _still(recent, self.noise_n))):
                self.phase = "moving"
                self._pending = []
                self._window, self._window_t0 = [], None
            else:
                while self._pending and float(t) - self._pending[0][0] >= HOLD_WINDOW_S:
                    t_old, z_old = self._pending.pop(0)
                    self._step(self.base, z_old, t_old - self._base_t)
                    self._base_t = t_old
                return LiveWeight(float(t), "baseline")
        # how long the load has stayed off the baseline (a short mean, so noise does not break it)
        a = 1.0 - np.exp(-max(dt, 0.0) / AWAY_TAU_S) if self._ema is not None else 1.0
        self._ema = z if self._ema is None else self._ema + a * (z - self._ema)
        if float(np.linalg.norm(self._ema - self.base.x[:, 0])) > MIN_HOLD_KG * G:
            if self._away_since is None:
                self._away_since = float(t)
            self._back_since = None
            if self._carry_since is None and float(t) - self._away_since >= AWAY_S:
                self._carry_since = self._away_since  # a load, not a grasp: the carry began
        else:
            self._away_since = None
            if self._back_since is None:
                self._back_since = float(t)
            if float(t) - self._back_since >= AWAY_S:
                self._carry_since = None  # put down
        if self.phase == "hold":
            dev = self._step(self.hold, z, dt)
            self._hold_n += 1
            if dev > MOTION_SIGMA:  # put down, bumped, swinging again
                self.phase, self.hold = "moving", None
                self._window, self._window_t0 = [], None
            else:
                return self._estimate(float(t))
        # moving: wait for HOLD_WINDOW_S (and HOLD_MIN_SAMPLES) of samples that stay still
        if self._window_t0 is None or not self._window:
            self._window, self._times = [], []
        self._window.append(z)
        self._times.append(float(t))
        w = np.array(self._window)
        spread = np.max(np.abs(w - w.mean(axis=0))) / self.noise_n
        if spread > MOTION_SIGMA:
            self._window, self._times = [z], [float(t)]
            self._window_t0 = float(t)
            return LiveWeight(float(t), "moving")
        # a sliding window: drop the oldest samples while the rest still span the window
        while (len(self._times) > HOLD_MIN_SAMPLES and
               self._times[-1] - self._times[1] >= HOLD_WINDOW_S):
            self._window.pop(0)
            self._times.pop(0)
        self._window_t0 = self._times[0]
        w = np.array(self._window)
        if self._times[-1] - self._times[0] >= HOLD_WINDOW_S and len(w) >= HOLD_MIN_SAMPLES:
            moved = float(np.linalg.norm(w.mean(axis=0) - self.base.x[:, 0]))
            away = self._away_since is not None and float(t) - self._away_since >= AWAY_S
            carried = self._carry_since is not None and float(t) - self._carry_since >= LOOSE_AWAY_S
            # the still test (a least-squares fit) only where the other two conditions hold
            if (away and moved > max(MOTION_SIGMA * self.noise_n / np.sqrt(len(w)), MIN_HOLD_KG * G)
                    and _still(w, self.noise_n, LOOSE_TREND_SE if carried else TREND_SE)):
                self.hold = _filter(w.mean(axis=0), self.noise_n ** 2 / len(w), self.noise_n)
                self._trend, self._window_n, self._hold_n = _trend_rms(w), len(w), len(w)
                self.phase, self._hold_t0 = "hold", self._window_t0
                return self._estimate(float(t))
        return LiveWeight(float(t), "moving")

    def _estimate(self, t: float) -> LiveWeight:
        diff = self.hold.x[:, 0] - self.base.x[:, 0]
        norm = float(np.linalg.norm(diff))
        u = diff / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
        var = float(u @ (self.hold.P + self.base.P) @ u)
        var += float(TREND_STD * (np.abs(u) * self._trend).sum() * self._window_n / self._hold_n) ** 2
        weight = self.scale * norm / G + self.offset_kg
        std = self.scale * np.sqrt(max(var, 0.0)) / G
        return LiveWeight(t, "hold", weight, std, t - self._hold_t0)


def estimate_stream(t: np.ndarray, force: np.ndarray, **kw) -> list[LiveWeight]:
    """Run :class:`HoldWeightEstimator` over arrays ``t`` (n,) seconds and ``force`` (n, 3) N."""
    est = HoldWeightEstimator(**kw)
    return [est.update(ti, fi) for ti, fi in zip(np.asarray(t, dtype=float), np.asarray(force, dtype=float))]
