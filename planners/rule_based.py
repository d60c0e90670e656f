"""Rule-based planner: the exact best order under the preference.

Offline, every permutation of the boxes is scored (up to EXACT_MAX = 8 boxes) by phi(a, P); ties are
broken toward fewer moves from the current stack, then toward physically safe stacks (fewer pairs
where an upper box has the larger footprint or is heavier than the one below), then by name.  Above
8 boxes a heuristic is used: start from the order of the first preference key and apply the best
single-box move (take one box out, insert it elsewhere) while the score improves.

Online, after each reveal, it plans over the boxes whose needed properties are known: with fewer
than two of them and more to come it waits; otherwise it moves to the best order of the known
boxes (nothing to do = wait).
"""

from __future__ import annotations

import itertools

from hiddenprops.planning import Planner
from hiddenprops.errors import PlannerError
from hiddenprops.preferences import JointPreference, known_boxes, lev, value
from hiddenprops.records import Action, BoxObservation, Plan, PlanRequest
from hiddenprops.stacking import moves

EXACT_MAX = 8


def _safety(order, boxes) -> int:
    bad = 0
    for lower, upper in zip(order, order[1:]):
        lo, up = boxes[lower], boxes[upper]
        if lo.size_m is not None and up.size_m is not None:
            bad += up.size_m[0] * up.size_m[1] > lo.size_m[0] * lo.size_m[1] + 1e-12
        if lo.weight_kg is not None and up.weight_kg is not None:
            bad += up.weight_kg > lo.weight_kg
    return bad


def best_order(names: list[str], pref: JointPreference, boxes: dict[str, BoxObservation],
               current: list[str] | None = None) -> list[str]:
    """The stack of ``names`` (bottom first) with the lowest phi under ``pref`` (see module doc)."""
    current = list(current or [])
    if not names:
        return []
    # sort keys per preference (sort_p is a *stable* sort of each candidate, so ties count exactly)
    sort_keys = [{b: (-1.0 if p.descending else 1.0) * value(boxes[b], p.key) for b in names}
                 for p in pref.parts]

    # without ties the stable sort of any candidate is the same sequence: compute it once
    fixed = [sorted(names, key=k.__getitem__) if len(set(k.values())) == len(k) else None
             for k in sort_keys]

    def cost(order):
        return sum(lev(order, f if f is not None else sorted(order, key=k.__getitem__))
                   for f, k in zip(fixed, sort_keys))

    def key(order):
        return (cost(order), len(moves(current, order)), _safety(order, boxes), tuple(order))

    if len(names) <= EXACT_MAX:
        perms = list(itertools.permutations(sorted(names)))
        costs = [cost(o) for o in perms]
        low = min(costs)
        return list(min((o for o, c in zip(perms, costs) if c == low), key=key))
    order = sorted(names, key=sort_keys[0].__getitem__)
    best = key(order)
    improved = True
    while improved:
        improved = False
        for i in range(len(order)):
            for j in range(len(order)):
                if i == j:
                    continue
                cand = order[:i] + order[i + 1:]
                cand.insert(j, order[i])
                k = key(cand)
                if k < best:
                    order, best, improved = cand, k, True
    return order


class RuleBasedPlanner(Planner):
    """Exact best order under the preference (all permutations up to 8 boxes)."""

    reads_text = False
    name = "rule-based"
    description = "exact best order under the preference; ties toward safe stacks"

    def plan(self, request: PlanRequest) -> Plan:
        boxes = {b.box: b for b in request.boxes}
        pref = request.preference
        if pref is None:
            raise PlannerError(f"the rule-based planner needs a preference it can read, not {request.text!r}")
        known = known_boxes(request.boxes, pref)
        current = list(request.stack)
        pending = len(known) < len(boxes)
        if request.online and pending and len(known) < 2:
            return Plan([Action("wait")], current, raw="wait")
        # a stacked box whose values are unknown makes best_order raise PreferenceError
        names = list(dict.fromkeys(known + [b for b in current if b in boxes]))
        target = best_order(names, pref, boxes, current)
        acts = moves(current, target)
        if not acts:
            acts = [Action("wait")]
        final = target if acts[0].kind != "wait" else current
        return Plan(acts, final, raw=", ".join(str(a) for a in acts))
