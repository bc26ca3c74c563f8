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
step size serves the state space.

usage: basis_step_sizes.py [--states N] [--seed S]
"""
import argparse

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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    states = np.stack([rng.uniform(0, n - 1, a.states) for n in CORES], axis=1)
    print("| kernel | radius | centres per dimension | features | normalised: mean [min, max] | "
          "traces unnormalised: mean [min, max] | unnormalised: mean [min, max] |")
    print("|---|---|---|---|---|---|---|")
    for name in ("gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"):
        for r in RADII:
            # Per dimension: the kernel at every centre; the 3-D features are their products.
            per_dim = [kernel(name, states[:, d, None] - np.arange(n)[None, :], r) for d, n in enumerate(CORES)]
            active = np.mean([np.mean((k > 1e-12 if name != "gaussian" else k > 0.01).sum(1)) for k in per_dim])
            sums = [k.sum(1) for k in per_dim]
            squares = [(k * k).sum(1) for k in per_dim]
            s1, s2 = np.prod(sums, axis=0), np.prod(squares, axis=0)  # sums over products factorise
            features = np.mean(np.prod([(k > 1e-12).sum(1) for k in per_dim], axis=0))
            cells = []
            for v in (s2 / s1 ** 2, s2 / s1, s2):
                cells.append(f"{v.mean():.3f} [{v.min():.3f}, {v.max():.3f}]")
            print(f"| {name} | {r:g} | {active:.2f} | {features:.0f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
