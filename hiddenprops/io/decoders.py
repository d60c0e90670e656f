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
from ..order_stats import distinct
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


def _time_order(frames, source: str) -> tuple[int, str] | None:
    """(frame index, message) where the timestamps of ``frames`` (:class:`FrameArrays`) first go
    backwards, or None; :class:`RecordingError` when there are no frames (the messages of
    :class:`in_time_order`)."""
    t = frames.timestamp
    if len(t) == 0:
        raise RecordingError(f"{source}: the CAN log holds no frames")
    back = np.nonzero(np.diff(t) < -1e-9)[0]
    if not len(back):
        return None
    i = int(back[0]) + 1
    return i, f"timestamps go backwards at frame {i + 1} ({t[i]:.6f} s after {t[i - 1]:.6f} s)"


def _be16(data: np.ndarray, col: int, signed: bool = True) -> np.ndarray:
    v = (data[:, col].astype(np.int32) << 8) | data[:, col + 1]
    return np.where(v >= 0x8000, v - 0x10000, v) if signed else v


def decode_ati(messages: Iterable, source: str, base_id: int = DEFAULT_BASE_ID,
               calibration: AtiCalibration | None = None) -> WrenchSeries:
    """Decode the frames of an ATI F/T sensor into a :class:`WrenchSeries`.

    messages: python-can messages or a :class:`~hiddenprops.io.fastlog.FrameArrays` (what the
    fast log readers return); the decoding works on arrays either way.  The matrix and counts are
    taken from the log when it holds the replies (a driver reads them at start-up), otherwise from
    ``calibration``.  Frames of other CAN ids are ignored, but a log with no frame of the sensor
    at all is an error, as are status error bits, a reading whose second half is missing and
    timestamps that go backwards; the first of these in frame order is the one reported.
    """
    from .fastlog import FrameArrays

    fr = FrameArrays.from_messages(messages)
    backwards = _time_order(fr, source)
    t, aid, dlc, data = fr.timestamp, fr.arbitration_id, fr.length, fr.data  # dlc: data bytes
    usable = ~(fr.is_error_frame | fr.is_remote_frame)
    mine = usable & ((aid >> 4) == base_id) & ~fr.is_extended_id
    other_ids = set(distinct(aid[usable & ~mine]))
    op = aid & 0xF
    sg_idx = np.nonzero(mine & (((op == OP_SG0) & (dlc != 0)) | (op == OP_SG1)))[0]
    kind = (op[sg_idx] == OP_SG1).astype(np.int8)  # 0: first half, 1: second half
    n_sg = len(sg_idx)
    pending_before = np.zeros(n_sg, dtype=bool)  # valid while every earlier frame was
    pending_before[1:] = kind[:-1] == 0
    d_sg = dlc[sg_idx]
    # (frame index, order at that frame, message): the first one is raised, as a decoder reading
    # frame by frame would (the time check comes before the frame's own checks)
    problems: list[tuple[int, int, str]] = [(backwards[0], 0, backwards[1])] if backwards else []

    first = kind == 0
    bad_len0 = first & (d_sg != 8)
    twice = first & ~bad_len0 & pending_before
    status = np.where(first & (d_sg >= 2), _be16(data[sg_idx], 0, signed=False), 0) if n_sg else np.zeros(0, np.int64)
    err_bit = first & ~bad_len0 & ~twice & ((status & STATUS_ERROR_BIT) != 0)
    bad_len1 = ~first & (d_sg != 6)
    orphan = ~first & ~bad_len1 & ~pending_before
    for mask, text in ((bad_len0, lambda j, i: f"strain-gauge reply at {t[i]:.6f} s has {d_sg[j]} bytes, "
                                               "expected 8"),
                       (twice, lambda j, i: f"strain-gauge reading at {t[sg_idx[j - 1]]:.6f} s is missing "
                                            "its second half (opcode 0x1 reply)"),
                       (err_bit, lambda j, i: f"sensor reported an error at {t[i]:.6f} s (status "
                                              f"0x{int(status[j]):04X})"),
                       (bad_len1, lambda j, i: f"strain-gauge reply (opcode 0x1) at {t[i]:.6f} s has "
                                               f"{d_sg[j]} bytes, expected 6"),
                       (orphan, lambda j, i: f"strain-gauge reading at {t[i]:.6f} s is missing its first "
                                             "half (opcode 0x0 reply)")):
        hits = np.nonzero(mask)[0]
        if len(hits):
            j = int(hits[0])
            problems.append((int(sg_idx[j]), 1, text(j, int(sg_idx[j]))))

    # the few calibration frames, in order (a row request sets the row of the replies after it)
    rows: dict[int, list[float | None]] = {}
    requested_row: int | None = None
    counts: tuple[int, int] | None = None
    for i in np.nonzero(mine & (np.isin(op, OP_MATRIX) | (op == OP_COUNTS)))[0]:
        o, n, payload = int(op[i]), int(dlc[i]), bytes(data[i, :dlc[i]])
        if o == OP_COUNTS:
            if n == 8:
                counts = struct.unpack(">II", payload)
            continue
        if o == OP_MATRIX[0] and n == 1:
            requested_row = payload[0]
            continue
        if n != 8:
            continue
        row = requested_row if requested_row is not None else len(
            [r for r in rows.values() if None not in r])
        if not 0 <= row <= 5:
            problems.append((int(i), 1, f"calibration matrix row {row} out of range 0-5"))
            break
        cols = rows.setdefault(row, [None] * 6)
        k = OP_MATRIX.index(o) * 2
        cols[k:k + 2] = struct.unpack(">ff", payload)
    if problems:
        raise RecordingError(f"{source}: {min(problems)[2]}")
    if n_sg and kind[-1] == 0:
        raise RecordingError(f"{source}: strain-gauge reading at {t[sg_idx[-1]]:.6f} s is missing its "
                             "second half (opcode 0x1 reply); the log may be truncated")
    if not n_sg:
        if other_ids and not rows:
            ids = ", ".join(f"0x{i:X}" for i in sorted(other_ids)[:8])
            raise RecordingError(f"{source}: no frame of an ATI sensor with base id 0x{base_id:X}; "
                                 f"unknown CAN ids {ids} (set [ft] base_id in recording.toml?)")
        raise RecordingError(f"{source}: the log holds no strain-gauge frames (opcode 0x0/0x1 "
                             f"replies of base id 0x{base_id:X})")
    a, b = data[sg_idx[0::2]], data[sg_idx[1::2]]
    gauges = np.stack([_be16(a, 2), _be16(b, 0), _be16(a, 4), _be16(b, 2), _be16(a, 6), _be16(b, 4)],
                      axis=1).astype(float)
    cal = _calibration_from_log(rows, counts, calibration, source)
    wrench = cal.wrench(gauges)
    return WrenchSeries(t[sg_idx[0::2]].copy(), wrench[:, :3], wrench[:, 3:], source=source)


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


