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
    #: standard deviation of ``stability`` (block bootstrap over the tilt's frames)
    std: float = 0.0
    #: one-line notes on the recording (a channel left out, a short tilt measured anyway)
    warnings: list = field(default_factory=list)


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
    #: standard deviation of ``stability`` (None when no audio was measured)
    stability_std: float | None = None
    #: one-line notes on damaged recordings that were still measured
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.size_m is None:
            d.pop("size_m")
        else:
            d["size_m"] = list(self.size_m)
        if not d["details"]:
            d.pop("details")
        return d


@dataclass(frozen=True)
class Action:
    """One robot action: ``stack`` a box on top (on the table if the stack is empty), ``unstack``
    the top box to the table, or ``wait`` for the next measurement."""

    kind: str
    box: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("stack", "unstack", "wait"):
            raise ValueError(f"unknown action {self.kind!r}")
        if (self.kind == "wait") != (self.box is None):
            raise ValueError("stack/unstack need a box, wait takes none")

    def __str__(self) -> str:
        return "wait" if self.kind == "wait" else f"{self.kind} {self.box}"


@dataclass(frozen=True)
class StackState:
    """The stack, bottom to top, and every box in the scene (the rest stand on the table)."""

    stack: tuple[str, ...]
    boxes: frozenset[str]

    @property
    def table(self) -> list[str]:
        return sorted(self.boxes - set(self.stack))


@dataclass
class PlanRequest:
    """What a planner is asked: the boxes (unknown properties are None), the current stack
    (bottom to top), the preference, and whether planning is offline (all boxes measured) or online
    (revealed one by one).

    ``preference`` is the parsed :class:`~hiddenprops.preferences.JointPreference`, or None when
    the text could not be read by the rule parser (only planners that read free text get such a
    request); ``preference_text`` is the user's text as written."""

    boxes: list[BoxObservation]
    stack: list[str]
    preference: "object"  # hiddenprops.preferences.JointPreference | None
    online: bool = False
    preference_text: str = ""

    @property
    def text(self) -> str:
        """The preference as the user wrote it (the canonical name when no text was given)."""
        if self.preference_text:
            return self.preference_text
        return getattr(self.preference, "text", "") or getattr(self.preference, "name", "")


@dataclass
class Plan:
    """A planner's answer: validated actions, the stack they lead to, and the raw model text."""

    actions: list[Action]
    final_stack: list[str]
    raw: str = ""
    decide_s: float | None = None
    #: planners that read the text themselves (llm-sort, and the LLM planners with
    #: ``wording="reading"``): the canonical preference they acted on, and its probability
    reading: str | None = None
    reading_p: float | None = None
    reading_by: str | None = None  #: "model", "parser", "spelling" (the parser and the model, of the mended text) or "reader" (llm-sort's)
    reading_text: str | None = None  #: the text as read, when its spelling was mended first

    def to_dict(self) -> dict:
        d = {"actions": [str(a) for a in self.actions], "final_stack": list(self.final_stack)}
        if self.reading is not None:
            d["reading"], d["reading_p"], d["reading_by"] = self.reading, self.reading_p, self.reading_by
            if self.reading_text is not None:
                d["reading_text"] = self.reading_text
        return d
