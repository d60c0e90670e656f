import itertools
from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hiddenprops.errors import PlannerOutputError
from hiddenprops.records import Action
from hiddenprops.stacking import apply, apply_all, moves, new_state

NAMES = ["box1", "box2", "box3", "box4"]


def test_transitions():
    s = new_state(NAMES)
    s = apply(s, Action("stack", "box2"))
    s = apply(s, Action("stack", "box1"))
    assert s.stack == ("box2", "box1") and s.table == ["box3", "box4"]
    s = apply(s, Action("unstack", "box1"))
    assert s.stack == ("box2",)
    assert apply(s, Action("wait")) == s


@pytest.mark.parametrize("stack,action,msg", [
    ((), Action("unstack", "box1"), "stack is empty"),
    (("box1", "box2"), Action("unstack", "box1"), "top of the stack is box2"),
    (("box1",), Action("stack", "box1"), "already in the stack"),
    ((), Action("stack", "box9"), "unknown box"),
])
def test_illegal_moves(stack, action, msg):
    with pytest.raises(PlannerOutputError, match=msg):
        apply(new_state(NAMES, stack), action)


def bfs_distance(start, goal):
    """Reference: fewest actions from one stack to another, by breadth-first search."""
    s0 = new_state(NAMES, start)
    seen = {s0.stack: 0}
    q = deque([s0])
    while q:
        s = q.popleft()
        if s.stack == tuple(goal):
            return seen[s.stack]
        cands = [Action("stack", b) for b in s.table] + ([Action("unstack", s.stack[-1])] if s.stack else [])
        for a in cands:
            n = apply(s, a)
            if n.stack not in seen:
                seen[n.stack] = seen[s.stack] + 1
                q.append(n)
    raise AssertionError


stacks = st.lists(st.sampled_from(NAMES), unique=True, max_size=4)


@settings(max_examples=150, deadline=None)
@given(stacks, stacks)
def test_moves_are_shortest_and_reach_the_target(current, target):
    acts = moves(current, target)
    assert list(apply_all(new_state(NAMES, current), acts).stack) == target
    assert len(acts) == bfs_distance(current, target)
