"""Language-model prompt text built from measurements, and the parser from model text to actions."""

from __future__ import annotations

import re
from typing import Sequence

from .errors import PlannerOutputError
from .records import Action, BoxObservation, StackState

ANSWER_FORMAT = ("Answer with the actions only, as one comma-separated line, for example: "
                 "stack box2, stack box1. \"stack box2\" puts box2 on top of the stack (on the table "
                 "if the stack is empty), \"unstack box2\" takes box2 off the top of the stack, and "
                 "\"wait\" asks for the next box's measurement before deciding. Stack each box once.")

INSTRUCTION = ("You plan how a robot stacks boxes whose contents it cannot see. Each box's weight is "
               "measured with a force/torque sensor while the robot lifts it, and its stability "
               "(1 = nothing moves inside, 0 = contents move freely) with microphones while it tilts "
               "the box. Build the stack that best follows the preference and does not fall.")


def box_fragment(obs: BoxObservation) -> str:
    """One line describing a box for the planner prompt, e.g.
    ``box1: weight 2.31 kg, stability 0.92, size 0.30 x 0.25 x 0.20 m``.

    Unknown properties (not measured yet) are written as ``unknown`` so the model sees what it
    does not know.
    """
    parts = []
    parts.append(f"weight {obs.weight_kg:.2f} kg" if obs.weight_kg is not None else "weight unknown")
    parts.append(f"stability {obs.stability:.2f}" if obs.stability is not None
                 else "stability unknown")
    if obs.size_m is not None:
        w, d, h = obs.size_m
        parts.append(f"size {w:.2f} x {d:.2f} x {h:.2f} m")
    return f"{obs.box}: " + ", ".join(parts)


def stack_text(stack: Sequence[str]) -> str:
    return "[" + ", ".join(stack) + "]" if stack else "[] (empty)"


def user_prompt(boxes: Sequence[BoxObservation], stack: Sequence[str], preference_text: str,
                online: bool = False) -> str:
    """The user turn: the boxes, the current stack bottom to top, the preference, the format."""
    lines = ["Boxes:"] + [f"- {box_fragment(b)}" for b in boxes]
    lines.append(f"Current stack (bottom to top): {stack_text(stack)}")
    lines.append(f"Preference: {preference_text}")
    if online:
        lines.append("Boxes with unknown weight or stability are still to be measured; you may "
                     "wait for them, or stack the measured ones now and restack later.")
    lines.append(ANSWER_FORMAT)
    return "\n".join(lines)


#: a worked example interaction (prompt tuning), in the style of the paper's prompt figure
EXAMPLE = (
    [BoxObservation("box1", 1.20, 0.02, 0.90), BoxObservation("box2", 0.50, 0.02, 0.40),
     BoxObservation("box3", 3.40, 0.02, 0.75)],
    [],
    "heaviest at the bottom",
    "stack box3, stack box1, stack box2",
)


# --- the compact format ---------------------------------------------------------------------------

COMPACT_INSTRUCTION = ("You plan how a robot stacks boxes. Weight is measured when the robot lifts a "
                       "box; stability when it tilts it (1 = nothing moves inside, 0 = contents "
                       "move freely; in percent here). Answer with comma-separated actions: \"stack boxN\" puts boxN "
                       "on top, \"unstack boxN\" takes the top box off, \"wait\" waits for the "
                       "next measurement. Follow the preference; the stack must not fall.")
COMPACT_ONLINE = (" A ? is not measured yet: wait, or stack the measured boxes now and restack "
                  "later.")
COMPACT_COLUMNS = ("box", "weight_kg", "stability_%", "volume_L", "footprint_cm2")


def _compact_values(obs: BoxObservation) -> list[str]:
    size = obs.size_m
    return [obs.box,
            "?" if obs.weight_kg is None else f"{obs.weight_kg:.2f}",
            "?" if obs.stability is None else f"{obs.stability * 100:.0f}",
            "?" if size is None else f"{size[0] * size[1] * size[2] * 1000:.1f}",
            "?" if size is None else f"{size[0] * size[1] * 10000:.0f}"]


