"""Plain force/torque CSV: a header with columns t, fx, fy, fz, tx, ty, tz (seconds, N, Nm).

Column order is free and extra columns are ignored.  Lines starting with '#' are comments.
"""

from __future__ import annotations

import csv as _csv
import math
from pathlib import Path

import numpy as np

from ..errors import RecordingError
from ..records import WrenchSeries
from ._files import existing_file

COLUMNS = ("t", "fx", "fy", "fz", "tx", "ty", "tz")


def read_ft_csv(path: str | Path) -> WrenchSeries:
    """Read an F/T CSV file.  Errors name the file and the line."""
    path = existing_file(path, allow_empty=True)  # empty: "file is empty" below
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: not a text CSV file") from None
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise RecordingError(f"{path}: file is empty")
    header = [h.strip().lower() for h in next(_csv.reader([lines[0][1]]))]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise RecordingError(f"{path}: header lacks column(s) {', '.join(missing)} "
                             f"(need {', '.join(COLUMNS)})")
    idx = [header.index(c) for c in COLUMNS]
    rows = _fast_rows([ln for _, ln in lines[1:]], len(header), idx) if '"' not in text else None
    if rows is None:
        rows = _checked_rows(path, lines, header, idx)
    if len(rows) < 2:
        raise RecordingError(f"{path}: fewer than two samples")
    back = np.nonzero(np.diff(rows[:, 0]) <= 0)[0]
    if back.size:
        lineno = lines[back[0] + 2][0]
        raise RecordingError(f"{path}: line {lineno}: timestamps do not increase "
                             f"({rows[back[0] + 1, 0]} s after {rows[back[0], 0]} s)")
    return WrenchSeries(rows[:, 0], rows[:, 1:4], rows[:, 4:7], source=str(path))


def _fast_rows(body: list[str], width: int, idx: list[int]) -> np.ndarray | None:
    """The (n, 7) columns of a plain numeric CSV body in one numpy conversion, or None when any
    line is not plain (short, quoted, a field that is not a finite number): then
    :func:`_checked_rows` finds and names it."""
    try:
        table = np.array([ln.split(",") for ln in body], dtype=float)
    except ValueError:
        return None
    if table.ndim != 2 or table.shape[1] < width or not np.all(np.isfinite(table[:, idx])):
        return None if body else np.empty((0, 7))
    return table[:, idx]


def _checked_rows(path: Path, lines: list[tuple[int, str]], header: list[str], idx: list[int]) -> np.ndarray:
    """The (n, 7) columns, line by line, with an error naming the first bad line."""
    rows = np.empty((len(lines) - 1, 7))
    for k, (lineno, fields) in enumerate(zip((n for n, _ in lines[1:]),
                                             _csv.reader(ln for _, ln in lines[1:]))):
        if len(fields) < len(header):
            raise RecordingError(f"{path}: line {lineno} has {len(fields)} of {len(header)} "
                                 "columns (truncated file?)")
        for j, col in enumerate(idx):
            try:
                v = float(fields[col])
            except ValueError:
                raise RecordingError(f"{path}: line {lineno}: {COLUMNS[j]} = {fields[col]!r} is "
                                     "not a number") from None
            if not math.isfinite(v):
                raise RecordingError(f"{path}: line {lineno}: {COLUMNS[j]} is {fields[col].strip()}")
            rows[k, j] = v
    return rows


def write_ft_csv(path: str | Path, series: WrenchSeries) -> None:
    """Write ``series`` as an F/T CSV file."""
    data = np.column_stack([series.t, series.force, series.torque])
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for row in data:
            fh.write(f"{row[0]:.6f}," + ",".join(f"{v:.4f}" for v in row[1:]) + "\n")
