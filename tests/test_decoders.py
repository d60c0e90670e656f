"""CAN log formats through python-can and the ATI / DBC decoders, against known wrenches."""

import json

import numpy as np
import pytest

from hiddenprops.errors import CalibrationError
from hiddenprops.io import read_wrench
from hiddenprops.io.ati_sim import example_calibration
from hiddenprops.io.can import ati_messages, read_can_log, write_can_log
from hiddenprops.io.decoders import AtiCalibration, decode_ati

CAL = example_calibration()
# quantisation of the example calibration: about 0.01 N and 0.001 Nm per count (x matrix mixing)
FORCE_TOL, TORQUE_TOL = 0.03, 0.003


def known_wrench(n=50, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.004 + 100.0
    w = np.column_stack([rng.uniform(-60, 60, (n, 3)), rng.uniform(-3, 3, (n, 3))])
    return t, w


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".csv", ".trc"])
def test_ati_round_trip_every_python_can_format(tmp_path, suffix):
    t, w = known_wrench()
    path = tmp_path / f"ft{suffix}"
    write_can_log(path, ati_messages(t, w, CAL))
    series = read_wrench(path, "ati")
    assert len(series) == len(t)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)
    assert np.allclose(series.torque, w[:, 3:], atol=TORQUE_TOL)
    # timestamps survive (some formats store them relative to the start)
    assert np.allclose(np.diff(series.t), np.diff(t), atol=1e-4)


def test_matrix_from_the_log_beats_the_calibration_file(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL))
    wrong = AtiCalibration(CAL.matrix * 2, CAL.counts_per_force, CAL.counts_per_torque)
    series = read_wrench(tmp_path / "ft.log", "ati", ati=wrong)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_matrix_from_calibration_when_the_log_lacks_it(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL, include_calibration=False))
    with pytest.raises(CalibrationError, match="matrix"):
        read_wrench(tmp_path / "ft.log", "ati")
    series = read_wrench(tmp_path / "ft.log", "ati", ati=CAL)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_sg_bias_is_subtracted(tmp_path):
    t, w = known_wrench()
    bias = np.array([100, -50, 20, 0, 10, -30], dtype=float)
    biased = AtiCalibration(CAL.matrix, CAL.counts_per_force, CAL.counts_per_torque, bias)
    msgs = ati_messages(t, w, biased, include_calibration=False)
    series = decode_ati(msgs, "mem", calibration=biased)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_other_base_id(tmp_path):
    t, w = known_wrench()
    write_can_log(tmp_path / "ft.log", ati_messages(t, w, CAL, base_id=0x31))
    series = read_wrench(tmp_path / "ft.log", "ati", base_id=0x31)
    assert np.allclose(series.force, w[:, :3], atol=FORCE_TOL)


def test_dbc_decoder_matches_sample(samples):
    """box5 is a generic F/T sensor described by a DBC file (0.01 N, 0.001 Nm resolution)."""
    series = read_wrench(samples / "box5" / "ft.log", "dbc:ft.dbc", root=samples / "box5")
    assert len(series) > 1000
    assert np.all(np.diff(series.t) > 0)
    frames = read_can_log(samples / "box5" / "ft.log")
    assert len(frames) == 2 * len(series)  # one force and one torque frame per sample


def _mutate(msgs, rng):
    """One random damage of a driver's frame stream (what real logs get wrong)."""
    import can

    msgs = list(msgs)
    i = int(rng.integers(len(msgs)))
    m = msgs[i]
    what = rng.integers(9)
    if what == 0:
        del msgs[i]                                   # a lost frame
    elif what == 1:
        msgs.insert(i, m)                             # a duplicated frame
    elif what == 2 and len(m.data) == 8:              # the status error bit
        msgs[i] = can.Message(timestamp=m.timestamp, arbitration_id=m.arbitration_id,
                              data=bytes([m.data[0] | 0x80]) + bytes(m.data[1:]), is_extended_id=False)
    elif what == 3 and len(m.data):                   # a short payload
        msgs[i] = can.Message(timestamp=m.timestamp, arbitration_id=m.arbitration_id,
                              data=bytes(m.data[:-1]), is_extended_id=False)
    elif what == 4 and i > 0:                         # time goes backwards
        msgs[i] = can.Message(timestamp=msgs[i - 1].timestamp - 0.5, arbitration_id=m.arbitration_id,
                              data=m.data, is_extended_id=False)
    elif what == 5:                                   # another device on the bus
        msgs.insert(i, can.Message(timestamp=m.timestamp, arbitration_id=0x123, data=b"\x01\x02"))
    elif what == 6:                                   # an error frame
        msgs.insert(i, can.Message(timestamp=m.timestamp, is_error_frame=True))
    elif what == 7:                                   # a matrix row request out of range
        msgs.insert(i, can.Message(timestamp=m.timestamp, arbitration_id=0x202, data=bytes([7]),
                                   is_extended_id=False))
    else:                                             # the log stops early
        msgs = msgs[:i]
    return msgs


