"""CAN I/O through python-can: recorded logs (any format python-can reads) and a live ATI sensor."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import RecordingError, SensorTimeoutError
from ._files import existing_file
from .decoders import (DEFAULT_BASE_ID, OP_COUNTS, OP_MATRIX, OP_SG0, OP_SG1, AtiCalibration,
                       _one_line, ati_id)

#: suffixes python-can's LogReader understands (also compressed with .gz)
CAN_LOG_SUFFIXES = (".log", ".asc", ".blf", ".csv", ".trc", ".mf4")
#: the formats `hiddenprops record` writes (MF4 needs asammdf, which hiddenprops does not install)
RECORD_SUFFIXES = tuple(s for s in CAN_LOG_SUFFIXES if s != ".mf4")


_CANDUMP = None


def _bad_candump_line(path: Path) -> tuple[int, str] | None:
    """(line number, text) of the first line of a candump log that is not a frame, if any."""
    import re

    global _CANDUMP
    if _CANDUMP is None:
        _CANDUMP = re.compile(r"^\(\d+(?:\.\d+)?\)\s+\S+\s+[0-9A-Fa-f]{1,8}#(?:#[0-9A-Fa-f])?"
                              r"[0-9A-Fa-fR.]*(?:\s+[RT])?\s*$")
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.read().split("\n")
    except OSError:
        return None
    for n, line in enumerate(lines, 1):
        if line.strip() and not _CANDUMP.match(line):
            if n == len(lines):  # no newline after it: the file stops inside this frame
                return n, "truncated: the file ends inside a frame"
            return n, f"not a candump frame: {line[:60]!r}"
    return None


def read_can_log(path: str | Path) -> list:
    """Read every frame of a CAN log with python-can's :class:`can.LogReader`.

    Returns a list of :class:`can.Message` (or, for candump and ASC logs in their common form, of
    the equivalent :class:`~hiddenprops.io.fastlog.Frame`: :mod:`hiddenprops.io.fastlog`).  Raises :class:`RecordingError` naming the file when it
    is missing, empty, of an unknown format or cannot be parsed (a truncated or damaged file).
    """
    from .fastlog import read_fast

    path = existing_file(path)
    fast = read_fast(path)  # candump and ASC in their common form; None: python-can reads it
    if fast:
        return fast
    import can  # 50-70 ms to import: only for the files the fast readers leave to it
    try:
        with can.LogReader(str(path)) as reader:
            messages = list(reader)
            declared = getattr(reader, "file_size", None)  # BLF headers record the file's size
    except ValueError as exc:
        if "unknown file type" in str(exc).lower() or "no write support" in str(exc).lower():
            raise RecordingError(f"{path}: not a CAN log format python-can reads "
                                 f"({', '.join(CAN_LOG_SUFFIXES)})") from None
        bad = _bad_candump_line(path) if path.suffix.lower() == ".log" else None
        if bad is not None:
            raise RecordingError(f"{path} line {bad[0]}: {bad[1]}") from None
        raise RecordingError(f"{path}: cannot parse CAN log (truncated or damaged?): "
                             f"{_one_line(exc)}") from None
    except Exception as exc:  # python-can's readers raise struct.error, IndexError, BLFParseException...
        bad = _bad_candump_line(path) if path.suffix.lower() == ".log" else None
        if bad is not None:
            raise RecordingError(f"{path} line {bad[0]}: {bad[1]}") from None
        raise RecordingError(f"{path}: cannot parse CAN log (truncated or damaged?): "
                             f"{_one_line(exc)}") from None
    size = path.stat().st_size
    if isinstance(declared, int) and 0 < size < declared:
        raise RecordingError(f"{path}: truncated BLF file ({size} of {declared} bytes)")
    if not messages:
        raise RecordingError(f"{path}: the CAN log holds no frames")
    return messages


# --- live sensor ---------------------------------------------------------------------------------

class AtiBusClient:
    """Polls an ATI F/T sensor over any python-can bus.

    Every frame sent or received is passed to ``listener`` (e.g. a :class:`can.Logger`), so the log
    it writes holds requests, replies and the start-up calibration read, which
    :func:`~hiddenprops.io.decoders.decode_ati` reads back.
    """

    def __init__(self, bus, base_id: int = DEFAULT_BASE_ID, timeout_s: float = 0.1,
                 listener: Callable | None = None, channel: str | None = None):
        self.bus = bus
        self.base_id = base_id
        self.timeout_s = timeout_s
        self.listener = listener
        self.channel = channel

    def _log(self, msg) -> None:
        """Pass ``msg`` to the listener, with this client's channel (received frames carry the
        bus's own channel name, which a BLF log cannot store when it ends in a large number)."""
        if self.listener is not None:
            if self.channel is not None and msg.channel != self.channel:
                import copy

                msg = copy.copy(msg)
                msg.channel = self.channel
            self.listener(msg)

    def _send(self, opcode: int, data: bytes = b"") -> None:
        import can

        msg = can.Message(arbitration_id=ati_id(self.base_id, opcode), data=data,
                          is_extended_id=False, timestamp=time.time(), channel=self.channel)
        self.bus.send(msg)
        self._log(msg)

    def _expect(self, opcodes: tuple[int, ...], what: str) -> dict[int, bytes]:
        """Wait for one reply on each of ``opcodes``; other frames are logged and skipped."""
        want = {ati_id(self.base_id, op): op for op in opcodes}
        got: dict[int, bytes] = {}
        deadline = time.monotonic() + self.timeout_s
        while len(got) < len(want):
            left = deadline - time.monotonic()
            msg = self.bus.recv(timeout=max(left, 0.0)) if left > 0 else None
            if msg is None:
                raise SensorTimeoutError(f"ATI sensor 0x{self.base_id:X} did not answer {what} "
                                         f"within {self.timeout_s * 1000:.0f} ms")
            if msg.timestamp == 0:
                msg.timestamp = time.time()
            self._log(msg)
            if msg.arbitration_id in want and len(msg.data) > 0:
                got[want[msg.arbitration_id]] = bytes(msg.data)
        return got

    def read_calibration(self) -> AtiCalibration:
        """Read the 6x6 matrix (opcodes 0x2-0x4) and counts per unit (opcode 0x7)."""
        import struct

        matrix = np.zeros((6, 6))
        for row in range(6):
            self._send(OP_MATRIX[0], bytes([row]))
            parts = self._expect(OP_MATRIX, f"the calibration-matrix request (row {row})")
            for k, op in enumerate(OP_MATRIX):
                matrix[row, 2 * k:2 * k + 2] = struct.unpack(">ff", parts[op])
        self._send(OP_COUNTS)
        cpf, cpt = struct.unpack(">II", self._expect((OP_COUNTS,), "the counts request")[OP_COUNTS])
        return AtiCalibration(matrix, cpf, cpt)

    def read_gauges(self) -> tuple[int, list[int]]:
        """One strain-gauge reading: (status, [SG0..SG5])."""
        import struct

        self._send(OP_SG0)
        parts = self._expect((OP_SG0, OP_SG1), "a strain-gauge request")
        if len(parts[OP_SG0]) != 8 or len(parts[OP_SG1]) != 6:
            raise RecordingError(f"ATI sensor 0x{self.base_id:X}: malformed strain-gauge reply")
        status, sg0, sg2, sg4 = struct.unpack(">Hhhh", parts[OP_SG0])
        sg1, sg3, sg5 = struct.unpack(">hhh", parts[OP_SG1])
        return status, [sg0, sg1, sg2, sg3, sg4, sg5]

    def poll(self, duration_s: float, rate_hz: float, progress: Callable[[int], None] | None = None,
             on_reading: Callable[[float, list[int]], bool] | None = None) -> int:
        """Poll strain gauges at ``rate_hz`` for ``duration_s`` seconds; returns readings taken.
        ``on_reading(t, gauges)`` (seconds since the start, SG0..SG5) is called after each reading;
        when it returns True, polling stops early."""
        period = 1.0 / rate_hz
        total = max(1, int(round(duration_s * rate_hz)))
        start = time.monotonic()
        for n in range(total):
            delay = start + n * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            _, gauges = self.read_gauges()
            if progress is not None:
                progress(1)
            if on_reading is not None and on_reading(time.monotonic() - start, gauges):
                return n + 1
        return total


