"""Scenes: closed boxes filled with spheres, boxes and cylinders (the paper's parameter table).

A scene is plain data (no PyBullet): it can be sampled, checked, written to JSON and read back.
Units: metres, kilograms, kg/m^3.  Every box carries its ground truth: weight (shell + contents),
the paper's geometric stability score, size (outer width x depth x height) and footprint.

Sampling (paper's Table of simulation parameters, design.md "Simulation"; ranges the paper does not
give are ours and stated here):

- boxes per scene: given (the paper uses 3-6); objects per box: uniform in [1, 7];
- box material density from {0.69, 0.7, 1.53} g/cm^3 (cardboard, wood, plastic);
  object density from {0.7, 1.53, 2.7, 2.7, 7.8, 8.6, 9.0, 11.3, 19.3} g/cm^3 (2.7 listed twice,
  so aluminium is drawn twice as often, as in the paper's list);
- outer width and depth uniform in [0.15, 0.40] m, height in [0.10, 0.30] m, wall thickness in
  [3, 10] mm (ours);
- objects: shape uniform over sphere / box / cylinder; each stands upright on the cavity floor in
  its own cell of a grid laid over the floor (so objects never overlap), with footprint dimensions
  uniform in [2 cm, cell size - 4 mm] and height uniform in [2 cm, min(12 cm, cavity height - 4 mm)]
  (ours).  A sphere's diameter is the smallest of the three; a cylinder's is the smaller footprint
  dimension.

Stability (paper, Eq. 1): object score ``s_o = min(w, d) / h`` (cylinder: ``w = d`` = diameter,
sphere: 0); a box's score is the mean over its objects.  Prompts and the measured stability use
[0, 1] (1 = nothing moves), so each box also gets ``stability = s / (1 + s)``, a monotone map that
keeps every order and therefore every preference score.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..records import BoxObservation

BOX_DENSITIES = (690.0, 700.0, 1530.0)  # kg/m^3: cardboard, wood, plastic
BOX_MATERIALS = {690.0: "cardboard", 700.0: "wood", 1530.0: "plastic"}
OBJECT_DENSITIES = (700.0, 1530.0, 2700.0, 2700.0, 7800.0, 8600.0, 9000.0, 11300.0, 19300.0)
SHAPES = ("sphere", "box", "cylinder")
OBJECTS_PER_BOX = (1, 7)
WIDTH_M = (0.15, 0.40)
HEIGHT_M = (0.10, 0.30)
WALL_M = (0.003, 0.010)
OBJECT_MIN_M = 0.02
OBJECT_MAX_H_M = 0.12
CLEARANCE_M = 0.004  # gap between an object and the walls/its cell
SCENE_VERSION = 1


class SceneError(ParameterError):
    """A scene file or scene parameter that cannot describe physical boxes."""


@dataclass
class SimObject:
    """One object inside a box.  ``size_m`` = (width, depth, height); a sphere has all three equal
    to its diameter, a cylinder ``width = depth`` = diameter.  ``position_m`` is the object's
    centre relative to the box centre."""

    shape: str
    size_m: tuple[float, float, float]
    density_kg_m3: float
    position_m: tuple[float, float, float]

    @property
    def volume_m3(self) -> float:
        w, d, h = self.size_m
        if self.shape == "sphere":
            return math.pi / 6 * w ** 3
        if self.shape == "cylinder":
            return math.pi / 4 * w ** 2 * h
        return w * d * h

    @property
    def mass_kg(self) -> float:
        return self.volume_m3 * self.density_kg_m3

    @property
    def stability_score(self) -> float:
        """The paper's ``min(w, d) / h``; 0 for a sphere."""
        if self.shape == "sphere":
            return 0.0
        w, d, h = self.size_m
        return min(w, d) / h

    def to_dict(self) -> dict:
        return {"shape": self.shape, "size_m": [round(v, 6) for v in self.size_m],
                "density_kg_m3": self.density_kg_m3,
                "position_m": [round(v, 6) for v in self.position_m]}


