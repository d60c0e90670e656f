#!/usr/bin/env python3
"""Latency per planning decision, with baselines measured in the same run.

    python benchmarks/plan.py [--decisions 5] [--no-llm] [--fresh-cache]

rule-based: one offline decision at 3-8 boxes (weight & stability, random boxes), against the
trivial baseline of sorting the boxes by their first key.  Target: < 5 ms at 6 boxes.

prompt-tuned SmolLM2-135M on the CPU, constrained decoding (the default):
- prompt tokens at 3 and 6 boxes, the paper's prompt format against the compact one;
- load time: cached (the de-quantised GGUF weights in the user's cache folder; target < 5 s) and,
  with --fresh-cache, the first load that fills the cache;
- per decision at 3 and 6 boxes, offline (empty stack) and online (one reveal after another, so
  the prompt prefix is reused), against one forward pass over the same prompt in the same run.
  Target: <= 0.3 s per decision at 6 boxes;
- bfloat16 against float32 (only where the CPU has bf16 instructions): time per decision and
  whether the decisions are the same on a fixed set of prompts.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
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


def rule_based() -> None:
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


def online_requests(bs, text):
    hidden = [BoxObservation(b.box, None, None, None, b.size_m) for b in bs]
    view = list(hidden)
    for i, b in enumerate(bs):
        view[i] = b
        yield list(view)


def llm(args) -> None:
    import torch

    from hiddenprops.planning import get_planner
    from hiddenprops.prompt import messages
    from planners.llm import _render
    from planners.runtime import cpu_supports_bf16

    text = "heaviest at the bottom"
    if args.fresh_cache:
        os.environ["HIDDENPROPS_CACHE"] = tempfile.mkdtemp(prefix="hp-cache-")
        t0 = time.perf_counter()
        get_planner("prompt-tuned", device="cpu")
        print(f"first load (de-quantise the GGUF file, fill the cache): {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    p = get_planner("prompt-tuned", device="cpu")
    load = time.perf_counter() - t0
    print(f"prompt-tuned SmolLM2-135M, CPU ({torch.get_num_threads()} threads), {p.model.dtype}, "
          f"bf16 instructions: {cpu_supports_bf16()}")
    print(f"  cached load {load:.2f} s  (target < 5 s: {'ok' if load < 5 else 'MISSED'})")

    print("  prompt tokens (offline, empty stack; with the worked example):")
    for k in (3, 6):
        bs = boxes(k, k)
        n = {fmt: len(p.tokenizer(_render(p.tokenizer, messages(bs, [], text, False, True, fmt)),
                                  add_special_tokens=False)["input_ids"]) for fmt in ("paper", "compact")}
        print(f"    {k} boxes: paper format {n['paper']}, compact {n['compact']} "
              f"({n['compact'] / n['paper']:.2f}x)")

    def forward_baseline(req):
        enc = p.tokenizer(_render(p.tokenizer, p.chat(req)), return_tensors="pt", add_special_tokens=False)
        with torch.inference_mode():
            p.model(**enc)
        return timed(lambda: p.model(**enc), 3), enc["input_ids"].shape[1]

    print("  per decision (median), constrained greedy decoding:")
    for k in (3, 6):
        sets = [boxes(k, 100 * r + k) for r in range(args.decisions + 1)]
        reqs = [PlanRequest(bs, [], None, preference_text=text) for bs in sets]
        p.plan(reqs[0])
        cold, warm, forwards = [], [], []
        for req in reqs[1:]:
            p._prefix.reset()  # nothing cached: the whole prompt is computed
            t0 = time.perf_counter()
            plan = p.plan(req)
            cold.append(time.perf_counter() - t0)
        for prev, req in zip(reqs, reqs[1:]):
            p.plan(prev)  # another box table before: the fixed part of the prompt is cached
            t0 = time.perf_counter()
            plan = p.plan(req)
            warm.append(time.perf_counter() - t0)
            forwards.append(p.last_decode["forwards"])
        reused = p.last_decode["reused_tokens"]
        with torch.inference_mode():
            base, ntok = forward_baseline(reqs[-1])
        online = []
        with torch.inference_mode():
            for bs in sets[:max(1, args.decisions // 2)]:
                for view in online_requests(bs, text):
                    t0 = time.perf_counter()
                    p.plan(PlanRequest(view, [], None, online=True, preference_text=text))
                    online.append(time.perf_counter() - t0)
        t, tc, to = statistics.median(warm), statistics.median(cold), statistics.median(online)
        note = f"  (target <= 0.3 s: {'ok' if t <= 0.3 else 'MISSED'})" if k == 6 else ""
        print(f"    {k} boxes offline: {t:.3f} s with the fixed {reused} tokens cached, {tc:.3f} s cold "
              f"({forwards[0]} scored steps)   forward pass over the whole {ntok}-token prompt "
              f"{base:.3f} s   ratio {t / base:.2f}x{note}")
        print(f"      e.g. {plan.raw!r}")
        print(f"    {k} boxes online, one decision per reveal: median {to:.3f} s, max {max(online):.3f} s")

    if cpu_supports_bf16() and not args.no_compare:
        f32 = get_planner("prompt-tuned", device="cpu", dtype="float32")
        same, n, t16, t32 = 0, 0, [], []
        for k in (3, 4, 5, 6):
            for seed in range(3):
                for pref in ("heaviest at the bottom", "most stable at the bottom", "weight & size"):
                    req = PlanRequest(boxes(k, 1000 * k + seed), [], None, preference_text=pref)
                    t0 = time.perf_counter()
                    a = p.plan(req).raw
                    t16.append(time.perf_counter() - t0)
                    t0 = time.perf_counter()
                    b = f32.plan(req).raw
                    t32.append(time.perf_counter() - t0)
                    same += a == b
                    n += 1
        print(f"  bfloat16 vs float32 on {n} fixed prompts (3-6 boxes): same decision in {same}/{n}; "
              f"median per decision {statistics.median(t16):.3f} s vs {statistics.median(t32):.3f} s "
              f"({statistics.median(t32) / statistics.median(t16):.2f}x)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decisions", type=int, default=5)
    ap.add_argument("--no-llm", action="store_true")
    ap.add_argument("--no-compare", action="store_true", help="skip bfloat16 vs float32")
    ap.add_argument("--fresh-cache", action="store_true", help="also time the first, uncached load")
    args = ap.parse_args()
    rule_based()
    if not args.no_llm:
        llm(args)


if __name__ == "__main__":
    main()
