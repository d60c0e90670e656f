"""Synthetic sensor recordings of simulated boxes, so ``hiddenprops measure`` can be checked against
physics ground truth.

:func:`write_recording` writes a standard recording folder (``recording.toml``, ``ft.log``,
``tilt.wav``) for one :class:`~hiddenprops.sim.scene.SimBox`, plus ``truth.json``.  Model:

- **lift** (``ft.log``): :func:`hiddenprops.synthetic.synthesize_lift` with the box's true mass
  (shell + contents), sent as the ATI CAN frames of :func:`hiddenprops.io.can.ati_messages`.  The
  simulated sensor is :func:`~hiddenprops.io.ati_sim.example_calibration` with a quarter of its
  counts per newton (0.04 N per strain-gauge count, range about +-1300 N), so the heaviest sampled
  boxes (about 50 kg) stay in range; matrix and counts are in the log, so no calibration is needed.
- **tilt** (:func:`simulate_tilt`, PyBullet): the box is built as in the stacking simulation
  (:meth:`hiddenprops.sim.physics.World._add_box`: six wall plates, contents as free rigid bodies on
  the cavity floor), held 1 m above the ground by a fixed constraint and turned by it from 0 to
  90 degrees about its y axis (its +x wall goes down) with a minimum-jerk profile over ``tilt_s``.
  Physics step 1 ms.  Per step and per touching pair (content-wall or content-content) the contact
  impulse is the sum of the contact points' normal forces times the step.  The *impact* of a pair in
  a step is the rise of that impulse over the previous step beyond ``JITTER_FRACTION`` of it:
  ``max(0, J_k - (1 + JITTER_FRACTION) J_(k-1))``.  A new contact counts in full; a resting contact
  whose load moves slowly with the tilt counts almost nothing, and the PGS solver's step-to-step
  redistribution of resting loads (about 1 %) is not taken for sound.
- **audio** (:func:`tilt_audio`): each impact is placed at a random instant inside its physics step
  and convolved with a wall resonance (two damped sinusoids, 1.2-3.5 kHz, 2-6 ms decay, unit peak)
  at ``GAIN_FS_PER_NS`` full scale per newton-second -- one constant for every box, so heavier
  contents hitting harder are louder.  The background (motor noise following the joint speed, gear
  whine, 50 Hz hum, handling bumps, sensor noise) is :func:`hiddenprops.synthetic.synthesize_tilt`
  with no content motion.  The sum goes through one fixed soft limiter ``L tanh(x / L)``,
  ``L = LIMIT_FS``, so loud boxes stay loud but 16-bit PCM never clips.

pybullet is imported only when a tilt is simulated.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scene import Scene, SceneError, SimBox

TIMESTEP_S = 1.0 / 1000.0     # physics step of the tilt (s)
DURATION_S = 5.0              # recording length (s)
TILT_S = (1.0, 4.0)           # the 90 degree tilt, start and end (s)
SETTLE_S = 0.2                # contents settle in the upright box before recording (s, not recorded)
HOLD_HEIGHT_M = 1.0           # box centre above the ground plane (m): the box never touches it
HOLD_FORCE_N = 1e5            # maximum force of the holding constraint (N)
JITTER_FRACTION = 0.05        # rise of a resting contact's impulse below this fraction is not an impact
GAIN_FS_PER_NS = 8.0          # audio full scale per newton-second of impact
LIMIT_FS = 0.95               # soft limiter level (full scale)
CHANNEL_COUPLING = (1.0, 0.8)  # the two finger microphones' coupling to the wall
CHANNEL_DELAY_S = (0.0, 0.00025)
FT_RATE_HZ = 200.0
AUDIO_RATE_HZ = 16000.0
T0 = 1765670400.0             # CAN log timestamps start here (2025-12-14), for reproducible files
COUNTS_PER_FORCE = 250_000    # simulated sensor's counts per newton (0.04 N per strain-gauge count)


@dataclass
class TiltContacts:
    """Impacts of a box's contents during a simulated tilt.

    times_s: (n,) seconds since the recording start; impulses_Ns: (n,) impact impulses in
    newton-seconds (one per touching pair and physics step with a positive impact).  tilt_s: the
    tilt window (s).  duration_s: recording length (s).  travel_m: summed path length of the
    contents' centres relative to the box (m).
    """

    times_s: np.ndarray
    impulses_Ns: np.ndarray
    tilt_s: tuple[float, float]
    duration_s: float
    travel_m: float

    @property
    def total_impulse_Ns(self) -> float:
        return float(np.sum(self.impulses_Ns))


def _tilt_angle(t: float, tilt_s: tuple[float, float]) -> float:
    """Minimum-jerk tilt angle (rad) at ``t`` seconds: 0 before, pi/2 after the window."""
    a, b = tilt_s
    tau = min(max((t - a) / (b - a), 0.0), 1.0)
    return 0.5 * math.pi * (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5)


def simulate_tilt(box: SimBox, seed: int = 0, tilt_s: tuple[float, float] = TILT_S,
                  duration_s: float = DURATION_S, timestep_s: float = TIMESTEP_S) -> TiltContacts:
    """Turn ``box`` by 90 degrees in PyBullet and collect its contents' impacts (module docstring).

    seed: draws each impact's instant inside its physics step.  tilt_s, duration_s, timestep_s:
    seconds.  Before ``tilt_s[0]`` the box is still and nothing moves, so the simulation starts
    there (after ``SETTLE_S`` of settling).
    """
    from .physics import BodyState, World

    a, b = tilt_s
    if not 0 <= a < b <= duration_s:
        raise SceneError(f"tilt_s {tilt_s} must satisfy 0 <= start < end <= duration {duration_s}")
    rng = np.random.default_rng(seed)
    z = HOLD_HEIGHT_M
    still = (0.0, 0.0, 0.0)
    states = (BodyState((0.0, 0.0, z), (0, 0, 0, 1), still, still),) + tuple(
        BodyState((o.position_m[0], o.position_m[1], z + o.position_m[2]), (0, 0, 0, 1), still, still)
        for o in box.objects)
    times, impulses = [], []
    travel = 0.0
    with World() as world:
        p, c = world.p, world.cid
        world._reset()
        p.setPhysicsEngineParameter(fixedTimeStep=timestep_s, physicsClientId=c)
        ids = world._add_box(box, states)
        shell, contents = ids[0], set(ids[1:])
        hold = p.createConstraint(shell, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, z],
                                  physicsClientId=c)
        p.changeConstraint(hold, maxForce=HOLD_FORCE_N, physicsClientId=c)

        def local_positions() -> np.ndarray:
            pos, orn = p.getBasePositionAndOrientation(shell, physicsClientId=c)
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            xyz = np.array([p.getBasePositionAndOrientation(i, physicsClientId=c)[0] for i in ids[1:]])
            return (xyz - np.array(pos)) @ rot

        prev: dict[tuple[int, int], float] = {}
        n_settle = int(round(SETTLE_S / timestep_s))
        n_steps = int(round((duration_s - a) / timestep_s))
        for k in range(-n_settle, n_steps):
            t = a + (k + 1) * timestep_s  # time at the end of this step
            th = _tilt_angle(t, tilt_s)
            p.changeConstraint(hold, jointChildPivot=[0, 0, z],
                               jointChildFrameOrientation=[0, math.sin(th / 2), 0, math.cos(th / 2)],
                               maxForce=HOLD_FORCE_N, physicsClientId=c)
            if k == 0:
                last = local_positions()
            p.stepSimulation(physicsClientId=c)
            cur: dict[tuple[int, int], float] = {}
            for cp in p.getContactPoints(physicsClientId=c):
                if cp[1] in contents or cp[2] in contents:
                    key = (min(cp[1], cp[2]), max(cp[1], cp[2]))
                    cur[key] = cur.get(key, 0.0) + cp[9] * timestep_s
            if k >= 0:
                for key, j in cur.items():
                    hit = j - (1.0 + JITTER_FRACTION) * prev.get(key, 0.0)
                    if hit > 0:
                        times.append(t - timestep_s * rng.random())
                        impulses.append(hit)
                now = local_positions()
                travel += float(np.linalg.norm(now - last, axis=1).sum())
                last = now
            prev = cur
    return TiltContacts(np.array(times), np.array(impulses), (float(a), float(b)), float(duration_s),
                        travel)


def _wall_resonance(rng: np.random.Generator, fs: float) -> np.ndarray:
    """Impulse response of the box wall: two damped sinusoids, 1.2-3.5 kHz, 2-6 ms, unit peak."""
    kt = np.arange(int(0.03 * fs)) / fs
    kernel = np.zeros(len(kt))
    for _ in range(2):
        kernel += np.exp(-kt / rng.uniform(0.002, 0.006)) * np.sin(2 * np.pi * rng.uniform(1200, 3500) * kt
                                                                    + rng.uniform(0, 2 * np.pi))
    return kernel / np.max(np.abs(kernel))


def tilt_audio(contacts: TiltContacts, fs: float = AUDIO_RATE_HZ, channels: int = 2, seed: int = 0,
               gain_fs_per_Ns: float = GAIN_FS_PER_NS, motor_level: float | None = None) -> np.ndarray:
    """Contact-microphone audio (full scale = 1) of the tilt whose impacts are ``contacts``.

    fs: sample rate (Hz).  channels: 1 or 2.  seed: background noise and wall resonance.
    gain_fs_per_Ns: full scale per newton-second of impact.  motor_level: motor noise level (full
    scale), None = drawn as in :func:`~hiddenprops.synthetic.synthesize_tilt`.
    Returns (n, channels) samples, soft-limited to ``LIMIT_FS``.
    """
    from scipy.signal import fftconvolve

    from ..synthetic import synthesize_tilt

    if channels not in (1, 2):
        raise SceneError(f"channels must be 1 or 2, got {channels}")
    background, _ = synthesize_tilt(0.0, fs=fs, channels=channels, duration_s=contacts.duration_s,
                                    tilt_s=contacts.tilt_s, motor_level=motor_level, seed=seed)
    n = len(background)
    rng = np.random.default_rng([int(seed), 1])
    clicks = np.zeros(n)
    idx = np.clip(np.round(contacts.times_s * fs).astype(int), 0, n - 1)
    np.add.at(clicks, idx, gain_fs_per_Ns * contacts.impulses_Ns)
    rattle = fftconvolve(clicks, _wall_resonance(rng, fs))[:n]
    out = background
    for ch in range(channels):
        out[:, ch] += CHANNEL_COUPLING[ch] * np.roll(rattle, int(round(CHANNEL_DELAY_S[ch] * fs)))
    return LIMIT_FS * np.tanh(out / LIMIT_FS)


def _toml(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(float(v))


def _check_name(name: str) -> str:
    if not name or name in (".", "..") or Path(name).name != name or "\\" in name:
        raise SceneError(f"box name {name!r} cannot be a folder name")
    return name


def write_recording(box: SimBox, folder: str | Path, seed: int = 0, overwrite: bool = False) -> Path:
    """Write the recording folder of ``box`` (module docstring) and return its path.

    Files: ``recording.toml``, ``ft.log`` (ATI CAN frames, candump format), ``tilt.wav`` (16 kHz,
    2 channels, 16-bit) and ``truth.json`` (weight_kg, stability_score, stability, objects, the
    simulated impacts).  Everything is written into ``<folder>.partial`` and renamed into place at
    the end, so an interrupted run never leaves a folder that looks complete.  Raises
    :class:`SceneError` when ``folder`` exists and is not empty, unless ``overwrite``.
    """
    from ..io.ati_sim import example_calibration
    from ..io.audio import write_audio
    from ..io.can import ati_messages, write_can_log
    from ..synthetic import synthesize_lift

    folder = Path(folder)
    if folder.exists() and not overwrite and (not folder.is_dir() or any(folder.iterdir())):
        raise SceneError(f"{folder}: exists and is not empty (choose another folder or overwrite)")
    partial = folder.with_name(folder.name + ".partial")
    try:
        if partial.exists():
            shutil.rmtree(partial)  # left by an interrupted run
        partial.mkdir(parents=True)
        series, _ = synthesize_lift(box.weight_kg, fs=FT_RATE_HZ, seed=seed)
        ati = dataclasses.replace(example_calibration(), counts_per_force=COUNTS_PER_FORCE)
        wrench = np.column_stack([series.force, series.torque])
        write_can_log(partial / "ft.log", ati_messages(series.t, wrench, ati, t0=T0))
        contacts = simulate_tilt(box, seed=seed)
        write_audio(partial / "tilt.wav", tilt_audio(contacts, seed=seed), AUDIO_RATE_HZ)
        toml = [f"# simulated box, written by hiddenprops.sim.record (seed {seed})",
                f"box = {_toml(box.name)}", f"size_m = {_toml(list(box.size_m))}",
                "", "[ft]", 'file = "ft.log"', 'decoder = "ati"',
                "", "[audio]", 'file = "tilt.wav"', f"tilt_s = {_toml(list(contacts.tilt_s))}"]
        (partial / "recording.toml").write_text("\n".join(toml) + "\n")
        truth = {"box": box.name, **box.truth(), "size_m": list(box.size_m), "wall_m": box.wall_m,
                 "density_kg_m3": box.density_kg_m3, "objects": [o.to_dict() for o in box.objects],
                 "seed": seed, "impacts": len(contacts.impulses_Ns),
                 "impulse_Ns": round(contacts.total_impulse_Ns, 6),
                 "travel_m": round(contacts.travel_m, 6)}
        (partial / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
        if folder.is_dir():
            shutil.rmtree(folder)
        elif folder.exists():
            folder.unlink()
        os.replace(partial, folder)
    except BaseException as exc:
        shutil.rmtree(partial, ignore_errors=True)
        if isinstance(exc, OSError):
            raise SceneError(f"{folder}: cannot write ({exc.strerror or exc})") from None
        raise
    return folder


def record_scene(scene: Scene, out_dir: str | Path, seed: int = 0, overwrite: bool = False) -> list[Path]:
    """One recording folder per box, ``out_dir/<box name>``, in scene order (box i gets seed
    ``seed + i``)."""
    out_dir = Path(out_dir)
    return [write_recording(b, out_dir / _check_name(b.name), seed + i, overwrite)
            for i, b in enumerate(scene.boxes)]


def compare(scene: Scene | list[SimBox], folders: list[str | Path],
            calibration=None) -> tuple[list[dict], float]:
    """Measure ``folders`` (the recordings of the scene's boxes, same order) with
    :func:`hiddenprops.recording.measure` and compare with the boxes' ground truth.

    Returns per-box rows ``{box, true_weight_kg, weight_kg, stability_score, stability}`` (kg; the
    paper's geometric score; measured stability in [0, 1]) and the Spearman rank correlation between
    measured stability and the geometric score (nan for one box or constant values).
    """
    from ..recording import measure

    boxes = scene.boxes if isinstance(scene, Scene) else list(scene)
    if len(boxes) != len(folders):
        raise SceneError(f"{len(boxes)} boxes but {len(folders)} recording folders")
    rows = [{"box": b.name, "true_weight_kg": b.weight_kg, "weight_kg": o.weight_kg,
             "stability_score": b.stability_score, "stability": o.stability}
            for b, o in zip(boxes, measure(list(folders), calibration))]
    return rows, spearman([r["stability"] for r in rows], [r["stability_score"] for r in rows])


def spearman(x, y) -> float:
    """Spearman rank correlation of two sequences; nan when shorter than 2 or constant."""
    import warnings

    from scipy.stats import spearmanr

    if len(x) < 2:
        return float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # constant input
        return float(spearmanr(x, y)[0])