@dataclass
class SimBox:
    """A closed hollow box: outer ``size_m`` (width, depth, height), walls ``wall_m`` thick."""

    name: str
    size_m: tuple[float, float, float]
    wall_m: float
    density_kg_m3: float
    objects: list[SimObject] = field(default_factory=list)

    @property
    def inner_m(self) -> tuple[float, float, float]:
        return tuple(s - 2 * self.wall_m for s in self.size_m)  # type: ignore[return-value]

    @property
    def shell_volume_m3(self) -> float:
        w, d, h = self.size_m
        iw, id_, ih = self.inner_m
        return w * d * h - iw * id_ * ih

    @property
    def shell_mass_kg(self) -> float:
        return self.shell_volume_m3 * self.density_kg_m3

    @property
    def weight_kg(self) -> float:
        """Total mass: shell plus contents (kg)."""
        return self.shell_mass_kg + sum(o.mass_kg for o in self.objects)

    @property
    def stability_score(self) -> float:
        """The paper's box stability: mean of its objects' ``min(w, d) / h``."""
        return float(np.mean([o.stability_score for o in self.objects])) if self.objects else 0.0

    @property
    def stability(self) -> float:
        """The score mapped to [0, 1): ``s / (1 + s)``."""
        s = self.stability_score
        return s / (1.0 + s)

    @property
    def footprint_m2(self) -> float:
        return self.size_m[0] * self.size_m[1]

    @property
    def volume_m3(self) -> float:
        return self.size_m[0] * self.size_m[1] * self.size_m[2]

    @property
    def material(self) -> str:
        return BOX_MATERIALS.get(self.density_kg_m3, "custom")

    def observation(self, hidden: bool = True) -> BoxObservation:
        """What a robot would know: size always; weight and stability when ``hidden`` is True
        (i.e. measured).  Ground truth, no sensor noise."""
        return BoxObservation(self.name, self.weight_kg if hidden else None, None,
                              self.stability if hidden else None, tuple(self.size_m))

    def truth(self) -> dict:
        return {"weight_kg": round(self.weight_kg, 6), "stability_score": round(self.stability_score, 6),
                "stability": round(self.stability, 6), "footprint_m2": round(self.footprint_m2, 6),
                "volume_m3": round(self.volume_m3, 6)}

    def to_dict(self) -> dict:
        return {"name": self.name, "size_m": [round(v, 6) for v in self.size_m],
                "wall_m": round(self.wall_m, 6), "density_kg_m3": self.density_kg_m3,
                "material": self.material, "objects": [o.to_dict() for o in self.objects],
                "truth": self.truth()}


