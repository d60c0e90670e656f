"""llm-sort: a language model reads the preference, the exact rule-based solver plans.

The model is asked one question per preference text: which canonical preference does it name
(:func:`hiddenprops.prompt.reading_messages`)?  Decoding is restricted to the finite set of valid
readings, one to three keys in order, each descending or ascending
(:func:`hiddenprops.preferences.all_readings`: 248 names), through a token trie
(:func:`planners.constrained.choose`), so the answer is always a valid preference.  Its probability
(the product of the model's probabilities of each token among the allowed ones) is reported; below
``min_p`` the planner refuses, as the rule parser does, instead of acting on a doubtful reading.
The reading then goes to :class:`~planners.rule_based.RuleBasedPlanner`, which plans exactly.

Model: SmolLM2 with the shipped reading adapter ``planners/adapters/smollm2-reading`` (LoRA trained
on ``hiddenprops dataset readings``; its README says how to reproduce it) by default; any base model
the LLM planners accept with ``model=``, with its own ``adapter=`` or none (``adapter="none"``: the
instruction and three worked examples in the prompt instead).

By default (``parser_first=True``) the rule parser's reading is taken when it has one (it never
misreads: it refuses what it cannot place), and the model reads only the texts the parser refuses:
measured on phrasings neither had seen (docs/planning.md), the shipped 135M reader (session 12,
trained on generator text and texts written by people) alone reads 58-93 % of them right, the
parser every one it reads.  ``parser_first=False`` lets the model read every text.  ``min_p``
(default 0.97) trades refusals for misreads: on 400 phrasings it had not seen (fresh sets 7-9 and
the 40 outside the lexicon), the default llm-sort misread none at 0.97, 2 at 0.95 and 6 at 0.90
(the session-4 reader: 2, 7 and 16).  A refusal
costs the user a rephrasing, a misread a fallen stack.  Readings are memoised per text, so an
online episode asks the model once.

Since session 15 a model reading is also checked against what the grammar reads of the text's
parts (:mod:`hiddenprops.reading_check`): one that contradicts them is refused, and one under
``min_p`` (down to ``confirm_p``, default 0.3) is acted on when the parser's clauses confirm each
of its keys in order; since session 20 a one-key reading down to ``STATED_P`` (0.6) is acted on
when the first clause the parser reads says that key and direction (a list said from the top
down whose last item is "... the steadiest on the floor").  On blind set 11 (150 texts) the defaults read 103 right and 0 wrong
(docs/planning.md).

Since session 17 misspelt words are mended first (:mod:`hiddenprops.spelling`: a word in no English
dictionary and not whole in the model's vocabulary, one edit from exactly one word of the grammar:
"botom" -> "bottom").  The model reads the mended text; when the rule parser reads the mended
text as well, the planner acts only if both readings agree (``reading_by`` "spelling"), and
refuses if they differ.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from hiddenprops.errors import PlannerError
from hiddenprops.planning import Planner
from hiddenprops.prompt import UNCLEAR
from hiddenprops.records import Plan, PlanRequest

from .llm import _render, end_ids, load_model

#: the reading adapter shipped in the package (used with SmolLM2 when no adapter is given)
DEFAULT_READING_ADAPTER = Path(__file__).resolve().parent / "adapters" / "smollm2-reading"

#: worked examples for a model without a reading adapter
EXAMPLES_TEXT = ("Examples: \"heaviest at the bottom\" -> weight; \"smallest boxes lowest, then "
                 "by stability\" -> size ascending & stability.")


_SAY_IT = "say it like \"heaviest at the bottom\" or \"most stable first, then by weight\""


def _probability(name: str, value) -> float:
    """``value`` as a probability in [0, 1]; :class:`PlannerError` naming the option otherwise."""
    try:
        p = float(value)
    except (TypeError, ValueError):
        raise PlannerError(f"{name} must be a number in [0, 1], got {value!r}") from None
    if not 0.0 <= p <= 1.0:
        raise PlannerError(f"{name} must be in [0, 1], got {value!r}")
    return p


#: the default min_p of a reader that can answer "unclear" (chosen on dev set 12 and 200 trap
#: texts, docs/planning.md, session 16)
UNCLEAR_MIN_P = 0.9


def _run_info(adapter: Path) -> dict:
    """The training.json of an adapter's run ({} when there is none or it is unreadable); a
    checkpoint folder is described by its run's."""
    import json

    from hiddenprops.training.lora import training_record

    try:
        info = json.loads(training_record(adapter).read_text())
    except (OSError, ValueError, AttributeError):
        return {}
    return info if isinstance(info, dict) else {}


#: the lowest probability of a one-key reading acted on when the text's first clause that the
#: parser reads says that very key and direction (:func:`hiddenprops.reading_check.stated`):
#: over session 19's 1,790 dev model readings it adds 11 right ones and no wrong one (3 right
#: with session 20's parser, which reads the rest itself); see docs/planning.md, session 20
STATED_P = 0.6


