#!/usr/bin/env python3
"""Per (preference, box count) cell: an evaluation's success-scaled score against the paper's
fine-tuned Mistral-7B and against another evaluation (issue 10's cell targets).

    python scripts/compare_cells.py runs/eval/ft-200 --against runs/eval/pt-200

Each folder is the --out of a `hiddenprops evaluate` run.  A cell's success-scaled score is the
mean over its episodes of success x relative preference score (0 for a failed episode), as in
`hiddenprops evaluate`'s table.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

#: the paper's Table, fine-tuned Mistral-7B, success-scaled score per preference and box count
PAPER_FT_7B = {
    "footprint": {3: 0.70, 4: 0.50, 5: 0.52, 6: 0.29},
    "size": {3: 0.74, 4: 0.68, 5: 0.53, 6: 0.35},
    "weight": {3: 0.85, 4: 0.64, 5: 0.42, 6: 0.19},
    "weight & size": {3: 1.00, 4: 0.78, 5: 0.46, 6: 0.28},
    "weight & stability": {3: 0.76, 4: 0.71, 5: 0.59, 6: 0.30},
}


def cells(folder: Path) -> dict[tuple[str, int], float]:
    acc: dict[tuple[str, int], list[float]] = defaultdict(list)
    for line in (folder / "episodes.jsonl").read_text().splitlines():
        e = json.loads(line)
        acc[(e["preference"], e["boxes"])].append((e["relative_score"] or 0.0) * bool(e["success"]))
    return {k: sum(v) / len(v) for k, v in acc.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--against", type=Path, default=None)
    args = ap.parse_args()
    mine = cells(args.run)
    other = cells(args.against) if args.against else {}
    at_paper = above_other = n = 0
    print("| preference | K | this run | paper FT 7B | " + ("other run |" if other else ""))
    print("|---|---|---|---|" + ("---|" if other else ""))
    for pref, row in PAPER_FT_7B.items():
        for k, paper in row.items():
            if (pref, k) not in mine:
                continue
            n += 1
            v = mine[(pref, k)]
            at_paper += v >= paper - 1e-9
            cols = [pref, str(k), f"{v:.2f}", f"{paper:.2f}"]
            if other:
                o = other.get((pref, k), 0.0)
                above_other += v > o + 1e-9
                cols.append(f"{o:.2f}")
            print("| " + " | ".join(cols) + " |")
    print(f"\nat or above the paper's fine-tuned 7B in {at_paper} of {n} cells"
          + (f"; above {args.against} in {above_other} of {n}" if other else ""))


if __name__ == "__main__":
    main()