def compact_table(boxes: Sequence[BoxObservation]) -> str:
    """One line per box under a header, every number in the same unit and to the same decimals,
    right-aligned to the widest value of its column (so a small model compares like with like):
    weight in kg (2 decimals), stability in percent (0-100, whole numbers: fewer tokens than
    0.00-1.00), volume in litres (1 decimal), footprint (width x depth) in cm^2 (whole numbers)."""
    rows = [_compact_values(b) for b in boxes]
    widths = [max(len(r[i]) for r in rows) for i in range(len(COMPACT_COLUMNS))]
    lines = [" ".join(COMPACT_COLUMNS)]
    lines += [" ".join(v if i == 0 else v.rjust(widths[i]) for i, v in enumerate(r)) for r in rows]
    return "\n".join(lines)


def compact_user_prompt(boxes: Sequence[BoxObservation], stack: Sequence[str], preference_text: str,
                        online: bool = False) -> str:
    """The user turn of the compact format.  The preference comes first: it is fixed for an
    episode, so the model's key/value cache of everything up to the box table is reused."""
    return (f"Preference: {preference_text}\n{compact_table(boxes)}\n"
            f"Stack (bottom to top): {', '.join(stack) if stack else 'empty'}")


# --- the ranked format ----------------------------------------------------------------------------

RANKED_INSTRUCTION = ("Stack boxes for a robot as the preference asks; the stack must not fall. "
                      "Each line lists boxes from most to least. Answer with actions: stack boxN "
                      "(on top), unstack boxN (off the top), wait (for a measurement).")
RANKED_ONLINE = " Not measured yet: wait, or stack now and restack later."
#: (line label, key) in the order the lines appear; "largest" is the volume (the ``size`` key)
RANKED_LINES = (("heaviest first", "weight"), ("most stable first", "stability"),
                ("largest first", "size"), ("widest base first", "footprint"))


def _ranked_value(obs: BoxObservation, key: str) -> float | None:
    if key == "weight":
        return obs.weight_kg
    if key == "stability":
        return obs.stability
    if obs.size_m is None:
        return None
    w, d, h = obs.size_m
    return w * d * h if key == "size" else w * d


def ranked_lines(boxes: Sequence[BoxObservation]) -> list[str]:
    """One line per property, the boxes from the most to the least of it (ties keep the table's
    order), e.g. ``heaviest first: box3 box1 box2``.  Boxes whose value is not known yet
    (weight and stability before they are measured, size without a ``size_m``) follow as
    ``not measured: box4 box5``.  The ranks are what a small model needs: it copies the line a
    preference names (forwards for "most at the bottom", backwards for "least at the bottom")
    instead of comparing numbers digit by digit."""
    lines = []
    for label, key in RANKED_LINES:
        known = [(i, b) for i, b in enumerate(boxes) if _ranked_value(b, key) is not None]
        order = [b.box for _, b in sorted(known, key=lambda ib: (-_ranked_value(ib[1], key), ib[0]))]
        unknown = [b.box for b in boxes if _ranked_value(b, key) is None]
        line = f"{label}: {' '.join(order) if order else 'none'}"
        if unknown:
            line += f"; not measured: {' '.join(unknown)}"
        lines.append(line)
    return lines


def ranked_user_prompt(boxes: Sequence[BoxObservation], stack: Sequence[str], preference_text: str,
                       online: bool = False) -> str:
    """The user turn of the ranked format: the preference, one ranking line per property
    (:func:`ranked_lines`), the stack bottom to top."""
    return "\n".join([f"Preference: {preference_text}", *ranked_lines(boxes),
                      f"Stack (bottom to top): {', '.join(stack) if stack else 'empty'}"])


