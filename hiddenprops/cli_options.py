"""Command-line options shared by several commands (kept apart so the sub-command modules can
import them without importing the whole command line)."""

from __future__ import annotations

from pathlib import Path

import click

from .prompt import PROMPT_FORMATS


def llm_options(f):
    """The options every in-process LLM planner takes (plan and evaluate)."""
    for opt in reversed([
        click.option("--model", default=None, help="LLM: local directory, GGUF file or cached hub id."),
        click.option("--adapter", default=None, type=click.Path(path_type=Path),
                     help="LoRA adapter (fine-tuned planner)."),
        click.option("--device", default=None, help="LLM device: auto, cpu, cuda, cuda:N, mps."),
        click.option("--dtype", default=None, type=click.Choice(["auto", "float32", "bfloat16"]),
                     help="LLM number format (default auto: bfloat16 where the CPU or GPU has it)."),
        click.option("--prompt-format", default=None, type=click.Choice(list(PROMPT_FORMATS)),
                     help="LLM prompt: compact (default) or the paper's (fine-tuned: as trained)."),
        click.option("--min-p", "min_p", default=None, type=click.FloatRange(0, 1),
                     help="llm-sort: refuse a model reading whose probability is below this [default 0.9 "
                          "with the shipped reader, which can answer 'unclear'; 0.97 with another]."),
        click.option("--endpoint", default=None, metavar="URL",
                     help="LLM planners: an OpenAI-compatible server (vLLM, llama.cpp, Ollama) instead "
                          "of a model in this process; --model is then the server's model name."),
        click.option("--api-key-env", default=None, metavar="NAME",
                     help="With --endpoint: the environment variable with the API key [OPENAI_API_KEY]."),
        click.option("--server", default=None, type=click.Choice(["auto", "vllm", "llama.cpp", "ollama", "plain"]),
                     help="With --endpoint: how answers are constrained (auto: ask the server)."),
        click.option("--wording", default=None, type=click.Choice(["reading", "text"]),
                     help="LLM planners: show the model a preference the rule parser reads in fixed plain "
                          "words (reading; fine-tuned's default) or as written (text; prompt-tuned's)."),
        click.option("--unconstrained", is_flag=True,
                     help="LLM: free decoding, parsed and validated (the paper's baseline), instead "
                          "of decoding constrained to legal answers."),
    ]):
        f = opt(f)
    return f


def llm_option_values(model, adapter, device, dtype, prompt_format, unconstrained, min_p=None,
                      endpoint=None, api_key_env=None, server=None, wording=None) -> dict:
    if (api_key_env or server) and not endpoint:
        raise click.BadParameter("--api-key-env and --server go with --endpoint", param_hint="--endpoint")
    opts = {"model": model, "adapter": adapter and str(adapter), "device": device, "dtype": dtype,
            "prompt_format": prompt_format, "constrained": False if unconstrained else None,
            "min_p": min_p, "endpoint": endpoint, "api_key_env": api_key_env, "server": server,
            "wording": wording}
    return {k: v for k, v in opts.items() if v is not None}


def read_preference(text: str, planner_cls):
    """The parsed preference, or None when the text is for a planner that reads free text."""
    from .preferences import check_text, parse_preference, reading

    check_text(text)  # empty, over 500 characters, binary or another script: refused for every planner
    if getattr(planner_cls, "reads_text", False):
        return reading(text)
    return parse_preference(text)  # refuses with the parser's one-line reason