#: parsed DBC databases by (file name suffix, SHA-1 of the content): a batch of recordings that
#: share one DBC (copied next to each recording) parses it once; cantools' parse is about 5 ms
_DBC_CACHE: dict[tuple[str, str], object] = {}
_DBC_CACHE_MAX = 32


def _dbc_digest(dbc_path: Path) -> str:
    """SHA-1 of the DBC file's content; RecordingError naming the file when it cannot be read."""
    import hashlib

    try:
        return hashlib.sha1(Path(dbc_path).read_bytes()).hexdigest()
    except FileNotFoundError:
        raise RecordingError(f"{dbc_path}: DBC file not found") from None
    except OSError as exc:
        raise RecordingError(f"{dbc_path}: cannot read DBC file: {exc.strerror or exc}") from None


def _load_dbc(dbc_path: Path):
    import cantools

    key = (Path(dbc_path).suffix.lower(), _dbc_digest(dbc_path))
    if key in _DBC_CACHE:
        return _DBC_CACHE[key]
    try:
        db = cantools.database.load_file(str(dbc_path))
        if len(_DBC_CACHE) >= _DBC_CACHE_MAX:
            _DBC_CACHE.pop(next(iter(_DBC_CACHE)))
        _DBC_CACHE[key] = db
        return db
    except FileNotFoundError:
        raise RecordingError(f"{dbc_path}: DBC file not found") from None
    except Exception as exc:  # cantools raises many parser error types
        raise RecordingError(f"{dbc_path}: cannot read DBC file: {_one_line(exc)}") from None


