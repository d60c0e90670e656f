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
    "llm-sort": "planners.llm_sort:LLMSortPlanner",
}


class Planner:
    """Base class.  ``requires`` names the modules it imports (checked without importing them),
    ``extra`` the pip extra that installs them."""

    name = ""
    description = ""
    requires: tuple[str, ...] = ()
    extra: str | None = None
    #: True for planners that read the preference text themselves (LLMs): they get requests whose
    #: ``preference`` is None when the rule parser cannot read the text.  False (the default, and
    #: what third-party planners get unless they say otherwise): the text must parse.
    reads_text = False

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


def planner_class(name: str):
    """The class of planner ``name`` (imported, not instantiated); PlannerError when it cannot be
    used here."""
    info = planner_info(name)
    if info.error:
        raise PlannerError(f"planner {name!r}: {info.error}")
    if info.missing:
        extra = f"; install it with: pip install 'hiddenprops[{info.extra}]'" if info.extra else ""
        raise PlannerError(f"planner {name!r} needs {', '.join(info.missing)}{extra}")
    return _find_class(info.target)


def accepted_options(cls) -> set[str] | None:
    """The keyword options ``cls`` takes (None when it takes any)."""
    import inspect

    if cls.__init__ is object.__init__:
        return set()
    try:
        params = inspect.signature(cls.__init__).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}


def get_planner(name: str, **options) -> Planner:
    """Instantiate planner ``name`` with ``options``; clear errors for unknown names, missing
    extras and options the planner does not take."""
    cls = planner_class(name)
    takes = accepted_options(cls)
    if takes is not None:
        bad = sorted(set(options) - takes)
        if bad:
            others = [n for n in sorted(_targets()) if n != name and _takes(n, bad[0])]
            hint = f" (planners that take it: {', '.join(others)})" if others else ""
            flag = _FLAGS.get(bad[0], bad[0].replace("_", "-"))
            raise PlannerError(f"planner {name!r} takes no --{flag} option{hint}")
    try:
        return cls(**options)
    except TypeError as exc:
        raise PlannerError(f"planner {name!r}: {exc}") from None


#: planner options whose command-line flag has another name
_FLAGS = {"constrained": "unconstrained", "min_p": "min-p", "api_key_env": "api-key-env"}


def _takes(name: str, option: str) -> bool:
    try:
        takes = accepted_options(planner_class(name))
    except PlannerError:
        return False
    return takes is None or option in takes


# --- observations in, plans out (used by `hiddenprops plan`) ------------------------------------

def load_observations(path) -> list:
    """Read the JSON list that ``hiddenprops measure --json`` prints; errors name the file, the
    entry and the problem."""
    import json
    import math
    from pathlib import Path

    from .errors import ParameterError
    from .records import BoxObservation

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"{path}: file not found")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, list) or not data:
        raise ParameterError(f"{path}: expected a non-empty JSON list of boxes (the output of "
                             "`hiddenprops measure --json`)")
    out, seen = [], set()

    def number(entry, key, i):
        v = entry.get(key)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ParameterError(f"{path}: entry {i}: '{key}' must be a number or null, got {v!r}")
        return float(v)

    for i, entry in enumerate(data):
        if not isinstance(entry, dict):
            raise ParameterError(f"{path}: entry {i} is not an object")
        name = entry.get("box")
        if not isinstance(name, str) or not name.strip():
            raise ParameterError(f"{path}: entry {i} has no 'box' name")
        if name in seen:
            raise ParameterError(f"{path}: box name {name!r} appears twice")
        seen.add(name)
        size = entry.get("size_m")
        if size is not None:
            if (not isinstance(size, list) or len(size) != 3 or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in size)):
                raise ParameterError(f"{path}: entry {i} ({name}): 'size_m' must be three positive numbers")
            size = tuple(float(v) for v in size)
        stability = number(entry, "stability", i)
        if stability is not None and not 0 <= stability <= 1:
            raise ParameterError(f"{path}: entry {i} ({name}): 'stability' must be in [0, 1]")
        weight = number(entry, "weight_kg", i)
        if weight is not None and weight < 0:
            raise ParameterError(f"{path}: entry {i} ({name}): 'weight_kg' must be >= 0")
        out.append(BoxObservation(name, weight, number(entry, "weight_std_kg", i), stability, size,
                                  entry.get("prompt", "") or ""))
    return out


def _checked(plan: Plan, state):
    """Validate a planner's actions against the state (third-party planners too)."""
    from .errors import PlannerOutputError
    from .stacking import apply_all

    if not isinstance(plan, Plan) or not plan.actions:
        raise PlannerOutputError("the planner returned no actions")
    moves_ = [a for a in plan.actions if a.kind != "wait"]
    if moves_ and len(moves_) != len(plan.actions):
        raise PlannerOutputError("the planner's answer mixes wait with stack/unstack actions")
    new = apply_all(state, moves_)
    plan.final_stack = list(new.stack)
    return plan, new


def _split_preference(preference):
    """(parsed preference or None, text) from a JointPreference or a text."""
    if isinstance(preference, str):
        from .preferences import reading

        return reading(preference), preference
    return preference, getattr(preference, "text", "") or getattr(preference, "name", "")


def plan_offline(planner: Planner, boxes: list, preference, stack=(), text: str | None = None) -> Plan:
    """One decision with every box measured.  ``preference``: a JointPreference, None (a text
    only an LLM planner reads) or a text; ``text`` is the user's wording.  The plan must put every
    box in the stack: an incomplete one is a :class:`PlannerOutputError`."""
    import time

    from .errors import PlannerOutputError
    from .records import PlanRequest
    from .stacking import new_state

    pref, words = _split_preference(preference)
    state = new_state([b.box for b in boxes], stack)
    t0 = time.perf_counter()
    raw = planner.plan(PlanRequest(list(boxes), list(stack), pref, preference_text=text or words))
    plan, new = _checked(raw, state)
    plan.decide_s = time.perf_counter() - t0
    left = sorted(state.boxes - set(new.stack))
    if left:
        raise PlannerOutputError(f"the planner's offline plan leaves {', '.join(left)} off the stack "
                                 f"(answer: {' '.join(str(plan.raw or '').split())[:80]!r})")
    return plan


def plan_online(planner: Planner, boxes: list, preference, stack=(), text: str | None = None) -> list[dict]:
    """Replay the online loop: sizes are known from the start, weight and stability are revealed
    one box at a time (in the given order), the planner is asked after each reveal and its actions
    run before the next one.  Returns one record per reveal, with ``decide_s`` (seconds)."""
    import time
    from dataclasses import replace

    from .records import PlanRequest
    from .stacking import new_state

    pref, words = _split_preference(preference)
    state = new_state([b.box for b in boxes], stack)
    view = [replace(b, weight_kg=None, weight_std_kg=None, stability=None) for b in boxes]
    steps = []
    for i, b in enumerate(boxes):
        view[i] = b
        request = PlanRequest(list(view), list(state.stack), pref, online=True,
                              preference_text=text or words)
        t0 = time.perf_counter()
        plan, state = _checked(planner.plan(request), state)
        steps.append({"revealed": b.box, **plan.to_dict(),
                      "decide_s": round(time.perf_counter() - t0, 4)})
    return steps