@dataclass
class Scene:
    """Boxes to stack.  ``seed`` seeds the placement noise of every simulated stack."""

    boxes: list[SimBox]
    seed: int = 0

    @property
    def names(self) -> list[str]:
        return [b.name for b in self.boxes]

    def box(self, name: str) -> SimBox:
        for b in self.boxes:
            if b.name == name:
                return b
        raise KeyError(name)

    def observations(self) -> dict[str, BoxObservation]:
        return {b.name: b.observation() for b in self.boxes}

    def to_dict(self) -> dict:
        return {"version": SCENE_VERSION, "seed": self.seed, "boxes": [b.to_dict() for b in self.boxes]}

    def key(self) -> str:
        """A content hash: the cache key of this scene's simulation results."""
        blob = json.dumps({k: v for k, v in self.to_dict().items()}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


# --- sampling ------------------------------------------------------------------------------------

def _r3(*v) -> tuple[float, float, float]:
    # sampled values are rounded as the JSON file stores them, so a scene read back from its file
    # simulates exactly like the sampled one
    return tuple(round(float(x), 6) for x in v)  # type: ignore[return-value]


def _sample_objects(rng: np.random.Generator, inner: tuple[float, float, float]) -> list[SimObject]:
    iw, id_, ih = inner
    n = int(rng.integers(OBJECTS_PER_BOX[0], OBJECTS_PER_BOX[1] + 1))
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    cw, cd = iw / cols, id_ / rows
    cells = [(i % cols, i // cols) for i in rng.permutation(cols * rows)[:n]]
    max_h = min(OBJECT_MAX_H_M, ih - CLEARANCE_M)
    objects = []
    for cx, cy in cells:
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        w = rng.uniform(OBJECT_MIN_M, cw - CLEARANCE_M)
        d = rng.uniform(OBJECT_MIN_M, cd - CLEARANCE_M)
        h = rng.uniform(OBJECT_MIN_M, max_h)
        if shape == "sphere":
            w = d = h = min(w, d, h)
        elif shape == "cylinder":
            w = d = min(w, d)
        density = float(OBJECT_DENSITIES[int(rng.integers(len(OBJECT_DENSITIES)))])
        # anywhere in its cell, resting on the cavity floor
        x0 = -iw / 2 + cx * cw + CLEARANCE_M / 2 + w / 2
        y0 = -id_ / 2 + cy * cd + CLEARANCE_M / 2 + d / 2
        x = x0 + rng.uniform(0, max(cw - CLEARANCE_M - w, 0))
        y = y0 + rng.uniform(0, max(cd - CLEARANCE_M - d, 0))
        z = -ih / 2 + h / 2
        objects.append(SimObject(shape, _r3(w, d, h), density, _r3(x, y, z)))
    return objects


def sample_box(rng: np.random.Generator, name: str) -> SimBox:
    w, d = rng.uniform(*WIDTH_M, size=2)
    h = rng.uniform(*HEIGHT_M)
    wall = rng.uniform(*WALL_M)
    density = float(BOX_DENSITIES[int(rng.integers(len(BOX_DENSITIES)))])
    box = SimBox(name, _r3(w, d, h), round(float(wall), 6), density)
    box.objects = _sample_objects(rng, box.inner_m)
    return box


def sample_scene(n_boxes: int, seed: int = 0) -> Scene:
    """A seeded scene of ``n_boxes`` boxes named box1..boxN (see the module docstring)."""
    if not isinstance(n_boxes, int) or n_boxes < 1:
        raise SceneError(f"a scene needs at least one box, not {n_boxes!r}")
    rng = np.random.default_rng([int(seed), n_boxes])
    return Scene([sample_box(rng, f"box{i + 1}") for i in range(n_boxes)], seed=int(seed))


# --- checking and files --------------------------------------------------------------------------

def check_scene(scene: Scene, where: str = "scene") -> Scene:
    """Raise :class:`SceneError` unless every box and object is physically possible: positive
    sizes and densities, walls thinner than half the box, objects inside the cavity and not
    overlapping (their bounding boxes), box names unique."""
    if not scene.boxes:
        raise SceneError(f"{where}: no boxes")
    names = [b.name for b in scene.boxes]
    if len(set(names)) != len(names):
        raise SceneError(f"{where}: box names repeat: {names}")
    for b in scene.boxes:
        w = f"{where}: box {b.name!r}"
        if any(not (s > 0) or not math.isfinite(s) for s in b.size_m):
            raise SceneError(f"{w}: size_m must be three positive numbers, got {list(b.size_m)}")
        if not (b.density_kg_m3 > 0) or not math.isfinite(b.density_kg_m3):
            raise SceneError(f"{w}: density_kg_m3 must be positive, got {b.density_kg_m3}")
        if not (b.wall_m > 0) or 2 * b.wall_m >= min(b.size_m):
            raise SceneError(f"{w}: wall_m {b.wall_m} must be positive and under half the smallest "
                             f"side {min(b.size_m)}")
        if not b.objects:
            raise SceneError(f"{w}: no objects inside (the paper's boxes hold 1-7)")
        half = np.array(b.inner_m) / 2
        boxes_ = []
        for i, o in enumerate(b.objects):
            ow = f"{w} object {i + 1}"
            if o.shape not in SHAPES:
                raise SceneError(f"{ow}: unknown shape {o.shape!r} (use {', '.join(SHAPES)})")
            if any(not (s > 0) or not math.isfinite(s) for s in o.size_m):
                raise SceneError(f"{ow}: size_m must be three positive numbers, got {list(o.size_m)}")
            if not (o.density_kg_m3 > 0) or not math.isfinite(o.density_kg_m3):
                raise SceneError(f"{ow}: density_kg_m3 must be positive, got {o.density_kg_m3}")
            sw, sd, sh = o.size_m
            if o.shape == "sphere" and not (sw == sd == sh):
                raise SceneError(f"{ow}: a sphere's size_m must be [diameter]*3, got {list(o.size_m)}")
            if o.shape == "cylinder" and sw != sd:
                raise SceneError(f"{ow}: a cylinder's width and depth are its diameter, got "
                                 f"{list(o.size_m)}")
            p = np.array(o.position_m, dtype=float)
            e = np.array(o.size_m) / 2
            if np.any(np.abs(p) + e > half + 1e-5):
                raise SceneError(f"{ow}: does not fit inside the box (cavity {[round(float(2 * v), 4) for v in half]} m, "
                                 f"object {list(o.size_m)} m at {list(o.position_m)})")
            for j, (q, f) in enumerate(boxes_):
                if np.all(np.abs(p - q) < e + f - 1e-5):
                    raise SceneError(f"{ow}: overlaps object {j + 1}")
            boxes_.append((p, e))
    return scene


def _float3(v, where: str, key: str) -> tuple[float, float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 3 or \
            not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise SceneError(f"{where}: {key} must be a list of three numbers, got {v!r}")
    return (float(v[0]), float(v[1]), float(v[2]))


def _num(d: dict, key: str, where: str) -> float:
    v = d.get(key)
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        raise SceneError(f"{where}: {key} must be a number, got {v!r}")
    return float(v)


def scene_from_dict(data, where: str = "scene") -> Scene:
    """A checked :class:`Scene` from the JSON form written by :func:`save_scene`."""
    if not isinstance(data, dict) or not isinstance(data.get("boxes"), list):
        raise SceneError(f"{where}: not a scene (a JSON object with a 'boxes' list)")
    if data.get("version", SCENE_VERSION) != SCENE_VERSION:
        raise SceneError(f"{where}: scene version {data.get('version')!r} is not {SCENE_VERSION}")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise SceneError(f"{where}: seed must be an integer, got {seed!r}")
    boxes = []
    for i, bd in enumerate(data["boxes"]):
        bw = f"{where}: box {i + 1}"
        if not isinstance(bd, dict) or not isinstance(bd.get("name"), str) or not bd["name"]:
            raise SceneError(f"{bw}: needs a 'name'")
        bw = f"{where}: box {bd['name']!r}"
        objs = bd.get("objects")
        if not isinstance(objs, list):
            raise SceneError(f"{bw}: 'objects' must be a list")
        objects = []
        for j, od in enumerate(objs):
            ow = f"{bw} object {j + 1}"
            if not isinstance(od, dict):
                raise SceneError(f"{ow}: must be an object")
            objects.append(SimObject(str(od.get("shape")), _float3(od.get("size_m"), ow, "size_m"),
                                     _num(od, "density_kg_m3", ow),
                                     _float3(od.get("position_m"), ow, "position_m")))
        boxes.append(SimBox(bd["name"], _float3(bd.get("size_m"), bw, "size_m"), _num(bd, "wall_m", bw),
                            _num(bd, "density_kg_m3", bw), objects))
    return check_scene(Scene(boxes, seed), where)


def load_scene(path: str | Path) -> Scene:
    """Read and check a scene JSON file; errors name the file."""
    p = Path(path)
    if not p.is_file():
        raise SceneError(f"{p}: file not found")
    try:
        data = json.loads(p.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SceneError(f"{p}: not valid JSON ({exc})") from None
    return scene_from_dict(data, str(p))


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a ``.partial`` file renamed into place, so an
    interrupted or failed write (a full disk) never leaves a file that looks complete."""
    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise SceneError(f"{path}: cannot write ({exc.strerror or exc})") from None


def check_output(path: str | Path, overwrite: bool = False) -> Path:
    """``path`` as a Path, if a file may be written there: it must not exist (unless
    ``overwrite``) and its folder must.  Raises :class:`SceneError` naming the path."""
    path = Path(path)
    if path.is_dir():
        raise SceneError(f"{path}: is a folder; give a file name (--force replaces files, not folders)")
    if path.exists() and not overwrite:
        raise SceneError(f"{path}: exists (choose another --out or pass --force)")
    if not path.parent.is_dir():
        raise SceneError(f"{path.parent}: output folder does not exist")
    return path


def save_scene(scene: Scene, path: str | Path, overwrite: bool = False) -> Path:
    """Write ``scene`` as JSON; refuses to overwrite an existing file unless asked."""
    path = check_output(path, overwrite)
    atomic_write_text(path, json.dumps(scene.to_dict(), indent=1) + "\n")
    return path
