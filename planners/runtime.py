"""Where and how an LLM runs: device checks, the number format, and the cache of de-quantised GGUF
weights.  Imports torch lazily (only the functions that need it do).

- :func:`check_device` validates ``--device`` before anything is loaded.
- :func:`choose_dtype`: bfloat16 on a GPU and on CPUs with bf16 matrix instructions (AMX or
  AVX512-BF16, read from the CPU flags at run time), float32 elsewhere.  On the CPU the weights
  themselves are cast to bfloat16: autocast re-casts every weight matrix on every forward pass,
  which for a 135M model decoding a few tokens at a time costs more than it saves (measured in
  benchmarks/plan.py).
- :func:`gguf_cache_folder`: transformers de-quantises a GGUF file on every load (about 20 s for
  SmolLM2); the first load saves the result as safetensors in the user's cache folder, keyed by the
  file's SHA-256, and later loads read that.
"""

from __future__ import annotations

import hashlib
import os
import platform
from functools import lru_cache
from pathlib import Path

from hiddenprops.cache import cache_root
from hiddenprops.errors import PlannerError

DTYPES = ("auto", "float32", "bfloat16")


@lru_cache(maxsize=1)
def cpu_supports_bf16() -> bool:
    """Whether this CPU has native bfloat16 matrix instructions (AMX-BF16 or AVX512-BF16).

    Read from /proc/cpuinfo on Linux; ``HIDDENPROPS_CPU_BF16=0/1`` overrides the detection.  Other
    systems report False (float32 is always correct, only slower)."""
    forced = os.environ.get("HIDDENPROPS_CPU_BF16")
    if forced in ("0", "1"):
        return forced == "1"
    if platform.system() != "Linux":
        return False
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return bool(flags & {"amx_bf16", "avx512_bf16"})
    except OSError:
        pass
    return False


def check_device(device: str | None) -> str:
    """The torch device for ``device`` ("auto", "cpu", "cuda", "cuda:1", "mps", ...), checked
    before any model is loaded; :class:`PlannerError` for an unknown or absent device."""
    import torch

    device = "auto" if device is None else str(device).strip()
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError):
        raise PlannerError(f"--device {device!r}: not a device (use auto, cpu, cuda, cuda:N or mps)") from None
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise PlannerError(f"--device {device!r}: no CUDA GPU is available here (use cpu or auto)")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise PlannerError(f"--device {device!r}: there are {torch.cuda.device_count()} CUDA devices")
    elif dev.type == "mps":
        if not (getattr(torch.backends, "mps", None) and torch.backends.mps.is_available()):
            raise PlannerError(f"--device {device!r}: MPS is not available here (use cpu or auto)")
    elif dev.type != "cpu":
        raise PlannerError(f"--device {device!r}: not supported (use auto, cpu, cuda, cuda:N or mps)")
    return device


def choose_dtype(device: str, dtype: str | None = "auto"):
    """The torch dtype to run in (see module docstring); ``dtype`` forces float32 or bfloat16."""
    import torch

    dtype = dtype or "auto"
    if dtype not in DTYPES:
        raise PlannerError(f"--dtype {dtype!r}: use one of {', '.join(DTYPES)}")
    if dtype != "auto":
        return getattr(torch, dtype)
    if str(device).startswith("cuda"):
        return torch.bfloat16 if torch.cuda.is_bf16_supported() else torch.float16
    if str(device) == "cpu" and cpu_supports_bf16():
        return torch.bfloat16
    return torch.float32


def file_sha256(path: str | os.PathLike, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def gguf_cache_folder(gguf_path: str | os.PathLike) -> Path:
    """The cache folder for one GGUF file's de-quantised weights (named by its SHA-256)."""
    p = Path(gguf_path)
    return cache_root() / "gguf" / f"{p.stem}-{file_sha256(p)[:20]}"


COMPLETE = "hiddenprops-cache.json"


def load_gguf(folder: str, gguf_file: str, dtype, kwargs: dict):
    """(model, tokenizer) from a GGUF file, through the cache of de-quantised weights.  A cache
    that cannot be written (read-only home, full disk) only costs the speed-up."""
    import json
    import shutil
    import tempfile

    from transformers import AutoModelForCausalLM, AutoTokenizer

    source = Path(folder) / gguf_file
    cached = gguf_cache_folder(source)
    def from_cache():
        tokenizer = AutoTokenizer.from_pretrained(cached, local_files_only=True)
        return AutoModelForCausalLM.from_pretrained(cached, dtype=dtype, local_files_only=True), tokenizer

    if (cached / COMPLETE).is_file():
        try:
            return from_cache()
        except (OSError, ValueError):
            shutil.rmtree(cached, ignore_errors=True)  # a damaged cache: rebuild it
    import torch

    tokenizer = AutoTokenizer.from_pretrained(folder, gguf_file=gguf_file, **kwargs)
    with _quiet_gguf():
        lm = AutoModelForCausalLM.from_pretrained(folder, gguf_file=gguf_file, dtype=torch.float32,
                                                  **kwargs)
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=cached.parent))
        try:
            _save_plain(lm, tmp)  # de-quantised float32: exactly what the GGUF load gives
            tokenizer.save_pretrained(tmp)
            (tmp / COMPLETE).write_text(json.dumps({"gguf": str(source.resolve())}) + "\n")
            os.replace(tmp, cached)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    except OSError:
        pass
    else:
        # the first run loads what every later run loads: the cast to ``dtype`` of a model read
        # from the GGUF in memory differs slightly from one loaded from the saved weights (reading
        # probabilities near a threshold then depended on whether the cache existed)
        try:
            return from_cache()
        except (OSError, ValueError):
            pass
    if lm.dtype != dtype:
        lm.to(dtype)
    return lm, tokenizer


def _save_plain(lm, folder) -> None:
    """save_pretrained for a model loaded from GGUF.  Its weights are plain tensors once
    de-quantised, but transformers still marks it as "quantized with gguf" and refuses to save it;
    drop that mark for the save."""
    quantizer = getattr(lm, "hf_quantizer", None)
    qconfig = getattr(lm.config, "quantization_config", None)
    try:
        lm.hf_quantizer = None
        if qconfig is not None:
            del lm.config.quantization_config
        lm.save_pretrained(folder)
    finally:
        lm.hf_quantizer = quantizer
        if qconfig is not None:
            lm.config.quantization_config = qconfig


class _quiet_gguf:
    """Silence transformers' "Converting and de-quantizing GGUF tensors" progress bar, which
    ignores its own progress-bar switch."""

    def __enter__(self):
        try:
            import transformers.modeling_gguf_pytorch_utils as g
        except ImportError:
            self.mod = None
            return self
        self.mod, self.old = g, getattr(g, "tqdm", None)
        if self.old is not None:
            g.tqdm = lambda it, *a, **k: it
        return self

    def __exit__(self, *exc):
        if self.mod is not None and self.old is not None:
            self.mod.tqdm = self.old
        return False
