"""The ATI decoder frame by frame, as it was before the array decoder: the oracle that
tests/test_decoders.py checks :func:`hiddenprops.io.decoders.decode_ati` against."""

from __future__ import annotations

import struct
from typing import Iterable

import numpy as np

from hiddenprops.errors import RecordingError
from hiddenprops.io.decoders import (DEFAULT_BASE_ID, OP_COUNTS, OP_MATRIX, OP_SG0, OP_SG1,
                                     STATUS_ERROR_BIT, AtiCalibration, _calibration_from_log,
                                     in_time_order)
from hiddenprops.records import WrenchSeries


def decode_ati(messages: Iterable, source: str, base_id: int = DEFAULT_BASE_ID,
               calibration: AtiCalibration | None = None) -> WrenchSeries:
    """Decode python-can messages of an ATI F/T sensor into a :class:`WrenchSeries`.

    The matrix and counts are taken from the log when it holds the replies (a driver reads them at
    start-up), otherwise from ``calibration``.  Frames of other CAN ids are ignored, but a log with no
    frame of the sensor at all is an error, as are status error bits, a reading whose second half is
    missing and timestamps that go backwards.
    """
    times: list[float] = []
    gauges: list[tuple[int, ...]] = []
    pending = None  # (t, sg0, sg2, sg4)
    rows: dict[int, list[float | None]] = {}
    requested_row: int | None = None
    counts: tuple[int, int] | None = None
    other_ids: set[int] = set()
    for t, msg in in_time_order(messages, source):
        if getattr(msg, "is_error_frame", False) or getattr(msg, "is_remote_frame", False):
            continue
        aid = msg.arbitration_id
        if aid >> 4 != base_id or getattr(msg, "is_extended_id", False):
            other_ids.add(aid)
            continue
        op = aid & 0xF
        data = bytes(msg.data)
        if op == OP_SG0:
            if len(data) == 0:
                continue  # the request
            if len(data) != 8:
                raise RecordingError(f"{source}: strain-gauge reply at {t:.6f} s has {len(data)} "
                                     "bytes, expected 8")
            if pending is not None:
                raise RecordingError(f"{source}: strain-gauge reading at {pending[0]:.6f} s is "
                                     "missing its second half (opcode 0x1 reply)")
            status, sg0, sg2, sg4 = struct.unpack(">Hhhh", data)
            if status & STATUS_ERROR_BIT:
                raise RecordingError(f"{source}: sensor reported an error at {t:.6f} s "
                                     f"(status 0x{status:04X})")
            pending = (t, sg0, sg2, sg4)
        elif op == OP_SG1:
            if len(data) != 6:
                raise RecordingError(f"{source}: strain-gauge reply (opcode 0x1) at {t:.6f} s has "
                                     f"{len(data)} bytes, expected 6")
            if pending is None:
                raise RecordingError(f"{source}: strain-gauge reading at {t:.6f} s is missing its "
                                     "first half (opcode 0x0 reply)")
            sg1, sg3, sg5 = struct.unpack(">hhh", data)
            times.append(pending[0])
            gauges.append((pending[1], sg1, pending[2], sg3, pending[3], sg5))
            pending = None
        elif op in OP_MATRIX:
            if op == OP_MATRIX[0] and len(data) == 1:
                requested_row = data[0]
                continue
            if len(data) != 8:
                continue
            row = requested_row if requested_row is not None else len(
                [r for r in rows.values() if None not in r])
            if not 0 <= row <= 5:
                raise RecordingError(f"{source}: calibration matrix row {row} out of range 0-5")
            cols = rows.setdefault(row, [None] * 6)
            k = OP_MATRIX.index(op) * 2
            cols[k:k + 2] = struct.unpack(">ff", data)
        elif op == OP_COUNTS:
            if len(data) == 8:
                counts = struct.unpack(">II", data)
        # other opcodes (serial number, unit codes, firmware...) carry nothing we need
    if pending is not None:
        raise RecordingError(f"{source}: strain-gauge reading at {pending[0]:.6f} s is missing its "
                             "second half (opcode 0x1 reply); the log may be truncated")
    if not gauges:
        if other_ids and not rows:
            ids = ", ".join(f"0x{i:X}" for i in sorted(other_ids)[:8])
            raise RecordingError(f"{source}: no frame of an ATI sensor with base id 0x{base_id:X}; "
                                 f"unknown CAN ids {ids} (set [ft] base_id in recording.toml?)")
        raise RecordingError(f"{source}: the log holds no strain-gauge frames (opcode 0x0/0x1 "
                             f"replies of base id 0x{base_id:X})")
    cal = _calibration_from_log(rows, counts, calibration, source)
    wrench = cal.wrench(np.array(gauges, dtype=float))
    return WrenchSeries(np.array(times), wrench[:, :3], wrench[:, 3:], source=source)
