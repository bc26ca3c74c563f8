#!/usr/bin/env python3
"""Decisions per second from Python against the C++ loop, side by side in one run, on the same
model and the same states: fsrl.Policy.decide_batch over all states at once, fsrl.Policy.decide
called once per state, and build/bin/fsrl_bench_decide_states (decide() in a C++ loop). Medians
over rounds; the ratios are what to read (a shared machine is noisy).

Run: PYTHONPATH=build/python /usr/bin/python3 python/bench/decide_bench.py [--model models/inwalk_kick.h5]
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np

import fsrl


def states_for(policy, n, seed):
    rng = np.random.default_rng(seed)
    cols = []
    for d in policy.inspect()["state"]:
        if d["kind"] == "continuous":
            cols.append(rng.uniform(d["min"], d["max"], n))
        else:
            cols.append(rng.integers(0, d["count"], n).astype(np.float64))
    return np.stack(cols, axis=1)


def median_ns(fn, calls, rounds):
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        fn()
        times.append((time.perf_counter_ns() - t0) / calls)
    return statistics.median(times)


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default=os.path.join(root, "models", "inwalk_kick.h5"))
    ap.add_argument("--bench", default=os.path.join(root, "build", "bin", "fsrl_bench_decide_states"))
    ap.add_argument("--states", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--seed", type=int, default=5)
    a = ap.parse_args()
    policy = fsrl.Policy.load(a.model)
    states = states_for(policy, a.states, a.seed)
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        np.savetxt(f, states, delimiter=",", fmt="%.17g")
        csv = f.name
    try:
        out = subprocess.run([a.bench, a.model, csv, str(a.rounds)], capture_output=True, text=True, check=True)
    finally:
        os.unlink(csv)
    cxx = json.loads(out.stdout)["median_ns"]
    batch = median_ns(lambda: policy.decide_batch(states), len(states), a.rounds)
    single_states = states[:20_000]

    def one_by_one():
        for s in single_states:
            policy.decide(s)

    single = median_ns(one_by_one, len(single_states), a.rounds)
    print(f"{a.model}: {len(states)} states, medians of {a.rounds} rounds")
    print("| loop | ns per decision | decisions per second | ratio to the C++ loop |")
    print("|---|---|---|---|")
    for name, ns in (("C++ decide() loop", cxx), ("Python decide_batch", batch), ("Python decide, one call per state", single)):
        print(f"| {name} | {ns:.0f} | {1e9 / ns:,.0f} | {ns / cxx:.2f} |")


if __name__ == "__main__":
    main()
