"""``hiddenprops finetune``.  Only click is imported here; torch loads when the command runs."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("finetune")
@click.argument("data", type=click.Path(path_type=Path))
@click.option("--out", "-o", "out", required=True, type=click.Path(path_type=Path),
              help="Output folder: checkpoints, train_log.csv, loss.png, training.json, final adapter.")
@click.option("--model", default=None,
              help="Base model: local directory, GGUF file or folder, cached hub id (default: SmolLM2).")
@click.option("--steps", default=1000, show_default=True, type=click.IntRange(min=1),
              help="Optimizer steps.")
@click.option("--batch-size", default=4, show_default=True, type=click.IntRange(min=1),
              help="Samples per step and process (times --grad-accum).")
@click.option("--grad-accum", default=1, show_default=True, type=click.IntRange(min=1),
              help="Gradient accumulation: micro-batches per step.")
@click.option("--lr", default=2e-4, show_default=True, type=click.FloatRange(min=0, min_open=True),
              help="Peak learning rate (AdamW, linear warm-up and decay).")
@click.option("--warmup-steps", default=None, type=click.IntRange(min=0),
              help="Warm-up steps [default: 10% of --steps, at most 100].")
@click.option("--rank", default=16, show_default=True, type=click.IntRange(min=1), help="LoRA rank r.")
@click.option("--alpha", default=32.0, show_default=True, type=click.FloatRange(min=0, min_open=True),
              help="LoRA alpha (scale alpha / r).")
@click.option("--dropout", default=0.05, show_default=True, type=click.FloatRange(0, 1, max_open=True),
              help="LoRA dropout.")
@click.option("--target-modules", default=None,
              help="Comma-separated module names to adapt [default: every attention and MLP projection].")
@click.option("--save-every", default=100, show_default=True, type=click.IntRange(min=1),
              help="Write out/checkpoint-<step>/ every N steps (and at the last step).")
@click.option("--keep-checkpoints", default=3, show_default=True, type=click.IntRange(min=0),
              help="Checkpoints kept (0: all).")
@click.option("--resume/--no-resume", default=True, show_default=True,
              help="Continue from the latest complete checkpoint in --out.")
@click.option("--device", default="auto", show_default=True, type=click.Choice(["auto", "cpu", "cuda"]))
@click.option("--max-length", default=1024, show_default=True, type=click.IntRange(min=8),
              help="Tokens per sample; longer prompts are cut from the left, never the answer.")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0))
@click.option("--gradient-checkpointing", is_flag=True, help="Recompute activations (less GPU memory).")
@click.option("--force", is_flag=True,
              help="Replace the outputs of another run (or an adapter) already in --out.")
@click.option("--precision", default="auto", show_default=True,
              type=click.Choice(["auto", "float32", "bf16"]),
              help="auto: bfloat16 autocast where the CPU (AMX/AVX512-BF16) or GPU has bf16.")
@click.option("--layers", default=None,
              help="Adapt only these layers, e.g. 15-29 or 0,5,10 (default: every layer); the "
                   "backward pass stops at the lowest one.")
@click.option("--epochs", default=None, type=click.FloatRange(min=0, min_open=True),
              help="Train this many passes over the data (sets --steps from the sample count).")
@click.option("--init-adapter", default=None, type=click.Path(path_type=Path),
              help="Start from this LoRA adapter's weights (continued training on new data); it "
                   "must have the same base model, prompt format, rank, alpha, modules and layers.")
def finetune(data, out, model, steps, batch_size, grad_accum, lr, warmup_steps, rank, alpha, dropout,
             target_modules, save_every, keep_checkpoints, resume, device, max_length, seed,
             gradient_checkpointing, force, precision, layers, epochs, init_adapter) -> None:
    """LoRA fine-tuning of a base LM on DATA (JSONL from `hiddenprops dataset build`).

    The loss is on the assistant answers only.  The adapter in --out loads with
    `hiddenprops plan ... --planner fine-tuned --adapter OUT --model <same base>`.  On several GPUs:
    `accelerate launch -m hiddenprops.cli finetune ...`.
    """
    from .lora import finetune as run

    modules = [m.strip() for m in target_modules.split(",") if m.strip()] if target_modules else None
    layer_ids = None
    if layers:
        try:
            layer_ids = sorted({i for part in layers.split(",") for i in (
                range(int(part.split("-")[0]), int(part.split("-")[1]) + 1) if "-" in part else [int(part)])})
        except ValueError:
            raise click.BadParameter(f"{layers!r}: expected layer numbers like 15-29 or 0,5,10",
                                     param_hint="--layers") from None
    if epochs is not None:
        import math

        from .data import read_jsonl

        steps = max(1, math.ceil(epochs * len(read_jsonl(data)) / (batch_size * grad_accum)))
    res = run(data, out, model=model, steps=steps, batch_size=batch_size, lr=lr, rank=rank, alpha=alpha,
              dropout=dropout, target_modules=modules, save_every=save_every, resume=resume,
              device=device, seed=seed, max_length=max_length, grad_accum=grad_accum,
              warmup_steps=warmup_steps, keep_checkpoints=keep_checkpoints,
              gradient_checkpointing=gradient_checkpointing, force=force, progress=True,
              precision=precision, layers=layer_ids, init_adapter=init_adapter)
    import os

    if int(os.environ.get("RANK", "0")) != 0:
        return
    where = f" (resumed from step {res.start_step})" if res.start_step else ""
    speed = f", {res.tokens_per_s:.0f} tokens/s" if res.tokens else ""
    loss = (f"loss {res.first_loss:.3f} -> {res.loss:.3f}, token accuracy {res.token_accuracy:.3f}"
            if res.loss is not None else "no steps logged")
    click.echo(f"trained {res.steps} steps{where} on {res.samples} samples: {loss}{speed}")
    import json

    try:
        fmt = json.loads((res.out_dir / "training.json").read_text()).get("prompt_format")
    except (OSError, ValueError):
        fmt = None
    planner = "llm-sort" if fmt == "reading" else "fine-tuned"
    click.echo(f"adapter: {res.out_dir} (use --planner {planner} --adapter {res.out_dir})")
