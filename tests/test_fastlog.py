"""The fast candump and ASC readers give the same frames as python-can's readers, frame for frame:
on every sample and reference log, and on random logs written by python-can's own writers; files
outside their subset (remote, error frames) are left to python-can."""

from __future__ import annotations

import random
from pathlib import Path

import can
import pytest

from hiddenprops.io.can import read_can_log
from hiddenprops.io.fastlog import read_asc, read_blf, read_candump, read_fast

ROOT = Path(__file__).resolve().parents[1]
LOGS = sorted(p for d in ("sample_recordings", "calibration") for p in (ROOT / d).rglob("*")
              if p.suffix in (".log", ".asc", ".blf"))
FIELDS = ("timestamp", "arbitration_id", "dlc", "is_extended_id", "channel", "is_rx",
          "is_remote_frame", "is_error_frame")


def python_can(path):
    with can.LogReader(str(path)) as reader:
        return list(reader)


def same(fast, ref):
    assert len(fast) == len(ref)
    for i, (a, b) in enumerate(zip(fast, ref)):
        for f in FIELDS:
            assert getattr(a, f) == getattr(b, f), (i, f, getattr(a, f), getattr(b, f))
        assert bytes(a.data) == bytes(b.data), i


def test_there_are_logs_to_check():
    assert {p.suffix for p in LOGS} == {".log", ".asc", ".blf"} and len(LOGS) >= 3


@pytest.mark.parametrize("path", LOGS, ids=[str(p.relative_to(ROOT)) for p in LOGS])
def test_every_shipped_log_reads_the_same(path):
    fast = read_fast(path)
    assert fast is not None, "a shipped log should be in the fast subset"
    same(fast, python_can(path))


def _messages(rng, n, remote=False, error=False):
    t = 1_700_000_000.0 + rng.random()
    out = []
    for i in range(n):
        t += rng.choice([0.0002, 0.001, 0.0049, 0.01])
        ext = rng.random() < 0.3
        aid = rng.randrange(0x20000000 if ext else 0x800)
        if remote and rng.random() < 0.1:
            out.append(can.Message(timestamp=t, arbitration_id=aid, is_extended_id=ext,
                                   is_remote_frame=True, dlc=rng.randrange(9), channel=0))
            continue
        if error and rng.random() < 0.05:
            out.append(can.Message(timestamp=t, is_error_frame=True, channel=0))
            continue
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(9)))
        out.append(can.Message(timestamp=t, arbitration_id=aid, is_extended_id=ext, data=data,
                               channel=rng.choice([0, 1]), is_rx=rng.random() < 0.8))
    return out


def _write(path, messages):
    writer = {".asc": can.ASCWriter, ".blf": can.BLFWriter}.get(path.suffix, can.CanutilsLogWriter)(str(path))
    for m in messages:
        writer.on_message_received(m)
    writer.stop()


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf"])
def test_random_logs_read_the_same(tmp_path, seed, suffix):
    path = tmp_path / f"r{seed}{suffix}"
    # BLF: more frames than one 128 KiB container holds, so objects span containers
    _write(path, _messages(random.Random(seed), 4000 if suffix == ".blf" else 400))
    fast = {".log": read_candump, ".asc": read_asc, ".blf": read_blf}[suffix](path)
    assert fast is not None
    same(fast, python_can(path))
    same(read_can_log(path), python_can(path))


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf"])
def test_remote_and_error_frames_are_left_to_python_can(tmp_path, suffix):
    path = tmp_path / f"odd{suffix}"
    _write(path, _messages(random.Random(9), 300, remote=True, error=True))
    assert read_fast(path) is None
    same(read_can_log(path), python_can(path))


def test_blf_remote_frames_read_the_same(tmp_path):
    """Remote frames are CAN messages in BLF (a flag): the fast reader reads them like python-can."""
    path = tmp_path / "remote.blf"
    _write(path, _messages(random.Random(11), 500, remote=True))
    fast = read_blf(path)
    assert fast is not None and fast.is_remote_frame.any()
    same(fast, python_can(path))