#: the ranked format whose answer is the whole stack wanted, bottom to top ("stack box3, stack
#: box1, ..."), not the moves to it: the planner works out the unstacking.  A restack after a
#: reveal is then the same copy of a ranking line as a first stack, instead of a longest common
#: bottom part to find and unstack above, which a 135M model got wrong (it put each newly measured
#: box at the bottom).
RANKED_STACK_INSTRUCTION = ("Stack boxes for a robot as the preference asks; the stack must not fall. "
                            "Each line lists boxes from most to least. Answer with the whole stack "
                            "you want, bottom to top: stack boxN, stack boxM, ... (the robot "
                            "restacks to reach it), or wait (for a measurement).")
RANKED_STACK_ONLINE = " Not measured yet: wait, or stack the measured boxes now and restack later."

#: prompt formats: "compact" (one short line per box, fixed part first), "ranked" (one line per
#: property with the boxes in order: no numbers to compare), "ranked-stack" (ranked, answered
#: with the whole stack instead of moves) and "paper" (the paper's prompt figure: one sentence
#: per box, sizes in metres)
PROMPT_FORMATS = ("compact", "ranked", "ranked-stack", "paper")
#: formats whose answer is the whole stack (bottom to top) rather than the actions to reach it
WHOLE_STACK_FORMATS = ("ranked-stack",)


def whole_stack_answer(fmt: str) -> bool:
    """True when prompt format ``fmt`` is answered with the whole stack wanted, bottom to top
    (:data:`WHOLE_STACK_FORMATS`), which the planner turns into moves
    (:func:`hiddenprops.stacking.moves`)."""
    return fmt in WHOLE_STACK_FORMATS


# --- the preference in plain words (what a planner model is shown) -------------------------------

#: (key, ascending) -> the superlative of the box that goes at the bottom
_BOTTOM_WORD = {("weight", False): "heaviest", ("weight", True): "lightest",
                ("stability", False): "most stable", ("stability", True): "least stable",
                ("size", False): "biggest", ("size", True): "smallest",
                ("footprint", False): "widest footprint", ("footprint", True): "narrowest footprint"}
#: size beside footprint: "biggest" would be read as either, so the volume is named
_VOLUME_WORD = {False: "largest volume", True: "smallest volume"}
#: WORDINGS: "reading" (the preference as read, in plain words) or "text" (as the user wrote it)
WORDINGS = ("reading", "text")


def plain_wording(preference) -> str:
    """One fixed sentence for a read preference (a :class:`~hiddenprops.preferences.JointPreference`
    or its canonical name), keys in order of importance: ``heaviest at the bottom``,
    ``heaviest and most stable at the bottom``, ``lightest, least stable and smallest volume ...``.

    An LLM planner shown this sentence instead of the user's text sees the same few words
    for every way of saying one preference; the rule parser reads each sentence back as the
    preference it came from (tests/test_prompt.py), so nothing is lost in the rewording."""
    name = preference if isinstance(preference, str) else preference.name
    parts = []
    for part in name.split(" & "):
        key, _, direction = part.strip().partition(" ")
        parts.append((key, direction == "ascending"))
    with_base = any(key == "footprint" for key, _ in parts)
    words = [_VOLUME_WORD[asc] if key == "size" and with_base else _BOTTOM_WORD[(key, asc)]
             for key, asc in parts]
    if len(words) == 1:
        noun = " boxes" if parts[0][0] in ("stability", "size") else ""
        return f"{words[0]}{noun} at the bottom"
    return f"{', '.join(words[:-1])} and {words[-1]} at the bottom"


# --- reading a preference (the llm-sort planner) ------------------------------------------------

#: the prompt format of reading samples and adapters (a text in, a canonical preference name out)
READING_FORMAT = "reading"
#: the reading answer of a text with no single reading (readers trained with `dataset readings --unclear`)
UNCLEAR = "unclear"
READING_INSTRUCTION = ("Read a box-stacking preference. Keys: weight, stability (contents do not "
                       "move), size (volume), footprint (base area). Answer with the keys it names, "
                       "most important first, joined by \" & \"; add \" ascending\" to a key whose "
                       "smallest value goes at the bottom.")


