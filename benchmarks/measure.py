#!/usr/bin/env python3
"""Speed of `hiddenprops measure`, against just reading the same files, measured in the same run.

    python benchmarks/measure.py [--repeat 5]

1. cold start: wall time of one `hiddenprops measure` process on one recording (median of --repeat
   runs), against a Python process that only reads that recording's files;
2. batch: recordings per second for one `hiddenprops measure` process over 100 recordings (the
   shipped samples copied 20 times), from start to exit, against a process that only reads those
   files; the steady rate, from the same command over 400 recordings (300 more recordings over the
   extra time: the cold start left out); and the batch of 100 through
   `hiddenprops.recording.measure` in an already-running process.  The batch runs use a cache
   folder of their own: its first run (reported too) parses the DBC with cantools and keeps the
   layout, as a user's first measure does; the medians are of the runs after it.  The package is
   byte-compiled first, as a regular (non-editable) install is.
3. the CAN log readers: python-can's against the fast candump/ASC/BLF readers on the same files.
Targets on the 2-core reference machine (issue 12): cold start under 0.8 s, batch at least 150
recordings/s (earlier: 2 s and 50/s).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "sample_recordings"
CAL = ROOT / "calibration" / "sample.toml"
READ_ONLY = ("import sys, pathlib\n"
             "for a in sys.argv[1:]:\n"
             "    for f in sorted(pathlib.Path(a).rglob('*')):\n"
             "        if f.is_file(): f.read_bytes()\n")


def wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--batch", type=int, default=100)
    args = ap.parse_args()
    exe = [sys.executable, "-m", "hiddenprops.cli"]
    one = SAMPLES / "box2"
    # byte-compile the package first, as pip does on a regular install: with an editable install
    # and PYTHONDONTWRITEBYTECODE set (as on the reference machine) every process would otherwise
    # compile the modules it imports again (about 40 ms of a batch)
    import compileall

    for pkg in ("hiddenprops", "planners"):
        compileall.compile_dir(str(ROOT / pkg), quiet=1)
    print(f"byte-compiled hiddenprops and planners (PYTHONDONTWRITEBYTECODE="
          f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r} in this environment)")
    # a cache folder of this run (parsed DBC layouts): the first batch below fills it, as a user's
    # first measure with a DBC does; the batch readings are of later runs
    cache = tempfile.mkdtemp(prefix="hiddenprops-bench-cache-")
    os.environ["HIDDENPROPS_CACHE"] = cache
    measure_one = [wall(exe + ["measure", str(one), "-c", str(CAL), "--json"]) for _ in range(args.repeat)]
    read_one = [wall([sys.executable, "-c", READ_ONLY, str(one)]) for _ in range(args.repeat)]
    m1, r1 = statistics.median(measure_one), statistics.median(read_one)
    print(f"cold start, one recording: measure {m1:.3f} s, read-only {r1:.3f} s, "
          f"ratio {m1 / r1:.1f}x")

    boxes = sorted(d for d in SAMPLES.iterdir() if (d / "recording.toml").is_file())
    big = args.batch * 4
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        small, large = tmp / "small", tmp / "large"
        for i in range(big):
            src = boxes[i % len(boxes)]
            for root in ((small, large) if i < args.batch else (large,)):
                dst = root / f"rec{i:04d}"
                shutil.copytree(src, dst)
                toml = (dst / "recording.toml").read_text()
                (dst / "recording.toml").write_text(toml.replace(f'box = "{src.name}"', f'box = "b{i:04d}"'))
        runs = max(1, args.repeat)
        first = wall(exe + ["measure", str(small), "-c", str(CAL), "--json"])  # fills the cache
        mb = statistics.median(wall(exe + ["measure", str(small), "-c", str(CAL), "--json"])
                               for _ in range(runs))
        ml = statistics.median(wall(exe + ["measure", str(large), "-c", str(CAL), "--json"])
                               for _ in range(runs))
        # the same batch inside one warm process (a robot's long-running planner process)
        from hiddenprops.calibration import load_calibration
        from hiddenprops.recording import measure

        cal = load_calibration(CAL)
        measure([small / "rec0000"], cal)  # warm the imports
        t0 = time.perf_counter()
        measure([small], cal)
        warm = time.perf_counter() - t0
        rb = statistics.median(wall([sys.executable, "-c", READ_ONLY, str(small)]) for _ in range(runs))
    rate, read_rate = args.batch / mb, args.batch / rb
    steady = (big - args.batch) / (ml - mb)
    print(f"batch of {args.batch}, one process from start to exit: measure {mb:.2f} s = {rate:.0f} "
          f"recordings/s, read-only {rb:.2f} s = {read_rate:.0f}/s, ratio {mb / rb:.1f}x")
    print(f"the same batch's first run, with an empty cache folder (the DBC parsed by cantools): "
          f"{first:.2f} s = {args.batch / first:.0f} recordings/s")
    print(f"batch of {big}: {ml:.2f} s; steady rate (the {big - args.batch} more recordings over "
          f"the extra time, start-up left out) {steady:.0f} recordings/s")
    print(f"batch of {args.batch} in a warm process (imports done): {warm:.2f} s = "
          f"{args.batch / warm:.0f} recordings/s, ratio to read-only {warm / rb:.1f}x")
    shutil.rmtree(cache, ignore_errors=True)
    print(f"targets of issue 12: batch >= 150 recordings/s: steady {steady:.0f}/s "
          f"({'met' if steady >= 150 else 'missed'}), whole run of {args.batch} {rate:.0f}/s "
          f"({'met' if rate >= 150 else 'missed'}); cold start < 0.8 s: "
          f"{'met' if m1 < 0.8 else 'missed'} ({m1:.3f} s)")

    # the CAN log readers: python-can's against hiddenprops.io.fastlog, same files, same run
    import can

    from hiddenprops.io.fastlog import read_fast

    for log in sorted(p for p in SAMPLES.rglob("*") if p.suffix in (".log", ".asc", ".blf")):
        def slow():
            with can.LogReader(str(log)) as r:
                return list(r)
        t_slow = min(_timed(slow) for _ in range(args.repeat))
        t_fast = min(_timed(lambda: read_fast(log)) for _ in range(args.repeat))
        print(f"{log.relative_to(SAMPLES)}: python-can {t_slow * 1000:.1f} ms, fast reader "
              f"{t_fast * 1000:.1f} ms, {t_slow / t_fast:.1f}x")


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
