"""Constrained decoding: a language model can only write legal, complete answers.

:class:`ActionEncoder` turns each action into token ids *in its real context*: the first action of
an answer right after the prompt's generation header, a later one after ``, `` and the action
before it (SmolLM2's tokenizer gives ``stack`` at the start of an answer and `` stack`` after a
comma different ids; a sentencepiece tokenizer adds its word-start marker).  Each encoding is
checked: it must continue the context's own tokens, decode back to the action's text, and contain
no unknown-token id, so a tokenizer that cannot write a box name is an error, not a silent
misspelling.

:class:`ActionConstraint` is a transformers ``LogitsProcessor``: a token trie over those encodings
driven by :class:`hiddenprops.answers.AnswerRules`, so at every step only tokens that continue a
legal answer (or end a complete one) keep their scores.  It works with ``model.generate`` as any
logits processor does; :func:`greedy_constrained` is the planners' faster loop over the same
constraint: it feeds forced tokens (those with no alternative) to the model in one step with the
next choice, scores only the allowed tokens, and reuses the key/value cache of the prompt prefix
shared with the previous decision (:class:`PrefixCache`).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

from hiddenprops.answers import AnswerRules
from hiddenprops.errors import PlannerError, PlannerOutputError
from hiddenprops.records import Action

try:  # the processor subclasses transformers' own base class when transformers is there
    from transformers import LogitsProcessor as _Base
except ImportError:  # pragma: no cover - the planners need transformers anyway
    _Base = object

SEPARATOR = ", "


class ActionEncoder:
    """Token ids of action texts in their real context (see module docstring).

    ``context`` is the end of the rendered prompt, up to and including the generation header
    (only its last :data:`TAIL` characters are used: they fix how the first answer token joins the
    prompt).  Encodings are memoised, so one encoder serves every decision of a planner.
    """

    TAIL = 48

    def __init__(self, tokenizer, context: str = ""):
        self.tokenizer = tokenizer
        self.context = context[-self.TAIL:]
        self._memo: dict[tuple[str, str], tuple[int, ...]] = {}
        self._unk = getattr(tokenizer, "unk_token_id", None)

    def _encode(self, text: str) -> list[int]:
        return list(self.tokenizer(text, add_special_tokens=False)["input_ids"])

    def _continuation(self, before: str, text: str) -> tuple[int, ...] | None:
        """Ids of ``text`` after ``before`` if the joint encoding extends ``before``'s, else None."""
        head = self._encode(before)
        full = self._encode(before + text)
        if len(full) > len(head) and full[:len(head)] == head:
            return tuple(full[len(head):])
        return None

    def _checked(self, ids: tuple[int, ...] | None, text: str) -> tuple[int, ...] | None:
        if not ids or (self._unk is not None and self._unk in ids):
            return None
        decoded = self.tokenizer.decode(list(ids), skip_special_tokens=False)
        return ids if decoded.strip() == text.strip() else None

    def encode(self, action: Action, previous: Action | None) -> tuple[int, ...]:
        """Token ids of ``action`` as the first action (``previous`` None) or after ``previous``."""
        key = (str(previous) if previous is not None else "", str(action))
        ids = self._memo.get(key)
        if ids is not None:
            return ids
        text = str(action) if previous is None else SEPARATOR + str(action)
        before = self.context + ("" if previous is None else str(previous))
        ids = (self._checked(self._continuation(before, text), text)
               or self._checked(self._continuation(before[-8:], text), text)
               or self._checked(tuple(self._encode(text)), text))
        if ids is None:
            box = action.box or action.kind
            raise PlannerError(f"the model's tokenizer cannot write {str(action)!r} (box name {box!r}): "
                               "rename the boxes to plain names such as box1, box2")
        self._memo[key] = ids
        return ids


@dataclass
class _Hyp:
    actions: tuple[Action, ...]   # completed actions before the current one
    action: Action                # the action being written
    ids: tuple[int, ...]          # its token ids
    pos: int                      # how many of them are written


