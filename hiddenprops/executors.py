"""Robots the closed loop drives (``hiddenprops run``), and the loop itself.

An executor is a class with three methods; the built-in one is the simulated robot, others plug in
through the entry-point group ``hiddenprops.executors``::

    [project.entry-points."hiddenprops.executors"]
    my-robot = "my_package.robot:MyRobot"

A skeleton for a real robot (its methods are what a lab fills in)::

    class MyRobot(Executor):
        name = "my-robot"

        def boxes(self):                      # what the cameras see: names and sizes (m)
            return [BoxObservation("box1", size_m=(0.3, 0.2, 0.2)), ...]

        def reveal(self, box, folder):        # lift and tilt it, record both streams
            folder.mkdir(parents=True)
            record_ft(folder / "ft.log")      # e.g. hiddenprops.io.can.record_ati
            record_tilt_audio(folder / "tilt.wav")
            (folder / "recording.toml").write_text(...)   # as in docs/sensing.md
            return folder

        def execute(self, action):            # move; report what happened
            ...
            return Outcome(stack=[...], fell=False)

The loop (:func:`run_loop`): each box in turn is revealed, its recording is measured
(:func:`hiddenprops.recording.measure_recording`: the planner sees *measured* weight and
stability, never the truth), the planner decides online, and the executor carries out each action;
after the last reveal the planner is asked again, up to once per box, while the stack is
incomplete.  It ends when every box stands, the stack falls, or the questions run out.
"""

from __future__ import annotations

import importlib
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

from .errors import HiddenPropsError, PlannerError
from .records import Action, BoxObservation

GROUP = "hiddenprops.executors"
BUILTIN = {"simulated": "hiddenprops.executors:SimulatedRobot"}


@dataclass
class Outcome:
    """What an action did: the stack afterwards (bottom first) and whether it fell."""

    stack: list[str]
    fell: bool = False


class Executor:
    """Base class of robots (see module docstring)."""

    name = ""

    def boxes(self) -> list[BoxObservation]:  # pragma: no cover - interface
        raise NotImplementedError

    def reveal(self, box: str, folder: Path) -> Path:  # pragma: no cover - interface
        raise NotImplementedError

    def execute(self, action: Action) -> Outcome:  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:
        pass


class SimulatedRobot(Executor):
    """The PyBullet robot: a scene's boxes, synthetic ATI lift logs and tilt audio from the physics
    (:func:`hiddenprops.sim.record.write_recording`), stacking checked by simulating the placement
    (:class:`hiddenprops.sim.orders.Oracle`).  ``seed``: the recordings' seed (box i: seed + i)."""

    name = "simulated"

    def __init__(self, scene, seed: int = 0):
        from .sim.orders import Oracle

        self.scene, self.seed = scene, int(seed)
        self.oracle = Oracle(scene)
        self.stack: list[str] = []

    def boxes(self) -> list[BoxObservation]:
        return [BoxObservation(b.name, size_m=b.size_m) for b in self.scene.boxes]

    def reveal(self, box: str, folder: Path) -> Path:
        from .sim.record import write_recording

        index = self.scene.names.index(box)
        return write_recording(self.scene.box(box), folder, self.seed + index, overwrite=True)

    def execute(self, action: Action) -> Outcome:
        if action.kind == "stack":
            self.stack.append(action.box)
            fell = not self.oracle.stands(tuple(self.stack))
            return Outcome(list(self.stack), fell)
        if action.kind == "unstack":
            if not self.stack or self.stack[-1] != action.box:
                raise HiddenPropsError(f"cannot unstack {action.box}: it is not on top")
            self.stack.pop()
        return Outcome(list(self.stack))


def executor_class(name: str):
    """The executor class registered as ``name`` (built-ins first, then entry points)."""
    target = BUILTIN.get(name)
    if target is None:
        from importlib.metadata import entry_points

        found = [ep for ep in entry_points(group=GROUP) if ep.name == name]
        if not found:
            known = sorted(set(BUILTIN) | {ep.name for ep in entry_points(group=GROUP)})
            raise HiddenPropsError(f"unknown executor {name!r} (known: {', '.join(known)})")
        target = found[0].value
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


@dataclass
class LoopResult:
    """One closed-loop run: the measured observations, one record per decision, how it ended."""

    observations: dict[str, BoxObservation]
    steps: list[dict] = field(default_factory=list)
    final_stack: list[str] = field(default_factory=list)
    end: str = ""

    def to_dict(self) -> dict:
        return {"observations": {k: v.to_dict() for k, v in self.observations.items()},
                "steps": self.steps, "final_stack": self.final_stack, "end": self.end}


def run_loop(executor: Executor, planner, text: str, calibration=None, workdir: str | Path | None = None,
             order: list[str] | None = None) -> LoopResult:
    """Reveal, measure, plan and execute (module docstring).  ``order``: the reveal order
    (default: the executor's box order).  Recordings go to ``workdir/<box>`` (a temporary folder
    by default)."""
    from .preferences import reading
    from .recording import load_recording, measure_recording
    from .records import PlanRequest
    from .stacking import apply, new_state

    visible = {b.box: b for b in executor.boxes()}
    names = list(visible)
    order = list(order or names)
    view = dict(visible)
    state = new_state(names)
    pref = reading(text)
    out = LoopResult({})
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="hiddenprops-run-")
        workdir = tmp.name
    workdir = Path(workdir)
    try:
        for q in order + [None] * len(names):
            if q is None and len(state.stack) == len(names):
                break
            if q is not None:
                folder = executor.reveal(q, workdir / q)
                obs = measure_recording(load_recording(folder), calibration)
                obs = replace(obs, box=q, size_m=obs.size_m or visible[q].size_m)
                view[q] = out.observations[q] = obs
            request = PlanRequest([view[n] for n in names], list(state.stack), pref, online=True,
                                  preference_text=text)
            step: dict = {"revealed": q}
            try:
                plan = planner.plan(request)
                moves = [a for a in plan.actions if a.kind != "wait"]
                s = state
                for a in moves:
                    s = apply(s, a)  # the whole answer is legal before anything moves
            except PlannerError as exc:
                step["invalid"] = str(exc)[:200]
                out.steps.append(step)
                continue
            step["actions"] = [str(a) for a in plan.actions]
            for a in moves:
                result = executor.execute(a)
                state = apply(state, a)
                if result.fell:
                    step["fell"] = str(a)
                    out.steps.append(step)
                    out.final_stack, out.end = list(state.stack), "fell"
                    return out
            step["stack"] = list(state.stack)
            out.steps.append(step)
        out.final_stack = list(state.stack)
        out.end = "complete" if len(state.stack) == len(names) else "questions ran out"
        return out
    finally:
        if tmp is not None:
            tmp.cleanup()
        executor.close()
