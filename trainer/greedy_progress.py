#!/usr/bin/env python3
"""What the greedy policy knew during training: every intermediate model of a run (train
--models-every N) and its final trial models, evaluated greedily through the runtime on the same
held-out starts (fsrl-train evaluate), as a table and a PNG of the means over trials.

usage: greedy_progress.py -s SCENARIO -o OUT.png [--up-to E] [--reference RUN -r SCENARIO] RUN

With --reference, the final trial models of another run (e.g. the K = 50 reproduction) are
evaluated on the same starts and drawn as a level; the table marks the first episode whose mean
errors are at or below that level's. Evaluations are cached in RUN/greedy_progress.csv (and the
reference's in its folder), one row per model file.
"""
import argparse
import concurrent.futures
import csv
import json
import os
import re
import subprocess

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

METRICS = ("goal", "distance_error", "angle_error")


def trained_episodes(path):
    with h5py.File(path, "r") as f:
        p = f["provenance"].attrs
        return int(p["trained_episodes"] if "trained_episodes" in p else p["episodes"])


def models_of(run, up_to):
    """(episode, path) of every intermediate and final trial model of a run."""
    found = []
    for folder in (os.path.join(run, "intermediate"), run):
        if not os.path.isdir(folder):
            continue
        for name in sorted(os.listdir(folder)):
            if re.fullmatch(r"trial-\d+(-episode-\d+)?\.h5", name):
                path = os.path.join(folder, name)
                e = trained_episodes(path)
                if up_to is None or e <= up_to:
                    found.append((e, path))
    return found


def evaluate_all(args, run, scenario, models):
    """Per model path: its held-out metrics, evaluated once per (seed, episodes) and cached in
    RUN/greedy_progress.csv."""
    cache = os.path.join(run, "greedy_progress.csv")
    rows = {}  # (model, seed, episodes) -> metrics
    if os.path.exists(cache):
        with open(cache, newline="") as f:
            for row in csv.DictReader(f):
                rows[(row["model"], int(row["seed"]), int(row["episodes"]))] = {m: float(row[m]) for m in METRICS}

    def run_one(path):
        out = subprocess.run([args.bin, "evaluate", path, "-s", scenario, "--seed", str(args.seed),
                              "-n", str(args.episodes), "--json"], capture_output=True, text=True, check=True)
        metrics = json.loads(out.stdout)["metrics"]
        return path, {m: metrics[m]["mean"] for m in METRICS}

    key = lambda path: (path, args.seed, args.episodes)  # noqa: E731
    todo = [path for _, path in models if key(path) not in rows]
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for path, r in pool.map(run_one, todo):
            rows[key(path)] = r
    with open(cache, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "seed", "episodes", *METRICS])
        for (path, seed, n), r in sorted(rows.items()):
            w.writerow([path, seed, n, *(r[m] for m in METRICS)])
    return {path: r for (path, seed, n), r in rows.items() if seed == args.seed and n == args.episodes}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run")
    p.add_argument("-s", "--scenario", required=True)
    p.add_argument("-o", "--out", required=True)
    p.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "fsrl-train"))
    p.add_argument("--seed", type=int, default=7, help="seed of the held-out starts")
    p.add_argument("-n", "--episodes", type=int, default=300)
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count())
    p.add_argument("--up-to", type=int, help="only models trained for at most this many episodes")
    p.add_argument("--reference", help="a run whose final trial models give the level to reach")
    p.add_argument("-r", "--reference-scenario")
    p.add_argument("--title", default="")
    p.add_argument("--label", help="the run's name in the legend (default: its folder's)")
    p.add_argument("--reference-label", help="the reference's name in the legend (default: its folder's)")
    a = p.parse_args()

    models = models_of(a.run, a.up_to)
    results = evaluate_all(a, a.run, a.scenario, models)
    episodes = sorted({e for e, _ in models})
    mean = {m: [] for m in METRICS}
    err = {m: [] for m in METRICS}
    counts = []
    for e in episodes:
        rows = [results[path] for ep, path in models if ep == e]
        counts.append(len(rows))
        for m in METRICS:
            v = np.array([r[m] for r in rows])
            mean[m].append(v.mean())
            err[m].append(v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else 0.0)

    level = None
    if a.reference:
        ref_models = [(e, path) for e, path in models_of(a.reference, None) if "-episode-" not in path]
        ref = evaluate_all(a, a.reference, a.reference_scenario or a.scenario, ref_models)
        level = {m: float(np.mean([ref[path][m] for _, path in ref_models])) for m in METRICS}
        print(f"reference: {len(ref_models)} final models of {a.reference}: goal {level['goal']:.3f}, "
              f"DistanceError {level['distance_error']:.3f}, AngleError {level['angle_error']:.3f}")

    print(f"held-out starts: evaluate --seed {a.seed} -n {a.episodes}; means over trials +- standard error")
    print("| episodes trained | trials | goal rate | DistanceError | AngleError |")
    print("|---|---|---|---|---|")
    first = None
    for i, e in enumerate(episodes):
        reached = level is not None and all(mean[m][i] <= level[m] for m in ("distance_error", "angle_error"))
        if reached and first is None:
            first = e
        cells = " | ".join(f"{mean[m][i]:.3f} +- {err[m][i]:.3f}" for m in METRICS)
        print(f"| {e} | {counts[i]} | {cells} |{' both errors at or below the reference' if reached else ''}")
    if level is not None:
        print(f"first episode at or below the reference in both errors: {first}")

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, m, label in zip(axes, METRICS, ("goal rate", "DistanceError", "AngleError")):
        mu, se = np.array(mean[m]), np.array(err[m])
        ax.plot(episodes, mu, marker="o", ms=3, label=a.label or os.path.basename(os.path.normpath(a.run)))
        ax.fill_between(episodes, mu - se, mu + se, alpha=0.25)
        if level is not None:
            ax.axhline(level[m], color="k", ls="--", lw=1,
                       label=a.reference_label or f"{os.path.basename(os.path.normpath(a.reference))}, final")
        ax.set_xlabel("episodes trained")
        ax.set_title(f"{label}, greedy, held-out starts")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")  # the goal rate rises: that corner stays free
    fig.suptitle(a.title or f"{a.scenario}: the greedy policy during training (mean over trials, band: standard error)")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"plot: {a.out}")


if __name__ == "__main__":
    main()
