"""The fine-tuning data: reading and checking the chat JSONL, and tokenising it so that the loss falls
on the assistant turns only.

A sample is one JSON object per line with a ``messages`` list (as ``hiddenprops dataset build``
writes): ``{"role": "system"|"user"|"assistant", "content": str}`` items ending with an assistant
turn; other keys (``meta``) are ignored.  Blank lines are skipped.

Tokenisation renders the conversation exactly as the planners do at inference time: the tokenizer's
chat template, or, when it has none, the planners' plain layout (``[SYSTEM] ...``, ``[USER] ...``,
``[ASSISTANT] ...``, one turn a line; see :func:`planners.llm._render`).  The text is cut into
segments at the start and end of each assistant answer and each segment is tokenised on its own, so
the prompt tokens are exactly those the planner feeds the model and the answer tokens are those it
has to generate after them.  Labels are -100 everywhere except on the answer tokens, which include
the end-of-turn token the template writes after the answer (SmolLM2: ``<|im_end|>``; Mistral:
``</s>``) or, when it writes none, the tokenizer's eos token.  Whitespace the template puts after the
end-of-turn token is not trained on.  Nothing here imports torch except :func:`collate`.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from hiddenprops.errors import ParameterError
from hiddenprops.prompt import PROMPT_FORMATS, READING_FORMAT

ROLES = ("system", "user", "assistant")
IGNORE = -100


class DatasetError(ParameterError):
    """A fine-tuning dataset cannot be read, or one of its rows is malformed."""


@dataclass
class Example:
    """One validated sample: its 1-based line in the file and its chat messages."""

    line: int
    messages: list[dict]
    prompt_format: str = "paper"  # meta.prompt_format; samples from before the record used the paper's


def _row_error(path, line: int, problem: str) -> DatasetError:
    return DatasetError(f"{path} line {line}: {problem}")


def check_messages(obj, path, line: int) -> list[dict]:
    """The ``messages`` of one decoded row, or a :class:`DatasetError` naming the file and line."""
    if not isinstance(obj, dict):
        raise _row_error(path, line, f"expected a JSON object, got {type(obj).__name__}")
    msgs = obj.get("messages")
    if msgs is None:
        raise _row_error(path, line, "no 'messages' list")
    if not isinstance(msgs, list):
        raise _row_error(path, line, f"'messages' is a {type(msgs).__name__}, not a list")
    if not msgs:
        raise _row_error(path, line, "'messages' is empty")
    out = []
    for i, m in enumerate(msgs, 1):
        if not isinstance(m, dict):
            raise _row_error(path, line, f"message {i} is not an object")
        role, content = m.get("role"), m.get("content")
        if role not in ROLES:
            raise _row_error(path, line, f"message {i} has role {role!r} (expected one of "
                                         f"{', '.join(ROLES)})")
        if not isinstance(content, str):
            raise _row_error(path, line, f"message {i} ({role}) has non-string content "
                                         f"({type(content).__name__})")
        out.append({"role": role, "content": content})
    if not any(m["role"] == "assistant" for m in out):
        raise _row_error(path, line, "no assistant turn")
    if out[-1]["role"] != "assistant":
        raise _row_error(path, line, f"the last turn is {out[-1]['role']!r}, not the assistant's answer")
    if not out[-1]["content"].strip():
        raise _row_error(path, line, "the assistant's answer is empty")
    if out[0]["role"] == "assistant":
        raise _row_error(path, line, "the conversation starts with an assistant turn (no prompt)")
    return out


def read_jsonl(path) -> list[Example]:
    """Every sample of a JSONL dataset, validated; errors name the file and the line."""
    path = Path(path)
    if not path.exists():
        raise DatasetError(f"{path}: dataset file not found")
    if not path.is_file():
        raise DatasetError(f"{path}: not a file (expected a JSONL dataset)")
    examples = []
    try:
        with open(path, "rb") as f:
            for n, raw in enumerate(f, 1):
                try:
                    text = raw.decode("utf-8")
                except UnicodeDecodeError:
                    raise _row_error(path, n, "not UTF-8 text") from None
                if not text.strip():
                    continue
                try:
                    obj = json.loads(text)
                except json.JSONDecodeError as exc:
                    raise _row_error(path, n, f"not valid JSON ({exc.msg} at column {exc.colno})") from None
                meta = obj.get("meta") if isinstance(obj.get("meta"), dict) else {}
                fmt = meta.get("prompt_format", "paper")
                if fmt not in (*PROMPT_FORMATS, READING_FORMAT):
                    raise _row_error(path, n, f"unknown meta.prompt_format {fmt!r}")
                examples.append(Example(n, check_messages(obj, path, n), fmt))
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if not examples:
        raise DatasetError(f"{path}: no samples (empty dataset)")
    formats = {e.prompt_format for e in examples}
    if len(formats) > 1:
        first = next(e for e in examples if e.prompt_format != examples[0].prompt_format)
        raise _row_error(path, first.line, f"prompt format {first.prompt_format!r} differs from line "
                         f"{examples[0].line}'s {examples[0].prompt_format!r} (one format per dataset)")
    return examples


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# --- rendering and tokenising ---------------------------------------------------------------------

def has_chat_template(tokenizer) -> bool:
    return bool(getattr(tokenizer, "chat_template", None))


def render(tokenizer, msgs: list[dict], generation_prompt: bool) -> str:
    """The conversation as text: the chat template, or the planners' plain layout without one."""
    if has_chat_template(tokenizer):
        return tokenizer.apply_chat_template(msgs, tokenize=False, add_generation_prompt=generation_prompt)
    text = "\n".join(f"[{m['role'].upper()}] {m['content']}" for m in msgs)
    return text + "\n[ASSISTANT] " if generation_prompt else text


