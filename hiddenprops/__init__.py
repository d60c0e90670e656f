"""hiddenprops: measure the hidden properties of boxes (weight, stability) from real sensor streams
and plan stacking orders with interchangeable planners.

The core imports numpy only; scipy, python-can and soundfile load when first used; torch and
transformers never load unless an LLM planner is used.
"""

from .errors import (CalibrationError, HiddenPropsError, ParameterError, PlannerError,
                     PlannerOutputError, RecordingError, SensorTimeoutError)
from .records import BoxObservation, StabilityEstimate, WeightEstimate, WrenchSeries

__version__ = "0.1.0"

__all__ = [
    "BoxObservation", "CalibrationError", "HiddenPropsError", "ParameterError", "PlannerError",
    "PlannerOutputError", "RecordingError", "SensorTimeoutError", "StabilityEstimate",
    "WeightEstimate", "WrenchSeries", "__version__",
]