class ActionConstraint(_Base):
    """A ``LogitsProcessor`` that keeps only tokens continuing a legal answer under ``rules``.

    ``eos_ids``: the token ids that end the answer (allowed only when the plan is complete).
    ``prompt_length``: where the answer starts in the ``input_ids`` that ``generate`` passes
    (batch size 1).  After decoding, :attr:`actions` holds the answer's actions.
    """

    def __init__(self, rules: AnswerRules, encoder: ActionEncoder, eos_ids, prompt_length: int = 0):
        self.rules = rules
        self.encoder = encoder
        self.eos_ids = tuple(sorted({int(i) for i in eos_ids if i is not None}))
        if not self.eos_ids:
            raise PlannerError("the model has no end-of-text token: constrained decoding needs one")
        self.prompt_length = prompt_length
        self.consumed = 0
        self.finished: tuple[Action, ...] | None = None
        self._end: tuple[Action, ...] | None = None
        self.hyps: list[_Hyp] = []
        self._expand(())

    # --- the trie walk ---------------------------------------------------------------------------
    def _expand(self, actions: tuple[Action, ...]) -> None:
        previous = actions[-1] if actions else None
        for a in self.rules.next_actions(actions):
            self.hyps.append(_Hyp(actions, a, self.encoder.encode(a, previous), 0))
        if self.rules.can_end(actions):
            self._end = actions

    def allowed(self) -> list[int]:
        """The token ids allowed next (sorted)."""
        if self.finished is not None:
            return list(self.eos_ids)
        ids = {h.ids[h.pos] for h in self.hyps}
        if self._end is not None:
            ids.update(self.eos_ids)
        return sorted(ids)

    def advance(self, token: int) -> None:
        """Consume one generated token; :class:`PlannerOutputError` if it was not allowed."""
        token = int(token)
        if self.finished is not None:
            return
        if token in self.eos_ids and self._end is not None:
            self.finished = self._end
            return
        old, self.hyps, self._end = self.hyps, [], None
        for h in old:
            if h.ids[h.pos] != token:
                continue
            if h.pos + 1 == len(h.ids):
                self._expand(h.actions + (h.action,))
            else:
                self.hyps.append(_Hyp(h.actions, h.action, h.ids, h.pos + 1))
        if not self.hyps and self._end is None:
            raise PlannerOutputError(f"token {token} does not continue a legal answer")

    @property
    def actions(self) -> list[Action]:
        if self.finished is None:
            raise PlannerOutputError("the answer was cut off before the plan was complete")
        return list(self.finished)

    def max_tokens(self) -> int:
        """An upper bound on the answer's length in tokens (the rules bound the actions)."""
        longest = max((len(h.ids) for h in self.hyps), default=1)
        return (self.rules.max_actions + 1) * (longest + 4) + 1

    # --- LogitsProcessor -------------------------------------------------------------------------
    def sync(self, input_ids) -> None:
        """Consume the tokens of ``input_ids`` (1 x n, prompt included) not consumed yet; call it
        on ``generate``'s output to take in the final end token, which generate does not pass to
        a logits processor."""
        if input_ids.shape[0] != 1:
            raise PlannerError("ActionConstraint decodes one answer at a time (batch size 1)")
        new = input_ids[0, self.prompt_length + self.consumed:].tolist()
        for t in new:
            self.advance(t)
        self.consumed += len(new)

    def __call__(self, input_ids, scores):
        import torch

        self.sync(input_ids)
        mask = torch.full_like(scores, float("-inf"))
        allowed = torch.tensor(self.allowed(), device=scores.device)
        mask[:, allowed] = 0
        return scores + mask


# --- the planners' decoding loop -----------------------------------------------------------------

def cache_keyword(module) -> str:
    """The name of the key/value cache argument of ``module.forward`` (``cache`` in recent
    transformers, ``past_key_values`` before)."""
    try:
        params = inspect.signature(module.forward).parameters
    except (TypeError, ValueError):
        return "past_key_values"
    return "cache" if "cache" in params else "past_key_values"


