"""Checks shared by the file readers."""

from __future__ import annotations

from pathlib import Path

from ..errors import RecordingError


def existing_file(path: str | Path, allow_empty: bool = False) -> Path:
    """``path`` as a Path; :class:`RecordingError` naming it when it is missing or empty."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: file not found")
    if not allow_empty and path.stat().st_size == 0:
        raise RecordingError(f"{path}: file is empty")
    return path
