"""Readers for recorded sensor data, dispatched by decoder and file suffix."""

from __future__ import annotations

from pathlib import Path

from ..errors import RecordingError
from ..records import WrenchSeries
from .audio import read_audio
from .csv import read_ft_csv
from .decoders import DEFAULT_BASE_ID, AtiCalibration


def read_wrench(path: str | Path, decoder: str = "ati", base_id: int = DEFAULT_BASE_ID,
                ati: AtiCalibration | None = None, root: Path | None = None,
                topic: str | None = None) -> WrenchSeries:
    """Read a force/torque stream.

    decoder: ``"csv"`` (F/T CSV, see :mod:`hiddenprops.io.csv`), ``"ati"`` (a CAN log of an ATI
    sensor), ``"dbc:<file.dbc>"`` (a CAN log decoded with a DBC file, relative to ``root``) or
    ``"ros2"`` (WrenchStamped messages on ``topic`` of a ROS 2 bag: :mod:`hiddenprops.io.ros2`).
    """
    path = Path(path)
    if decoder == "csv":
        return read_ft_csv(path)
    if decoder == "ros2":
        from .ros2 import read_ros2_wrench

        return read_ros2_wrench(path, topic or "")
    from .can import read_can_log

    if decoder == "ati":
        from .decoders import decode_ati

        return decode_ati(read_can_log(path), str(path), base_id=base_id, calibration=ati)
    if decoder.startswith("dbc:") and len(decoder) > 4:
        from .decoders import decode_dbc

        dbc = Path(decoder[4:])
        if root is not None and not dbc.is_absolute():
            dbc = root / dbc
        return decode_dbc(read_can_log(path), str(path), dbc)
    raise RecordingError(f"{path}: unknown decoder {decoder!r} (use 'ati', 'dbc:<file.dbc>', 'csv' or 'ros2')")


__all__ = ["read_wrench", "read_audio", "read_ft_csv", "AtiCalibration"]
