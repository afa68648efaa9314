#!/usr/bin/python3
"""Performance gate of the nightly (issue 9): compares the fps counter of every benchmark of two
Google Benchmark JSON files (e.g. results/perf/bench_pipeline.json and tonight's run) and exits 1
when one is slower than the baseline by more than the relative tolerance.

usage: scripts/perf-gate.py BASE.json NEW.json [--tolerance 0.3] [--counter fps]

Benchmarks are paired by name; one missing from NEW is a regression, a new one is listed.
A higher counter is better (fps). The machine is shared and noisy: the default tolerance is 30%,
and a baseline is only meaningful from the same machine kind (its context is printed).
When both benchmarks of a pair carry a host_probe_ms counter of the same host_probe_version
(bench_pipeline measures one around each benchmark: src/core/host_probe.h), NEW's counter is
scaled by new_probe / base_probe before the test, so a slower host is not read as slower code
(docs/batch.md, "Host speed"); --no-host-scaling compares the raw counters.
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
    ap.add_argument("--no-host-scaling", action="store_true",
                    help="compare raw counters, not scaled by the host probes")
    a = ap.parse_args()
    base, new = load(a.base), load(a.new)
    for name, d in (("base", base), ("new", new)):
        c = d.get("context", {})
        print(f"{name}: {c.get('date', '?')} {c.get('host_name', '?')} "
              f"{c.get('num_cpus', '?')} cpus, load {c.get('load_avg', '?')}")
    b = {x["name"]: x for x in base["benchmarks"] if a.counter in x}
    n = {x["name"]: x for x in new["benchmarks"] if a.counter in x}
    regressions = 0
    scaled_pairs = 0

    def host_scale(bx, nx):
        """new_probe / base_probe, or None when the pair cannot be scaled."""
        if a.no_host_scaling:
            return None
        pb, pn = bx.get("host_probe_ms"), nx.get("host_probe_ms")
        if not pb or not pn or pb <= 0 or pn <= 0:
            return None
        if bx.get("host_probe_version") != nx.get("host_probe_version"):
            return None
        return pn / pb

    print(f"{'verdict':10} {a.counter:>8} {'base':>8} {'new':>8} {'ratio':>6} {'host':>5}  benchmark")
    for name, bx in b.items():
        if name not in n:
            print(f"{'MISSING':10} {'':>8} {bx[a.counter]:8.2f} {'-':>8} {'-':>6} {'-':>5}  {name}")
            regressions += 1
            continue
        bv, nv = bx[a.counter], n[name][a.counter]
        scale = host_scale(bx, n[name])
        if scale is not None:
            scaled_pairs += 1
        ratio = (nv * (scale or 1.0)) / bv if bv > 0 else float("inf")
        verdict = "same"
        if ratio < 1.0 - a.tolerance:
            verdict = "SLOWER"
            regressions += 1
        elif ratio > 1.0 + a.tolerance:
            verdict = "faster"
        label = n[name].get("label", "")
        host = f"{scale:5.2f}" if scale is not None else f"{'-':>5}"
        print(f"{verdict:10} {'':>8} {bv:8.2f} {nv:8.2f} {ratio:6.2f} {host}  {name} {label}")
    for name in n:
        if name not in b:
            print(f"{'new':10} {'':>8} {'-':>8} {n[name][a.counter]:8.2f} {'-':>6}  {name}")
    if scaled_pairs:
        print(f"ratio = new x host / base for the {scaled_pairs} pairs with host probes "
              "(host = new host_probe_ms / base host_probe_ms)")
    print(f"{len(b)} baseline benchmarks, {regressions} beyond the {a.tolerance:.0%} tolerance")
    return 1 if regressions else 0


if __name__ == "__main__":
    sys.exit(main())
