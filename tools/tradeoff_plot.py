#!/usr/bin/python3
"""Log-log plot of error against cost of a gleb_tradeoff table (tradeoff.csv), Pareto front marked.

usage: tradeoff_plot.py TABLE.csv OUT.png [TITLE [wall|cpu]]
The reference row (error 0) is drawn at the bottom edge; refused and stopped runs are left out
(they are listed in the table).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    title = sys.argv[3] if len(sys.argv) > 3 else ""
    kind = sys.argv[4] if len(sys.argv) > 4 else "wall"
    cost_col = "cpu_per_sim" if kind == "cpu" and "cpu_per_sim" in rows[0] else "wall_per_sim"
    pts = []
    for r in rows:
        if r["status"] != "stable" or not r[cost_col] or not r["err_pct_ptp"]:
            continue
        pts.append((float(r[cost_col]), float(r["err_pct_ptp"]), r))
    if not pts:
        sys.exit("no stable run with an error to plot")
    positive = [e for _, e, _ in pts if e > 0]
    floor = min(positive) / 10 if positive else 1e-6
    fig, ax = plt.subplots(figsize=(6, 4), dpi=90)
    colours = {"window": "C0", "scheme": "C1", "dt": "C2", "integrator": "C3", "beam": "C4",
               "elements": "C5", "base": "k", "reference": "k", "grid": "C7"}
    # A grid's points are labelled with the settings that differ between the rows.
    keys = [k for k in ("scheme", "n", "dt", "integrator", "beam", "elements")
            if len({row[k] for row in rows}) > 1]
    fmt = {"n": "n=%s", "dt": "dt=%s", "elements": "e=%s"}
    seen = set()
    for c, e, r in pts:
        axis = r["axis"]
        label = axis if axis not in seen else None
        seen.add(axis)
        marker = "s" if r["reference"] == "1" else ("D" if r["base"] == "1" else "o")
        ax.scatter(c, max(e, floor), c=colours.get(axis, "C7"), marker=marker, s=28, label=label,
                   zorder=3)
        short = "n=%s" % r["n"] if axis == "window" else {
            "scheme": r["scheme"], "dt": "dt=%s" % r["dt"], "integrator": r["integrator"],
            "beam": r["beam"], "elements": "e=%s" % r["elements"]}.get(axis, axis)
        if axis == "grid" or (axis in ("base", "reference") and any(x["axis"] == "grid"
                                                                    for x in rows)):
            short = " ".join(fmt.get(k, "%s") % r[k] for k in keys)
        ax.annotate(short, (c, max(e, floor)), fontsize=6, xytext=(3, 3),
                    textcoords="offset points")
    # The front of the cost plotted (the table's P column is for the tool's --cost).
    front = []
    for c, e, r in pts:
        if not any(c2 <= c and e2 <= e and (c2 < c or e2 < e) for c2, e2, _ in pts):
            front.append((c, max(e, floor)))
    front.sort()
    if front:
        xs, ys = zip(*front)
        ax.step(xs, ys, where="post", color="r", lw=1, label="Pareto front", zorder=2)
    ax.axhline(0.1, color="grey", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(("CPU" if cost_col == "cpu_per_sim" else "wall") + " s per simulated s")
    ax.set_ylabel("error, % of reference peak-to-peak")
    ax.set_title(title + " (reference drawn at %.2g %%)" % floor, fontsize=9)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
