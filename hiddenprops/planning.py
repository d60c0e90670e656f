"""The planner interface and its registry (entry-point group ``hiddenprops.planners``).

A planner is a class with one method, :meth:`Planner.plan`.  Built-ins live in the top-level
``planners`` package; third-party packages add theirs with an entry point::

    [project.entry-points."hiddenprops.planners"]
    my-planner = "my_package.module:MyPlanner"

Planners are imported only when asked for, so listing them does not load torch.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass

from .errors import PlannerError
from .records import Plan, PlanRequest

GROUP = "hiddenprops.planners"

#: the built-ins, also used when the package metadata is not installed (running from a checkout)
BUILTIN = {
    "rule-based": "planners.rule_based:RuleBasedPlanner",
    "prompt-tuned": "planners.llm:PromptTunedPlanner",
    "fine-tuned": "planners.finetuned:FineTunedPlanner",
}


class Planner:
    """Base class.  ``requires`` names the modules it imports (checked without importing them),
    ``extra`` the pip extra that installs them."""

    name = ""
    description = ""
    requires: tuple[str, ...] = ()
    extra: str | None = None

    def plan(self, request: PlanRequest) -> Plan:  # pragma: no cover - interface
        """Decide the next actions for ``request``.  Raise PlannerOutputError if no legal answer."""
        raise NotImplementedError


@dataclass
class PlannerInfo:
    name: str
    target: str
    description: str = ""
    missing: tuple[str, ...] = ()
    extra: str | None = None
    error: str = ""

    @property
    def available(self) -> bool:
        return not self.missing and not self.error


def _targets() -> dict[str, str]:
    from importlib.metadata import entry_points

    found = dict(BUILTIN)
    for ep in entry_points(group=GROUP):
        found[ep.name] = ep.value
    return found


def _split(target: str) -> tuple[str, str]:
    module, _, attr = target.partition(":")
    return module, attr


def _find_class(target: str):
    module, attr = _split(target)
    mod = importlib.import_module(module)
    return getattr(mod, attr)


def planner_info(name: str) -> PlannerInfo:
    targets = _targets()
    if name not in targets:
        raise PlannerError(f"unknown planner {name!r} (available: {', '.join(sorted(targets))})")
    target = targets[name]
    module, _ = _split(target)
    try:
        if importlib.util.find_spec(module) is None:
            return PlannerInfo(name, target, error=f"module {module} not found")
    except (ImportError, ValueError) as exc:
        return PlannerInfo(name, target, error=str(exc))
    # read `requires` without importing heavy modules: the planner modules import them lazily
    try:
        cls = _find_class(target)
    except Exception as exc:  # a broken third-party plug-in
        return PlannerInfo(name, target, error=f"cannot import {target}: {exc}")
    missing = tuple(m for m in getattr(cls, "requires", ()) if importlib.util.find_spec(m) is None)
    doc = (getattr(cls, "description", "") or (cls.__doc__ or "").strip().split("\n")[0])
    return PlannerInfo(name, target, doc, missing, getattr(cls, "extra", None))


def list_planners() -> list[PlannerInfo]:
    """Every registered planner and whether it can run here."""
    return [planner_info(n) for n in sorted(_targets())]


def get_planner(name: str, **options) -> Planner:
    """Instantiate planner ``name`` with ``options``; clear errors for unknown names, missing
    extras and bad options."""
    info = planner_info(name)
    if info.error:
        raise PlannerError(f"planner {name!r}: {info.error}")
    if info.missing:
        extra = f"; install it with: pip install 'hiddenprops[{info.extra}]'" if info.extra else ""
        raise PlannerError(f"planner {name!r} needs {', '.join(info.missing)}{extra}")
    cls = _find_class(info.target)
    try:
        return cls(**options)
    except TypeError as exc:
        raise PlannerError(f"planner {name!r}: {exc}") from None
