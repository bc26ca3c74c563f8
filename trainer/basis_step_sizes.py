#!/usr/bin/env python3
"""How a basis setting scales a Sarsa update, without training: for each kernel, support radius
and normalisation of the figure5-factorial experiment, over states drawn uniformly on the kick's
grid (rho 15, gamma 11, phi 13 centres, in units of their spacing), the centres a state activates
per dimension and in all, and the one-step change of Q(s) per unit of alpha * delta from the
state's own trace:
  normalised (Q and traces):      sum(phi_n^2)            phi_n = phi / sum(phi)
  traces-unnormalised (MATLAB):   sum(phi_n * phi) = sum(phi^2) / sum(phi)
  unnormalised:                   sum(phi^2)
A larger change is a larger effective step size; its spread over states is how unevenly one
step size serves the state space. With --factorial, each cell's held-out goal rate and training
area against its effective step size (alpha times the mean change) as a PNG.

usage: basis_step_sizes.py [--states N] [--seed S]
       basis_step_sizes.py --factorial factorial.csv --alpha A -o OUT.png [--title T]
       (A: the scenario's step size, for the cells at alpha 0)
"""
import argparse
import csv
import textwrap

import numpy as np

CORES = (15, 11, 13)  # rho, gamma, phi (inwalk_kick_common.lua)
RADII = (1.0, 1.5, 2.0)


def kernel(name, x, r):
    """The plugins' kernels (plugins/*.c) at distance x [spacings], support radius r."""
    u = np.abs(x) / r
    if name == "gaussian":
        return np.exp(-0.5 * (x / (r / 3)) ** 2)
    if name == "gaussian3sigma":
        return np.where(u < 1, np.exp(-0.5 * (x / (r / 3)) ** 2), 0.0)
    if name == "epanechnikov":
        return np.where(u < 1, 1 - u * u, 0.0)
    if name == "cosine":
        return np.where(u < 1, np.cos(0.5 * np.pi * u), 0.0)
    if name == "triangular":
        return np.where(u < 1, 1 - u, 0.0)
    raise ValueError(name)


def changes(name, r, states):
    """Per state: centres per dimension, features, and the one-step change for each normalisation."""
    per_dim = [kernel(name, states[:, d, None] - np.arange(n)[None, :], r) for d, n in enumerate(CORES)]
    active = np.mean([np.mean((k > 1e-12 if name != "gaussian" else k > 0.01).sum(1)) for k in per_dim])
    s1 = np.prod([k.sum(1) for k in per_dim], axis=0)  # sums over products factorise
    s2 = np.prod([(k * k).sum(1) for k in per_dim], axis=0)
    features = np.mean(np.prod([(k > 1e-12).sum(1) for k in per_dim], axis=0))
    return active, features, {"normalised": s2 / s1 ** 2, "traces-unnormalised": s2 / s1, "unnormalised": s2}


def plot(a, states):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(a.factorial, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["diverged"] == "0"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    marker = {"normalised": "o", "traces-unnormalised": "^", "unnormalised": "s"}
    colour = {"gaussian": "tab:blue", "gaussian3sigma": "tab:cyan", "epanechnikov": "tab:red", "cosine": "tab:orange",
              "triangular": "tab:green"}
    cache = {}
    steps, goals, areas = [], [], []
    for r in rows:
        key = (r["kernel"], float(r["radius"]))
        if key not in cache:
            cache[key] = changes(key[0], key[1], states)[2]
        alpha = float(r["alpha"]) or a.alpha
        step = alpha * cache[key][r["normalisation"]].mean()
        steps.append(step)
        goals.append(float(r["held_out_goal_mean"]))
        areas.append(float(r["auc_distance_error_mean"]))
        for ax, column, scale in ((axes[0], "held_out_goal", 100), (axes[1], "auc_distance_error", 1)):
            ax.errorbar(step, scale * float(r[column + "_mean"]), yerr=scale * float(r[column + "_se"]),
                        fmt=marker[r["normalisation"]], color=colour[r["kernel"]], ms=6, alpha=0.85, capsize=2)
    for ax, label in ((axes[0], "held-out goal rate [%]"), (axes[1], "area under the DistanceError curve")):
        ax.set_xscale("log")
        ax.set_xlabel("effective step size: alpha x mean one-step change of Q per alpha delta")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color=c, marker="o", ls="", label=k) for k, c in colour.items()]
    handles += [plt.Line2D([], [], color="k", marker=m, ls="", label=n) for n, m in marker.items()]
    axes[0].legend(handles=handles, fontsize=8, loc="upper left")
    fig.suptitle("\n".join(textwrap.wrap(a.title or "each cell against its effective step size", 110)), fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    # Spearman's rank correlation over the cells up to the step where larger stops helping.
    steps, goals, areas = map(np.array, (steps, goals, areas))
    below = steps <= a.up_to
    rank = lambda v: np.argsort(np.argsort(v))
    for name, v in (("held-out goal rate", goals), ("area under DistanceError", areas)):
        rho = np.corrcoef(rank(steps[below]), rank(v[below]))[0, 1]
        print(f"{name} against the effective step size, the {below.sum()} cells up to {a.up_to:g}: Spearman {rho:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--factorial")
    ap.add_argument("--alpha", type=float, default=0.1)
    ap.add_argument("-o", "--out")
    ap.add_argument("--title", default="")
    ap.add_argument("--up-to", type=float, default=0.5, help="--factorial: the rank correlation up to this step")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    states = np.stack([rng.uniform(0, n - 1, a.states) for n in CORES], axis=1)
    if a.factorial:
        plot(a, states)
        return
    print("| kernel | radius | centres per dimension | features | normalised: mean [min, max] | "
          "traces unnormalised: mean [min, max] | unnormalised: mean [min, max] |")
    print("|---|---|---|---|---|---|---|")
    for name in ("gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"):
        for r in RADII:
            # Per dimension: the kernel at every centre; the 3-D features are their products.
            active, features, change = changes(name, r, states)
            cells = [f"{v.mean():.3f} [{v.min():.3f}, {v.max():.3f}]" for v in change.values()]
            print(f"| {name} | {r:g} | {active:.2f} | {features:.0f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