def test_damaged_blf_is_left_to_python_can(tmp_path):
    """A BLF cut short or with a flipped byte is never read by the fast path; python-can (through
    read_can_log) names the problem."""
    from hiddenprops.errors import RecordingError

    path = tmp_path / "ok.blf"
    _write(path, _messages(random.Random(12), 3000))
    raw = path.read_bytes()
    cut = tmp_path / "cut.blf"
    cut.write_bytes(raw[:len(raw) * 2 // 3])
    assert read_blf(cut) is None
    with pytest.raises(RecordingError, match="cut.blf"):
        read_can_log(cut)
    flipped = tmp_path / "flipped.blf"
    flipped.write_bytes(raw[:200] + bytes([raw[200] ^ 0xFF]) + raw[201:])
    assert read_blf(flipped) is None


@pytest.mark.parametrize("st", [(2024, 3, 5, 14, 9, 30, 59, 123), (1999, 12, 5, 31, 23, 59, 59, 999),
                                (0, 0, 0, 0, 0, 0, 0, 0), (2024, 2, 4, 30, 0, 0, 0, 0)])
def test_blf_start_time_is_python_cans(st):
    # the BLF fast path converts the header's SYSTEMTIME itself (importing python-can costs
    # 50-70 ms); it must give python-can's timestamp, and 0 for what is not a date
    from can.io.blf import systemtime_to_timestamp

    from hiddenprops.io.fastlog import _systemtime

    assert _systemtime(st) == systemtime_to_timestamp(st)


@pytest.mark.parametrize("suffix", [".log", ".asc"])
@pytest.mark.parametrize("edit", ["crlf", "blank line", "comment line", "trailing blanks", "tabs"])
def test_layouts_off_the_column_path_read_the_same(tmp_path, suffix, edit):
    """The column-at-a-time readers take only files of one plain layout; a file with CR LF line
    ends, a blank or comment line among the frames, trailing blanks or tabs goes through the
    line regex, and either way reads as python-can reads it (or is left to python-can)."""
    from hiddenprops.io import fastlog

    path = tmp_path / f"plain{suffix}"
    _write(path, _messages(random.Random(21), 200))
    lines = path.read_bytes().split(b"\n")
    frame_rows = [i for i, x in enumerate(lines) if x.strip()[:1].isdigit() or x.startswith(b"(")]
    mid = frame_rows[len(frame_rows) // 2]
    if edit == "crlf":
        lines = [x + b"\r" if x else x for x in lines]
    elif edit == "blank line":
        lines.insert(mid, b"")
    elif edit == "comment line":
        lines.insert(mid, b"// a comment" if suffix == ".asc" else b"# a comment")
    elif edit == "trailing blanks":
        lines = [x + b"  " if i in frame_rows else x for i, x in enumerate(lines)]
    else:
        lines = [x.replace(b" ", b"\t", 1) if i in frame_rows else x for i, x in enumerate(lines)]
    path.write_bytes(b"\n".join(lines))
    raw = path.read_bytes()
    if edit in ("crlf", "blank line", "comment line"):
        columns = (fastlog._candump_columns(raw) if suffix == ".log" else
                   fastlog._asc_columns(raw, fastlog._ASC_FRAME.search(raw).start()))
        assert columns is None
    try:
        ref = python_can(path)
    except Exception:
        ref = None
    fast = read_fast(path)
    if fast is not None:
        assert ref is not None
        same(fast, ref)


@pytest.mark.parametrize("seed", range(4))
def test_column_path_is_taken_for_plain_logs(tmp_path, seed):
    """python-can's own writers give the plain layout: the column readers take those files (so
    the speed-up is real) and read them frame for frame as python-can does."""
    from hiddenprops.io import fastlog

    for suffix in (".log", ".asc"):
        path = tmp_path / f"p{seed}{suffix}"
        _write(path, _messages(random.Random(30 + seed), 300))
        raw = path.read_bytes()
        if suffix == ".log":
            assert fastlog._candump_columns(raw) is not None
        else:
            assert fastlog._asc_columns(raw, fastlog._ASC_FRAME.search(raw).start()) is not None
        same(read_fast(path), python_can(path))


@pytest.mark.parametrize("edit", ["a byte short of the DLC", "DLC of two digits", "a byte of three digits",
                                  "a lone hex digit"])
def test_asc_frames_outside_the_subset_are_left_to_python_can(tmp_path, edit):
    path = tmp_path / "odd.asc"
    _write(path, _messages(random.Random(22), 100))
    lines = path.read_bytes().split(b"\n")
    i = next(i for i, x in enumerate(lines) if b" d 8 " in x)
    head, data = lines[i].split(b" d 8 ")
    lines[i] = head + {"a byte short of the DLC": b" d 8 " + data[:-3],
                       "DLC of two digits": b" d 80 " + data,
                       "a byte of three digits": b" d 8 " + data[:-2] + b"ABC",
                       "a lone hex digit": b" d 8 " + data + b" A"}[edit]
    path.write_bytes(b"\n".join(lines))
    assert read_fast(path) is None
