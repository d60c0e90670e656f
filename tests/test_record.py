"""`hiddenprops record` against a simulated ATI sensor on python-can's virtual bus."""

import uuid

import numpy as np
import pytest
from click.testing import CliRunner

from hiddenprops.cli import main
from hiddenprops.errors import RecordingError
from hiddenprops.io import read_wrench
from hiddenprops.io.ati_sim import SimulatedATISensor, example_calibration
from hiddenprops.io.can import record_ati


def channel():
    return f"test-{uuid.uuid4().hex[:8]}"


def test_record_constant_wrench_round_trip(tmp_path):
    import can

    ch = channel()
    wrench = np.array([1.5, -2.0, -30.0, 0.1, -0.2, 0.05])
    with SimulatedATISensor(can.Bus(interface="virtual", channel=ch), lambda t: wrench) as sensor:
        n = record_ati(tmp_path / "ft.log", "virtual", ch, duration_s=0.3, rate_hz=200)
    sensor.bus.shutdown()
    assert n == 60 and sensor.requests >= n
    series = read_wrench(tmp_path / "ft.log", "ati")  # the matrix comes from the log
    assert len(series) == n
    assert np.allclose(series.force, wrench[:3], atol=0.03)
    assert np.allclose(series.torque, wrench[3:], atol=0.003)
    # readings are paced at the requested rate
    assert np.median(np.diff(series.t)) == pytest.approx(1 / 200, rel=0.2)


@pytest.mark.parametrize("suffix,name", [(".blf", None), (".asc", None), (".blf", "vcan-8c905148"),
                                         (".asc", "vcan-8c905148")])
def test_record_other_formats(tmp_path, suffix, name):
    """Also on a channel whose name ends in a number too large for BLF's 16-bit channel field (the
    random test channels hit that one time in a few)."""
    import can

    ch = name + uuid.uuid4().hex[:4] + "1234567" if name else channel()
    with SimulatedATISensor(can.Bus(interface="virtual", channel=ch), lambda t: np.zeros(6) + 1.0) as s:
        record_ati(tmp_path / f"ft{suffix}", "virtual", ch, duration_s=0.1, rate_hz=100)
    s.bus.shutdown()
    assert np.allclose(read_wrench(tmp_path / f"ft{suffix}", "ati").force, 1.0, atol=0.03)


def test_record_a_lift_then_measure_its_weight(tmp_path):
    """The whole loop through the CLI: record a simulated 2 kg lift, then measure it."""
    ch = channel()
    folder = tmp_path / "rec"
    folder.mkdir()
    r = CliRunner().invoke(main, ["record", "-i", "virtual", "-C", ch, "--simulate", "2.0",
                                  "--duration", "6", "--rate", "200", "-o", str(folder / "ft.log")])
    assert r.exit_code == 0, r.output
    (folder / "recording.toml").write_text('box = "lifted"\n[ft]\nfile = "ft.log"\ndecoder = "ati"\n')
    r = CliRunner().invoke(main, ["measure", str(folder), "--json"])
    assert r.exit_code == 0, r.output
    import json

    (obs,) = json.loads(r.stdout)
    # real-time polling over threads jitters; the lift itself is the synthetic 2 kg one
    assert obs["weight_kg"] == pytest.approx(2.0, abs=0.03)


def test_status_error_from_live_sensor_is_reported_by_measure(tmp_path):
    import can

    ch = channel()
    with SimulatedATISensor(can.Bus(interface="virtual", channel=ch), lambda t: np.zeros(6),
                            status=0x8001) as s:
        record_ati(tmp_path / "ft.log", "virtual", ch, duration_s=0.05, rate_hz=100)
    s.bus.shutdown()
    with pytest.raises(RecordingError, match="status 0x8001"):
        read_wrench(tmp_path / "ft.log", "ati")


def test_missing_second_half_times_out(tmp_path):
    import can

    from hiddenprops.errors import SensorTimeoutError

    ch = channel()
    with SimulatedATISensor(can.Bus(interface="virtual", channel=ch), lambda t: np.zeros(6),
                            drop_second_half=True) as s:
        with pytest.raises(SensorTimeoutError, match="did not answer"):
            record_ati(tmp_path / "ft.log", "virtual", ch, duration_s=0.1, rate_hz=100, timeout_s=0.05)
    s.bus.shutdown()
    assert not (tmp_path / "ft.log").exists()
    assert list(tmp_path.iterdir()) == []


def test_calibration_read_at_start_matches_sensor():
    import can

    from hiddenprops.io.can import AtiBusClient

    ch = channel()
    cal = example_calibration(seed=3)
    with SimulatedATISensor(can.Bus(interface="virtual", channel=ch), lambda t: np.zeros(6),
                            calibration=cal) as s:
        with can.Bus(interface="virtual", channel=ch) as bus:
            got = AtiBusClient(bus).read_calibration()
    s.bus.shutdown()
    assert np.allclose(got.matrix, cal.matrix, rtol=1e-6)  # float32 on the wire
    assert (got.counts_per_force, got.counts_per_torque) == (cal.counts_per_force, cal.counts_per_torque)
