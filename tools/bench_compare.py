#!/usr/bin/env python3
"""Compare two vibrodem_bench JSON runs: per-benchmark ratio of medians, B / A.

    bench_compare.py A.json B.json [--metric ns_per_particle_step] [--filter REGEX]

For every benchmark present in both runs prints the median of the metric in A and B and
B/A (< 1: B is faster for time-like metrics). The metric defaults to ns_per_particle_step
where a benchmark has it and real time otherwise. Medians come from the JSON aggregates,
or are computed from the repetitions when the run kept them. Noise on the shared machine is
±5–40% (docs/performance.md, "The machine"): a ratio inside the two runs' min–max spread is
no change.
"""
import argparse
import math
import re
import sys

sys.path.insert(0, __import__("os").path.dirname(__file__))
from bench_report import load  # noqa: E402


def value(row, metric, which="median"):
    if metric == "auto":
        v = row.stat("ns_per_particle_step", which)
        if v is not None:
            return v, "ns/particle-step"
        t = row.stat("real_time", which)
        return (t * 1e9 if t is not None else None), "ns real"
    v = row.stat(metric, which)
    if metric in ("real_time", "cpu_time") and v is not None:
        return v * 1e9, "ns"
    return v, metric


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--metric", default="auto",
                    help="counter or real_time/cpu_time (default: ns_per_particle_step, else real_time)")
    ap.add_argument("--filter", default="", help="only benchmarks whose name matches this regex")
    args = ap.parse_args()
    _, ra = load(args.a)
    _, rb = load(args.b)
    pat = re.compile(args.filter)
    names = [n for n in ra if n in rb and pat.search(n)]
    if not names:
        print("bench_compare.py: no benchmark in both runs", file=sys.stderr)
        return 1
    width = max(len(n) for n in names)
    print(f"{'benchmark':<{width}}  {'A median':>12}  {'A min-max':>19}  {'B median':>12}  {'B min-max':>19}  {'B/A':>7}  metric")
    ratios = []
    for n in names:
        a, unit = value(ra[n], args.metric)
        b, _ = value(rb[n], args.metric)
        if a is None or b is None:
            continue
        lo_a, _ = value(ra[n], args.metric, "min")
        hi_a, _ = value(ra[n], args.metric, "max")
        lo_b, _ = value(rb[n], args.metric, "min")
        hi_b, _ = value(rb[n], args.metric, "max")
        r = b / a if a else float("nan")
        if a and b:
            ratios.append(r)
        overlap = lo_a is not None and lo_b is not None and hi_a is not None and hi_b is not None \
            and lo_a <= hi_b and lo_b <= hi_a
        spread_a = f"{lo_a:.4g}-{hi_a:.4g}" if lo_a is not None and hi_a is not None else "-"
        spread_b = f"{lo_b:.4g}-{hi_b:.4g}" if lo_b is not None and hi_b is not None else "-"
        print(f"{n:<{width}}  {a:12.4g}  {spread_a:>19}  {b:12.4g}  {spread_b:>19}  {r:7.3f}  {unit}"
              f"{'  (ranges overlap)' if overlap else ''}")
    if ratios:
        geo = math.exp(sum(math.log(r) for r in ratios) / len(ratios))
        print(f"\ngeometric mean of B/A over {len(ratios)} benchmarks: {geo:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
