"""Where hiddenprops keeps what it can rebuild: de-quantised GGUF weights, parsed DBC layouts.

Everything under :func:`cache_root` is keyed by the content it was made from (a hash), so it is
never stale; deleting it only costs the speed-up, and an unwritable one is skipped.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    """``$HIDDENPROPS_CACHE``, else ``$XDG_CACHE_HOME/hiddenprops``, else ``~/.cache/hiddenprops``."""
    if os.environ.get("HIDDENPROPS_CACHE"):
        return Path(os.environ["HIDDENPROPS_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hiddenprops"


def write_atomic(path: Path, text: str) -> bool:
    """Write ``text`` to ``path`` through a temporary file and a rename (a reader never sees half a
    file); False, and nothing left behind, when the cache cannot be written."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        os.replace(tmp, path)
        return True
    except OSError:
        try:
            tmp.unlink()
        except OSError:
            pass
        return False
