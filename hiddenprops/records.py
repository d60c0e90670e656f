"""Plain records passed between the modules.  Units: seconds, newtons, newton-metres, kilograms."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class WrenchSeries:
    """A force/torque time series in the sensor frame.

    t: (n,) seconds, strictly increasing.  force: (n, 3) newtons.  torque: (n, 3) newton-metres.
    source: where it came from (a file path), used in error messages.
    """

    t: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        self.force = np.asarray(self.force, dtype=float).reshape(-1, 3)
        self.torque = np.asarray(self.torque, dtype=float).reshape(-1, 3)
        if not (len(self.t) == len(self.force) == len(self.torque)):
            raise ValueError("t, force and torque must have the same length")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def sample_rate(self) -> float:
        """Median sample rate in hertz."""
        if len(self.t) < 2:
            return 0.0
        return float(1.0 / np.median(np.diff(self.t)))


@dataclass
class WeightEstimate:
    """Weight of a lifted box.

    weight_kg: estimated mass in kilograms (after calibration).  std_kg: its standard deviation.
    delta_force_n: force change between the window before the grasp and the static hold (newtons,
    sensor frame).  baseline_s, hold_s: the two static windows (start, end) in seconds.
    """

    weight_kg: float
    std_kg: float
    delta_force_n: tuple[float, float, float]
    baseline_s: tuple[float, float]
    hold_s: tuple[float, float]


@dataclass
class StabilityEstimate:
    """Stability of a box's contents from tilt audio.

    stability: in [0, 1], 1 = nothing moves inside.  excess_energy: accumulated band energy above the
    stationary noise floor during the tilt, in full-scale squared times seconds, mean over channels.
    tilt_s: the tilt window (start, end) in seconds from the start of the audio file.
    """

    stability: float
    excess_energy: float
    tilt_s: tuple[float, float]
    events: int = 0


@dataclass
class BoxObservation:
    """What the robot knows about one box: the output of ``hiddenprops measure``."""

    box: str
    weight_kg: float | None = None
    weight_std_kg: float | None = None
    stability: float | None = None
    size_m: tuple[float, float, float] | None = None
    prompt: str = ""
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.size_m is None:
            d.pop("size_m")
        else:
            d["size_m"] = list(self.size_m)
        if not d["details"]:
            d.pop("details")
        return d
