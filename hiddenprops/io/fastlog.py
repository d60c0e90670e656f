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
from pathlib import Path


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


_CANDUMP = re.compile(rb"^\((\d+(?:\.\d+)?)\)[ \t]+(\S+)[ \t]+([0-9A-Fa-f]{1,8})#((?:[0-9A-Fa-f]{2})*)"
                      rb"(?:[ \t]+([RT]))?[ \t]*\r?$", re.MULTILINE)
_CAN_ERR_FLAG = 0x20000000


def _lines(raw: bytes) -> int:
    """Number of non-blank lines."""
    return sum(1 for line in raw.split(b"\n") if line.strip())


def read_candump(path: str | Path) -> list[Frame] | None:
    """Frames of a candump log, or None when the file is outside the fast subset (see module)."""
    raw = Path(path).read_bytes()
    found = _CANDUMP.findall(raw)
    if len(found) != _lines(raw):
        return None
    out = []
    channels: dict[bytes, int | str] = {}
    for ts, ch, cid, data, rx in found:
        can_id = int(cid, 16)
        if can_id & _CAN_ERR_FLAG:
            return None  # error frames: python-can's rules
        channel = channels.get(ch)
        if channel is None:
            text = ch.decode()
            channel = channels[ch] = int(text) if text.isdigit() else text
        payload = bytes.fromhex(data.decode())
        out.append(Frame(float(ts), can_id & 0x1FFFFFFF, payload, len(payload), len(cid) > 3, channel,
                         rx != b"T"))
    return out


_ASC_FRAME = re.compile(rb"^[ \t]*(\d+\.\d+)[ \t]+(\d+)[ \t]+([0-9A-Fa-f]{1,8})(x?)[ \t]+(Rx|Tx)[ \t]+d[ \t]+"
                        rb"([0-8])((?:[ \t]+[0-9A-Fa-f]{2})*)[ \t]*\r?$", re.MULTILINE)
_ASC_SKIP = re.compile(rb"^[ \t]*(?:date[ \t].*|base[ \t]+hex.*|(?:no[ \t]+)?internal[ \t]+events[ \t]+logged.*|"
                       rb"//.*|Begin[ \t]+Triggerblock.*|End[ \t]+TriggerBlock.*|"
                       rb"\d+\.\d+[ \t]+Start of measurement.*)[ \t]*\r?$", re.MULTILINE | re.IGNORECASE)


def read_asc(path: str | Path) -> list[Frame] | None:
    """Frames of a Vector ASC log, or None when the file is outside the fast subset."""
    raw = Path(path).read_bytes()
    if re.search(rb"^[ \t]*base[ \t]+dec", raw, re.MULTILINE | re.IGNORECASE):
        return None
    if _header_eats_a_frame(raw):
        return None
    found = _ASC_FRAME.findall(raw)
    if len(found) + len(_ASC_SKIP.findall(raw)) != _lines(raw):
        return None
    out = []
    for ts, ch, cid, ext, direction, dlc, data in found:
        n = int(dlc)
        payload = bytes.fromhex(data.decode())[:n]
        if len(payload) < n:
            return None  # fewer bytes than the DLC: python-can's rules
        out.append(Frame(float(ts), int(cid, 16), payload, n, ext == b"x", int(ch) - 1,
                         direction == b"Rx"))
    return out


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


def read_fast(path: str | Path) -> list[Frame] | None:
    """Frames of ``path`` by its suffix (.log candump, .asc), or None (use python-can)."""
    suffix = Path(path).suffix.lower()
    try:
        if suffix == ".log":
            return read_candump(path)
        if suffix == ".asc":
            return read_asc(path)
    except (OSError, ValueError):
        return None  # python-can names the problem
    return None
