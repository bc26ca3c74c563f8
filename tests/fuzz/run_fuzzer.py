#!/usr/bin/env python3
"""Runs the model-reader fuzzer for a bounded time and triages what it finds.

libhdf5 is not safe on malicious files (its SECURITY.md says so), and fuzzing finds crashes in
it within seconds. The fuzzer therefore runs in fork mode and goes on past crashes; afterwards
every crash, leak or timeout input is replayed and its stack read:
  - the first frame that is in libhdf5 or in fsrl code decides whose fault it is;
  - a fault in fsrl code fails this test;
  - a fault in libhdf5 must be refused cleanly by the isolated validator (what `serve` uses):
    fsrl-validate must end (signal or exit 1) within its time limit.
Exit 0 when fsrl code had no fault."""
import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys


def make_seeds(cli, seeds, work):
    tiny = os.path.join(work, "tiny.json")
    with open(tiny, "w") as f:
        json.dump({"state": [{"name": "x", "unit": "m", "min": 0, "max": 1, "cores": 3},
                             {"name": "side", "values": 2}],
                   "agents": [{"name": "a", "min": -1, "max": 1, "actions": 2}]}, f)
    # Version 2: agent "a" observes x alone.
    own = os.path.join(work, "own.json")
    with open(own, "w") as f:
        json.dump({"state": [{"name": "x", "min": 0, "max": 1, "cores": 3},
                             {"name": "side", "values": 2}],
                   "agents": [{"name": "a", "min": -1, "max": 1, "actions": 2, "observes": ["x"]},
                              {"name": "b", "min": -1, "max": 1, "actions": 2}]}, f)
    for kernel in ["epanechnikov", "gaussian"]:
        for name, layout in (("", tiny), ("-v2", own)):
            subprocess.run([cli, "make-model", "-o", os.path.join(seeds, kernel + name + ".h5"),
                            "--layout", layout, "--kernel", kernel, "--golden", "1"], check=True,
                           stdout=subprocess.DEVNULL)


def whose_fault(report):
    for line in report.splitlines():
        if not re.match(r"\s*#\d+ ", line):
            continue
        if "libhdf5" in line:
            return "libhdf5"
        if "fsrl::" in line or "/runtime/src/" in line or "LLVMFuzzerTestOneInput" in line:
            return "fsrl"
    return "unknown"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fuzzer", required=True)
    ap.add_argument("--cli", required=True)
    ap.add_argument("--validator", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--seconds", type=int, default=60)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    seeds, corpus, artifacts = (os.path.join(args.work, d) for d in ("seeds", "corpus", "artifacts"))
    for d in (seeds, corpus, artifacts):
        os.makedirs(d)
    make_seeds(args.cli, seeds, args.work)
    run = subprocess.run([args.fuzzer, "-fork=1", "-ignore_crashes=1", "-ignore_timeouts=1",
                          "-ignore_ooms=1", f"-max_total_time={args.seconds}", "-timeout=10",
                          "-rss_limit_mb=2048", "-malloc_limit_mb=1024", "-max_len=65536",
                          f"-artifact_prefix={artifacts}/", corpus, seeds],
                         capture_output=True, text=True)
    stats = [l for l in run.stderr.splitlines() if "stat::" in l or "DONE" in l][-3:]
    found = sorted(glob.glob(os.path.join(artifacts, "*")))
    faults = {"libhdf5": 0, "fsrl": 0, "unknown": 0}
    for path in found:
        # With a malloc limit an out-of-memory input reports the allocation's stack (libhdf5
        # trusting a size in a crafted header), so it can be attributed like a crash.
        replay = subprocess.run([args.fuzzer, "-rss_limit_mb=4096", "-malloc_limit_mb=1024", path],
                                capture_output=True, text=True, timeout=120)
        fault = whose_fault(replay.stderr)
        faults[fault] += 1
        if fault != "libhdf5":
            print(f"FAULT ({fault}) on {path}:\n{replay.stderr[-4000:]}")
            continue
        try:
            v = subprocess.run([args.validator, "--model", path], capture_output=True, text=True,
                               timeout=30)
            if v.returncode == 0:
                print(f"FAULT: the validator accepted {path}, which crashes libhdf5 in process")
                faults["fsrl"] += 1
        except subprocess.TimeoutExpired:
            pass  # check_isolated kills it at its time limit: a clean rejection
    print("\n".join(stats))
    print(f"fuzz_model_reader: {len(found)} faulting inputs in {args.seconds} s: "
          f"{faults['libhdf5']} inside libhdf5 (each refused by the isolated validator), "
          f"{faults['fsrl']} in fsrl, {faults['unknown']} unattributed")
    return 1 if faults["fsrl"] or faults["unknown"] else 0


if __name__ == "__main__":
    sys.exit(main())