class PrefixCache:
    """The key/value cache of the last decision's tokens; a new prompt reuses the longest common
    token prefix (the fixed part of the prompt comes first, so that is most of it)."""

    def __init__(self):
        self.cache = None
        self.ids: list[int] = []
        self.reused = 0

    def prepare(self, ids: list[int]):
        """(cache, n): a cache holding the first ``n`` tokens of ``ids`` (n < len(ids))."""
        from transformers import DynamicCache

        n = 0
        if self.cache is not None:
            limit = min(len(self.ids), len(ids) - 1)
            while n < limit and self.ids[n] == ids[n]:
                n += 1
        if n == 0:
            self.cache, self.ids = DynamicCache(), []
        else:
            drop = len(self.ids) - n
            if drop:
                self.cache.crop(-drop)  # negative: remove that many (every transformers version)
            self.ids = self.ids[:n]
        self.reused = n
        return self.cache, n

    def extend(self, ids: list[int]) -> None:
        self.ids.extend(ids)

    def reset(self) -> None:
        self.cache, self.ids = None, []


class _Scorer:
    """Runs the model over new tokens and scores only the allowed next tokens."""

    def __init__(self, model):
        import torch

        self.model = model
        self.decoder = None
        head = model.get_output_embeddings() if hasattr(model, "get_output_embeddings") else None
        decoder = model.get_decoder() if hasattr(model, "get_decoder") else None
        # the hidden state times the rows of the output matrix that are allowed: the same argmax
        # as the full logits (any final soft-capping or scaling is monotonic), without the
        # vocabulary-sized matrix product
        if isinstance(head, torch.nn.Linear) and decoder is not None and decoder is not model:
            self.decoder, self.head = decoder, head
        self.kw = cache_keyword(self.decoder if self.decoder is not None else model)

    def next_choice(self, ids: list[int], cache, allowed: list[int]) -> int:
        import torch

        return allowed[int(torch.argmax(self.scores(ids, cache, allowed)))]

    def scores(self, ids: list[int], cache, allowed: list[int]):
        """The model's next-token logits of the ``allowed`` ids (float32 tensor) after feeding
        ``ids`` (appended to ``cache``)."""
        import torch

        x = torch.tensor([ids], device=self.model.device)
        if self.decoder is not None:
            out = self.decoder(input_ids=x, use_cache=True, **{self.kw: cache})
            h = out[0][0, -1]
            w = self.head.weight[allowed]
            scores = w @ h.to(w.dtype)
            if self.head.bias is not None:
                scores = scores + self.head.bias[allowed]
        else:
            kwargs = {self.kw: cache, "use_cache": True}
            try:
                out = self.model(input_ids=x, logits_to_keep=1, **kwargs)
            except TypeError:
                out = self.model(input_ids=x, **kwargs)
            scores = out.logits[0, -1, allowed]
        return scores.float()


def greedy_constrained(model, prompt_ids: list[int], constraint: ActionConstraint,
                       prefix: PrefixCache | None = None, scorer: _Scorer | None = None) -> dict:
    """Greedy decoding under ``constraint``; returns ``{"tokens", "forwards", "reused"}``.

    Tokens with no alternative are not scored: they are fed to the model together with the next
    scored choice.  ``prefix`` keeps the key/value cache between calls."""
    prefix = prefix or PrefixCache()
    scorer = scorer or _Scorer(model)
    cache, n = prefix.prepare(prompt_ids)
    pending = list(prompt_ids[n:])
    out: list[int] = []
    forwards = 0
    limit = constraint.max_tokens()
    try:
        forwards = _loop(constraint, scorer, prefix, cache, pending, out, limit)
    except BaseException:
        prefix.reset()  # the cache may hold tokens that prefix.ids does not list
        raise
    return {"tokens": out, "forwards": forwards, "reused": n}


