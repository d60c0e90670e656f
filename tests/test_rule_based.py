import itertools
import random

import pytest

from hiddenprops.preferences import JointPreference, Preference, parse_preference, phi
from hiddenprops.records import Action, BoxObservation, PlanRequest
from planners.rule_based import RuleBasedPlanner, best_order

PREFS = ["weight", "size", "footprint", "weight & size", "weight & stability",
         "most stable first, then by weight", "lightest at the bottom"]


def random_boxes(k, rng, ties=False):
    out = []
    for i in range(k):
        w = rng.choice([1.0, 2.0, 3.0]) if ties else rng.uniform(0.1, 5)
        out.append(BoxObservation(f"box{i + 1}", weight_kg=w, stability=rng.random(),
                                  size_m=(rng.uniform(.1, .5), rng.uniform(.1, .5), rng.uniform(.1, .5))))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_offline_is_optimal_against_brute_force(seed):
    rng = random.Random(seed)
    k = rng.randint(3, 6)
    boxes = random_boxes(k, rng, ties=seed % 3 == 0)
    pref = parse_preference(PREFS[seed % len(PREFS)])
    table = {b.box: b for b in boxes}
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, [], pref))
    brute = min(phi(list(p), pref, table) for p in itertools.permutations(table))
    assert sorted(plan.final_stack) == sorted(table)
    assert phi(plan.final_stack, pref, table) == pytest.approx(brute)


def test_single_preference_gives_the_sorted_order():
    rng = random.Random(3)
    boxes = random_boxes(6, rng)
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, [], parse_preference("heaviest at the bottom")))
    weights = [next(b.weight_kg for b in boxes if b.box == n) for n in plan.final_stack]
    assert weights == sorted(weights, reverse=True)


def test_ties_broken_toward_safe_stacks():
    # equal weight: the preference cannot decide; the larger footprint goes lower
    boxes = [BoxObservation("small", weight_kg=2.0, stability=1, size_m=(0.2, 0.2, 0.2)),
             BoxObservation("big", weight_kg=2.0, stability=1, size_m=(0.5, 0.5, 0.2))]
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, [], parse_preference("weight")))
    assert plan.final_stack == ["big", "small"]


def test_keeps_a_good_current_stack_and_moves_least():
    boxes = random_boxes(4, random.Random(1))
    pref = parse_preference("weight")
    best = best_order([b.box for b in boxes], pref, {b.box: b for b in boxes})
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, best[:2], pref))
    assert plan.actions == [Action("stack", b) for b in best[2:]]
    done = RuleBasedPlanner().plan(PlanRequest(boxes, best, pref))
    assert done.actions == [Action("wait")]


def test_online_like_the_paper():
    """box1 revealed: wait; box2 belongs under box1: stack box2, stack box1; box3 belongs at the
    bottom: unstack and restack."""
    sizes = (0.3, 0.3, 0.2)
    full = [BoxObservation("box1", weight_kg=1.0, stability=0.9, size_m=sizes),
            BoxObservation("box2", weight_kg=2.0, stability=0.9, size_m=sizes),
            BoxObservation("box3", weight_kg=3.0, stability=0.9, size_m=sizes)]
    hidden = [BoxObservation(b.box, size_m=sizes) for b in full]
    pref = parse_preference("heaviest at the bottom")
    p = RuleBasedPlanner()
    step1 = p.plan(PlanRequest([full[0], hidden[1], hidden[2]], [], pref, online=True))
    assert step1.actions == [Action("wait")]
    step2 = p.plan(PlanRequest([full[0], full[1], hidden[2]], [], pref, online=True))
    assert [str(a) for a in step2.actions] == ["stack box2", "stack box1"]
    step3 = p.plan(PlanRequest(full, step2.final_stack, pref, online=True))
    assert [str(a) for a in step3.actions] == ["unstack box1", "unstack box2", "stack box3",
                                               "stack box2", "stack box1"]
    assert step3.final_stack == ["box3", "box2", "box1"]


def test_visible_only_preference_plans_at_once_online():
    boxes = [BoxObservation(f"b{i}", size_m=(0.1 * i, 0.1 * i, 0.1)) for i in (1, 2, 3)]
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, [], parse_preference("footprint"), online=True))
    assert plan.final_stack == ["b3", "b2", "b1"]


def test_heuristic_above_exact_limit():
    rng = random.Random(5)
    boxes = random_boxes(10, rng)
    pref = parse_preference("weight")
    plan = RuleBasedPlanner().plan(PlanRequest(boxes, [], pref))
    assert phi(plan.final_stack, pref, {b.box: b for b in boxes}) == 0.0