def _outcome(fn, msgs):
    from hiddenprops.errors import HiddenPropsError

    try:
        s = fn(msgs, "mem", calibration=CAL)
    except HiddenPropsError as exc:
        return type(exc).__name__, str(exc)
    return s.t, s.force, s.torque


@pytest.mark.parametrize("seed", range(80))
def test_array_decoder_matches_the_frame_by_frame_protocol(seed):
    """On damaged streams (lost, duplicated, short, foreign and error frames, error bits, time going
    backwards, bad row requests, truncation: one to three at random) the array decoder gives the
    frame-by-frame decoder's series, or the same error message."""
    from ati_reference import decode_ati as reference

    rng = np.random.default_rng(seed)
    t, w = known_wrench(20, seed=seed)
    msgs = ati_messages(t, w, CAL, include_calibration=bool(rng.integers(2)))
    for _ in range(int(rng.integers(1, 4))):
        if msgs:
            msgs = _mutate(msgs, rng)
    got, want = _outcome(decode_ati, msgs), _outcome(reference, msgs)
    if isinstance(want[0], str):
        assert got == want
    else:
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)


def _random_dbc(rng, path):
    """Two messages of three signals each, at random bit positions, lengths (2-21 bits), byte
    orders, signedness, scales and offsets, none overlapping (cantools checks that)."""
    lines = ['VERSION ""', "", "NS_ :", "", "BS_:", "", "BU_: FT", ""]
    layouts = {}
    for fid, names in ((0x1A0, ("Fx", "Fy", "Fz")), (0x1A1, ("Tx", "Ty", "Tz"))):
        lines.append(f"BO_ {fid} M{fid}: 8 FT")
        used: set[tuple[int, int]] = set()
        for name in names:
            for _ in range(200):
                length = int(rng.integers(2, 22))
                little = bool(rng.integers(2))
                p = int(rng.integers(0, 64 - length + 1))
                # physical (byte, bit) of each bit: Intel counts from the LSB of byte 0 upwards,
                # Motorola from the MSB of byte 0 (big-endian bit order)
                bits = ({((p + k) // 8, (p + k) % 8) for k in range(length)} if little else
                        {((p + k) // 8, 7 - (p + k) % 8) for k in range(length)})
                if not bits & used:
                    used |= bits
                    break
            else:
                raise AssertionError("no free bits left for a signal")
            start = p if little else 8 * (p // 8) + (7 - p % 8)
            signed = bool(rng.integers(2))
            scale = float(rng.choice([1, 0.5, 0.01, 0.001, 2.5]))
            offset = float(rng.choice([0, -10, 3.25]))
            lines.append(f" SG_ {name} : {start}|{length}@{1 if little else 0}{'-' if signed else '+'} "
                         f"({scale:g},{offset:g}) [0|0] \"\" Vector__XXX")
        lines.append("")
        layouts[fid] = names
    path.write_text("\n".join(lines) + "\n")
    return layouts


@pytest.mark.parametrize("seed", range(40))
def test_dbc_array_decoder_matches_cantools(tmp_path, seed, monkeypatch):
    """Random signal layouts of both byte orders and random payloads: the array decoder's series
    equals the one cantools decodes frame by frame."""
    import can

    from hiddenprops.io.decoders import _decode_dbc_frames, _dbc_columns, _load_dbc, decode_dbc
    from hiddenprops.io.fastlog import FrameArrays

    rng = np.random.default_rng(seed)
    dbc = tmp_path / "ft.dbc"
    _random_dbc(rng, dbc)
    msgs, t = [], 10.0
    for _ in range(int(rng.integers(5, 40))):
        fid = int(rng.choice([0x1A0, 0x1A1, 0x1A0, 0x1A1, 0x300]))  # 0x300: not in the DBC
        t += float(rng.choice([0.0, 0.001, 0.002]))
        msgs.append(can.Message(timestamp=t, arbitration_id=fid, is_extended_id=False,
                                data=bytes(rng.integers(0, 256, 8, dtype=np.uint8).tolist())))
    db = _load_dbc(dbc)
    try:
        want = _decode_dbc_frames(FrameArrays.from_messages(msgs), "mem", db, _dbc_columns(db, dbc), dbc)
    except Exception as exc:  # no complete sample in this stream
        with pytest.raises(type(exc), match="no frame matches"):
            decode_dbc(msgs, "mem", dbc)
        return
    import hiddenprops.io.decoders as decoders

    def no_fallback(*a, **k):
        raise AssertionError("the array decoder fell back to cantools")

    monkeypatch.setattr(decoders, "_decode_dbc_frames", no_fallback)
    got = decode_dbc(msgs, "mem", dbc)
    np.testing.assert_array_equal(got.t, want.t)
    np.testing.assert_allclose(got.force, want.force, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got.torque, want.torque, rtol=1e-12, atol=1e-12)


def test_a_dbc_edited_in_place_is_parsed_again(tmp_path):
    """The parsed-DBC cache is keyed by content: two copies of one DBC share one parse, and a DBC
    rewritten at the same path with another scale decodes with the new scale (never stale)."""
    from hiddenprops.io.decoders import _load_dbc

    rng = np.random.default_rng(5)
    a, b = tmp_path / "a.dbc", tmp_path / "b.dbc"
    _random_dbc(rng, a)
    b.write_bytes(a.read_bytes())
    assert _load_dbc(a) is _load_dbc(b)
    scales = {s.name: s.scale for m in _load_dbc(a).messages for s in m.signals}
    text = a.read_text()
    edited = text.replace(f"({scales['Fx']:g},", f"({scales['Fx'] * 4:g},", 1)
    assert edited != text
    a.write_text(edited)
    got = {s.name: s.scale for m in _load_dbc(a).messages for s in m.signals}
    assert got["Fx"] == pytest.approx(4 * scales["Fx"])
    assert {s.name: s.scale for m in _load_dbc(b).messages for s in m.signals} == scales


def _random_stream(rng):
    import can

    msgs, t = [], 10.0
    for _ in range(60):
        fid = int(rng.choice([0x1A0, 0x1A1]))
        t += 0.001
        msgs.append(can.Message(timestamp=t, arbitration_id=fid, is_extended_id=False,
                                data=bytes(rng.integers(0, 256, 8, dtype=np.uint8).tolist())))
    return msgs


def _forget_parsed_dbcs(monkeypatch):
    """A new process: nothing parsed in memory, and cantools may not be asked to parse."""
    import hiddenprops.io.decoders as decoders

    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    monkeypatch.setattr(decoders, "_DBC_CACHE", {})

    def no_cantools(path):
        raise AssertionError("cantools parsed the DBC although its layout was in the cache")

    monkeypatch.setattr(decoders, "_load_dbc", no_cantools)


@pytest.mark.parametrize("seed", range(8))
def test_dbc_layout_from_the_cache_decodes_as_cantools(tmp_path, seed, monkeypatch):
    """The first decode parses the DBC with cantools and keeps its layout in the cache folder;
    a later run reads the layout instead (no cantools import) and gives the same series, on
    random layouts of both byte orders."""
    from hiddenprops.io.decoders import decode_dbc

    import hiddenprops.io.decoders as decoders

    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    monkeypatch.setenv("HIDDENPROPS_CACHE", str(tmp_path / "cache"))
    rng = np.random.default_rng(100 + seed)
    dbc = tmp_path / "ft.dbc"
    _random_dbc(rng, dbc)
    msgs = _random_stream(rng)
    want = decode_dbc(msgs, "mem", dbc)
    assert len(list((tmp_path / "cache" / "dbc").glob("*.json"))) == 1
    _forget_parsed_dbcs(monkeypatch)
    got = decode_dbc(msgs, "mem", dbc)
    np.testing.assert_array_equal(got.t, want.t)
    np.testing.assert_array_equal(got.force, want.force)
    np.testing.assert_array_equal(got.torque, want.torque)


def test_a_damaged_or_unwritable_dbc_cache_costs_only_the_speed(tmp_path, monkeypatch):
    from hiddenprops.io.decoders import decode_dbc

    import hiddenprops.io.decoders as decoders

    rng = np.random.default_rng(7)
    dbc = tmp_path / "ft.dbc"
    _random_dbc(rng, dbc)
    msgs = _random_stream(rng)
    cache = tmp_path / "cache"
    monkeypatch.setenv("HIDDENPROPS_CACHE", str(cache))
    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    want = decode_dbc(msgs, "mem", dbc)
    (layout,) = (cache / "dbc").glob("*.json")
    for damage in ("{not json", '{"version": 1, "messages": [{"frame_id": 416}]}', ""):
        layout.write_text(damage)
        monkeypatch.setattr(decoders, "_LAYOUTS", {})
        got = decode_dbc(msgs, "mem", dbc)
        np.testing.assert_array_equal(got.force, want.force)
        assert json.loads(layout.read_text())["version"] == decoders.DBC_LAYOUT_VERSION  # rewritten
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache folder should be")
    monkeypatch.setenv("HIDDENPROPS_CACHE", str(blocked))
    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    got = decode_dbc(msgs, "mem", dbc)
    np.testing.assert_array_equal(got.torque, want.torque)
    assert blocked.read_text().startswith("a file")


def test_a_dbc_edited_in_place_is_not_read_from_a_stale_layout(tmp_path, monkeypatch):
    from hiddenprops.io.decoders import decode_dbc

    import hiddenprops.io.decoders as decoders

    monkeypatch.setenv("HIDDENPROPS_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    rng = np.random.default_rng(5)
    dbc = tmp_path / "ft.dbc"
    _random_dbc(rng, dbc)
    msgs = _random_stream(rng)
    before = decode_dbc(msgs, "mem", dbc)
    text = dbc.read_text()
    scale = text.split("SG_ Fx :")[1].split("(")[1].split(",")[0]
    dbc.write_text(text.replace(f"({scale},", f"({float(scale) * 4:g},", 1))
    monkeypatch.setattr(decoders, "_LAYOUTS", {})
    after = decode_dbc(msgs, "mem", dbc)
    fx_offset = float(text.split("SG_ Fx :")[1].split("(")[1].split(",")[1].split(")")[0])
    np.testing.assert_allclose(after.force[:, 0] - fx_offset, 4 * (before.force[:, 0] - fx_offset),
                               rtol=1e-9, atol=1e-9)


def test_measure_with_a_cached_dbc_layout_does_not_import_cantools(tmp_path, samples, sample_calibration):
    """The second `measure` of a DBC recording reads the layout from the cache folder: the same
    numbers, without importing cantools (with python-can, about 65 ms of every worker's start)."""
    import os
    import subprocess
    import sys

    code = ("import sys, json\n"
            "from pathlib import Path\n"
            "from hiddenprops.calibration import load_calibration\n"
            "from hiddenprops.recording import measure\n"
            f"o = measure([Path({str(samples / 'box5')!r})], load_calibration(Path({str(sample_calibration)!r})))[0]\n"
            "print(json.dumps([o.weight_kg, o.weight_std_kg, 'cantools' in sys.modules, 'can' in sys.modules]))\n")
    env = {**os.environ, "HIDDENPROPS_CACHE": str(tmp_path / "cache")}
    runs = [json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                      text=True, check=True).stdout) for _ in range(2)]
    assert runs[0][2] is True and runs[1][2:] == [False, False]
    assert runs[0][:2] == runs[1][:2]
