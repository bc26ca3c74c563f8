#!/usr/bin/env python3
"""The authors' prototype's per-episode rows (run_peer.m's CSVs: speed %, faults %, goal,
seconds simulated; a last row holding the run's wall seconds) as an fsrl curves file, one trial
per CSV, with fitness = (100 - speed + faults) / 2 (their RUN_SCRIPT.m), so that
trainer/curve_summary.py and trainer/plot_curves.py read it as they read fsrl's own runs.

usage: to_curves.py OUT.h5 LABEL RUN.csv [RUN.csv ...]
"""
import sys

import h5py
import numpy as np


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    out, label, paths = sys.argv[1], sys.argv[2], sys.argv[3:]
    rows = [np.loadtxt(p, delimiter=",", ndmin=2) for p in paths]
    episodes = min(r.shape[0] - 1 for r in rows)
    speed = np.stack([r[:episodes, 0] for r in rows])
    faults = np.stack([r[:episodes, 1] for r in rows])
    columns = {
        "fitness": (100 - speed + faults) / 2,
        "speed": speed,
        "faults": faults,
        "goal": np.stack([r[:episodes, 2] for r in rows]),
        "sim_time": np.stack([r[:episodes, 3] for r in rows]),
    }
    wall = np.array([r[-1, 0] for r in rows])
    with h5py.File(out, "w") as f:
        f.attrs["schema"] = "fsrl.curves"
        f.attrs["schema_version"] = 2
        f.attrs["scenario"] = "Thesis-DRL e52059d"
        f.attrs["label"] = label
        f.attrs["summary"] = label
        f.attrs["wall_seconds_per_episode"] = float(wall.sum() / (episodes * len(rows)))
        for name, values in columns.items():
            f[name] = values
        f["columns"] = np.array(list(columns), dtype=h5py.string_dtype())
        f["headline"] = np.array(["fitness", "speed", "faults", "goal"], dtype=h5py.string_dtype())
        f["seeds"] = np.arange(1, len(rows) + 1)
    print(f"{out}: {len(rows)} runs of {episodes} episodes, {wall.sum() / (episodes * len(rows)):.3f} s per episode")


if __name__ == "__main__":
    main()
