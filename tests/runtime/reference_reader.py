#!/usr/bin/env python3
"""An independent reader of fsrl model files, written from docs/model-format.md with only h5py
and numpy. It computes Q-values and greedy actions densely (equation 2 over every feature) and
checks that `fsrl-runtime decide --q` prints the same, for every kernel and both normalisations,
and for a version 2 model whose agents observe different dimensions.

Invariant: |Q_runtime - Q_reference| <= 1e-5 * max(1, |Q_reference|); equal greedy actions
except where two Q-values tie within that tolerance."""
import argparse
import json
import os
import subprocess
import sys

import h5py
import numpy as np

KERNELS = {
    "gaussian": (lambda x, s, w: np.exp(-0.5 * x * x / (s * s)), lambda s, w: np.inf),
    "gaussian3sigma": (lambda x, s, w: np.where(np.abs(x) < 3 * s, np.exp(-0.5 * x * x / (s * s)), 0.0),
                       lambda s, w: 3 * s),
    "epanechnikov": (lambda x, s, w: np.where(np.abs(x) < w / 2, 1 - (x / (w / 2)) ** 2, 0.0),
                     lambda s, w: w / 2),
    "cosine": (lambda x, s, w: np.where(np.abs(x) < w / 2, np.cos(np.pi / 2 * x / (w / 2)), 0.0),
               lambda s, w: w / 2),
    "triangular": (lambda x, s, w: np.where(np.abs(x) < w / 2, 1 - np.abs(x) / (w / 2), 0.0),
                   lambda s, w: w / 2),
    "box": (lambda x, s, w: np.where(np.abs(x) < 0.5 + 1e-9, 1.0, 0.0), lambda s, w: 0.5 + 2e-9),
}


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def load(path):
    f = h5py.File(path, "r")
    version = int(f.attrs["schema_version"])
    assert text(f.attrs["schema"]) == "fsrl.policy" and version in (1, 2)
    st = f["state"]
    dims = [dict(name=text(n), kind=text(k), lo=float(a), hi=float(b), count=int(c))
            for n, k, a, b, c in zip(st["name"][()], st["kind"][()], st["min"][()], st["max"][()],
                                     st["count"][()])]
    basis = f["basis"].attrs
    model = dict(dims=dims, kernel=text(basis["kernel"]), sigma=float(basis["sigma"]),
                 width=float(basis["width"]), normalised=int(basis["normalised"]) == 1, agents=[])
    for k in range(len(f["agents"])):
        g = f["agents"][str(k)]
        # Version 2: the names of the dimensions the agent observes; version 1: all of them.
        names = [text(n) for n in g["observes"][()]] if version == 2 else [d["name"] for d in dims]
        observes = [i for i, d in enumerate(dims) if d["name"] in names]
        model["agents"].append(dict(name=text(g.attrs["name"]), values=g["action_values"][()],
                                    weights=g["weights"][()].astype(np.float64), observes=observes))
    return model


def features(model, state, observes):
    """The full feature vector over the dimensions `observes`: row-major product over them, the
    last fastest. Every value of the state must be valid, observed or not."""
    kernel, _ = KERNELS[model["kernel"]]
    phi = np.ones(1)
    for i, (d, s) in enumerate(zip(model["dims"], state)):
        if not np.isfinite(s):
            raise ValueError("a NaN or infinite state is invalid")
        if d["kind"] == "discrete":
            if s != int(s) or not 0 <= s < d["count"]:
                raise ValueError(f"discrete value {s} not in 0..{d['count'] - 1}")
            if i not in observes:
                continue
            one = np.zeros(d["count"])
            one[int(s)] = 1.0
        elif i not in observes:
            continue
        else:
            # The position in units of the spacing, exactly as docs/model-format.md gives it.
            u = (np.clip(s, d["lo"], d["hi"]) - d["lo"]) * (1.0 / ((d["hi"] - d["lo"]) / (d["count"] - 1)))
            x = u - np.arange(d["count"])
            one = kernel(x, model["sigma"], model["width"])
            if model["normalised"]:
                one = one / one.sum()
        phi = np.outer(phi, one).ravel()
    return phi


def reference(model, state):
    return [features(model, state, a["observes"]) @ a["weights"] for a in model["agents"]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--workdir", required=True)
    args = ap.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    rng = np.random.default_rng(11)
    failures = 0
    checked = 0
    # Version 2: the own-axis Mountain Car's agents (fx: x, vx; fy: y, vy, phase) beside one
    # that observes everything.
    own_axis = os.path.join(args.workdir, "own-axis.json")
    with open(own_axis, "w") as out:
        json.dump({"state": [{"name": "x", "min": -1.2, "max": 0.6, "cores": 9},
                             {"name": "vx", "min": -0.07, "max": 0.07, "cores": 6},
                             {"name": "y", "min": -1.2, "max": 0.6, "cores": 9},
                             {"name": "vy", "min": -0.07, "max": 0.07, "cores": 6},
                             {"name": "phase", "values": 2}],
                   "agents": [{"name": "fx", "min": -1, "max": 1, "actions": 3, "observes": ["x", "vx"]},
                              {"name": "fy", "min": -1, "max": 1, "actions": 3,
                               "observes": ["y", "vy", "phase"]},
                              {"name": "all", "min": -1, "max": 1, "actions": 5}]}, out)
    for kernel in KERNELS:
        for layout in ("paper", "paper-crl", own_axis):
            path = os.path.join(args.workdir, f"{kernel}-{os.path.basename(layout)}.h5")
            subprocess.run([args.cli, "make-model", "-o", path, "--kernel", kernel, "--layout",
                            layout, "--seed", "4", "--golden", "2"], check=True,
                           stdout=subprocess.DEVNULL)
            model = load(path)
            if layout == own_axis:
                states = [[rng.uniform(-1.3, 0.7), rng.uniform(-0.08, 0.08), rng.uniform(-1.3, 0.7),
                           rng.uniform(-0.08, 0.08), float(rng.integers(0, 2))] for _ in range(8)]
            else:
                states = [[rng.uniform(-50, 850), rng.uniform(-80, 80), rng.uniform(-95, 95),
                           float(rng.integers(0, 2))] for _ in range(8 if layout == "paper" else 3)]
            out = subprocess.run([args.cli, "decide", "--q", path],
                                 input="\n".join(",".join(repr(v) for v in s) for s in states),
                                 capture_output=True, text=True, check=True).stdout.splitlines()
            assert len(out) == len(states), out
            for s, line in zip(states, out):
                cells = [float(c) for c in line.split(",")]
                outputs = sum(a["values"].shape[1] for a in model["agents"])
                q_runtime = np.array(cells[outputs:])
                q_ref = reference(model, s)
                q_all = np.concatenate(q_ref)
                err = np.abs(q_runtime - q_all) / np.maximum(1.0, np.abs(q_all))
                checked += 1
                if err.max() > 1e-5:
                    failures += 1
                    print(f"FAIL {kernel} {layout} state {s}: max rel error {err.max():.3g}")
                # Greedy action values, agent after agent.
                col = 0
                for a, q in zip(model["agents"], q_ref):
                    chosen = cells[col:col + a["values"].shape[1]]
                    best = int(np.argmax(q))
                    tie = np.sum(q >= q[best] - 1e-5) > 1
                    if not tie and not np.allclose(chosen, a["values"][best]):
                        failures += 1
                        print(f"FAIL {kernel} {layout} {a['name']}: runtime {chosen}, "
                              f"reference {a['values'][best]}")
                    col += a["values"].shape[1]
    print(f"reference reader: {checked} states checked, {failures} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
