#!/usr/bin/env python3
"""Learning curves of fsrl training runs as a PNG: mean and standard error over trials per
episode (smoothed by a moving average), one panel per metric (the kick's and the Mountain Car's
by their paper names; a run whose headline metrics are others, declared by its scenario, gets
one panel for each of those), one line per run; on the kick's
error panels, each run's bar (half of its first 100 episodes' mean) dotted; a uniformly random
policy's level dashed where the curves file holds it; reference levels given with --level
(e.g. a published figure) dash-dotted; the title names each run's scenario file and its summary
line (e.g. the reward's K).

usage: plot_curves.py -o OUT.png [--title T] [--window N] [--level METRIC=VALUE:TEXT ...]
                      LABEL=curves.h5 [LABEL=curves.h5 ...]
"""
import argparse
import textwrap

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

PANELS = {
    "distance_error": "DistanceError",
    "angle_error": "AngleError",
    "goal": "goal rate",
    "steps": "steps per episode",
    "return": "return",
}


def smooth(x, window):
    if window <= 1 or x.shape[-1] < window:
        return x
    kernel = np.ones(window) / window
    return np.stack([np.convolve(row, kernel, mode="valid") for row in x])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-o", "--out", required=True)
    p.add_argument("--title", default="")
    p.add_argument("--window", type=int, default=50)
    p.add_argument("--level", action="append", default=[],
                   help="METRIC=VALUE:TEXT, a reference level drawn on METRIC's panel (repeatable)")
    p.add_argument("runs", nargs="+")
    a = p.parse_args()
    levels = []
    for spec in a.level:
        metric, _, rest = spec.partition("=")
        value, _, text = rest.partition(":")
        try:
            levels.append((metric, float(value), text))
        except ValueError:
            p.error(f"--level {spec}: expected METRIC=VALUE:TEXT with a number VALUE")
    runs, scenarios, random_levels, headlines = [], [], [], []
    for spec in a.runs:
        label, _, path = spec.rpartition("=")
        with h5py.File(path, "r") as f:
            cols = [c.decode() if isinstance(c, bytes) else c for c in f["columns"][()]]
            runs.append((label, {c: f[c][()] for c in cols}))
            headlines.append([h.decode() if isinstance(h, bytes) else h for h in f["headline"][()]]
                             if "headline" in f else [])
            text = lambda v: v.decode() if isinstance(v, bytes) else str(v)
            name = text(f.attrs["scenario"])
            summary = text(f.attrs.get("summary", ""))
            described = f"{name} ({summary})" if summary else name
            if described not in scenarios:
                scenarios.append(described)
            level = {}
            if "random_policy" in f:
                level = dict(zip(cols, f["random_policy"][()]))
                level["episodes"] = int(f.attrs["random_policy_episodes"])
            random_levels.append(level)
    first = runs[0][1]
    labels = dict(PANELS)
    panels = [c for c in PANELS if c in first]
    if headlines[0] and any(h not in PANELS for h in headlines[0]):
        panels = headlines[0]  # the scenario's own metrics, by their names
        labels.update({h: h for h in panels if h not in labels})
    elif "distance_error" in first:
        panels = [c for c in panels if c != "return"]
    elif "steps" in first:
        panels = ["steps"]
    fig, axes = plt.subplots(1, len(panels), figsize=(max(9, 5.5 * len(panels)), 4), squeeze=False)
    for ax, col in zip(axes[0], panels):
        drawn = set()
        for level in random_levels:
            value = level.get(col, np.nan)
            if np.isfinite(value) and value not in drawn:
                drawn.add(value)
                ax.axhline(value, color="0.4", linestyle="--", linewidth=1)
                ax.text(0.01, value, f"random policy ({level['episodes']} episodes)", color="0.3",
                        fontsize=7, va="bottom", ha="left", transform=ax.get_yaxis_transform())
        for metric, value, text in levels:
            if metric == col:
                ax.axhline(value, color="0.15", linestyle="-.", linewidth=1)
                ax.text(0.01, value, text, color="0.1", fontsize=7, va="bottom", ha="left",
                        transform=ax.get_yaxis_transform())
        for label, data in runs:
            y = smooth(np.asarray(data[col], dtype=float), a.window)
            mean = y.mean(axis=0)
            se = y.std(axis=0, ddof=1) / np.sqrt(y.shape[0]) if y.shape[0] > 1 else 0 * mean
            x = np.arange(mean.size) + (a.window if y.shape[-1] != data[col].shape[-1] else 1)
            line, = ax.plot(x, mean, label=f"{label} ({y.shape[0]} trials)")
            ax.fill_between(x, mean - se, mean + se, alpha=0.25)
            if col in ("distance_error", "angle_error") and data[col].shape[-1] >= 100:
                # The bar "it must really learn": half of the first 100 episodes' mean.
                bar = 0.5 * np.asarray(data[col], dtype=float)[:, :100].mean()
                ax.axhline(bar, color=line.get_color(), linestyle=":", linewidth=1)
                ax.text(x[-1], bar, " half of the first 100", color=line.get_color(), fontsize=7,
                        va="bottom", ha="right")
        ax.set_xlabel("episode")
        ax.set_ylabel(labels[col])
        if col == "steps":  # from thousands down to a few hundred: both ends readable
            ax.set_yscale("log")
            ax.set_yticks([100, 200, 300, 500, 1000, 2000, 5000])
            ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
            ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    # The scenarios wrapped to the figure's width (about 5.5 points per character at 10 points).
    described = textwrap.fill("; ".join(scenarios), width=max(60, int(fig.get_figwidth() * 72 / 5.5)))
    fig.suptitle(a.title + f"  (moving average over {a.window} episodes, band: standard error)\n"
                 + described, fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