#: format of the DBC layouts kept in the cache folder (hiddenprops.cache): bump when it changes
DBC_LAYOUT_VERSION = 1
_LAYOUTS: dict[str, "DbcLayout"] = {}


@dataclass(frozen=True)
class DbcSignal:
    """What the array decoder reads of a cantools signal (the same attribute names)."""

    name: str
    start: int
    length: int
    byte_order: str
    is_signed: bool
    scale: float
    offset: float
    is_float: bool
    is_multiplexer: bool
    multiplexer_ids: tuple | None


@dataclass(frozen=True)
class DbcMessage:
    """What the array decoder reads of a cantools message (the same attribute names)."""

    frame_id: int
    length: int
    multiplexed: bool
    signals: tuple[DbcSignal, ...]

    def is_multiplexed(self) -> bool:
        return self.multiplexed


@dataclass(frozen=True)
class DbcLayout:
    """The messages and signals of a DBC file, as cantools parsed it once: kept in the cache folder
    by the file's SHA-1, so later runs decode integer signals without importing cantools (with
    python-can, about 65 ms of every worker's start)."""

    messages: tuple[DbcMessage, ...]

    @classmethod
    def from_cantools(cls, db) -> "DbcLayout":
        return cls(tuple(DbcMessage(int(m.frame_id), int(m.length), bool(m.is_multiplexed()), tuple(
            DbcSignal(s.name, int(s.start), int(s.length), str(s.byte_order), bool(s.is_signed),
                      float(s.scale), float(s.offset), bool(s.is_float), bool(s.is_multiplexer),
                      tuple(s.multiplexer_ids) if s.multiplexer_ids else None)
            for s in m.signals)) for m in db.messages))

    def to_json(self) -> str:
        import json
        from dataclasses import asdict

        return json.dumps({"version": DBC_LAYOUT_VERSION, "messages": [asdict(m) for m in self.messages]})

    @classmethod
    def from_json(cls, text: str) -> "DbcLayout":
        import json

        d = json.loads(text)
        if d.get("version") != DBC_LAYOUT_VERSION:
            raise ValueError("another layout version")
        return cls(tuple(DbcMessage(m["frame_id"], m["length"], m["multiplexed"], tuple(
            DbcSignal(**{**s, "multiplexer_ids": tuple(s["multiplexer_ids"]) if s["multiplexer_ids"] else None})
            for s in m["signals"])) for m in d["messages"]))


def _dbc_layout(dbc_path: Path):
    """The DBC's :class:`DbcLayout` from this process or the cache folder, else the cantools
    database (parsed now, and its layout saved for the next run)."""
    from ..cache import cache_root, write_atomic

    digest = _dbc_digest(dbc_path)
    if digest in _LAYOUTS:
        return _LAYOUTS[digest]
    cached = cache_root() / "dbc" / f"{digest}.json"
    try:
        layout = DbcLayout.from_json(cached.read_text())
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        layout = None  # none yet, or damaged: parse again
    db = layout
    if layout is None:
        db = _load_dbc(dbc_path)
        layout = DbcLayout.from_cantools(db)
        write_atomic(cached, layout.to_json())
    _LAYOUTS[digest] = layout
    return db


def _dbc_columns(db, dbc_path: Path) -> dict[str, int]:
    """Signal name -> wrench column (0-2 force, 3-5 torque)."""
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
    return names


def _simple_signal(sig) -> bool:
    """A signal the array decoder reads bit for bit as cantools does: an integer of 1-63 bits,
    not multiplexed."""
    return (not sig.is_float and 1 <= sig.length <= 63 and not sig.multiplexer_ids
            and not sig.is_multiplexer)