def record_ati(out: str | Path, interface: str, channel: str, duration_s: float, rate_hz: float,
               base_id: int = DEFAULT_BASE_ID, bitrate: int | None = None, timeout_s: float = 0.1,
               bus_factory: Callable | None = None, progress: Callable[[int], None] | None = None,
               on_wrench: Callable[[float, "np.ndarray"], bool] | None = None) -> int:
    """Record an ATI sensor into a CAN log at ``out`` (format by suffix, as python-can's Logger).

    The calibration read at start-up is in the log, so ``measure`` needs no calibration matrix.
    Refuses to overwrite ``out``.  Returns the number of strain-gauge readings written.
    ``on_wrench(t, wrench)`` gets each reading as seconds and (6,) N / Nm, through the sensor's own
    calibration; True from it ends the recording early (``record --live --until-std``).
    """
    import can

    out = Path(out)
    if out.exists():
        raise RecordingError(f"{out}: already exists; not overwriting it")
    if not out.parent.is_dir():
        raise RecordingError(f"{out}: folder {out.parent} does not exist")
    kwargs = {"interface": interface, "channel": channel}
    if bitrate:
        kwargs["bitrate"] = bitrate
    try:
        bus = bus_factory() if bus_factory else can.Bus(**kwargs)
    except Exception as exc:
        raise RecordingError(f"cannot open CAN bus {interface}:{channel}: {_one_line(exc)}") from None
    tmp = out.with_name(out.stem + ".partial" + out.suffix)
    log_channel = channel
    if out.suffix.lower() == ".blf":  # BLF stores the channel as a 16-bit number
        number = can.util.channel2int(channel)
        if number is None or not 0 <= number <= 0xFFFF:
            log_channel = 0  # "vcan-8c905148" would be channel 905148: python-can's writer fails
    try:
        with bus, can.Logger(str(tmp)) as logger:
            client = AtiBusClient(bus, base_id, timeout_s, logger.on_message_received, log_channel)
            cal = client.read_calibration()
            hook = None
            if on_wrench is not None:
                def hook(t, gauges):
                    return on_wrench(t, cal.wrench(np.array([gauges]))[0])
            n = client.poll(duration_s, rate_hz, progress, hook)
        tmp.replace(out)
    except SensorTimeoutError as exc:
        raise SensorTimeoutError(f"{interface}:{channel}: {exc}; {out} not written") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return n