def _loop(constraint, scorer, prefix, cache, pending, out, limit) -> int:
    import torch

    forwards = 0
    with torch.inference_mode():
        while constraint.finished is None:
            if len(out) > limit:
                raise PlannerOutputError("constrained decoding ran past its token bound")
            allowed = constraint.allowed()
            if len(allowed) == 1:
                tok = allowed[0]
            else:
                tok = scorer.next_choice(pending, cache, allowed)
                prefix.extend(pending)
                pending = []
                forwards += 1
            constraint.advance(tok)
            if constraint.finished is None:
                pending.append(tok)
                out.append(tok)
    return forwards


# --- one answer out of a finite set (the llm-sort planner's reading) -----------------------------

def encode_in_context(tokenizer, context: str, text: str) -> tuple[int, ...]:
    """Token ids of ``text`` as it continues ``context`` (see :class:`ActionEncoder`); a
    PlannerError when the tokenizer cannot write it."""
    enc = ActionEncoder(tokenizer, context)
    ids = (enc._checked(enc._continuation(enc.context, text), text)
           or enc._checked(tuple(enc._encode(text)), text))
    if not ids:
        raise PlannerError(f"the tokenizer cannot write {text!r} (unknown tokens or no round trip)")
    return ids


class ChoiceTrie:
    """A token trie over a finite set of answers, each encoded in the context of the prompt's end.

    ``nodes[i]`` maps a next token id to a child node; ``final[i]`` is the answer that may end at
    node i (followed by one of the end ids)."""

    def __init__(self, tokenizer, context: str, choices, end_ids):
        self.end_ids = sorted({int(i) for i in end_ids})
        if not self.end_ids:
            raise PlannerError("the model has no end-of-answer token")
        self.nodes: list[dict[int, int]] = [{}]
        self.final: dict[int, str] = {}
        for choice in choices:
            node = 0
            for tok in encode_in_context(tokenizer, context, choice):
                nxt = self.nodes[node].get(tok)
                if nxt is None:
                    nxt = self.nodes[node][tok] = len(self.nodes)
                    self.nodes.append({})
                node = nxt
            if node in self.final:
                raise PlannerError(f"answers {self.final[node]!r} and {choice!r} have the same tokens")
            self.final[node] = choice
        if set(self.end_ids) & {t for n in self.nodes for t in n}:
            raise PlannerError("an answer's tokens contain the end-of-answer token")


def choose(model, prompt_ids: list[int], trie: ChoiceTrie, prefix: PrefixCache | None = None,
           scorer: _Scorer | None = None) -> tuple[str, float]:
    """The answer of ``trie`` that greedy decoding restricted to the trie picks, and its
    probability: the product over its tokens of the model's probability of that token among the
    allowed ones (all end ids count as one "end")."""
    import math

    import torch

    prefix = prefix or PrefixCache()
    scorer = scorer or _Scorer(model)
    cache, n = prefix.prepare(prompt_ids)
    pending = list(prompt_ids[n:])
    node, logp = 0, 0.0
    try:
        with torch.inference_mode():
            while True:
                children = trie.nodes[node]
                ends = trie.end_ids if node in trie.final else []
                allowed = list(children) + ends
                if not children:
                    break  # only the end remains: probability 1
                if len(allowed) == 1:
                    tok, lp = allowed[0], 0.0
                else:
                    logits = scorer.scores(pending, cache, allowed)
                    prefix.extend(pending)
                    pending = []
                    lps = torch.log_softmax(logits, dim=0)
                    end_lp = float(torch.logsumexp(lps[len(children):], dim=0)) if ends else -math.inf
                    best = int(torch.argmax(lps[:len(children)]))
                    if end_lp >= float(lps[best]):
                        logp += end_lp
                        break
                    tok, lp = allowed[best], float(lps[best])
                logp += lp
                pending.append(tok)
                node = children[tok]
    except BaseException:
        prefix.reset()
        raise
    return trie.final[node], math.exp(logp)  # forced tokens left in pending were never fed
