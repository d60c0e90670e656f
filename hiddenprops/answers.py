"""The set of legal answers to one planning question, as a small state machine over actions.

An answer is a comma-separated list of actions (design.md, "Actions and the online loop").  Given
the current stack, which boxes are known and whether planning is online, :class:`AnswerRules` says
which action may come next and whether the answer may end.  Constrained decoding
(:mod:`planners.constrained`) walks this machine token by token, so a language model can only write
legal, complete answers; the rules are plain Python so they can be tested without a model.

The rules:

- ``stack B`` only for a box B not in the stack; online only for a *known* box (one with a value
  for every key the preference needs, :func:`hiddenprops.preferences.known_boxes`);
- ``unstack B`` only for the current top, and only before the first ``stack``; the first
  ``stack`` after unstacking is not the box just taken off: every answer is a shortest move
  sequence to the stack it builds (:func:`hiddenprops.stacking.moves`), so no answer moves boxes
  to no purpose;
- ``wait`` only as the whole answer: online while some box is still unknown, and otherwise only
  when the stack is already complete;
- the answer may end only when the plan is complete: offline every box stacked, online every known
  box in the stack; an ``unstack`` is offered only when a legal end is still reachable after it;
- at most ``2 * len(stack) + len(targets)`` actions (at least one), and an action is allowed only when the plan
  can still be completed within that bound, so every path through the machine ends in a complete
  plan (no dead ends, no endless stack/unstack loops).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

from .records import Action, StackState

#: the end of an answer, as a pseudo-action
END = None


@dataclass(frozen=True)
class AnswerRules:
    """Legal answers for one question.

    state: the stack before the answer and every box in the scene.  targets: the boxes a complete
    plan must have in the stack (offline: every box; online: the known ones).  stackable: boxes that
    may be stacked.  wait_ok: whether ``wait`` is a legal answer.
    """

    state: StackState
    targets: frozenset[str]
    stackable: frozenset[str]
    wait_ok: bool

    @classmethod
    def for_question(cls, boxes: Iterable[str], stack: Sequence[str], known: Iterable[str],
                     online: bool) -> "AnswerRules":
        """Rules for a question about ``boxes`` with ``stack`` (bottom to top); ``known`` are the
        boxes whose needed values are measured (ignored offline, where every box is known)."""
        from .stacking import new_state

        state = new_state(boxes, stack)
        known = frozenset(known) & state.boxes if online else state.boxes
        everything_known = known == state.boxes
        # once every box is known, wait only when there is nothing left to do
        wait_ok = not everything_known or known <= set(state.stack)
        return cls(state, known, known, wait_ok)

    @property
    def max_actions(self) -> int:
        """The bound on the number of actions of an answer."""
        return max(1, 2 * len(self.state.stack) + len(self.targets))

    def _missing(self, stack: Sequence[str]) -> int:
        return len(self.targets - set(stack))

    def after(self, actions: Sequence[Action]) -> StackState:
        """The state after ``actions`` (assumed legal)."""
        stack = list(self.state.stack)
        for a in actions:
            if a.kind == "stack":
                stack.append(a.box)
            elif a.kind == "unstack":
                stack.pop()
        return StackState(tuple(stack), self.state.boxes)

    def complete(self, stack: Sequence[str]) -> bool:
        return self._missing(stack) == 0

    def _viable(self, stack: tuple[str, ...], last_unstacked: str | None) -> bool:
        """Whether an answer that has reached ``stack`` can still end legally; ``last_unstacked``
        is the box the previous action took off (None once stacking has begun)."""
        if self.complete(stack):
            return True
        if any(b != last_unstacked for b in self.stackable - set(stack)):
            return True
        return last_unstacked is not None and bool(stack) and self._viable(stack[:-1], stack[-1])

    def next_actions(self, actions: Sequence[Action]) -> list[Action]:
        """The actions that may follow ``actions`` (sorted: stacks by box name, then the unstack).

        Answers have the form of a shortest move sequence (:func:`hiddenprops.stacking.moves`):
        unstacks first, then stacks, and the first stack is not the box just taken off (that
        pair would cancel out).  Every useful answer has that form, and it rules out loops."""
        if actions and actions[0].kind == "wait":
            return []
        out: list[Action] = [Action("wait")] if not actions and self.wait_ok else []
        stack = self.after(actions).stack
        n = len(actions) + 1
        on = set(stack)
        last = actions[-1] if actions else None
        stacking = last is not None and last.kind == "stack"
        undo = last.box if last is not None and last.kind == "unstack" else None
        for b in sorted(self.stackable - on):
            if b != undo and n + self._missing(stack + (b,)) <= self.max_actions:
                out.append(Action("stack", b))
        if stack and not stacking:
            top = stack[-1]
            if n + self._missing(stack[:-1]) <= self.max_actions and self._viable(stack[:-1], top):
                out.append(Action("unstack", top))
        return out

    def can_end(self, actions: Sequence[Action]) -> bool:
        """Whether the answer may end after ``actions``."""
        if not actions:
            return False
        if actions[0].kind == "wait":
            return len(actions) == 1
        return self.complete(self.after(actions).stack)

    def is_legal(self, actions: Sequence[Action]) -> bool:
        """Whether ``actions`` is a whole legal answer under these rules."""
        for i, a in enumerate(actions):
            if a not in self.next_actions(actions[:i]):
                return False
        return self.can_end(actions)


def answer_text(actions: Sequence[Action]) -> str:
    """The canonical answer text: ``stack box2, stack box1``."""
    return ", ".join(str(a) for a in actions)