def _signal_values(sig, data: np.ndarray) -> np.ndarray:
    """Physical values (raw * scale + offset) of integer signal ``sig`` in frames ``data`` (n, 8)."""
    mask = np.uint64((1 << sig.length) - 1)
    if sig.byte_order == "little_endian":
        raw = (data.view("<u8")[:, 0] >> np.uint64(sig.start)) & mask
    else:  # Motorola: the DBC start bit is the MSB, numbered within its byte from the LSB
        msb = 8 * (sig.start // 8) + (7 - sig.start % 8)
        shift = 64 - (msb + sig.length)
        if shift < 0:
            raise ValueError("signal runs past the 8 data bytes")
        raw = (data.view(">u8")[:, 0].astype(np.uint64) >> np.uint64(shift)) & mask
    value = raw.astype(np.int64)
    if sig.is_signed:
        value = np.where(value >= (1 << (sig.length - 1)), value - (1 << sig.length), value)
    return value * float(sig.scale) + float(sig.offset)


def decode_dbc(messages: Iterable, source: str, dbc_path: str | Path) -> WrenchSeries:
    """Decode frames with a DBC file (cantools).  A sample is emitted each time all six signals
    have been updated, stamped with the time of the frame that completed it.

    Integer signals of classic (8-byte) messages without multiplexing are extracted from all
    frames at once with numpy, bit for bit as cantools decodes them (``tests/test_decoders.py``
    checks this on random layouts of both byte orders); anything else (float or multiplexed
    signals, CAN FD, a frame shorter than its message) is decoded frame by frame by cantools."""
    from .fastlog import FrameArrays

    dbc_path = Path(dbc_path)
    db = _dbc_layout(dbc_path)
    names = _dbc_columns(db, dbc_path)
    fr = FrameArrays.from_messages(messages)
    backwards = _time_order(fr, source)
    by_id = {m.frame_id: m for m in db.messages}
    relevant = np.isin(fr.arbitration_id, list(by_id)) & ~fr.is_error_frame
    idx = np.nonzero(relevant)[0]
    simple = fr.data.shape[1] == 8
    for fid in distinct(fr.arbitration_id[idx]):
        m = by_id[fid]
        rows = idx[fr.arbitration_id[idx] == fid]
        if (m.length > 8 or m.is_multiplexed() or np.any(fr.length[rows] < m.length)
                or not all(_simple_signal(sg) for sg in m.signals if sg.name in names)):
            simple = False
    if not simple:
        if isinstance(db, DbcLayout):
            db = _load_dbc(dbc_path)  # frame by frame: cantools itself
        return _decode_dbc_frames(fr, source, db, names, dbc_path)
    if backwards is not None:
        raise RecordingError(f"{source}: {backwards[1]}")
    # per relevant frame: the columns it updates and their values
    values = np.full((len(idx), 6), np.nan)
    bits = np.zeros(len(idx), dtype=np.int64)
    ids = fr.arbitration_id[idx]
    for fid in distinct(ids):
        sel = ids == fid
        data = fr.data[idx[sel]]
        for sg in by_id[fid].signals:
            if sg.name in names:
                col = names[sg.name]
                values[sel, col] = _signal_values(sg, data)
                bits[sel] |= 1 << col
    emit: list[int] = []
    updated = 0
    for k, b in enumerate(bits.tolist()):
        updated |= b
        if updated == 63:
            emit.append(k)
            updated = 0
    if not emit:
        raise RecordingError(f"{source}: no frame matches the force/torque messages of {dbc_path.name}")
    # the latest value of each column at each emitting frame (forward fill per column)
    pos = np.arange(len(idx))
    out = np.empty((len(emit), 6))
    for col in range(6):
        have = ~np.isnan(values[:, col])
        last = np.maximum.accumulate(np.where(have, pos, -1))
        out[:, col] = values[last[emit], col]
    t = fr.timestamp[idx[emit]]
    return WrenchSeries(t.copy(), out[:, :3], out[:, 3:], source=source)


def _decode_dbc_frames(frames, source: str, db, names: dict[str, int], dbc_path: Path) -> WrenchSeries:
    """:func:`decode_dbc` frame by frame through cantools (every DBC feature, exact errors)."""
    ids = {m.frame_id for m in db.messages}
    latest = np.zeros(6)
    updated: set[int] = set()
    times: list[float] = []
    values: list[np.ndarray] = []
    stream = in_time_order(frames, source)
    for t, msg in stream:
        if msg.arbitration_id not in ids or msg.is_error_frame:
            continue
        try:
            decoded = db.decode_message(msg.arbitration_id, bytes(msg.data), decode_choices=False)
        except Exception as exc:
            raise RecordingError(f"{source}: frame {stream.count} (id 0x{msg.arbitration_id:X}) does not "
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
