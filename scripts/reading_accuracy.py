"""How well llm-sort and the rule parser read preferences they have not seen.

Three sets: the generator's held-out phrasings (held-out templates and held-out words, and mixed
preferences of two and three keys: :func:`hiddenprops.sim.readings.heldout_cases`), and the
phrasings written by hand in tests/test_parser_phrasings.py (readable ones; their wording is apart
from the generator), and tests/data/outside_lexicon.json (40 phrasings written outside the parser's
lexicon, with their meaning).  For each phenomenon: how many the rule parser reads right, refuses and
misreads; how many the model reads right alone; and what llm-sort does with the text, with every
default (parser first, spelling mended, the reading check, ``min_p``; or the ``--min-p`` given):
right, refused, wrong.

    python scripts/reading_accuracy.py [--adapter DIR] [--min-p P] [--mixed 200] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--adapter", default=None)
    ap.add_argument("--model", default=None)
    ap.add_argument("--min-p", type=float, default=None, help="llm-sort's min_p (default: the planner's)")
    ap.add_argument("--mixed", type=int, default=200)
    ap.add_argument("--json", default=None)
    ap.add_argument("--only", default=None, help="only the sets whose name contains this")
    args = ap.parse_args()

    from test_parser_phrasings import CASES, EXACT

    from hiddenprops.preferences import PreferenceError, parse_preference
    from hiddenprops.sim.readings import heldout_cases
    from planners.llm_sort import LLMSortPlanner, ReadingRefused

    outside = json.loads((ROOT / "tests" / "data" / "outside_lexicon.json").read_text())
    dev4 = json.loads((ROOT / "tests" / "data" / "dev_phrasings_4.json").read_text())
    sets = {"generator, held out": heldout_cases(args.mixed),
            "hand-written": [(ph, t, w) for ph, cases in CASES.items() for t, w in cases if w is not None],
            # the later sessions' groups of exact cases (their readable ones): code, lists from the top ...
            "hand-written, sessions 14-19": [(ph, t, w) for ph, cases in EXACT.items() for t, w in cases if w is not None],
            "outside the lexicon": [("outside the lexicon", c["text"], c["preference"]) for c in outside],
            "dev 4": [("dev 4", c["text"], c["preference"]) for c in dev4]}
    # the blind sets, each written by someone who had not read the grammar: fresh, fresh 2, ...
    for path in sorted((ROOT / "tests" / "data").glob("fresh_phrasings*.json"),
                       key=lambda p: int(p.stem.rsplit("_", 1)[-1]) if p.stem[-1].isdigit() else 1):
        name = "fresh" if not path.stem[-1].isdigit() else f"fresh {path.stem.rsplit('_', 1)[-1]}"
        sets[name] = [(name, c["text"], c["preference"]) for c in json.loads(path.read_text())]
    if args.only:
        sets = {k: v for k, v in sets.items() if args.only in k}
    t0 = time.perf_counter()
    planner = LLMSortPlanner(model=args.model, adapter=args.adapter, min_p=0.0)
    load_s = time.perf_counter() - t0
    # llm-sort as a user runs it, on the same loaded model
    llm_sort = LLMSortPlanner(model=args.model, adapter=args.adapter, min_p=args.min_p,
                              loaded=(planner.model, planner.tokenizer, planner.device))
    rows, times = [], []
    for set_name, cases in sets.items():
        for phenomenon, text, want in cases:
            try:
                parsed = parse_preference(text).name
            except PreferenceError:
                parsed = None
            t = time.perf_counter()
            name, p = planner.read_text(text)
            times.append(time.perf_counter() - t)
            try:
                decided, _, by = llm_sort.read(text)
            except ReadingRefused:
                decided, by = None, None
            rows.append({"set": set_name, "phenomenon": phenomenon, "text": text, "want": want,
                         "parser": parsed, "model": name, "p": round(p, 4), "llm-sort": decided, "by": by})
    table = defaultdict(lambda: defaultdict(int))
    for r in rows:
        c = table[(r["set"], r["phenomenon"])]
        c["n"] += 1
        c["parser right"] += r["parser"] == r["want"]
        c["parser refused"] += r["parser"] is None
        c["parser wrong"] += r["parser"] not in (None, r["want"])
        c["model right"] += r["model"] == r["want"]
        c["llm-sort right"] += r["llm-sort"] == r["want"]
        c["llm-sort refused"] += r["llm-sort"] is None
        c["llm-sort wrong"] += r["llm-sort"] not in (None, r["want"])
    cols = ["n", "parser right", "parser refused", "parser wrong", "model right", "llm-sort right",
            "llm-sort refused", "llm-sort wrong"]
    print(f"| set | phenomenon | {' | '.join(cols)} |")
    print("|" + "---|" * (len(cols) + 2))
    totals = defaultdict(lambda: defaultdict(int))
    for (s, ph), c in sorted(table.items()):
        print(f"| {s} | {ph} | " + " | ".join(str(c[k]) for k in cols) + " |")
        for k in cols:
            totals[s][k] += c[k]
    for s, c in totals.items():
        print(f"| {s} | **all** | " + " | ".join(str(c[k]) for k in cols) + " |")
        print(f"{s}: parser {c['parser right'] / c['n']:.3f} right, {c['parser wrong'] / c['n']:.3f} wrong; "
              f"model alone {c['model right'] / c['n']:.3f} right; llm-sort (min_p {llm_sort.min_p}) "
              f"{c['llm-sort right'] / c['n']:.3f} right, {c['llm-sort wrong'] / c['n']:.3f} wrong",
              file=sys.stderr)
    print(f"load {load_s:.1f} s, mean reading {sum(times) / len(times):.3f} s over {len(times)} texts",
          file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