def segments(tokenizer, msgs: list[dict]) -> list[tuple[str, bool]]:
    """``msgs`` rendered and cut into (text, is_answer) pieces; answers carry their end-of-turn.

    A trailing ``(eos_token, True)`` piece is added after an answer the template ends with nothing.
    Raises ValueError when the template does not render the conversation turn by turn (the text
    before an answer is not a prefix of the whole).
    """
    full = render(tokenizer, msgs, False)
    pieces: list[tuple[str, bool]] = []
    pos = 0
    for i, m in enumerate(msgs):
        if m["role"] != "assistant":
            continue
        prompt = render(tokenizer, msgs[:i], True)
        upto = render(tokenizer, msgs[:i + 1], False)
        if not (full.startswith(prompt) and full.startswith(upto) and pos <= len(prompt) <= len(upto)):
            raise ValueError("the chat template does not render the conversation turn by turn")
        answer = full[len(prompt):len(upto)]
        core = answer.rstrip()
        if prompt[pos:]:
            pieces.append((prompt[pos:], False))
        pieces.append((core, True))
        if core.endswith(m["content"].rstrip()) and tokenizer.eos_token:
            # the template wrote nothing after the answer: train on the eos token as its end
            pieces.append((tokenizer.eos_token, True))
        if answer[len(core):]:
            pieces.append((answer[len(core):], False))
        pos = len(upto)
    if full[pos:]:
        pieces.append((full[pos:], False))
    return pieces


def _ids(tokenizer, text: str) -> list[int]:
    if text == tokenizer.eos_token:
        return [tokenizer.eos_token_id]
    return list(tokenizer(text, add_special_tokens=False)["input_ids"])


def encode(tokenizer, msgs: list[dict], max_length: int) -> dict:
    """``input_ids`` and ``labels`` (-100 except on the answer tokens) of one conversation, cut
    from the left of the prompt to at most ``max_length`` tokens.  ValueError when the last answer
    alone does not fit."""
    ids: list[int] = []
    labels: list[int] = []
    last_answer_start = 0
    prev_answer = False
    for text, is_answer in segments(tokenizer, msgs):
        t = _ids(tokenizer, text)
        if is_answer and not prev_answer:
            last_answer_start = len(ids)
        ids += t
        labels += t if is_answer else [IGNORE] * len(t)
        prev_answer = is_answer
    if len(ids) > max_length:
        cut = len(ids) - max_length
        if cut > last_answer_start:
            answer_len = sum(1 for x in labels[last_answer_start:] if x != IGNORE)
            raise ValueError(f"the answer alone is {answer_len} tokens and the sample "
                             f"{len(ids)} tokens, more than max_length {max_length} allows")
        ids, labels = ids[cut:], labels[cut:]
    if all(x == IGNORE for x in labels[1:]):
        raise ValueError("no answer tokens to train on")
    return {"input_ids": ids, "labels": labels}


def encode_dataset(tokenizer, examples: list[Example], max_length: int, path) -> list[dict]:
    """:func:`encode` every example; problems become :class:`DatasetError` naming file and line."""
    out = []
    for ex in examples:
        try:
            enc = encode(tokenizer, ex.messages, max_length)
        except ValueError as exc:
            raise _row_error(path, ex.line, str(exc)) from None
        except Exception as exc:  # a chat template that rejects the conversation (jinja errors)
            if type(exc).__name__ not in ("TemplateError", "TemplateSyntaxError", "UndefinedError"):
                raise
            raise _row_error(path, ex.line, f"the tokenizer's chat template rejects it: {exc}") from None
        enc["line"] = ex.line
        out.append(enc)
    return out


def collate(batch: list[dict], pad_id: int) -> dict:
    """Right-padded tensors ``input_ids``, ``attention_mask`` and ``labels`` of a batch."""
    import torch

    width = max(len(b["input_ids"]) for b in batch)
    ids = torch.full((len(batch), width), pad_id, dtype=torch.long)
    labels = torch.full((len(batch), width), IGNORE, dtype=torch.long)
    mask = torch.zeros((len(batch), width), dtype=torch.long)
    for i, b in enumerate(batch):
        n = len(b["input_ids"])
        ids[i, :n] = torch.tensor(b["input_ids"])
        labels[i, :n] = torch.tensor(b["labels"])
        mask[i, :n] = 1
    return {"input_ids": ids, "attention_mask": mask, "labels": labels}
