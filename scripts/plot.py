#!/usr/bin/python3
"""Draws the charts of a jointrecon report (eval/report, docs/report.md).

Usage: plot.py SPEC.json OUT_DIR
SPEC is a JSON list of charts: {"type": "line"|"box"|"bar", "out": "charts/x.png", "title",
"xlabel", "ylabel", "series": [{"label", "x", "y"}] | "groups": [{"label", "values"}] |
"bars": [{"label", "value"}], "log_y": bool}. Prints one line per chart drawn: "ok <out>", or
"fail <out> <reason>". Exit 2 when matplotlib is missing.
"""
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # the report says so and shows the data instead
    print("matplotlib missing: %s" % e, file=sys.stderr)
    sys.exit(2)


def finite(v):
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def draw(chart, out_dir):
    fig, ax = plt.subplots(figsize=(6.4, 3.4), dpi=100)
    kind = chart["type"]
    if kind == "line":
        drawn = 0
        for s in chart.get("series", []):
            pts = [(x, y) for x, y in zip(s.get("x", []), s.get("y", [])) if finite(x) and finite(y)]
            if not pts:
                continue
            xs, ys = zip(*pts)
            style = "-" if len(xs) > 1 else "o"
            ax.plot(xs, ys, style, label=s.get("label", ""), linewidth=1.4, markersize=3)
            drawn += 1
        if drawn == 0:
            raise ValueError("no finite data")
        if chart.get("log_y"):
            ax.set_yscale("log")
        if drawn > 1 or chart.get("series", [{}])[0].get("label"):
            ax.legend(fontsize=8, loc="best")
    elif kind == "box":
        groups = [(g["label"], [v for v in g.get("values", []) if finite(v)]) for g in chart["groups"]]
        groups = [g for g in groups if g[1]]
        if not groups:
            raise ValueError("no finite data")
        ax.boxplot([g[1] for g in groups], labels=[g[0] for g in groups], showmeans=True)
        ax.tick_params(axis="x", labelrotation=20, labelsize=8)
    elif kind == "bar":
        bars = [b for b in chart["bars"] if finite(b.get("value"))]
        if not bars:
            raise ValueError("no finite data")
        ax.bar([b["label"] for b in bars], [b["value"] for b in bars], color="#4c72b0")
        ax.tick_params(axis="x", labelrotation=20, labelsize=8)
    else:
        raise ValueError("unknown chart type %s" % kind)
    ax.set_title(chart.get("title", ""), fontsize=10)
    ax.set_xlabel(chart.get("xlabel", ""))
    ax.set_ylabel(chart.get("ylabel", ""))
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, chart["out"])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(sys.argv[1]) as f:
        charts = json.load(f)
    for chart in charts:
        try:
            draw(chart, sys.argv[2])
            print("ok %s" % chart["out"])
        except Exception as e:  # one bad chart must not cost the others
            plt.close("all")
            print("fail %s %s" % (chart.get("out", "?"), str(e).replace("\n", " ")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