def reading_messages(text: str) -> list[dict]:
    """Chat messages that ask a model to read preference ``text``; the answer is a canonical
    name (:func:`hiddenprops.preferences.all_readings`), e.g. ``weight & stability ascending``."""
    return [{"role": "system", "content": READING_INSTRUCTION},
            {"role": "user", "content": f"Preference: {text}"}]


def messages(boxes: Sequence[BoxObservation], stack: Sequence[str], preference_text: str,
             online: bool = False, example: bool = True, fmt: str = "paper") -> list[dict]:
    """Chat messages for the planner: system instruction, optional worked example, the question,
    in prompt format ``fmt`` (:data:`PROMPT_FORMATS`)."""
    if fmt == "paper":
        system, user = INSTRUCTION, user_prompt
    elif fmt == "compact":
        system = COMPACT_INSTRUCTION + (COMPACT_ONLINE if online else "")
        user = compact_user_prompt
    elif fmt == "ranked":
        system = RANKED_INSTRUCTION + (RANKED_ONLINE if online else "")
        user = ranked_user_prompt
    elif fmt == "ranked-stack":
        system = RANKED_STACK_INSTRUCTION + (RANKED_STACK_ONLINE if online else "")
        user = ranked_user_prompt
    else:
        raise ValueError(f"unknown prompt format {fmt!r} (use {', '.join(PROMPT_FORMATS)})")
    out = [{"role": "system", "content": system}]
    if example:
        ex_boxes, ex_stack, ex_pref, ex_answer = EXAMPLE
        out.append({"role": "user", "content": user(ex_boxes, ex_stack, ex_pref)})
        out.append({"role": "assistant", "content": ex_answer})
    out.append({"role": "user", "content": user(boxes, stack, preference_text, online)})
    return out


def _norm(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


_ACTION = re.compile(r"\b(unstack|stack|wait)\b(?:[\s:]*(?:the\s+)?(box(?:es)?\b)?[\s#_\-]*"
                     r"([a-z0-9_\-]+))?", re.IGNORECASE)


def parse_actions(text: str, state: StackState) -> list[Action]:
    """Actions in a model's answer, validated one by one against ``state``.

    Tolerates case, spacing, punctuation, numbering and spellings like "box 2", "Box-2", "box #2".
    Raises :class:`PlannerOutputError` for text with no action, unknown boxes and illegal moves
    (unstacking a box that is not on top, stacking a box twice).  ``wait`` alone means no move.
    """
    from .stacking import apply

    names = {_norm(b): b for b in state.boxes}
    # a box can be named by its number alone when all names are box<N>
    numbered = {n[3:]: b for n, b in names.items() if n.startswith("box") and n[3:].isdigit()}
    actions: list[Action] = []
    for m in _ACTION.finditer(text):
        kind = m.group(1).lower()
        if kind == "wait":
            actions.append(Action("wait"))
            continue
        prefix, raw = m.group(2), m.group(3)
        key = _norm(raw or "")
        box = names.get(key) or names.get("box" + key) or numbered.get(key) if key else None
        if box is None:
            if prefix or key.startswith("box") or any(c.isdigit() for c in key):
                raise PlannerOutputError(f"unknown box {raw!r} (boxes: "
                                         f"{', '.join(sorted(state.boxes))})")
            continue  # "stack" as a noun in prose ("the stack is ...")
        actions.append(Action(kind, box))
    if not actions:
        snippet = " ".join(text.split())[:80]
        raise PlannerOutputError(f"no action (stack, unstack, wait) in the answer: {snippet!r}")
    moves = [a for a in actions if a.kind != "wait"]
    if moves and len(moves) != len(actions):
        raise PlannerOutputError("the answer mixes wait with stack/unstack actions")
    for a in moves:
        state = apply(state, a)
    return moves or [Action("wait")]
