"""PyBullet physics of one placement: put a box on a resting stack and see whether it stands.

The unit of work is :func:`place`: given a resting stack (a :class:`StackSnapshot`: every body's pose
and velocity) and the next box, it builds a fresh PyBullet world holding *only* the boxes in the
stack and their contents, drops the new box with the paper's placement noise, steps until everything
is at rest, and returns the new snapshot and whether the stack fell.  Because the world is rebuilt
from the snapshot each time, the outcome is a pure function of (snapshot, box, noise): replaying an
order from scratch (naive) and continuing from a stored prefix (prefix sharing) give identical
results, and boxes not in the stack never exist in the world, so they cost nothing.

Model (paper, "Dataset Generation"; design.md "Simulation"):

- a box is a closed hollow container: a compound of six wall plates ``wall_m`` thick, with the shell
  mass and the hollow box's inertia; each object inside is its own rigid body (sphere, box,
  cylinder) resting on the cavity floor;
- placement: horizontally centred on the box below (on the table origin for the first box) plus
  Gaussian noise sigma 2 cm per axis, bottom face ``DROP_GAP_M`` above the stack top; the box and
  its contents start with 0.4 m/s pointing down, tilted from the gravity vector by an angle with
  sigma 13 degrees (half-normal) toward a uniform random azimuth;
- rest: every box shell slower than ``REST_LIN`` m/s and ``REST_ANG`` rad/s, and every object
  inside slower than ``REST_LIN_CONTENT`` and ``REST_ANG_CONTENT``, at two checks in a row (checked
  every ``CHECK_EVERY`` steps, from ``MIN_SETTLE_S`` on), or ``MAX_SETTLE_S`` simulated seconds.
  Objects get the looser limit because a light object jittering against a wall inside a resting
  box would otherwise hold a placement for the full 3 s;
- **the stack fell** when, at any check, a box in it is tilted more than ``FALL_TILT_DEG`` from
  upright, or its bottom face has dropped more than ``FALL_DROP_M`` below where it would sit on the
  box below (a box that slid off or a tower that leans).  A fall ends the settling at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import SimBox

#: bump when the physics changes: cached simulation results carry it and older ones are recomputed
PHYSICS_VERSION = 2
TIMESTEP_S = 1.0 / 240.0
SOLVER_ITERATIONS = 30
PLACE_SIGMA_M = 0.02
IMPULSE_SPEED = 0.4
IMPULSE_SIGMA_DEG = 13.0
DROP_GAP_M = 0.002
CHECK_EVERY = 6
MIN_SETTLE_S = 0.15
MAX_SETTLE_S = 3.0
REST_LIN = 0.02            # box shells (m/s, rad/s)
REST_ANG = 0.2
REST_LIN_CONTENT = 0.05    # objects inside the boxes
REST_ANG_CONTENT = 1.0
FALL_TILT_DEG = 20.0
FALL_DROP_M = 0.03
FRICTION = 0.5
ROLLING_FRICTION = 0.01


def _pybullet():
    """Import pybullet without its banner: it writes "pybullet build time ..." to the process's
    stderr from C at import, which would add a line to every error message and progress bar."""
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        import ctypes
        import os

        sys.stderr.flush()
        saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        try:
            import pybullet
            ctypes.CDLL(None).fflush(None)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            os.close(devnull)
    except ImportError:
        from ..errors import HiddenPropsError

        raise HiddenPropsError("the simulator needs pybullet: pip install 'hiddenprops[sim]'") from None
    return pybullet


@dataclass(frozen=True)
class BodyState:
    """Pose and velocity of one rigid body (world frame; metres, quaternion xyzw, m/s, rad/s)."""

    pos: tuple[float, float, float]
    orn: tuple[float, float, float, float]
    lin: tuple[float, float, float]
    ang: tuple[float, float, float]


@dataclass(frozen=True)
class StackSnapshot:
    """A resting stack: box names bottom to top, and per box its shell and content body states."""

    stack: tuple[str, ...] = ()
    bodies: tuple[tuple[BodyState, ...], ...] = ()  # per box: (shell, object1, object2, ...)
    base_z: tuple[float, ...] = ()  # per box: height of its bottom face when it came to rest

    def top_xy(self) -> tuple[float, float]:
        return (self.bodies[-1][0].pos[0], self.bodies[-1][0].pos[1]) if self.bodies else (0.0, 0.0)

    def top_z(self) -> float:
        return 0.0 if not self.base_z else self.base_z[-1]


@dataclass(frozen=True)
class Placement:
    """The random part of one placement: horizontal offset (m) and the impulse direction."""

    dx: float
    dy: float
    tilt_rad: float
    azimuth_rad: float

    @property
    def velocity(self) -> tuple[float, float, float]:
        s = math.sin(self.tilt_rad)
        return (IMPULSE_SPEED * s * math.cos(self.azimuth_rad),
                IMPULSE_SPEED * s * math.sin(self.azimuth_rad),
                -IMPULSE_SPEED * math.cos(self.tilt_rad))


def draw_placement(rng: np.random.Generator) -> Placement:
    """Placement noise per the paper: N(0, 2 cm) per horizontal axis; impulse angle |N(0, 13 deg)|."""
    dx, dy = rng.normal(0.0, PLACE_SIGMA_M, size=2)
    tilt = abs(rng.normal(0.0, math.radians(IMPULSE_SIGMA_DEG)))
    az = rng.uniform(0.0, 2 * math.pi)
    return Placement(float(dx), float(dy), float(tilt), float(az))


@dataclass
class PlaceResult:
    snapshot: StackSnapshot
    fell: bool
    steps: int


def _hollow_inertia(box: SimBox) -> tuple[float, float, float]:
    """Principal moments (kg m^2) of a hollow box: solid outer minus solid cavity."""
    w, d, h = box.size_m
    iw, id_, ih = box.inner_m
    rho = box.density_kg_m3
    mo, mi = rho * w * d * h, rho * iw * id_ * ih
    return (mo * (d * d + h * h) / 12 - mi * (id_ * id_ + ih * ih) / 12,
            mo * (w * w + h * h) / 12 - mi * (iw * iw + ih * ih) / 12,
            mo * (w * w + d * d) / 12 - mi * (iw * iw + id_ * id_) / 12)


class World:
    """One PyBullet physics client (DIRECT, no GUI), reused for many placements."""

    def __init__(self):
        self.p = _pybullet()
        self.cid = self.p.connect(self.p.DIRECT)

    def close(self) -> None:
        try:
            self.p.disconnect(self.cid)
        except Exception:  # already gone
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- building ---------------------------------------------------------------------------------
    def _reset(self) -> None:
        p, c = self.p, self.cid
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        # pyramid friction (enableConeFriction=0) steps about 1.5x faster than the cone model
        p.setPhysicsEngineParameter(fixedTimeStep=TIMESTEP_S, numSolverIterations=SOLVER_ITERATIONS,
                                    deterministicOverlappingPairs=1, enableConeFriction=0,
                                    physicsClientId=c)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        ground = p.createMultiBody(0, plane, physicsClientId=c)
        p.changeDynamics(ground, -1, lateralFriction=FRICTION, physicsClientId=c)

    def _add_box(self, box: SimBox, states: tuple[BodyState, ...]) -> list[int]:
        p, c = self.p, self.cid
        w, d, h = box.size_m
        t = box.wall_m
        half = [[w / 2, d / 2, t / 2], [w / 2, d / 2, t / 2],
                [t / 2, d / 2 - t, h / 2 - t], [t / 2, d / 2 - t, h / 2 - t],
                [w / 2 - t, t / 2, h / 2 - t], [w / 2 - t, t / 2, h / 2 - t]]
        pos = [[0, 0, -h / 2 + t / 2], [0, 0, h / 2 - t / 2],
               [-w / 2 + t / 2, 0, 0], [w / 2 - t / 2, 0, 0],
               [0, -d / 2 + t / 2, 0], [0, d / 2 - t / 2, 0]]
        shell = p.createCollisionShapeArray([p.GEOM_BOX] * 6, halfExtents=half, collisionFramePositions=pos,
                                            physicsClientId=c)
        ids = []
        s0 = states[0]
        bid = p.createMultiBody(box.shell_mass_kg, shell, basePosition=s0.pos, baseOrientation=s0.orn,
                                physicsClientId=c)
        p.changeDynamics(bid, -1, localInertiaDiagonal=_hollow_inertia(box), lateralFriction=FRICTION,
                         physicsClientId=c)
        ids.append(bid)
        for o, s in zip(box.objects, states[1:]):
            ow, od, oh = o.size_m
            if o.shape == "sphere":
                shape = p.createCollisionShape(p.GEOM_SPHERE, radius=ow / 2, physicsClientId=c)
            elif o.shape == "cylinder":
                shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=ow / 2, height=oh, physicsClientId=c)
            else:
                shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[ow / 2, od / 2, oh / 2],
                                               physicsClientId=c)
            oid = p.createMultiBody(o.mass_kg, shape, basePosition=s.pos, baseOrientation=s.orn,
                                    physicsClientId=c)
            p.changeDynamics(oid, -1, lateralFriction=FRICTION, rollingFriction=ROLLING_FRICTION,
                             physicsClientId=c)
            ids.append(oid)
        for bid_, s in zip(ids, states):
            p.resetBaseVelocity(bid_, s.lin, s.ang, physicsClientId=c)
        return ids

    def _state(self, bid: int) -> BodyState:
        p, c = self.p, self.cid
        pos, orn = p.getBasePositionAndOrientation(bid, physicsClientId=c)
        lin, ang = p.getBaseVelocity(bid, physicsClientId=c)
        return BodyState(tuple(pos), tuple(orn), tuple(lin), tuple(ang))

    # -- one placement ----------------------------------------------------------------------------
    def place(self, snapshot: StackSnapshot, boxes: dict[str, SimBox], name: str,
              placement: Placement) -> PlaceResult:
        """Drop box ``name`` on the stack in ``snapshot`` and simulate until rest or a fall.

        The world is rebuilt from the snapshot's body states for every placement, so a placement
        depends only on its snapshot (the prefix cache and the workers rely on that)."""
        self._reset()
        ids: list[list[int]] = []
        for bname, states in zip(snapshot.stack, snapshot.bodies):
            ids.append(self._add_box(boxes[bname], states))
        return self.drop(snapshot, boxes, name, placement, ids)[0]

    def drop(self, snapshot: StackSnapshot, boxes: dict[str, SimBox], name: str,
             placement: Placement, ids: list[list[int]]) -> tuple[PlaceResult, list[int]]:
        """Drop box ``name`` into the world as it is (holding ``snapshot``'s bodies ``ids``, one
        list per box) and simulate; returns the result and the new box's body ids, left in the
        world (a persistent world removes them to go back: ``benchmarks/sim.py --restore``)."""
        p, c = self.p, self.cid
        ids = list(ids)
        box = boxes[name]
        x0, y0 = snapshot.top_xy()
        z_bottom = snapshot.top_z() + (boxes[snapshot.stack[-1]].size_m[2] if snapshot.stack else 0.0)
        cx, cy, cz = x0 + placement.dx, y0 + placement.dy, z_bottom + DROP_GAP_M + box.size_m[2] / 2
        vel = placement.velocity
        still = (0.0, 0.0, 0.0)
        new_states = (BodyState((cx, cy, cz), (0, 0, 0, 1), vel, still),) + tuple(
            BodyState((cx + o.position_m[0], cy + o.position_m[1], cz + o.position_m[2]), (0, 0, 0, 1),
                      vel, still) for o in box.objects)
        ids.append(self._add_box(box, new_states))
        stack = snapshot.stack + (name,)
        heights = [boxes[b].size_m[2] for b in stack]
        all_ids = [i for group in ids for i in group]
        shells = [g[0] for g in ids]
        rest_limits = {i: (REST_LIN_CONTENT ** 2, REST_ANG_CONTENT ** 2) for i in all_ids}
        rest_limits.update({i: (REST_LIN ** 2, REST_ANG ** 2) for i in shells})

        cos_fall = math.cos(math.radians(FALL_TILT_DEG))
        max_steps = int(MAX_SETTLE_S / TIMESTEP_S)
        min_steps = int(MIN_SETTLE_S / TIMESTEP_S)
        calm = 0
        fell = False
        step = 0
        while step < max_steps:
            for _ in range(CHECK_EVERY):
                p.stepSimulation(physicsClientId=c)
            step += CHECK_EVERY
            # fall test: tilt and drop of every box
            expected = 0.0
            for k, sid in enumerate(shells):
                pos, orn = p.getBasePositionAndOrientation(sid, physicsClientId=c)
                qx, qy = orn[0], orn[1]
                up_z = 1.0 - 2.0 * (qx * qx + qy * qy)  # z component of the box's up axis
                bottom = pos[2] - heights[k] / 2
                if up_z < cos_fall or bottom < expected - FALL_DROP_M:
                    fell = True
                    break
                expected = bottom + heights[k]
            if fell:
                break
            if step < min_steps:
                continue
            moving = False
            for bid in all_ids:
                lin, ang = p.getBaseVelocity(bid, physicsClientId=c)
                vl, va = rest_limits[bid]
                if lin[0] ** 2 + lin[1] ** 2 + lin[2] ** 2 > vl or ang[0] ** 2 + ang[1] ** 2 + ang[2] ** 2 > va:
                    moving = True
                    break
            calm = 0 if moving else calm + 1
            if calm >= 2:
                break
        if fell:
            return PlaceResult(StackSnapshot(stack), True, step), ids[-1]
        bodies = tuple(tuple(self._state(i) for i in group) for group in ids)
        base_z = tuple(b[0].pos[2] - boxes[n].size_m[2] / 2 for n, b in zip(stack, bodies))
        return PlaceResult(StackSnapshot(stack, bodies, base_z), False, step), ids[-1]
