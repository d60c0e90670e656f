"""LoRA fine-tuned LLM planner: a base causal LM plus a peft adapter directory.

Fine-tuned models learned the answer format from the dataset, so the worked example is left out of
the prompt by default (``example=True`` puts it back).

Without ``adapter`` the planner uses the adapter shipped in the package,
``planners/adapters/smollm2-stacking`` (LoRA on SmolLM2-135M-Instruct; its README.md says how it
was made and how to reproduce it).
"""

from __future__ import annotations

from pathlib import Path

from hiddenprops.errors import PlannerError, first_line

from .llm import PromptTunedPlanner, load_model

#: the adapter shipped in the package (used when no adapter is given)
DEFAULT_ADAPTER = Path(__file__).resolve().parent / "adapters" / "smollm2-stacking"


class FineTunedPlanner(PromptTunedPlanner):
    """A base model with a LoRA adapter (peft), e.g. from `hiddenprops finetune`."""

    name = "fine-tuned"
    description = "base causal LM + LoRA adapter (peft); default: the shipped SmolLM2 stacking adapter"
    requires = ("torch", "transformers", "peft")
    extra = "llm"

    def __init__(self, adapter: str | None = None, model: str | None = None, device: str | None = "auto",
                 max_new_tokens: int = 64, example: bool = False, retries: int = 1,
                 constrained: bool = True, prompt_format: str | None = None, dtype: str | None = "auto",
                 endpoint: str | None = None, api_key_env: str = "OPENAI_API_KEY", server: str = "auto",
                 wording: str | None = None):
        if endpoint is not None:
            # a LoRA adapter served by the server, named by --model; --adapter (optional) says
            # which prompt format it was trained on
            self.adapter = Path(adapter) if adapter is not None else None
            fmt = prompt_format or (self._trained_format() if self.adapter is not None else "compact")
            if not model:
                raise PlannerError("the fine-tuned planner with --endpoint needs --model: the name "
                                   "under which the server serves the adapter")
            super().__init__(model=model, max_new_tokens=max_new_tokens, example=example, retries=retries,
                             constrained=constrained, prompt_format=fmt, endpoint=endpoint,
                             api_key_env=api_key_env, server=server, wording=wording)
            return
        if adapter is None:
            if not (DEFAULT_ADAPTER / "adapter_config.json").is_file():
                raise PlannerError("the fine-tuned planner needs an adapter directory (--adapter DIR): "
                                   f"the shipped one is missing from {DEFAULT_ADAPTER}")
            if model is not None and str(model).lower() not in ("smollm2", "smollm2-135m-instruct"):
                raise PlannerError(f"the shipped adapter is for SmolLM2, not {model!r}: give --adapter "
                                   "DIR for another base model")
            adapter = DEFAULT_ADAPTER
        self.adapter = Path(adapter)
        if not (self.adapter / "adapter_config.json").is_file():
            raise PlannerError(f"{self.adapter}: not a LoRA adapter directory (no adapter_config.json)")
        self._check_base(model)
        trained = self._trained_format()
        if prompt_format is not None and prompt_format != trained:
            raise PlannerError(f"{self.adapter}: adapter was trained on the {trained!r} prompt format, "
                               f"not {prompt_format!r}")
        super().__init__(model=model, device=device, max_new_tokens=max_new_tokens, example=example,
                         retries=retries, constrained=constrained, prompt_format=trained, dtype=dtype,
                         wording=wording)

    def _default_wording(self) -> str:
        return "reading"  # held-out words are the model's weak point; the parser's reading is exact

    def _trained_format(self) -> str:
        """The prompt format recorded in the adapter's training.json; adapters from before the
        record (and from elsewhere) were trained on the paper's format."""
        import json

        from hiddenprops.prompt import PROMPT_FORMATS

        try:
            fmt = json.loads(self._training_json().read_text()).get("prompt_format", "paper")
        except (OSError, ValueError, AttributeError):
            return "paper"
        if fmt not in PROMPT_FORMATS:
            raise PlannerError(f"{self.adapter}: training.json names an unknown prompt format {fmt!r}")
        return fmt

    def _training_json(self) -> Path:
        """The adapter's training.json; a checkpoint of `hiddenprops finetune`
        (``OUT/checkpoint-<step>``) shares its run's."""
        from hiddenprops.training.lora import training_record

        return training_record(self.adapter)

    def _check_base(self, model) -> None:
        """An adapter from `hiddenprops finetune` records its base model in training.json: refuse
        another base even when the shapes happen to match (peft would load it silently)."""
        import json
        import os

        from .llm import resolve_model

        info = self._training_json()
        if not info.is_file():
            return  # an adapter from elsewhere: peft's shape check is all there is
        try:
            trained_on = json.loads(info.read_text()).get("model")
        except (ValueError, OSError):
            return
        def where(m):
            spec = resolve_model(m)
            return (os.path.realpath(spec.path) if os.path.exists(spec.path) else spec.path, spec.gguf_file)
        try:
            same = where(trained_on) == where(model)
        except PlannerError:
            return  # the recorded base is gone (moved?): leave it to peft's shape check
        if not same:
            raise PlannerError(f"{self.adapter}: adapter was trained on base model "
                               f"{trained_on or 'smollm2'!r}, not {model or 'smollm2'!r} "
                               f"(pass --model {trained_on or 'smollm2'})")

    def _load(self, model, device, dtype="auto"):
        lm, tokenizer, device = load_model(model, device, dtype)
        return attach_adapter(lm, self.adapter, model, device), tokenizer, device


def attach_adapter(lm, adapter, model, device):
    """``lm`` with the peft LoRA adapter folder ``adapter`` on it, in eval mode on ``device``;
    PlannerError when the adapter does not fit the base ``model``."""
    from peft import PeftModel

    try:
        lm = PeftModel.from_pretrained(lm, str(adapter), is_trainable=False)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise PlannerError(f"{adapter}: adapter does not fit base model "
                           f"{model or 'smollm2'!r}: {first_line(exc)[:200]}") from None
    lm.to(device)
    lm.eval()
    return lm
