"""Turn CAN frames into force/torque samples.

Two decoders:

* :func:`decode_ati` implements the ATI CAN F/T protocol (see docs/sensing.md): CAN id =
  ``(base_id << 4) | opcode``; a strain-gauge reading is two replies (opcode 0x0: status, SG0, SG2,
  SG4; opcode 0x1: SG1, SG3, SG5, all big-endian int16); the calibration matrix comes as three replies
  per row (opcodes 0x2, 0x3, 0x4, two big-endian float32 each) and the counts per unit as opcode 0x7.
  ``wrench = diag(1/cpf x3, 1/cpt x3) . C . (sg - bias)``.
* :func:`decode_dbc` decodes frames with a user's DBC file through cantools; the database must have
  signals named Fx, Fy, Fz (newtons) and Tx, Ty, Tz or Mx, My, Mz (newton-metres), case-insensitive.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from ..errors import CalibrationError, RecordingError
from ..records import WrenchSeries

DEFAULT_BASE_ID = 0x20
OP_SG0 = 0x0
OP_SG1 = 0x1
OP_MATRIX = (0x2, 0x3, 0x4)
OP_COUNTS = 0x7
STATUS_ERROR_BIT = 0x8000


def ati_id(base_id: int, opcode: int) -> int:
    """CAN arbitration id of an ATI opcode."""
    return ((base_id & 0x7F) << 4) | (opcode & 0xF)


@dataclass
class AtiCalibration:
    """The sensor's own calibration: 6x6 matrix (SG counts -> force/torque counts), counts per unit.

    counts_per_force: counts per newton.  counts_per_torque: counts per newton-metre.
    sg_bias: strain-gauge offsets subtracted before the matrix (raw counts, default zeros).
    """

    matrix: np.ndarray
    counts_per_force: float
    counts_per_torque: float
    sg_bias: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        self.matrix = np.asarray(self.matrix, dtype=float)
        self.sg_bias = np.asarray(self.sg_bias, dtype=float)
        if self.matrix.shape != (6, 6):
            raise CalibrationError(f"ATI matrix must be 6x6, got shape {self.matrix.shape}")
        if self.sg_bias.shape != (6,):
            raise CalibrationError(f"ATI sg_bias must have 6 values, got {self.sg_bias.size}")
        if not (self.counts_per_force > 0 and self.counts_per_torque > 0):
            raise CalibrationError("ATI counts_per_force and counts_per_torque must be positive")
        if not np.all(np.isfinite(self.matrix)):
            raise CalibrationError("ATI matrix has NaN or inf entries")

    def wrench(self, sg: np.ndarray) -> np.ndarray:
        """(n, 6) strain gauges SG0..SG5 -> (n, 6) force (N) and torque (Nm)."""
        ft = (np.asarray(sg, dtype=float) - self.sg_bias) @ self.matrix.T
        scale = np.array([self.counts_per_force] * 3 + [self.counts_per_torque] * 3)
        return ft / scale

    def strain_gauges(self, wrench: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`wrench`: (n, 6) N / Nm -> (n, 6) strain gauges, rounded to int16."""
        scale = np.array([self.counts_per_force] * 3 + [self.counts_per_torque] * 3)
        sg = np.linalg.solve(self.matrix, (np.atleast_2d(wrench) * scale).T).T + self.sg_bias
        if np.any(np.abs(sg) > 32767):
            raise ValueError("wrench out of the sensor's range (strain gauge beyond int16)")
        return np.round(sg).astype(np.int16)


# --- frame encoding (used by the live recorder and the simulated sensor) -------------------------

def encode_sg_replies(status: int, sg: Iterable[int]) -> tuple[bytes, bytes]:
    """Payloads of the two strain-gauge replies (opcodes 0x0 and 0x1)."""
    s = [int(v) for v in sg]
    return struct.pack(">Hhhh", status, s[0], s[2], s[4]), struct.pack(">hhh", s[1], s[3], s[5])


def encode_matrix_row(row: np.ndarray) -> tuple[bytes, bytes, bytes]:
    """Payloads of the three replies (opcodes 0x2, 0x3, 0x4) for one matrix row."""
    r = [float(v) for v in row]
    return struct.pack(">ff", r[0], r[1]), struct.pack(">ff", r[2], r[3]), struct.pack(">ff", r[4], r[5])


def encode_counts(cpf: float, cpt: float) -> bytes:
    """Payload of the counts-per-unit reply (opcode 0x7)."""
    return struct.pack(">II", int(cpf), int(cpt))


# --- decoding ------------------------------------------------------------------------------------

