"""Stack state transitions and the shortest stack/unstack sequence between two stacks."""

from __future__ import annotations

from typing import Iterable, Sequence

from .errors import PlannerOutputError
from .records import Action, StackState


def new_state(boxes: Iterable[str], stack: Sequence[str] = ()) -> StackState:
    """A state with ``stack`` (bottom to top) built from ``boxes``; raises for unknown or repeated
    boxes in the stack."""
    names = frozenset(boxes)
    stack = tuple(stack)
    for b in stack:
        if b not in names:
            raise PlannerOutputError(f"stack names unknown box {b!r}")
    if len(set(stack)) != len(stack):
        raise PlannerOutputError("a box appears twice in the stack")
    return StackState(stack, names)


def apply(state: StackState, action: Action) -> StackState:
    """The state after ``action``; raises :class:`PlannerOutputError` if it is illegal."""
    if action.kind == "wait":
        return state
    b = action.box
    if b not in state.boxes:
        raise PlannerOutputError(f"unknown box {b!r}")
    if action.kind == "stack":
        if b in state.stack:
            raise PlannerOutputError(f"cannot stack {b}: it is already in the stack")
        return StackState(state.stack + (b,), state.boxes)
    if not state.stack or state.stack[-1] != b:
        top = state.stack[-1] if state.stack else "nothing (the stack is empty)"
        raise PlannerOutputError(f"cannot unstack {b}: the top of the stack is {top}")
    return StackState(state.stack[:-1], state.boxes)


def apply_all(state: StackState, actions: Iterable[Action]) -> StackState:
    for a in actions:
        state = apply(state, a)
    return state


def moves(current: Sequence[str], target: Sequence[str]) -> list[Action]:
    """Shortest action list turning stack ``current`` into stack ``target`` (both bottom to top).

    Only the top can move, so every box above the longest common bottom part must come off (top
    first), and then the rest of ``target`` goes on in order; nothing shorter exists.
    """
    k = 0
    while k < min(len(current), len(target)) and current[k] == target[k]:
        k += 1
    return ([Action("unstack", b) for b in reversed(current[k:])] +
            [Action("stack", b) for b in target[k:]])