class ReadingRefused(PlannerError):
    """The model's reading of a preference text is too unlikely to act on."""


class LLMSortPlanner(Planner):
    """An LLM reads the preference into one of the valid readings; the exact solver plans.

    min_p: the lowest reading probability acted on (default: the "min_p" of the reader's
    training.json, the probability it was chosen at; else 0.9 for a reader that can answer
    "unclear", which refuses what it cannot read itself; else 0.97).  parser_first: use the rule
    parser's reading when it has one (default).  check: refuse a model reading that contradicts
    what the grammar reads of the text's parts (:func:`hiddenprops.reading_check.disagreement`;
    default), and act on one under ``min_p`` but at least ``confirm_p`` (default 0.3) when the
    parser's clauses confirm each of its keys in order (:func:`~hiddenprops.reading_check.confirmed`).  spelling: mend
    misspelt words first (:mod:`hiddenprops.spelling`; default): the model reads the mended text, and
    when the rule parser reads it too, the two readings must agree.  adapter: a reading adapter folder,
    None (the shipped one for SmolLM2, none for another model) or "none".
    """

    name = "llm-sort"
    description = "an LLM reads the preference (only valid readings), the exact rule-based solver plans"
    requires = ("torch", "transformers", "peft", "spellchecker")
    extra = "llm"
    reads_text = True

    def __init__(self, model: str | None = None, adapter: str | None = None, device: str | None = "auto",
                 dtype: str | None = "auto", min_p: float | None = None, parser_first: bool = True,
                 check: bool = True, confirm_p: float = 0.3, spelling: bool = True, loaded=None):
        import time

        from .llm import _flag

        self.confirm_p = _probability("confirm_p", confirm_p)
        self.parser_first = _flag(parser_first)
        self.check = _flag(check)
        self.adapter = self._adapter(model, adapter)
        #: a reader trained with `dataset readings --unclear` may answer "unclear": a refusal
        info = _run_info(self.adapter) if self.adapter is not None else {}
        self.unclear = UNCLEAR in str(info.get("answers", ""))
        # a reader's training.json may name the min_p it was chosen at; else a reader that can
        # answer "unclear" refuses what it cannot read, so a lower probability is acted on
        chosen = info.get("min_p")
        if chosen is not None:
            chosen = _probability(f"{self.adapter}: training.json's min_p", chosen)
        default = chosen if chosen is not None else UNCLEAR_MIN_P if self.unclear else 0.97
        self.min_p = _probability("min_p", min_p if min_p is not None else default)
        self.examples = self.adapter is None
        self.spelling = _flag(spelling)
        self._is_word = None
        #: text -> (mended text, [(word, mended word)]) for the texts whose spelling was mended
        self.mended: dict[str, tuple[str, list[tuple[str, str]]]] = {}
        t0 = time.perf_counter()
        self.model, self.tokenizer, self.device = loaded if loaded is not None else self._load(model, device, dtype)
        self.load_s = time.perf_counter() - t0
        self._trie = None
        self._prefix = None
        self._scorer = None
        #: text -> (reading, probability, source, disagreement, confirmed: True when the clauses
        #: confirm each key, "stated" when the first clause says the one key): the model and the check run once
        self._memo: dict[str, tuple[str, float, str, str | None, bool | str]] = {}
        from hiddenprops.preferences import all_readings

        self.choices = all_readings(3)
        if self.unclear:
            self.choices = self.choices + [UNCLEAR]
        from .rule_based import RuleBasedPlanner

        self.solver = RuleBasedPlanner()

    @staticmethod
    def _adapter(model, adapter) -> Path | None:
        if adapter is not None and str(adapter).lower() == "none":
            return None
        smollm2 = model is None or str(model).lower() in ("smollm2", "smollm2-135m-instruct")
        if adapter is None:
            if not smollm2:
                return None
            if not (DEFAULT_READING_ADAPTER / "adapter_config.json").is_file():
                raise PlannerError(f"the shipped reading adapter is missing from {DEFAULT_READING_ADAPTER} "
                                   "(give --adapter DIR, or --adapter none)")
            return DEFAULT_READING_ADAPTER
        path = Path(adapter)
        if not (path / "adapter_config.json").is_file():
            raise PlannerError(f"{path}: not a LoRA adapter directory (no adapter_config.json)")
        fmt = _run_info(path).get("prompt_format")
        if fmt is not None and fmt != "reading":
            raise PlannerError(f"{path}: adapter was trained on the {fmt!r} prompt format, not on "
                               "reading preferences (`hiddenprops dataset readings`)")
        return path

    def _load(self, model, device, dtype):
        from .finetuned import attach_adapter

        lm, tokenizer, device = load_model(model, device, dtype)
        if self.adapter is not None:
            lm = attach_adapter(lm, self.adapter, model, device)
        return lm, tokenizer, device

    # --- reading ---------------------------------------------------------------------------------
    def chat(self, text: str) -> list[dict]:
        from hiddenprops.prompt import reading_messages

        msgs = reading_messages(text)
        if self.examples:
            msgs[0] = {"role": "system", "content": msgs[0]["content"] + " " + EXAMPLES_TEXT}
        return msgs

    def read_text(self, text: str) -> tuple[str, float]:
        """(canonical name, probability) of the model's reading of ``text``."""
        from .constrained import ChoiceTrie, PrefixCache, _Scorer, choose

        prompt = _render(self.tokenizer, self.chat(text))
        ids = list(self.tokenizer(prompt, add_special_tokens=False)["input_ids"])
        if self._trie is None:
            self._trie = ChoiceTrie(self.tokenizer, prompt, self.choices, end_ids(self.model, self.tokenizer))
            self._prefix, self._scorer = PrefixCache(), _Scorer(self.model)
        return choose(self.model, ids, self._trie, self._prefix, self._scorer)

    def mend(self, text: str) -> tuple[str, list[tuple[str, str]]]:
        """``text`` with its misspelt words mended (:func:`hiddenprops.spelling.correct`, with the
        model's tokenizer as a second judge of what is a word), and the words changed."""
        from hiddenprops.spelling import correct, tokenizer_is_word

        if self._is_word is None:
            self._is_word = tokenizer_is_word(self.tokenizer)
        return correct(text, self._is_word)

    def read(self, text: str) -> tuple[str, float, str]:
        """(canonical name, probability, source) for ``text``: source "parser", "model" or
        "spelling" (the parser read the mended text, :meth:`mend`, and the model read it the same
        way).  Raises :class:`ReadingRefused` below ``min_p``."""
        if text not in self._memo:
            self._memo[text] = self._read(text)
        name, p, source, why, confirmed = self._memo[text]
        if name == UNCLEAR:
            raise ReadingRefused(f"cannot read preference {text!r} for sure: the reader finds no single reading "
                                 f"in it (p = {p:.2f}); {_SAY_IT}")
        if why is not None:
            raise ReadingRefused(f"cannot read preference {text!r} for sure: the model's reading "
                                 f"{name!r} (p = {p:.2f}) disagrees with the text: {why}; {_SAY_IT}")
        if source == "spelling":
            return name, p, source  # the parser and the model read the mended text the same way
        if confirmed is True and self.confirm_p <= p < self.min_p:
            return name, p, source  # each key, in order, read the same way by the parser's clauses
        if confirmed == "stated" and min(STATED_P, self.min_p) <= p < self.min_p:
            return name, p, source  # one key, said in so many words by the first clause that reads
        if p < self.min_p:
            raise ReadingRefused(f"cannot read preference {text!r} for sure: the model's best reading "
                                 f"{name!r} has probability {p:.2f} < {self.min_p:.2f}; {_SAY_IT}")
        return name, p, source

    def _read(self, text: str) -> tuple[str, float, str, str | None, bool | str]:
        """(reading, probability, source, disagreement, confirmed) of ``text``, uncached.  The model
        reads the text as written; the parser and the check read a text on several lines as one
        (:func:`hiddenprops.preference_parser.one_line`)."""
        from hiddenprops.preference_parser import one_line
        from hiddenprops.preferences import reading

        if self.parser_first:
            parsed = reading(text)
            if parsed is not None:
                return parsed.name, 1.0, "parser", None, False
        read = text
        if self.spelling:
            mended, changes = self.mend(text)
            if changes:
                self.mended[text] = (mended, changes)
                read = mended
                parsed = reading(mended) if self.parser_first else None
                if parsed is not None:
                    # two readers of the mended text: act only when they agree
                    name, p = self.read_text(mended)
                    if name == parsed.name:
                        return name, p, "spelling", None, False
                    said = ", ".join(f"{a!r} as {b!r}" for a, b in changes)
                    return name, p, "model", (f"with {said}, the rule parser reads it as {parsed.name!r}"), False
        name, p = self.read_text(read)
        why, confirmed = None, False
        if self.check and name != UNCLEAR:
            from hiddenprops.reading_check import check_reading, stated

            flat = one_line(read)
            why, confirmed = check_reading(flat, name)
            if why is None and not confirmed and stated(flat, name):
                confirmed = "stated"
        return name, p, "model", why, confirmed

    def plan(self, request: PlanRequest) -> Plan:
        from hiddenprops.preferences import JointPreference, from_canonical

        name, p, source = self.read(request.text)
        pref = JointPreference(from_canonical(name).parts, request.text)
        plan = self.solver.plan(replace(request, preference=pref))
        plan.reading, plan.reading_p, plan.reading_by = name, round(p, 4), source
        if request.text in self.mended:
            plan.reading_text = self.mended[request.text][0]
        return plan