class in_time_order:
    """Iterate (timestamp, message), raising :class:`RecordingError` when timestamps go backwards
    and, at the end, when there was no frame at all.  ``count`` is the frames seen so far."""

    def __init__(self, messages: Iterable, source: str):
        self.messages, self.source, self.count = messages, source, 0

    def __iter__(self):
        last = -np.inf
        for msg in self.messages:
            self.count += 1
            t = float(msg.timestamp)
            if t < last - 1e-9:
                raise RecordingError(f"{self.source}: timestamps go backwards at frame {self.count} "
                                     f"({t:.6f} s after {last:.6f} s)")
            last = t
            yield t, msg
        if self.count == 0:
            raise RecordingError(f"{self.source}: the CAN log holds no frames")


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


def _calibration_from_log(rows, counts, calibration, source) -> AtiCalibration:
    complete = {r: c for r, c in rows.items() if None not in c}
    if rows and len(complete) < 6:
        have = ", ".join(str(r) for r in sorted(complete)) or "none"
        raise RecordingError(f"{source}: the calibration matrix in the log is incomplete "
                             f"(complete rows: {have} of 0-5)")
    if complete:
        matrix = np.array([complete[r] for r in range(6)])
    elif calibration is not None:
        matrix = calibration.matrix
    else:
        raise CalibrationError(f"{source}: no ATI calibration matrix in the log and none in the "
                               "calibration file ([ati] matrix)")
    if counts is not None:
        cpf, cpt = counts
    elif calibration is not None:
        cpf, cpt = calibration.counts_per_force, calibration.counts_per_torque
    else:
        raise CalibrationError(f"{source}: no ATI counts per unit in the log and none in the "
                               "calibration file ([ati] counts_per_force, counts_per_torque)")
    bias = calibration.sg_bias if calibration is not None else np.zeros(6)
    try:
        return AtiCalibration(matrix, cpf, cpt, bias)
    except CalibrationError as exc:
        raise RecordingError(f"{source}: {exc}") from None


_DBC_FORCE = ("fx", "fy", "fz")
_DBC_TORQUE = (("tx", "mx"), ("ty", "my"), ("tz", "mz"))


def decode_dbc(messages: Iterable, source: str, dbc_path: str | Path) -> WrenchSeries:
    """Decode frames with a DBC file (cantools).  A sample is emitted each time all six signals
    have been updated, stamped with the time of the frame that completed it."""
    import cantools

    dbc_path = Path(dbc_path)
    try:
        db = cantools.database.load_file(str(dbc_path))
    except FileNotFoundError:
        raise RecordingError(f"{dbc_path}: DBC file not found") from None
    except Exception as exc:  # cantools raises many parser error types
        raise RecordingError(f"{dbc_path}: cannot read DBC file: {_one_line(exc)}") from None
    names: dict[str, int] = {}
    for m in db.messages:
        for s in m.signals:
            key = s.name.lower()
            for i, k in enumerate(_DBC_FORCE):
                if key == k:
                    names[s.name] = i
            for i, ks in enumerate(_DBC_TORQUE):
                if key in ks:
                    names[s.name] = 3 + i
    if sorted(set(names.values())) != list(range(6)):
        raise RecordingError(f"{dbc_path}: DBC needs signals Fx, Fy, Fz, Tx, Ty, Tz (or Mx, My, Mz)")
    ids = {m.frame_id for m in db.messages}
    latest = np.zeros(6)
    updated: set[int] = set()
    times: list[float] = []
    values: list[np.ndarray] = []
    frames = in_time_order(messages, source)
    for t, msg in frames:
        if msg.arbitration_id not in ids or getattr(msg, "is_error_frame", False):
            continue
        try:
            decoded = db.decode_message(msg.arbitration_id, bytes(msg.data), decode_choices=False)
        except Exception as exc:
            raise RecordingError(f"{source}: frame {frames.count} (id 0x{msg.arbitration_id:X}) does not "
                                 f"match the DBC: {_one_line(exc)}") from None
        for name, value in decoded.items():
            if name in names:
                latest[names[name]] = float(value)
                updated.add(names[name])
        if len(updated) == 6:
            times.append(t)
            values.append(latest.copy())
            updated.clear()
    if not values:
        raise RecordingError(f"{source}: no frame matches the force/torque messages of {dbc_path.name}")
    w = np.array(values)
    return WrenchSeries(np.array(times), w[:, :3], w[:, 3:], source=source)


def _one_line(exc: BaseException) -> str:
    from ..errors import first_line

    return first_line(exc)
