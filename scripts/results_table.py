#!/usr/bin/env python3
"""Combine evaluation folders into one table (laid out like the paper's) and one figure.

    python scripts/results_table.py eval/rule-based eval/prompt-tuned eval/fine-tuned \
        --boxes 3-6 --plot docs/results_preferences.png

Each folder is the --out of a `hiddenprops evaluate` run; its planner name comes from config.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hiddenprops.sim.cli import parse_box_counts  # noqa: E402
from hiddenprops.sim.evaluate import load_summary, markdown_table, plot  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--boxes", default="3-6")
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args()
    summaries = {}
    for folder in args.folders:
        cfg = json.loads((folder / "config.json").read_text())
        name = cfg["planner"] + (f" ({folder.name})" if cfg["planner"] in summaries else "")
        summaries[name] = load_summary(folder)
    print(markdown_table(summaries, parse_box_counts(args.boxes)))
    if args.plot:
        plot(summaries, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
