"""A simulated ATI F/T sensor on a python-can bus (e.g. the ``virtual`` interface).

It answers requests the way the real sensor does (see :mod:`hiddenprops.io.decoders`): strain-gauge
requests with the two replies, matrix-row requests with three replies, the counts request with one.
Used by the tests of ``hiddenprops record`` and by ``hiddenprops record --simulate MASS``.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

from .decoders import (DEFAULT_BASE_ID, OP_COUNTS, OP_MATRIX, OP_SG0, OP_SG1, AtiCalibration,
                       ati_id, encode_counts, encode_matrix_row, encode_sg_replies)


def example_calibration(seed: int = 7) -> AtiCalibration:
    """A plausible, well-conditioned ATI calibration (about 0.01 N and 0.001 Nm per count)."""
    rng = np.random.default_rng(seed)
    matrix = 1e4 * (np.eye(6) + 0.05 * rng.normal(size=(6, 6)))
    return AtiCalibration(np.round(matrix, 2), 1_000_000, 10_000_000)


class SimulatedATISensor:
    """Answers ATI requests on ``bus`` from a background thread.

    wrench_fn(t) -> 6 values (N, Nm) at ``t`` seconds since :meth:`start`.  ``status`` is sent with
    every strain-gauge reply (set bit 15 to simulate a sensor error); ``drop_second_half`` omits the
    opcode 0x1 replies; ``mute`` ignores all requests (a sensor that does not answer).
    """

    def __init__(self, bus, wrench_fn: Callable[[float], np.ndarray], calibration: AtiCalibration | None = None,
                 base_id: int = DEFAULT_BASE_ID, status: int = 0, drop_second_half: bool = False,
                 mute: bool = False):
        import can

        self._can = can
        self.bus = bus
        self.wrench_fn = wrench_fn
        self.calibration = calibration or example_calibration()
        self.base_id = base_id
        self.status = status
        self.drop_second_half = drop_second_half
        self.mute = mute
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = 0.0
        self.requests = 0

    def _reply(self, opcode: int, data: bytes) -> None:
        self.bus.send(self._can.Message(arbitration_id=ati_id(self.base_id, opcode), data=data,
                                        is_extended_id=False))

    def _run(self) -> None:
        sg_req, mat_req, cnt_req = (ati_id(self.base_id, op) for op in (OP_SG0, OP_MATRIX[0], OP_COUNTS))
        while not self._stop.is_set():
            msg = self.bus.recv(timeout=0.05)
            if msg is None or self.mute:
                continue
            aid, data = msg.arbitration_id, bytes(msg.data)
            if aid == sg_req and len(data) == 0:
                self.requests += 1
                w = np.asarray(self.wrench_fn(time.monotonic() - self._t0), dtype=float)
                sg = self.calibration.strain_gauges(w)[0]
                first, second = encode_sg_replies(self.status, sg)
                self._reply(OP_SG0, first)
                if not self.drop_second_half:
                    self._reply(OP_SG1, second)
            elif aid == mat_req and len(data) == 1 and data[0] < 6:
                for op, payload in zip(OP_MATRIX, encode_matrix_row(self.calibration.matrix[data[0]])):
                    self._reply(op, payload)
            elif aid == cnt_req and len(data) == 0:
                self._reply(OP_COUNTS, encode_counts(self.calibration.counts_per_force,
                                                     self.calibration.counts_per_torque))

    def start(self) -> "SimulatedATISensor":
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="simulated-ati", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)

    def __enter__(self) -> "SimulatedATISensor":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def lift_wrench_fn(mass_kg: float, seed: int = 0, duration_s: float = 6.0) -> Callable[[float], np.ndarray]:
    """wrench_fn replaying :func:`hiddenprops.synthetic.synthesize_lift` in real time."""
    from ..synthetic import synthesize_lift

    series, _ = synthesize_lift(mass_kg, fs=1000.0, seed=seed, duration_s=duration_s)
    w = np.column_stack([series.force, series.torque])

    def fn(t: float) -> np.ndarray:
        i = min(int(t * 1000.0), len(w) - 1)
        return w[i]

    return fn
