"""Fast readers for the two text CAN log formats a robot lab writes most: candump ``.log`` and
Vector ``.asc``.

python-can's readers build a validated :class:`can.Message` per frame, line by line; for a 6 s
recording at 250 Hz (about 3,600 frames) that is most of ``hiddenprops measure``'s time.  These
readers match the whole file with one compiled regular expression and build a light
:class:`Frame` per frame (the fields the decoders read).  They cover the common subset: classic
CAN data frames, hex ids and data, relative ASC timestamps (what python-can's ``LogReader``
gives).  A file with anything else (remote, error or CAN FD frames, decimal ASC, a line they do
not recognise) returns None and is read by python-can instead, so every file reads the same as
with python-can: ``tests/test_fastlog.py`` checks them frame for frame on every sample and on random
logs written by python-can.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import repeat
from pathlib import Path

import numpy as np
from struct import error as _struct_error


@dataclass(slots=True)
class Frame:
    """One CAN frame (the attributes of :class:`can.Message` the decoders use)."""

    timestamp: float
    arbitration_id: int
    data: bytes
    dlc: int
    is_extended_id: bool
    channel: int | str | None
    is_rx: bool = True
    is_remote_frame: bool = False
    is_error_frame: bool = False
    is_fd: bool = False


_CANDUMP = re.compile(rb"^\((\d+(?:\.\d+)?)\)[ \t]+(\S+)[ \t]+([0-9A-Fa-f]{1,8})#([0-9A-Fa-f]*)"
                      rb"(?:[ \t]+([RT]))?[ \t]*\r?$", re.MULTILINE)
_CAN_ERR_FLAG = 0x20000000


_NONBLANK = re.compile(rb"^[ \t\r\f\v]*[^\s]", re.MULTILINE)


def _line_count(raw: bytes) -> int:
    """Number of lines, blank or not (fast: the common file has no blank line)."""
    return raw.count(b"\n") + (0 if raw.endswith(b"\n") or not raw else 1)


def _lines(raw: bytes) -> int:
    """Number of non-blank lines."""
    return len(_NONBLANK.findall(raw))


@dataclass
class FrameArrays:
    """The frames of a CAN log as arrays, one row per frame (what the vectorised decoders read).

    Iterating gives :class:`Frame` objects, so code written for python-can's messages works
    unchanged.  ``data`` is (n, width) uint8: each frame's ``length`` data bytes, then zeros
    (``length`` is ``dlc`` except for remote frames, which carry no data)."""

    timestamp: np.ndarray        # (n,) float64, seconds
    arbitration_id: np.ndarray   # (n,) int64
    dlc: np.ndarray              # (n,) int64, data bytes
    data: np.ndarray             # (n, width) uint8
    is_extended_id: np.ndarray   # (n,) bool
    channel: list                # (n,) int | str | None
    is_rx: np.ndarray            # (n,) bool
    is_remote_frame: np.ndarray  # (n,) bool
    is_error_frame: np.ndarray   # (n,) bool
    length: np.ndarray | None = None  # (n,) int64, data bytes (default: dlc, 0 for remote frames)

    def __post_init__(self) -> None:
        if self.length is None:
            self.length = np.where(self.is_remote_frame, 0, self.dlc)

    def __len__(self) -> int:
        return len(self.timestamp)

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, i: int) -> Frame:
        return Frame(float(self.timestamp[i]), int(self.arbitration_id[i]),
                     bytes(self.data[i, :int(self.length[i])]), int(self.dlc[i]),
                     bool(self.is_extended_id[i]), self.channel[i], bool(self.is_rx[i]),
                     bool(self.is_remote_frame[i]), bool(self.is_error_frame[i]))

    @classmethod
    def from_messages(cls, messages) -> "FrameArrays":
        """Arrays of any sequence of python-can messages (or :class:`Frame` objects)."""
        if isinstance(messages, cls):
            return messages
        msgs = list(messages)
        payloads = [bytes(m.data) if m.data is not None else b"" for m in msgs]
        width = max([8] + [len(p) for p in payloads])
        return cls(np.array([float(m.timestamp) for m in msgs], dtype=float),
                   np.array([int(m.arbitration_id) for m in msgs], dtype=np.int64),
                   np.array([int(m.dlc) for m in msgs], dtype=np.int64),
                   _pad_rows(payloads, width),
                   np.array([bool(m.is_extended_id) for m in msgs], dtype=bool),
                   [m.channel for m in msgs],
                   np.array([bool(getattr(m, "is_rx", True)) for m in msgs], dtype=bool),
                   np.array([bool(getattr(m, "is_remote_frame", False)) for m in msgs], dtype=bool),
                   np.array([bool(getattr(m, "is_error_frame", False)) for m in msgs], dtype=bool),
                   np.array([len(p) for p in payloads], dtype=np.int64))


def _pad_rows(payloads: list[bytes], width: int) -> np.ndarray:
    """(n, width) uint8 of byte strings, zero-padded on the right."""
    joined = b"".join(p.ljust(width, b"\0") for p in payloads)
    return np.frombuffer(joined, dtype=np.uint8).reshape(len(payloads), width).copy()


def _hex_rows(hexes: list[bytes], width: int = 8) -> np.ndarray | None:
    """(n, width) uint8 of hex strings of at most ``width`` bytes (None if one is longer)."""
    if not hexes:
        return np.zeros((0, width), dtype=np.uint8)
    if max(map(len, hexes)) > 2 * width:
        return None
    joined = b"".join(map(bytes.ljust, hexes, repeat(2 * width), repeat(b"0")))
    return np.frombuffer(bytes.fromhex(joined.decode()), dtype=np.uint8).reshape(len(hexes), width).copy()


def _floats(texts: list[bytes]) -> np.ndarray:
    """Decimal texts as float64, each through ``float()`` as python-can parses a timestamp."""
    return np.fromiter(map(float, texts), float, len(texts))


def _hex_ids(texts) -> np.ndarray:
    """int64 of hex texts of 1-8 digits: left-padded to 8, decoded at once as big-endian uint32."""
    if not texts:
        return np.zeros(0, dtype=np.int64)
    joined = b"".join(map(bytes.rjust, texts, repeat(8), repeat(b"0")))
    return np.frombuffer(bytes.fromhex(joined.decode()), dtype=">u4").astype(np.int64)


_CANDUMP_TS = re.compile(rb"(?:\(\d+(?:\.\d+)?\)\n)*\(\d+(?:\.\d+)?\)")
_CANDUMP_FRAME = re.compile(rb"(?:[0-9A-Fa-f]{1,8}#[0-9A-Fa-f]*\n)*[0-9A-Fa-f]{1,8}#[0-9A-Fa-f]*")


def _candump_columns(raw: bytes) -> tuple | None:
    """(timestamps, channels, ids, data, directions) of a candump file whose every line is
    ``(ts) channel id#data [R|T]`` with the same number of fields, split at once on whitespace
    and checked a column at a time (3-4x faster than matching each line); None for any other
    layout (blank or indented lines, CR, form feeds, mixed fields): the line regex decides then.

    Why the columns are the lines' fields: every line starts with "(" and the file holds no
    other "(", so the timestamp column's tokens, which all start with "(", are the lines' first
    fields in order, and each line has exactly ``len(tokens) / lines`` fields."""
    if not raw.startswith(b"(") or any(c in raw for c in (b"\r", b"\x0b", b"\x0c")):
        return None
    lines = _line_count(raw)
    if raw.count(b"\n(") != lines - 1 or raw.count(b"(") != lines or raw.count(b")") != lines:
        return None
    tokens = raw.split()
    k, extra = divmod(len(tokens), lines)
    if extra or k not in (3, 4):
        return None
    ts, chans, frames = tokens[0::k], tokens[1::k], tokens[2::k]
    if k == 4:
        rxs = tokens[3::4]
        if not set(rxs) <= {b"R", b"T"}:
            return None
    else:
        rxs = [b""] * lines
    stamps = b"\n".join(ts)
    if _CANDUMP_TS.fullmatch(stamps) is None:
        return None
    joined = b"\n".join(frames)
    if _CANDUMP_FRAME.fullmatch(joined) is None:
        return None
    parts = joined.replace(b"#", b"\n").split(b"\n")
    return stamps.translate(None, b"()").split(b"\n"), chans, parts[0::2], parts[1::2], rxs


def read_candump(path: str | Path) -> FrameArrays | None:
    """Frames of a candump log, or None when the file is outside the fast subset (see module)."""
    raw = Path(path).read_bytes()
    columns = _candump_columns(raw)
    if columns is None:
        found = _CANDUMP.findall(raw)
        if not found or (len(found) != _line_count(raw) and len(found) != _lines(raw)):
            return None
        columns = zip(*found)
    ts, chans, cids, datas, rxs = columns
    ids = _hex_ids(cids)
    if np.any(ids & _CAN_ERR_FLAG):
        return None  # error frames: python-can's rules
    n = len(ts)
    sizes = np.fromiter(map(len, datas), np.int64, n)
    if np.any(sizes % 2):
        return None  # an odd number of hex digits: python-can's rules
    data = _hex_rows(list(datas))
    if data is None:
        return None  # more than 8 data bytes: python-can's rules
    names: dict[bytes, int | str] = {}
    for ch in set(chans):
        text = ch.decode()
        names[ch] = int(text) if text.isdigit() else text
    channel = [names[chans[0]]] * n if len(names) == 1 else [names[c] for c in chans]
    return FrameArrays(_floats(list(ts)), ids & 0x1FFFFFFF, sizes // 2, data,
                       np.fromiter(map(len, cids), np.int64, n) > 3, channel,
                       np.array(rxs, dtype=np.bytes_) != b"T", np.zeros(n, dtype=bool),
                       np.zeros(n, dtype=bool))


_ASC_FRAME_BODY = (rb"[ \t]*(\d+\.\d+)[ \t]+(\d+)[ \t]+([0-9A-Fa-f]{1,8})(x?)[ \t]+(Rx|Tx)[ \t]+d[ \t]+"
                   rb"([0-8])((?:[ \t]+[0-9A-Fa-f]{2})*)[ \t]*\r?")
_ASC_SKIP_BODY = (rb"(?i:[ \t]*(?:date[ \t].*|base[ \t]+hex.*|(?:no[ \t]+)?internal[ \t]+events[ \t]+logged.*|"
                  rb"//.*|Begin[ \t]+Triggerblock.*|End[ \t]+TriggerBlock.*|"
                  rb"\d+\.\d+[ \t]+Start of measurement.*)[ \t]*\r?)")
_ASC_FRAME = re.compile(rb"^" + _ASC_FRAME_BODY + rb"$", re.MULTILINE)
#: every line of a file in the fast subset: a frame (groups filled), a header/comment line or a
#: blank line (groups empty); one match per line, so a line that is neither shows as a missing match
#: a header, comment or blank line (no frame)
_ASC_OTHER_BODY = _ASC_SKIP_BODY + rb"|[ \t\r\f\v]*"
_ASC_LINE = re.compile(rb"^(?:" + _ASC_FRAME_BODY + rb"|" + _ASC_OTHER_BODY + rb")$", re.MULTILINE)


_ASC_OTHER = re.compile(_ASC_OTHER_BODY)
_ASC_TS = re.compile(rb"(?:\d+\.\d+\n)*\d+\.\d+")
_ASC_CHANNEL = re.compile(rb"(?:\d+\n)*\d+")
_ASC_ID = re.compile(rb"(?:[0-9A-Fa-f]{1,8}x?\n)*[0-9A-Fa-f]{1,8}x?")
_HEX_BYTE = np.zeros(256, dtype=bool)
_HEX_BYTE[np.frombuffer(b"0123456789abcdefABCDEF", np.uint8)] = True
_BLANK_BYTE = np.zeros(256, dtype=bool)
_BLANK_BYTE[np.frombuffer(b" \t\n", np.uint8)] = True


def _hex_pairs_only(a: np.ndarray) -> bool:
    """True when the bytes ``a`` (uint8) are hex digits in runs of exactly two, between blanks
    (spaces, tabs, newlines): what the line regex's data group ``([ \t]+[0-9A-Fa-f]{2})*``
    accepts on each line."""
    hexes = _HEX_BYTE[a]
    if not np.all(hexes | _BLANK_BYTE[a]):
        return False
    edges = np.diff(np.concatenate(([False], hexes, [False])).astype(np.int8))
    return bool(np.all(np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1) == 2))


def _asc_columns(raw: bytes, first: int) -> tuple | None:
    """(timestamps, channels, ids, extended, directions, DLCs, data hex) of an ASC file whose
    frame lines run unbroken from the one at byte ``first`` to the trailer: each line split into
    its fields once and the fields checked a column at a time (about 2x faster than the line
    regex); None for any other layout (the line regex decides then)."""
    if any(c in raw for c in (b"\r", b"\x0b", b"\x0c")):
        return None
    lines = raw.split(b"\n")
    i0 = raw.count(b"\n", 0, first)
    i1 = len(lines)
    while i1 > i0 and _ASC_FRAME.fullmatch(lines[i1 - 1]) is None:
        i1 -= 1
    if i1 == i0 or any(_ASC_OTHER.fullmatch(x) is None for x in lines[:i0] + lines[i1:]):
        return None
    # time, channel, id, direction, "d", then the DLC and the data bytes as one field
    rows = [x.split(None, 5) for x in lines[i0:i1]]
    if set(map(len, rows)) != {6}:
        return None
    ts, chans, ids, dirs, ds, rests = zip(*rows)
    if not (set(ds) == {b"d"} and set(dirs) <= {b"Rx", b"Tx"}):
        return None
    ids_text = b"\n".join(ids)
    if (_ASC_TS.fullmatch(b"\n".join(ts)) is None or _ASC_CHANNEL.fullmatch(b"\n".join(chans)) is None
            or _ASC_ID.fullmatch(ids_text) is None):
        return None
    text = np.frombuffer(b"\n".join(rests), np.uint8).copy()
    starts = np.concatenate(([0], np.flatnonzero(text == ord("\n")) + 1))
    dlc = text[starts].astype(np.int64) - ord("0")
    after = text[np.minimum(starts + 1, len(text) - 1)]
    one_digit = (starts + 1 >= len(text)) | _BLANK_BYTE[after]  # the DLC field ends there
    if np.any((dlc < 0) | (dlc > 8)) or not np.all(one_digit):
        return None
    text[starts] = ord(" ")
    if not _hex_pairs_only(text):
        return None
    hexes = text.tobytes().translate(None, b" \t").split(b"\n")
    ends = np.frombuffer(ids_text + b"\n", np.uint8)
    extended = ends[np.flatnonzero(ends == ord("\n")) - 1] == ord("x")  # the id's last character
    return ts, chans, ids_text.replace(b"x", b"").split(b"\n"), extended, dirs, dlc, hexes


def read_asc(path: str | Path) -> FrameArrays | None:
    """Frames of a Vector ASC log, or None when the file is outside the fast subset."""
    raw = Path(path).read_bytes()
    first = _ASC_FRAME.search(raw)
    if first is None or re.search(rb"^[ \t]*base[ \t]+dec", raw[:first.start()],
                                  re.MULTILINE | re.IGNORECASE):
        return None
    if _header_eats_a_frame(raw[:first.end() + 1]):
        return None
    columns = _asc_columns(raw, first.start())
    if columns is None:
        lines = _ASC_LINE.findall(raw)
        if len(lines) != raw.count(b"\n") + 1:
            return None  # a line that is neither a frame nor a header line: python-can decides
        ts, chans, cids, exts, dirs, dlcs, datas = zip(*[f for f in lines if f[0]])
        hexes = [d.translate(None, b" \t") for d in datas]
        dlc = np.array(dlcs, dtype=np.bytes_).astype(np.int64)
        extended = np.array(exts, dtype=np.bytes_) == b"x"
    else:
        ts, chans, cids, extended, dirs, dlc, hexes = columns
    n = len(ts)
    have = np.fromiter(map(len, hexes), np.int64, n) // 2
    if np.any(have < dlc):
        return None  # fewer bytes than the DLC: python-can's rules
    data = _hex_rows(hexes)
    if data is None:
        return None
    data[np.arange(8)[None, :] >= dlc[:, None]] = 0  # bytes past the DLC are dropped
    names = {c: int(c) - 1 for c in set(chans)}
    channel = [names[chans[0]]] * n if len(names) == 1 else [names[c] for c in chans]
    return FrameArrays(_floats(list(ts)), _hex_ids(cids), dlc, data, extended, channel,
                       np.array(dirs, dtype=np.bytes_) == b"Rx", np.zeros(n, dtype=bool),
                       np.zeros(n, dtype=bool))


def _header_eats_a_frame(raw: bytes) -> bool:
    """python-can's ASC header scan consumes the first line that is not a date, base or comment
    line (normally "internal events logged" or "Begin Triggerblock"); when that line is a frame,
    python-can drops it, and the fast path leaves such a file to python-can."""
    for line in raw.split(b"\n"):
        text = line.strip()
        if re.match(rb"(?i)date\s+\w+\s+.+|base\s+(hex|dec)|//", text):
            continue
        return bool(_ASC_FRAME.match(line))
    return False


# --- BLF -----------------------------------------------------------------------------------------

#: one CAN_MESSAGE (type 1) or CAN_MESSAGE2 (type 86) object with a version-1 object header, as
#: python-can's BLF reader unpacks it (OBJ_HEADER_BASE, OBJ_HEADER_V1, CAN_MSG)
_BLF_CAN = np.dtype([("sig", "S4"), ("header_size", "<u2"), ("header_version", "<u2"),
                     ("obj_size", "<u4"), ("obj_type", "<u4"), ("flags", "<u4"), ("client", "<u2"),
                     ("obj_version", "<u2"), ("timestamp", "<u8"), ("channel", "<u2"),
                     ("msg_flags", "u1"), ("dlc", "u1"), ("can_id", "<u4"), ("data", "u1", (8,))])


def read_blf(path: str | Path) -> FrameArrays | None:
    """Frames of a Vector BLF log, or None when the file is outside the fast subset: every object
    in its containers a classic CAN message of one object size (what python-can's writer and most
    loggers write), no error frames, no CAN FD, no other object types, not truncated."""
    import struct
    import zlib

    raw = Path(path).read_bytes()
    if len(raw) < 144 or raw[:4] != b"LOGG":
        return None
    header = struct.unpack_from("<4sLBBBBBBBBQQLL8H8H", raw)
    if len(raw) < header[10]:
        return None  # truncated: python-can's path names it
    pos, chunks = header[1], []
    while pos + 16 <= len(raw):
        sig, _, _, size, kind = struct.unpack_from("<4sHHLL", raw, pos)
        if sig != b"LOBJ" or size < 32 or pos + size > len(raw):
            return None
        if kind == 10:  # LOG_CONTAINER: compression method, uncompressed size, then the data
            method = struct.unpack_from("<H", raw, pos + 16)[0]
            body = raw[pos + 32:pos + size]
            if method == 2:
                try:
                    body = zlib.decompressobj().decompress(body)
                except zlib.error:
                    return None
            elif method != 0:
                return None
            chunks.append(body)
        pos += size + size % 4
    if pos != len(raw):
        return None
    data = b"".join(chunks)
    if not data:
        return None
    first = np.frombuffer(data[:_BLF_CAN.itemsize], dtype=_BLF_CAN) if len(data) >= _BLF_CAN.itemsize else None
    if first is None:
        return None
    step = int(first["obj_size"][0])
    if step < _BLF_CAN.itemsize or step % 4 or len(data) % step:
        return None
    rec = np.lib.stride_tricks.as_strided(np.frombuffer(data, dtype=_BLF_CAN, count=1),
                                          shape=(len(data) // step,), strides=(step,))
    if (np.any(rec["sig"] != b"LOBJ") or np.any(rec["obj_size"] != step)
            or np.any(rec["header_version"] != 1) or np.any(rec["header_size"] != 32)
            or np.any((rec["obj_type"] != 1) & (rec["obj_type"] != 86)) or np.any(rec["dlc"] > 8)):
        return None
    start = _systemtime(header[14:22])
    ticks = rec["timestamp"].astype(float)
    seconds = np.where(rec["flags"] == 1, ticks / 1e5, ticks / 1e9) + start
    dlc = rec["dlc"].astype(np.int64)
    payload = rec["data"].copy()
    payload[np.arange(8)[None, :] >= dlc[:, None]] = 0
    can_id = rec["can_id"].astype(np.int64)
    return FrameArrays(seconds, can_id & 0x1FFFFFFF, dlc, payload, (can_id & 0x80000000) != 0,
                       (rec["channel"].astype(np.int64) - 1).tolist(), (rec["msg_flags"] & 1) == 0,
                       (rec["msg_flags"] & 0x80) != 0, np.zeros(len(rec), dtype=bool))


def _systemtime(st: tuple) -> float:
    """A BLF header's SYSTEMTIME (year, month, weekday, day, hour, minute, second, milliseconds)
    as a UTC POSIX timestamp in seconds, 0 when it is not a date: what python-can's BLF reader
    does, without importing python-can (50-70 ms) for a file the fast path reads."""
    import datetime

    try:
        return datetime.datetime(st[0], st[1], st[3], st[4], st[5], st[6], st[7] * 1000,
                                 tzinfo=datetime.timezone.utc).timestamp()
    except ValueError:
        return 0


def read_fast(path: str | Path) -> FrameArrays | None:
    """Frames of ``path`` by its suffix (.log candump, .asc, .blf), or None (use python-can)."""
    suffix = Path(path).suffix.lower()
    try:
        if suffix == ".log":
            return read_candump(path)
        if suffix == ".asc":
            return read_asc(path)
        if suffix == ".blf":
            return read_blf(path)
    except (OSError, ValueError, ArithmeticError, _struct_error):
        return None  # python-can names the problem
    return None
