#!/usr/bin/env python3
"""Heat maps of a basis factorial (fsrl-train experiment figure5-factorial): one panel per
figure (held-out goal rate, area under the DistanceError curve, final DistanceError), kernels
down, support radius x normalisation across, each cell's mean written in it.

usage: plot_factorial.py -o OUT.png [--title T] factorial.csv
(each (kernel, radius, normalisation) at the scenario's step size, alpha 0 in the csv; a cell
whose learning diverged is marked "div.")
"""
import argparse
import csv
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PANELS = (  # column, title, percent, higher is better
    ("held_out_goal", "held-out goal rate [%]", True, True),
    ("auc_distance_error", "area under the DistanceError curve", False, False),
    ("final_distance_error", "DistanceError, last tenth of training", False, False),
)
SHORT = {"normalised": "norm.", "traces-unnormalised": "traces raw", "unnormalised": "raw"}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-o", "--out", required=True)
    p.add_argument("--title", default="")
    p.add_argument("csv")
    a = p.parse_args()
    with open(a.csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if float(r["alpha"]) == 0]
    kernels = list(dict.fromkeys(r["kernel"] for r in rows))
    columns = list(dict.fromkeys((r["normalisation"], float(r["radius"])) for r in rows))
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(1.0 * len(columns) + 2.5, 2.2 * len(PANELS) + 1.2))
    for ax, (name, title, percent, higher) in zip(axes, PANELS):
        m = np.full((len(kernels), len(columns)), np.nan)
        for r in rows:
            if r.get("diverged") == "1":
                continue
            m[kernels.index(r["kernel"]), columns.index((r["normalisation"], float(r["radius"])))] = float(
                r[name + "_mean"]
            )
        shown = 100 * m if percent else m
        im = ax.imshow(shown, cmap="viridis" if higher else "viridis_r", aspect="auto")
        for i in range(len(kernels)):
            for j in range(len(columns)):
                v = shown[i, j]
                if not np.isfinite(v):
                    ax.text(j, i, "div.", ha="center", va="center", fontsize=7, color="tab:red")
                else:
                    lo, hi = np.nanmin(shown), np.nanmax(shown)
                    light = (v - lo) / (hi - lo + 1e-12) < 0.5 if higher else (v - lo) / (hi - lo + 1e-12) > 0.5
                    ax.text(j, i, f"{v:.0f}" if percent else f"{v:.2f}", ha="center", va="center", fontsize=8,
                            color="white" if light else "black")
        ax.set_yticks(range(len(kernels)), kernels)
        ax.set_xticks(range(len(columns)), [f"{SHORT.get(n, n)}\nr {r:g}" for n, r in columns], fontsize=8)
        ax.set_title(title + (" (higher is better)" if higher else " (lower is better)"), fontsize=10)
        fig.colorbar(im, ax=ax, fraction=0.025, pad=0.01)
    fig.suptitle("\n".join(textwrap.wrap(a.title or "basis factorial", 90)), fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
