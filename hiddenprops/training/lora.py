"""LoRA fine-tuning of a causal LM on the stacking dataset with peft and accelerate.

:func:`finetune` loads the base model with :func:`planners.llm.load_model` (the same resolution as
the planners: local directory, GGUF file or folder, cached hub id, default SmolLM2), wraps it in a
LoRA adapter, and trains with AdamW under a linear warm-up / linear decay schedule, the loss on the
assistant answers only (:mod:`hiddenprops.training.data`).  One *step* is one optimizer update over
``batch_size x processes x grad_accum`` samples; the loss of a step is the mean over all its answer
tokens (so gradient accumulation equals a larger batch).

Output folder::

    out/checkpoint-<step>/   adapter + optimizer + scheduler + RNG states + trainer_state.json
    out/train_log.csv        step, loss, token_accuracy, lr, tokens, elapsed_s
    out/loss.png             loss and token accuracy against step
    out/training.json        base model, dataset, hyper-parameters, final metrics
    out/adapter_config.json  the final adapter (peft ``save_pretrained``), loadable with
    out/adapter_model.safetensors   ``--planner fine-tuned --adapter out``

Checkpoints are written to a hidden temporary folder and renamed when complete.  A rerun with
``resume`` continues from the latest complete checkpoint: the adapter, optimizer, scheduler, data
position and RNG states are restored, the log is cut back to the checkpoint's step, and the result
on the CPU is the same as an uninterrupted run.  torch, transformers, peft and accelerate are
imported inside the functions.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
import re
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from hiddenprops.errors import ParameterError
from hiddenprops.prompt import UNCLEAR

from .data import collate, encode_dataset, file_sha256, read_jsonl

LOG_FIELDS = ("step", "loss", "token_accuracy", "lr", "tokens", "elapsed_s")
CHECKPOINT = re.compile(r"^checkpoint-(\d+)$")
ADAPTER_FILES = ("adapter_config.json", "adapter_model.safetensors", "adapter_model.bin")
#: attention and MLP projection names of common architectures (Llama/Mistral/Qwen/SmolLM, GPT-2,
#: Falcon/GPT-NeoX, Phi, MPT); the ones present in the model are adapted
PROJECTIONS = ("q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj",
               "c_attn", "c_proj", "c_fc", "query_key_value", "dense", "dense_h_to_4h",
               "dense_4h_to_h", "Wqkv", "out_proj", "fc1", "fc2", "qkv_proj", "gate_up_proj")
#: hyper-parameters a resumed run must share with its checkpoint
RESUME_KEYS = ("batch_size", "grad_accum", "lr", "rank", "alpha", "dropout", "target_modules",
               "seed", "max_length", "warmup_steps", "weight_decay", "max_grad_norm", "init_adapter")


@dataclass
class TrainResult:
    """What :func:`finetune` did.  ``model`` is the trained peft model in memory (eval mode)."""

    out_dir: Path
    steps: int
    start_step: int  #: the checkpoint step the run resumed from (0: from scratch)
    samples: int
    loss: float | None  #: of the last step
    token_accuracy: float | None
    first_loss: float | None  #: of step 1 (from the log)
    tokens: int  #: tokens processed by this run (excluding steps done before the resume)
    train_s: float  #: seconds of training in this run
    tokens_per_s: float
    target_modules: list[str] = field(default_factory=list)
    model: Any = field(default=None, repr=False)
    tokenizer: Any = field(default=None, repr=False)


# --- the output folder ----------------------------------------------------------------------------

def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def checkpoints(out_dir: Path) -> list[tuple[int, Path]]:
    """Complete checkpoints (with trainer_state.json) in ``out_dir``, by step."""
    found = []
    if out_dir.is_dir():
        for p in out_dir.iterdir():
            m = CHECKPOINT.match(p.name)
            if m and p.is_dir() and (p / "trainer_state.json").is_file():
                found.append((int(m.group(1)), p))
    return sorted(found)


def _ours(out_dir: Path) -> list[Path]:
    """Files and folders in ``out_dir`` that a finetune run writes."""
    names = {"training.json", "train_log.csv", "loss.png", *ADAPTER_FILES}
    return [p for p in out_dir.iterdir() if p.name in names or CHECKPOINT.match(p.name)
            or (p.name.startswith(".") and p.name.endswith(".tmp"))]


def _clear(out_dir: Path) -> None:
    for p in _ours(out_dir):
        shutil.rmtree(p) if p.is_dir() else p.unlink()


def check_out_dir(out_dir: Path, identity: dict, config: dict, resume: bool, force: bool
                  ) -> tuple[tuple[int, Path] | None, bool]:
    """What to do with ``out_dir`` for this run, changing nothing: (checkpoint to resume from or
    None, whether earlier outputs must be removed first).

    Never silently replaces a user's adapter: a folder holding another run (different dataset or
    base model), an adapter made elsewhere, or, with ``resume`` off, any earlier output of this run
    is refused with a :class:`ParameterError` unless ``force``."""
    if out_dir.exists() and not out_dir.is_dir():
        raise ParameterError(f"{out_dir}: exists and is not a folder")
    if not out_dir.exists():
        return None, False
    problem = None
    info = out_dir / "training.json"
    if info.is_file():
        try:
            prev = json.loads(info.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            prev = {}
        mine = {k: prev.get(k) for k in identity}
        if mine != identity:
            diff = [k for k in identity if mine.get(k) != identity[k] and k != "data_sha256"]
            what = ", ".join(f"{k} {mine.get(k)!r}" for k in diff) or "the same dataset path, other content"
            problem = f"holds another training run ({what})"
    elif any((out_dir / f).exists() for f in ADAPTER_FILES):
        problem = "holds an adapter that `hiddenprops finetune` did not make (no training.json)"
    ckpts = checkpoints(out_dir)
    if problem is None and ckpts and resume:
        step, path = ckpts[-1]
        state = json.loads((path / "trainer_state.json").read_text(encoding="utf-8"))
        old = state.get("config", {})
        diff = [k for k in RESUME_KEYS if old.get(k) != config.get(k)]
        if diff:
            k = diff[0]
            problem = f"has {path.name} made with {k} {old.get(k)!r}, not {config.get(k)!r} (resume needs the same options)"
        elif step > config["steps"]:
            problem = f"has {path.name}, beyond --steps {config['steps']}"
        else:
            return (step, path), False
    if problem is None and _ours(out_dir):
        problem = ("holds the outputs of an earlier run of this training with no checkpoint to "
                   "resume from" if resume else "holds the outputs of an earlier run (--no-resume)")
    if problem is None:
        return None, False
    if not force:
        raise ParameterError(f"{out_dir}: {problem}; choose another --out, or pass --force to "
                             "replace it")
    return None, True


def prepare_out_dir(out_dir: Path, identity: dict, config: dict, resume: bool, force: bool
                    ) -> tuple[int, Path] | None:
    """:func:`check_out_dir`, then create the folder or remove the earlier outputs it allows to
    replace; returns the checkpoint to resume from, or None."""
    resume_from, clear = check_out_dir(out_dir, identity, config, resume, force)
    _apply(out_dir, clear)
    return resume_from


def _apply(out_dir: Path, clear: bool) -> None:
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"{out_dir}: cannot create the output folder ({exc.strerror or exc})") from None
    if clear:
        _clear(out_dir)


def _truncate_log(log: Path, step: int) -> None:
    rows = []
    if log.is_file():
        with open(log, newline="", encoding="utf-8") as f:
            rows = [r for r in csv.DictReader(f) if r.get("step", "").isdigit() and int(r["step"]) <= step]
    lines = [",".join(LOG_FIELDS)] + [",".join(str(r[k]) for k in LOG_FIELDS) for r in rows]
    _atomic_write(log, "\n".join(lines) + "\n")


def read_log(log) -> list[dict]:
    """The rows of a train_log.csv, numbers parsed."""
    with open(log, newline="", encoding="utf-8") as f:
        return [{"step": int(r["step"]), "loss": float(r["loss"]),
                 "token_accuracy": float(r["token_accuracy"]), "lr": float(r["lr"]),
                 "tokens": int(r["tokens"]), "elapsed_s": float(r["elapsed_s"])}
                for r in csv.DictReader(f)]


def plot_log(log, png) -> bool:
    """Loss and token accuracy against step (matplotlib, Agg); False when matplotlib is missing."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        return False
    rows = read_log(log)
    fig = Figure(figsize=(6, 3.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    steps = [r["step"] for r in rows]
    ax.plot(steps, [r["loss"] for r in rows], color="tab:blue", lw=1.2, label="loss")
    ax.set_xlabel("step")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("training loss (assistant tokens)", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(steps, [r["token_accuracy"] for r in rows], color="tab:orange", lw=1.2,
             label="token accuracy")
    ax2.set_ylabel("next-token accuracy", color="tab:orange")
    ax2.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    tmp = Path(png).with_name(f".{Path(png).name}.tmp")
    fig.savefig(tmp, format="png")
    os.replace(tmp, png)
    return True


# --- model helpers --------------------------------------------------------------------------------

def auto_target_modules(model) -> list[str]:
    """The attention and MLP projection names (:data:`PROJECTIONS`) among the model's linear
    layers, in :data:`PROJECTIONS` order."""
    import torch

    present = set()
    for name, module in model.named_modules():
        last = name.rsplit(".", 1)[-1]
        if last in PROJECTIONS and (isinstance(module, torch.nn.Linear)
                                    or type(module).__name__ == "Conv1D"):
            present.add(last)
    return [p for p in PROJECTIONS if p in present]


def _rng_state() -> dict:
    import numpy as np
    import torch

    state = {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def _set_rng_state(state: dict) -> None:
    import numpy as np
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


class DataOrder:
    """The sample index at each global position: a seeded shuffle of the dataset per epoch."""

    def __init__(self, n: int, seed: int):
        self.n, self.seed, self._epoch, self._perm = n, seed, -1, None

    def __getitem__(self, pos: int) -> int:
        import torch

        epoch = pos // self.n
        if epoch != self._epoch:
            g = torch.Generator().manual_seed(int(self.seed) * 1_000_003 + epoch)
            self._perm, self._epoch = torch.randperm(self.n, generator=g).tolist(), epoch
        return self._perm[pos % self.n]


def _make_accelerator(device: str):
    import torch
    from accelerate import Accelerator

    if device not in ("auto", "cpu", "cuda"):
        raise ParameterError(f"device {device!r}: expected auto, cpu or cuda")
    if device == "cuda" and not torch.cuda.is_available():
        raise ParameterError("device 'cuda': no CUDA GPU is available here (use --device cpu or auto)")
    return Accelerator(cpu=(device == "cpu"))


def _check(name, value, low, integer=True):
    if integer and (isinstance(value, bool) or not isinstance(value, int)):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if not integer and not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    if value < low or (not integer and not math.isfinite(value)):
        raise ParameterError(f"{name} must be >= {low}, got {value!r}")


# --- starting from a trained adapter ----------------------------------------------------------------

def training_record(adapter) -> Path:
    """The training.json that describes adapter folder ``adapter``: its own, or for a checkpoint
    of `hiddenprops finetune` (``OUT/checkpoint-<step>``, which has none) its run's.  The path may
    not exist (an adapter made elsewhere)."""
    adapter = Path(adapter)
    own, parent = adapter / "training.json", adapter.parent / "training.json"
    if not own.is_file() and adapter.name.startswith("checkpoint-") and parent.is_file():
        return parent
    return own


def check_init_adapter(path, identity: dict, rank: int, alpha: float, targets: list[str] | None,
                       layers: list[int] | None) -> dict:
    """Check that the LoRA adapter folder ``path`` can seed this run (continued training): same
    base model and prompt format where its training.json (:func:`training_record`) says, same
    rank, alpha, target modules
    and layers.  Returns ``{"path", "sha256"}`` for the run's record; raises
    :class:`ParameterError` naming the first mismatch."""
    path = Path(path)
    cfg_file, weights = path / "adapter_config.json", path / "adapter_model.safetensors"
    if not cfg_file.is_file() or not weights.is_file():
        raise ParameterError(f"{path}: not a LoRA adapter folder (needs adapter_config.json and "
                             "adapter_model.safetensors)")
    try:
        cfg = json.loads(cfg_file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{cfg_file}: unreadable adapter configuration ({exc})") from None
    info = {}
    record = training_record(path)
    if record.is_file():
        try:
            info = json.loads(record.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            info = {}
    for key in ("model", "prompt_format"):
        if info.get(key) is not None and info[key] != identity[key]:
            raise ParameterError(f"{path}: trained with {key} {info[key]!r}, this run uses "
                                 f"{identity[key]!r}")
    want = {"r": rank, "lora_alpha": float(alpha),
            "target_modules": sorted(targets) if targets else None,
            "layers_to_transform": sorted(layers) if layers else None}
    have = {"r": cfg.get("r"), "lora_alpha": float(cfg.get("lora_alpha") or 0),
            "target_modules": sorted(cfg.get("target_modules") or []) or None,
            "layers_to_transform": sorted(cfg["layers_to_transform"]) if cfg.get("layers_to_transform") else None}
    if targets is None:  # the run adapts what it finds; the adapter's own list decides
        want["target_modules"] = have["target_modules"]
    for key, option in (("r", "--rank"), ("lora_alpha", "--alpha"), ("target_modules", "--target-modules"),
                        ("layers_to_transform", "--layers")):
        if have[key] != want[key]:
            raise ParameterError(f"{path}: adapter has {key} {have[key]!r}, this run {option} "
                                 f"{want[key]!r}")
    return {"path": str(path.resolve()), "sha256": file_sha256(weights)}


# --- training -------------------------------------------------------------------------------------

def finetune(data_path, out_dir, model: str | None = None, steps: int = 1000, batch_size: int = 4,
             lr: float = 2e-4, rank: int = 16, alpha: float = 32, dropout: float = 0.05,
             target_modules: list[str] | None = None, save_every: int = 100, resume: bool = True,
             device: str = "auto", seed: int = 0, max_length: int = 1024, grad_accum: int = 1,
             warmup_steps: int | None = None, weight_decay: float = 0.0, max_grad_norm: float = 1.0,
             keep_checkpoints: int = 3, gradient_checkpointing: bool = False, force: bool = False,
             progress: bool = True, callback: Callable[[dict], None] | None = None,
             precision: str = "auto", layers: list[int] | None = None,
             init_adapter=None) -> TrainResult:
    """Train a LoRA adapter for ``model`` on the chat JSONL ``data_path``; outputs in ``out_dir``.

    ``precision``: "auto" runs forward and backward under bfloat16 autocast where the hardware has
    bf16 (a GPU, or a CPU with AMX/AVX512-BF16: :func:`planners.runtime.cpu_supports_bf16`), with
    float32 master weights and optimizer; "float32" never autocasts; "bf16" always does.  On the CPU
    under bf16 the frozen base weights are held in bfloat16 (autocast would cast them on every
    step); the LoRA weights and the optimizer stay float32.  ``layers``: adapt only these layer
    indices (peft ``layers_to_transform``; None = every layer); the backward pass then stops at the
    lowest adapted layer.  ``init_adapter``: a LoRA adapter folder whose weights the run starts
    from (continued training on new data; :func:`check_init_adapter`); a resumed run starts from
    its checkpoint instead.

    ``warmup_steps`` defaults to 10% of ``steps`` (at most 100).  ``target_modules`` None adapts
    every attention and MLP projection found (:func:`auto_target_modules`).  ``callback(row)`` is
    called after each step with the logged row (an exception from it stops training; the
    checkpoints written so far stay).  ``keep_checkpoints`` (0 = all) limits the checkpoint folders
    kept.  Errors a user can cause raise :class:`~hiddenprops.errors.HiddenPropsError`.
    """
    for name, value, low in (("steps", steps, 1), ("batch_size", batch_size, 1), ("rank", rank, 1),
                             ("save_every", save_every, 1), ("max_length", max_length, 8),
                             ("grad_accum", grad_accum, 1), ("seed", seed, 0),
                             ("keep_checkpoints", keep_checkpoints, 0)):
        _check(name, value, low)
    for name, value in (("lr", lr), ("alpha", alpha), ("weight_decay", weight_decay),
                        ("max_grad_norm", max_grad_norm)):
        _check(name, value, 0, integer=False)
    if not 0 <= dropout < 1:
        raise ParameterError(f"dropout must be in [0, 1), got {dropout!r}")
    if lr <= 0:
        raise ParameterError(f"lr must be > 0, got {lr!r}")
    if warmup_steps is None:
        warmup_steps = min(100, steps // 10)
    _check("warmup_steps", warmup_steps, 0)

    data_path = Path(data_path)
    out_dir = Path(out_dir)
    examples = read_jsonl(data_path)  # a malformed dataset fails before the model loads
    identity = {"model": _model_id(model),
                "data": str(data_path.resolve()), "data_sha256": file_sha256(data_path),
                "prompt_format": examples[0].prompt_format}
    if examples[0].prompt_format == "reading" and any(e.messages[-1]["content"] == UNCLEAR for e in examples):
        identity["answers"] = f"readings and {UNCLEAR!r}"  # the reader may refuse (llm-sort reads this)
    config = {"steps": steps, "batch_size": batch_size, "grad_accum": grad_accum, "lr": lr,
              "rank": rank, "alpha": alpha, "dropout": dropout,
              "target_modules": list(target_modules) if target_modules else None, "seed": seed,
              "max_length": max_length, "warmup_steps": warmup_steps, "weight_decay": weight_decay,
              "max_grad_norm": max_grad_norm, "precision": precision, "layers": layers,
              "init_adapter": None}
    if init_adapter is not None:
        config["init_adapter"] = check_init_adapter(init_adapter, identity, rank, alpha, target_modules,
                                                    layers)
    if precision not in ("auto", "float32", "bf16"):
        raise ParameterError(f"precision {precision!r}: expected auto, float32 or bf16")

    accelerator = _make_accelerator(device)
    main_proc = accelerator.is_main_process
    # every process checks (and fails alike) before the main one changes anything
    resume_from, clear = check_out_dir(out_dir, identity, config, resume, force)
    created = not out_dir.exists()
    accelerator.wait_for_everyone()
    if main_proc:
        _apply(out_dir, clear)
    accelerator.wait_for_everyone()

    import torch
    from peft import LoraConfig, get_peft_model, set_peft_model_state_dict

    from planners.llm import load_model

    try:  # setup: a failure here leaves no empty output folder behind
        # master weights in float32 on the CPU (bf16 inference casts the weights themselves)
        lm, tokenizer, _ = load_model(model, str(accelerator.device),
                                      "float32" if accelerator.device.type == "cpu" else "auto")
        from planners.runtime import cpu_supports_bf16

        dev_type = accelerator.device.type
        use_bf16 = precision == "bf16" or (precision == "auto" and (
            cpu_supports_bf16() if dev_type == "cpu" else dev_type == "cuda" and torch.cuda.is_bf16_supported()))
        if dev_type == "cpu":
            lm = lm.to(torch.bfloat16 if use_bf16 else torch.float32)
        lm.config.use_cache = False
        if gradient_checkpointing:
            lm.gradient_checkpointing_enable(gradient_checkpointing_kwargs={"use_reentrant": False})
            lm.enable_input_require_grads()
        targets = list(target_modules) if target_modules else auto_target_modules(lm)
        if not targets:
            raise ParameterError(f"model {identity['model']!r}: no attention or MLP projection layer "
                                 "found to adapt; name them with target_modules")
        encoded = encode_dataset(tokenizer, examples, max_length, data_path)

        torch.manual_seed(seed)
        random.seed(seed)
        try:
            peft_model = get_peft_model(lm, LoraConfig(r=rank, lora_alpha=alpha, lora_dropout=dropout,
                                                       target_modules=targets, task_type="CAUSAL_LM",
                                                       bias="none", layers_to_transform=layers))
        except ValueError as exc:
            raise ParameterError(f"target modules {targets}: {str(exc).splitlines()[0][:200]}") from None
    except BaseException:
        if main_proc and created and out_dir.is_dir() and not any(out_dir.iterdir()):
            out_dir.rmdir()
        raise
    if init_adapter is not None and resume_from is None:
        from safetensors.torch import load_file

        state = load_file(str(Path(init_adapter) / "adapter_model.safetensors"))
        result = set_peft_model_state_dict(peft_model, state)
        missing = [k for k in getattr(result, "missing_keys", []) if "lora_" in k]
        if missing or not state:
            raise ParameterError(f"{init_adapter}: its weights do not fit this model "
                                 f"({len(missing)} LoRA tensors missing)")
    params = [p for p in peft_model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(params, lr=lr, weight_decay=weight_decay)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, _schedule(warmup_steps, steps))

    start_step, micro_pos, elapsed0 = 0, 0, 0.0
    if resume_from is not None:
        start_step, ck = resume_from
        from safetensors.torch import load_file

        # loaded on the CPU (safetensors rejects "cpu:0"); copied into the parameters' device
        set_peft_model_state_dict(peft_model, load_file(str(ck / "adapter_model.safetensors")))
        optimizer.load_state_dict(torch.load(ck / "optimizer.pt", map_location="cpu", weights_only=False))
        scheduler.load_state_dict(torch.load(ck / "scheduler.pt", weights_only=False))
        state = json.loads((ck / "trainer_state.json").read_text(encoding="utf-8"))
        micro_pos, elapsed0 = state["micro_steps"], state["elapsed_s"]
        rng = ck / f"rng-{accelerator.process_index}.pt"
        if rng.is_file():
            _set_rng_state(torch.load(rng, weights_only=False))
    log = out_dir / "train_log.csv"
    if main_proc:
        if resume_from is not None:
            _truncate_log(log, start_step)
        else:
            _atomic_write(log, ",".join(LOG_FIELDS) + "\n")
        info = {**identity, "status": "running", "hyperparameters": {**config, "target_modules": targets},
                "samples": len(encoded)}
        _atomic_write(out_dir / "training.json", json.dumps(info, indent=1) + "\n")

    wrapped, optimizer = accelerator.prepare(peft_model, optimizer)
    order = DataOrder(len(encoded), seed)
    procs, rank_i = accelerator.num_processes, accelerator.process_index
    pad_id = tokenizer.pad_token_id if tokenizer.pad_token_id is not None else 0

    def save_checkpoint(step: int, elapsed: float) -> None:
        accelerator.wait_for_everyone()
        tmp = out_dir / f".checkpoint-{step}.tmp"
        if main_proc:
            if tmp.exists():
                shutil.rmtree(tmp)
            tmp.mkdir()
            accelerator.unwrap_model(wrapped).save_pretrained(str(tmp), save_embedding_layers=False)
            (tmp / "README.md").unlink(missing_ok=True)
            torch.save(optimizer.state_dict(), tmp / "optimizer.pt")
            torch.save(scheduler.state_dict(), tmp / "scheduler.pt")
        accelerator.wait_for_everyone()
        torch.save(_rng_state(), tmp / f"rng-{rank_i}.pt")
        accelerator.wait_for_everyone()
        if main_proc:
            state = {"step": step, "micro_steps": micro_pos, "elapsed_s": elapsed,
                     "processes": procs, "config": config, **identity}
            _atomic_write(tmp / "trainer_state.json", json.dumps(state, indent=1) + "\n")
            final = out_dir / f"checkpoint-{step}"
            if final.exists():
                shutil.rmtree(final)
            os.replace(tmp, final)
            if keep_checkpoints:
                for _, old in checkpoints(out_dir)[:-keep_checkpoints]:
                    shutil.rmtree(old, ignore_errors=True)
        accelerator.wait_for_everyone()

    # the lm_head (a large share of a small model's compute and memory: 49k x 576 for SmolLM2)
    # only needs to run where the loss is, the answer positions
    import inspect

    keep_arg = "logits_to_keep" in inspect.signature(lm.forward).parameters
    autocast = (lambda: torch.autocast(device_type=dev_type, dtype=torch.bfloat16)) if use_bf16 else _null
    if main_proc:
        info["precision"] = "bf16 autocast" if use_bf16 else "float32"
        _atomic_write(out_dir / "training.json", json.dumps(info, indent=1) + "\n")
    from hiddenprops.progress import Progress

    bar = Progress(steps, "finetune", "steps", initial=start_step, enabled=progress and main_proc)
    t_start = time.perf_counter()
    run_tokens = 0
    row = None
    try:
        wrapped.train()
        for step in range(start_step + 1, steps + 1):
            micro = []
            for _ in range(grad_accum):
                base = micro_pos * batch_size * procs + rank_i * batch_size
                micro.append(collate([encoded[order[base + j]] for j in range(batch_size)], pad_id))
                micro_pos += 1
            targets_here = sum(int((b["labels"][:, 1:] != -100).sum()) for b in micro)
            total = accelerator.reduce(torch.tensor(float(targets_here), device=accelerator.device),
                                       "sum") / procs  # mean answer tokens per process
            loss_sum = torch.zeros((), device=accelerator.device)
            correct = torch.zeros((), device=accelerator.device)
            count = torch.zeros((), device=accelerator.device)
            tokens = torch.zeros((), device=accelerator.device)
            for k, b in enumerate(micro):
                b = {key: v.to(accelerator.device) for key, v in b.items()}
                ctx = accelerator.no_sync(wrapped) if k < len(micro) - 1 else _null()
                with ctx, autocast():
                    labels = b["labels"][:, 1:]
                    if keep_arg:  # logits only where some sample of the batch has an answer token
                        where = (labels != -100).any(0).nonzero().squeeze(1)
                        out = wrapped(input_ids=b["input_ids"], attention_mask=b["attention_mask"],
                                      logits_to_keep=where)
                        logits, labels = out.logits.float(), labels[:, where]
                    else:
                        out = wrapped(input_ids=b["input_ids"], attention_mask=b["attention_mask"])
                        logits = out.logits[:, :-1].float()
                    ls = torch.nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]),
                                                           labels.reshape(-1), ignore_index=-100,
                                                           reduction="sum")
                    accelerator.backward(ls / total)
                with torch.no_grad():
                    keep = labels != -100
                    correct += (logits.argmax(-1)[keep] == labels[keep]).sum()
                    count += keep.sum()
                    loss_sum += ls.detach()
                    tokens += b["attention_mask"].sum()
            if max_grad_norm > 0:
                accelerator.clip_grad_norm_(params, max_grad_norm)
            lr_now = scheduler.get_last_lr()[0]
            optimizer.step()
            scheduler.step()
            optimizer.zero_grad(set_to_none=True)
            stats = accelerator.reduce(torch.stack([loss_sum, correct, count, tokens]), "sum").tolist()
            run_tokens += int(stats[3])
            elapsed = elapsed0 + time.perf_counter() - t_start
            row = {"step": step, "loss": stats[0] / max(stats[2], 1), "token_accuracy": stats[1] / max(stats[2], 1),
                   "lr": lr_now, "tokens": int(stats[3]), "elapsed_s": elapsed}
            if main_proc:
                with open(log, "a", encoding="utf-8") as f:
                    f.write(f"{step},{row['loss']:.6f},{row['token_accuracy']:.6f},{lr_now:.6g},"
                            f"{row['tokens']},{elapsed:.3f}\n")
                bar.set_postfix(f"loss {row['loss']:.3f}, accuracy {row['token_accuracy']:.2f}")
                bar.update(1)
            if step % save_every == 0 or step == steps:
                save_checkpoint(step, elapsed)
            if callback is not None:
                callback(row)
    finally:
        bar.close()
    train_s = time.perf_counter() - t_start

    trained = accelerator.unwrap_model(wrapped)
    trained.eval()
    rows = read_log(log) if log.is_file() else []
    last = rows[-1] if rows else None
    if main_proc:
        tmp = out_dir / ".final.tmp"
        if tmp.exists():
            shutil.rmtree(tmp)
        trained.save_pretrained(str(tmp), save_embedding_layers=False)
        for name in ADAPTER_FILES:
            if (tmp / name).exists():
                os.replace(tmp / name, out_dir / name)
        shutil.rmtree(tmp, ignore_errors=True)
        plotted = plot_log(log, out_dir / "loss.png") if rows else False
        final = {"loss": last and last["loss"], "token_accuracy": last and last["token_accuracy"],
                 "first_loss": rows[0]["loss"] if rows else None, "steps": steps,
                 "elapsed_s": last and last["elapsed_s"],
                 "tokens_per_s_last_run": run_tokens / train_s if train_s > 0 and run_tokens else None}
        info = {**identity, "status": "complete", "base_model_path": getattr(lm, "name_or_path", None),
                "hyperparameters": {**config, "target_modules": targets,
                                    "processes": procs, "device": str(accelerator.device)},
                "samples": len(encoded), "resumed_from_step": start_step, "final": final,
                "loss_png": plotted, "precision": "bf16 autocast" if use_bf16 else "float32"}
        _atomic_write(out_dir / "training.json", json.dumps(info, indent=1) + "\n")
    accelerator.wait_for_everyone()
    return TrainResult(out_dir=out_dir, steps=steps, start_step=start_step, samples=len(encoded),
                       loss=last and last["loss"], token_accuracy=last and last["token_accuracy"],
                       first_loss=rows[0]["loss"] if rows else None, tokens=run_tokens,
                       train_s=train_s, tokens_per_s=run_tokens / train_s if train_s > 0 else 0.0,
                       target_modules=targets, model=trained, tokenizer=tokenizer)


def _model_id(model) -> str:
    """The base model argument as recorded in training.json (existing paths made absolute)."""
    if model is None:
        return "smollm2"
    p = Path(model).expanduser()
    return str(p.resolve()) if p.exists() else str(model)


def _schedule(warmup: int, steps: int):
    """LR factor at 0-based step s: linear warm-up (no zero-lr first step) over ``warmup`` steps,
    then linear decay that reaches 1 / (steps - warmup) on the last step."""
    def factor(s: int) -> float:
        if s < warmup:
            return (s + 1) / (warmup + 1)
        return max(0.0, (steps - s) / max(1, steps - warmup))
    return factor


class _null:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


__all__ = ["TrainResult", "finetune", "checkpoints", "read_log", "plot_log", "auto_target_modules",
           "prepare_out_dir", "check_out_dir"]