# --- writing logs (synthetic recordings, tests) --------------------------------------------------

def ati_messages(t: np.ndarray, wrench: np.ndarray, calibration: AtiCalibration,
                 base_id: int = DEFAULT_BASE_ID, include_calibration: bool = True,
                 t0: float = 0.0, channel: str = "can0", status: int = 0) -> list:
    """The frames a polling driver exchanges with an ATI sensor: optional start-up reads of the
    matrix and counts, then per reading a request and its two replies (0.2 ms apart).

    t: (n,) seconds; wrench: (n, 6) N and Nm.
    """
    import can

    from .decoders import encode_counts, encode_matrix_row, encode_sg_replies

    def m(ts, op, data):
        return can.Message(timestamp=float(t0 + ts), arbitration_id=ati_id(base_id, op), data=data,
                           is_extended_id=False, channel=channel, dlc=len(data))

    out = []
    start = float(t[0]) - 0.05
    if include_calibration:
        for row in range(6):
            ts = start + row * 0.002
            out.append(m(ts, OP_MATRIX[0], bytes([row])))
            for k, (op, payload) in enumerate(zip(OP_MATRIX, encode_matrix_row(calibration.matrix[row]))):
                out.append(m(ts + 0.0002 * (k + 1), op, payload))
        ts = start + 0.02
        out.append(m(ts, OP_COUNTS, b""))
        out.append(m(ts + 0.0002, OP_COUNTS, encode_counts(calibration.counts_per_force,
                                                           calibration.counts_per_torque)))
    sg = calibration.strain_gauges(wrench)
    for ti, g in zip(t, sg):
        first, second = encode_sg_replies(status, g)
        out.append(m(ti, OP_SG0, b""))
        out.append(m(ti + 0.0002, OP_SG0, first))
        out.append(m(ti + 0.0004, OP_SG1, second))
    return out


def write_can_log(path: str | Path, messages: list) -> None:
    """Write frames with python-can's :class:`can.Logger` (format by suffix)."""
    import can

    with can.Logger(str(path)) as logger:
        for msg in messages:
            logger.on_message_received(msg)
