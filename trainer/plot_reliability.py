#!/usr/bin/env python3
"""Held-out goal rate of every trial per condition as a PNG (a strip of points per condition,
its median and 10th/90th percentiles marked), with the oracle's ceiling as a line.

usage: plot_reliability.py -o OUT.png [--title T] reliability.csv
(the csv of `fsrl-train experiment kick-reliability`: condition,trial,seed,goal,distance_error,
angle_error; the row of condition "oracle" is the ceiling)
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-o", "--out", required=True)
    p.add_argument("--title", default="")
    p.add_argument("csv")
    a = p.parse_args()
    groups, oracle = {}, None
    with open(a.csv, newline="") as f:
        for row in csv.DictReader(f):
            if row["condition"] == "oracle":
                oracle = float(row["goal"])
            else:
                groups.setdefault(row["condition"], []).append(float(row["goal"]))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    rng = np.random.default_rng(0)  # horizontal jitter only, fixed
    for i, (name, goals) in enumerate(groups.items()):
        g = np.array(goals)
        ax.scatter(i + rng.uniform(-0.12, 0.12, g.size), 100 * g, s=18, alpha=0.8, label=None)
        for q, style in ((50, "-"), (10, ":"), (90, ":")):
            ax.hlines(100 * np.percentile(g, q), i - 0.25, i + 0.25, colors="k", linestyles=style)
        ax.text(i + 0.28, 100 * np.median(g), f"median {100 * np.median(g):.0f} %", va="center", fontsize=9)
    if oracle is not None:
        ax.axhline(100 * oracle, color="tab:green", linestyle="--", label=f"oracle {100 * oracle:.0f} %")
        ax.legend(loc="lower right")
    ax.set_xticks(range(len(groups)), list(groups))
    ax.set_xlim(-0.5, len(groups) - 0.2)
    ax.set_ylim(0, 100)
    ax.set_ylabel("goal rate on held-out starts [%]")
    ax.set_title(a.title or "held-out goal rate per trial")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
