"""Progress of long work that a person can follow, on a terminal or in a log file.

On a terminal this is a tqdm bar.  When stderr is not a terminal (a log file, CI, ``2> log``) a bar
would print nothing useful, so a plain line is printed at most every ``interval`` seconds (and at
the end): ``evaluate: 40/200 episodes, 0.31/s, about 8 min left``.
"""

from __future__ import annotations

import sys
import time


def _fmt_left(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """``with Progress(total, "evaluate", "episodes", initial=done) as p: p.update(1)``."""

    def __init__(self, total: int, desc: str, unit: str, initial: int = 0, interval: float = 10.0,
                 stream=None, enabled: bool = True):
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.stream = stream or sys.stderr
        self.interval = interval
        self.enabled = enabled
        self.bar = None
        self._t0 = time.monotonic()
        self._start_n = initial
        self._last = self._t0
        self.postfix = ""
        tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        if enabled and tty:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit.rstrip("s") or unit,
                            file=self.stream)

    def line(self) -> str:
        elapsed = time.monotonic() - self._t0
        done = self.n - self._start_n
        rate = done / elapsed if elapsed > 0 else 0.0
        left = f", about {_fmt_left((self.total - self.n) / rate)} left" if rate > 0 and self.n < self.total else ""
        extra = f", {self.postfix}" if self.postfix else ""
        n = f"{self.n:.0f}" if abs(self.n - round(self.n)) < 1e-9 else f"{self.n:.1f}"
        return f"{self.desc}: {n}/{self.total} {self.unit}, {rate:.2f}/s{left}{extra}"

    def update(self, n: int = 1) -> None:
        self.n += n
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.monotonic()
        if now - self._last >= self.interval or self.n >= self.total - 1e-9:
            self._last = now
            print(self.line(), file=self.stream, flush=True)

    def set_postfix(self, text: str) -> None:
        self.postfix = text
        if self.bar is not None:
            self.bar.set_postfix_str(text)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
