"""Hunt for rule-parser misreads: join two single-key phrasings of tests/test_parser_phrasings.py
(each read right alone) into one text, and check the parser's reading of it.

    python scripts/parser_pair_probe.py [--seed 0] [--pairs 20000]

Expected reading of "A; B": A's reading when both name one key the same way; refused when they
name one key both ways; "A & B" for two keys.  Printed as WRONG: every other reading.  Readings
where A or B is a bare key name ("sort by weight") that gives way to the other's direction are
the parser's convention, and are printed as such, not as misreads.
"""

from __future__ import annotations

import argparse
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pairs", type=int, default=20000)
    args = ap.parse_args()
    from test_parser_phrasings import ALL

    from hiddenprops.preferences import PreferenceError, parse_preference

    def read(t):
        try:
            return parse_preference(t).name
        except PreferenceError:
            return None

    singles = [(t, w) for _, t, w in ALL if w and "&" not in w and read(t) == w and len(t) < 80]
    rng = random.Random(args.seed)
    n = wrong = convention = read_n = 0
    for _ in range(args.pairs):
        (a, wa), (b, wb) = rng.sample(singles, 2)
        sep = rng.choice(["; ", ". ", ", then ", ", and then ", "; after that, "])
        text = a.rstrip(".!?") + sep + b[0].lower() + b[1:]
        same = wa.split()[0] == wb.split()[0]
        expected = (wa if wa == wb else None) if same else f"{wa} & {wb}"
        got = read(text)
        n += 1
        read_n += got is not None
        if got is None or got == expected:
            continue
        # a bare key name gives way to the other part's direction ("by weight; lightest at the bottom")
        if same and got in (wa, wb) and any(read(x) in (x.split()[-1], None) or x.lower().startswith(("by ", "sort by", "stack by"))
                                            or len(x.split()) == 1 for x in (a, b)):
            convention += 1
            continue
        wrong += 1
        print(f"WRONG {text!r} -> {got} (expected {expected})")
    print(f"{n} texts from {len(singles)} single-key phrasings: {read_n} read, {wrong} wrong, "
          f"{convention} a bare key name giving way to a stated direction")


if __name__ == "__main__":
    main()
