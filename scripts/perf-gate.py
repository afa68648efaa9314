#!/usr/bin/python3
"""Performance gate of the nightly (issue 9): compares the fps counter of every benchmark of two
Google Benchmark JSON files (e.g. results/perf/bench_pipeline.json and tonight's run) and exits 1
when one is slower than the baseline by more than the relative tolerance.

usage: scripts/perf-gate.py BASE.json NEW.json [--tolerance 0.3] [--counter fps]

Benchmarks are paired by name; one missing from NEW is a regression, a new one is listed.
A higher counter is better (fps). The machine is shared and noisy: the default tolerance is 30%,
and a baseline is only meaningful from the same machine kind (its context is printed).
"""
import argparse
import json
import sys


def load(path):
    try:
        with open(path) as f:
            d = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"perf-gate: {path}: cannot read a Google Benchmark JSON file ({e})")
    if "benchmarks" not in d:
        sys.exit(f"perf-gate: {path}: no 'benchmarks' array (not a --benchmark_out JSON file)")
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--tolerance", type=float, default=0.3, help="relative (default 0.3)")
    ap.add_argument("--counter", default="fps")
    a = ap.parse_args()
    base, new = load(a.base), load(a.new)
    for name, d in (("base", base), ("new", new)):
        c = d.get("context", {})
        print(f"{name}: {c.get('date', '?')} {c.get('host_name', '?')} "
              f"{c.get('num_cpus', '?')} cpus, load {c.get('load_avg', '?')}")
    b = {x["name"]: x for x in base["benchmarks"] if a.counter in x}
    n = {x["name"]: x for x in new["benchmarks"] if a.counter in x}
    regressions = 0
    print(f"{'verdict':10} {a.counter:>8} {'base':>8} {'new':>8} {'ratio':>6}  benchmark")
    for name, bx in b.items():
        if name not in n:
            print(f"{'MISSING':10} {'':>8} {bx[a.counter]:8.2f} {'-':>8} {'-':>6}  {name}")
            regressions += 1
            continue
        bv, nv = bx[a.counter], n[name][a.counter]
        ratio = nv / bv if bv > 0 else float("inf")
        verdict = "same"
        if ratio < 1.0 - a.tolerance:
            verdict = "SLOWER"
            regressions += 1
        elif ratio > 1.0 + a.tolerance:
            verdict = "faster"
        label = n[name].get("label", "")
        print(f"{verdict:10} {'':>8} {bv:8.2f} {nv:8.2f} {ratio:6.2f}  {name} {label}")
    for name in n:
        if name not in b:
            print(f"{'new':10} {'':>8} {'-':>8} {n[name][a.counter]:8.2f} {'-':>6}  {name}")
    print(f"{len(b)} baseline benchmarks, {regressions} beyond the {a.tolerance:.0%} tolerance")
    return 1 if regressions else 0


if __name__ == "__main__":
    sys.exit(main())
