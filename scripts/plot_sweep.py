#!/usr/bin/env python3
"""Plots a fungraph-bench sweep table: each metric against the swept value, one line per metric
(and per value of any further grid key). Usage: plot_sweep.py SWEEP.csv OUT.png --x KEY
Needs matplotlib (Debian: python3-matplotlib)."""
import argparse
import csv
import math
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--x", required=True, help="the grid key on the x axis")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(args.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or args.x not in rows[0]:
        sys.exit(f"plot_sweep.py: {args.csv} has no column {args.x!r}")
    metrics = [c for c in rows[0] if c.startswith(("task1.", "queries."))]
    others = [c for c in rows[0] if c not in metrics and c not in (args.x, "source")]
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r[o] for o in others), []).append(r)
    for key, grp in sorted(groups.items()):
        grp.sort(key=lambda r: float(r[args.x]))
        xs = [float(r[args.x]) for r in grp]
        for m in metrics:
            ys = [100 * float(r[m]) if r[m] not in ("", None) else math.nan for r in grp]
            if all(math.isnan(y) for y in ys):
                continue
            label = m + ("" if not others else " (" + ", ".join(f"{o}={v}" for o, v in zip(others, key)) + ")")
            ax.plot(xs, ys, marker="o", label=label)
    ax.set_xlabel(args.x)
    ax.set_ylabel("score (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.png)


if __name__ == "__main__":
    main()
