#!/usr/bin/env python3
"""Latency per planning decision, with a baseline measured in the same run.

    python benchmarks/plan.py [--llm-decisions 3] [--no-llm]

rule-based: one offline decision at 3-8 boxes (weight & stability, random boxes), against the
trivial baseline of sorting the boxes by their first key.  Target: < 5 ms at 6 boxes.
prompt-tuned SmolLM2 on the CPU: one offline 3-box decision (greedy decoding, stopped once the plan
is complete), against one forward pass over the same prompt.  Target: < 5 s per decision (the
paper's figure for a 24B model on two GPUs).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hiddenprops.preferences import parse_preference, sort_p  # noqa: E402
from hiddenprops.records import BoxObservation, PlanRequest  # noqa: E402


def boxes(k: int, seed: int) -> list[BoxObservation]:
    rng = random.Random(seed)
    return [BoxObservation(f"box{i + 1}", weight_kg=rng.uniform(0.1, 5), stability=rng.random(),
                           size_m=(rng.uniform(.1, .5), rng.uniform(.1, .5), rng.uniform(.1, .5)))
            for i in range(k)]


def timed(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--llm-decisions", type=int, default=3)
    ap.add_argument("--no-llm", action="store_true")
    args = ap.parse_args()
    from planners.rule_based import RuleBasedPlanner

    pref = parse_preference("weight & stability")
    planner = RuleBasedPlanner()
    print("rule-based, one offline decision (median):")
    for k in range(3, 9):
        bs = boxes(k, k)
        table = {b.box: b for b in bs}
        req = PlanRequest(bs, [], pref)
        repeat = 20 if k <= 6 else 3
        t = timed(lambda: planner.plan(req), repeat)
        base = timed(lambda: sort_p(list(table), pref.parts[0], table), 200)
        note = f"  (target < 5 ms: {'ok' if t < 5e-3 else 'MISSED'})" if k == 6 else ""
        print(f"  {k} boxes: {t * 1e3:8.2f} ms   sort baseline {base * 1e6:6.1f} us   ratio {t / base:8.0f}x{note}")
    if args.no_llm:
        return
    import torch

    from hiddenprops.planning import get_planner
    from planners.llm import _render
    from hiddenprops.prompt import messages

    t0 = time.perf_counter()
    llm = get_planner("prompt-tuned", device="cpu")
    load = time.perf_counter() - t0
    bs = boxes(3, 0)
    req = PlanRequest(bs, [], parse_preference("heaviest at the bottom"))
    enc = llm.tokenizer(_render(llm.tokenizer, messages(bs, [], "heaviest at the bottom")),
                        return_tensors="pt", add_special_tokens=False)

    def forward():
        with torch.no_grad():
            llm.model(**enc)

    forward()
    base = timed(forward, 5)
    results = []
    for _ in range(args.llm_decisions):
        calls = llm.generate_calls
        t0 = time.perf_counter()
        try:
            llm.plan(req)
            ok = "parsed"
        except Exception as exc:  # the retry path counts as a decision too
            ok = type(exc).__name__
        results.append((time.perf_counter() - t0, llm.generate_calls - calls, ok))
    t = statistics.median(r[0] for r in results)
    print(f"prompt-tuned SmolLM2-135M on CPU ({torch.get_num_threads()} threads): load {load:.1f} s; "
          f"prompt {enc['input_ids'].shape[1]} tokens")
    print(f"  per decision {t:.2f} s (generate calls {[r[1] for r in results]}, {[r[2] for r in results]})"
          f"   forward-pass baseline {base * 1e3:.0f} ms   ratio {t / base:.0f}x"
          f"  (target < 5 s: {'ok' if t < 5 else 'MISSED'})")


if __name__ == "__main__":
    main()
