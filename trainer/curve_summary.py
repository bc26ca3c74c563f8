#!/usr/bin/env python3
"""A table of training runs from their curves files, the way the dribbling prototype reports
its runs (dleottau/Thesis-DRL, Dribbling/RUN_SCRIPT.m at e52059d): per metric, the mean over
trials of each trial's mean over the last fraction of its episodes (their 30 %), with the
spread over trials; optionally the episodes until the trials' mean curve, smoothed, first falls below a threshold
(their Tth: fitness below 20) and from which it stays there, and the same first episode for
each trial's own curve (median and range over the trials, and how many never get there).

usage: curve_summary.py [--last 0.3] [--window 50] [--below fitness=20] [--metrics a,b]
                        LABEL=curves.h5 [LABEL=curves.h5 ...]
"""
import argparse

import h5py
import numpy as np


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def smoothed(curve, window):
    """The moving average over `window` episodes; element i is the window ending at episode
    i + window (1-based). None if the curve is shorter than the window."""
    if curve.size < window:
        return None
    return np.convolve(curve, np.ones(window) / window, mode="valid")


def first_below(curve, threshold, window):
    """The first episode (1-based) at which the moving average over `window` episodes (the
    window ending there) is below `threshold`; None if it never is."""
    s = smoothed(curve, window)
    below = np.nonzero(s < threshold)[0] if s is not None else np.array([])
    return None if below.size == 0 else int(below[0] + window)


def stays_below(curve, threshold, window):
    """The first episode (1-based) from which the moving average over `window` episodes (the
    window ending there) stays below `threshold` to the end; None if it never does."""
    s = smoothed(curve, window)
    if s is None:
        return None
    above = np.nonzero(s >= threshold)[0]
    first = 0 if above.size == 0 else above[-1] + 1
    return None if first >= s.size else int(first + window)


def per_trial_first(trials, threshold, window):
    """Each trial's first_below, summarised: the median and range over the trials that get
    there, and how many never do."""
    firsts = [first_below(t, threshold, window) for t in trials]
    reached = np.array([e for e in firsts if e is not None])
    never = len(firsts) - reached.size
    if reached.size == 0:
        return f"never in all {never} trials"
    text = f"median episode {np.median(reached):g} ({reached.min()} to {reached.max()}) over {reached.size} trials"
    return text + (f", never in {never}" if never else "")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--last", type=float, default=0.3, help="fraction of the episodes at the end (default 0.3)")
    p.add_argument("--window", type=int, default=50, help="moving average for --below (default 50)")
    p.add_argument("--below", default="", help="METRIC=VALUE: episodes until the mean curve stays below VALUE")
    p.add_argument("--metrics", default="", help="comma-separated (default: the run's headline)")
    p.add_argument("runs", nargs="+")
    a = p.parse_args()
    if not 0 < a.last <= 1:
        p.error("--last must be in (0, 1]")
    for spec in a.runs:
        label, _, path = spec.rpartition("=")
        with h5py.File(path, "r") as f:
            names = a.metrics.split(",") if a.metrics else [text(h) for h in f["headline"][()]]
            missing = [n for n in names if n not in f]
            if missing:
                p.error(f"{path} has no metric {', '.join(missing)}")
            data = {n: np.asarray(f[n][()], dtype=float) for n in names}
            if a.below:
                metric, _, value = a.below.partition("=")
                if metric not in f:
                    p.error(f"{path} has no metric {metric}")
                below_trials = np.asarray(f[metric][()], dtype=float)
                below_curve = below_trials.mean(axis=0)
            trials, episodes = next(iter(data.values())).shape
        start = episodes - max(1, int(round(a.last * episodes)))
        print(f"{label or path}: {trials} trials of {episodes} episodes, means over episodes {start + 1}..{episodes}")
        for n, values in data.items():
            per_trial = values[:, start:].mean(axis=1)
            se = per_trial.std(ddof=1) / np.sqrt(trials) if trials > 1 else 0.0
            print(f"  {n:<14} {per_trial.mean():9.3f} +- {se:.3f}   (trials: min {per_trial.min():.3f}, "
                  f"median {np.median(per_trial):.3f}, max {per_trial.max():.3f})")
        if a.below:
            first = first_below(below_curve, float(value), a.window)
            at = stays_below(below_curve, float(value), a.window)
            shown = lambda e: "never" if e is None else f"episode {e}"
            print(f"  {metric} of the trials' mean ({a.window}-episode average) first below {value}: {shown(first)}, "
                  f"below from then on: {shown(at)}")
            print(f"  {metric} of each trial ({a.window}-episode average) first below {value}: "
                  f"{per_trial_first(below_trials, float(value), a.window)}")


if __name__ == "__main__":
    main()
