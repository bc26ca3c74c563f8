#!/usr/bin/env python3
"""A model over a slice of its state space, from Python: every state of a grid over two
continuous dimensions (the others held fixed) decided in one batch, then each agent's greedy
command and its best Q-value drawn as maps (matplotlib, PNG).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/q_slice.py models/inwalk_kick.h5 \\
        --x rho --y gamma --fix phi=0 --fix phaseType=0 -o q_slice.png
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fsrl  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("--x", default="rho", help="state dimension along the horizontal axis")
    ap.add_argument("--y", default="gamma", help="state dimension along the vertical axis")
    ap.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                    help="value of another dimension (default: the middle of its range, or 0)")
    ap.add_argument("--points", type=int, default=200, help="grid points per axis")
    ap.add_argument("-o", "--out", default="q_slice.png")
    a = ap.parse_args()

    policy = fsrl.Policy.load(a.model)
    info = policy.inspect()
    dims = info["state"]
    names = [d["name"] for d in dims]
    for n in (a.x, a.y):
        if n not in names or dims[names.index(n)]["kind"] != "continuous":
            ap.error(f"{n} is not a continuous dimension of the model ({', '.join(names)})")
    fixed = {}
    for d in dims:
        fixed[d["name"]] = (d["min"] + d["max"]) / 2 if d["kind"] == "continuous" else 0.0
    for f in a.fix:
        name, _, value = f.partition("=")
        if name not in names:
            ap.error(f"--fix {f}: no dimension {name}")
        fixed[name] = float(value)

    xd, yd = dims[names.index(a.x)], dims[names.index(a.y)]
    xs = np.linspace(xd["min"], xd["max"], a.points)
    ys = np.linspace(yd["min"], yd["max"], a.points)
    gx, gy = np.meshgrid(xs, ys)
    states = np.tile([fixed[n] for n in names], (gx.size, 1))
    states[:, names.index(a.x)] = gx.ravel()
    states[:, names.index(a.y)] = gy.ravel()
    actions, q = policy.decide_batch(states)  # one call, without the GIL

    agents = info["agents"]
    fig, axes = plt.subplots(2, len(agents), figsize=(4.2 * len(agents), 7), squeeze=False)
    offset = 0
    extent = (xs[0], xs[-1], ys[0], ys[-1])
    for k, agent in enumerate(agents):
        n = agent["actions"]
        command = policy.action_values(k)[actions[:, k], 0].reshape(gx.shape)
        best_q = q[:, offset:offset + n].max(axis=1).reshape(gx.shape)
        offset += n
        for row, (values, title, cmap) in enumerate(((command, f"greedy {agent['outputs'][0]} [{agent['output_units'][0]}]", "coolwarm"),
                                                      (best_q, f"max Q of agent {agent['name']}", "viridis"))):
            ax = axes[row][k]
            im = ax.imshow(values, origin="lower", extent=extent, aspect="auto", cmap=cmap)
            fig.colorbar(im, ax=ax)
            ax.set_title(title)
            ax.set_xlabel(f"{a.x} [{xd['unit']}]")
            ax.set_ylabel(f"{a.y} [{yd['unit']}]")
    others = ", ".join(f"{n} = {fixed[n]:g}" for n in names if n not in (a.x, a.y))
    fig.suptitle(f"{a.model}: {gx.size} states in one decide_batch ({others})")
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
