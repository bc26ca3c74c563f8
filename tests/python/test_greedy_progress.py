"""trainer/greedy_progress.py on a real run of fsrl-train (train --models-every): every
intermediate and final model evaluated greedily through the runtime, the means per episode as
`fsrl-train evaluate` gives them, the reference level, the cache, the plot.

Run by ctest (python_policy): FSRL_TRAIN_CLI names fsrl-train, FSRL_SCRIPTS the scenario folder."""
import csv
import json
import os
import subprocess
import sys

import pytest

TRAIN = os.environ["FSRL_TRAIN_CLI"]
KICK = os.path.join(os.environ["FSRL_SCRIPTS"], "inwalk_kick.lua")
SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "trainer", "greedy_progress.py")


def progress(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


def held_out(model, n):
    out = subprocess.run([TRAIN, "evaluate", model, "-s", KICK, "--seed", "7", "-n", str(n), "--json"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)["metrics"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    subprocess.run([TRAIN, "train", KICK, "-o", str(out), "--trials", "2", "--seed", "3", "--episodes", "5",
                    "--models-every", "2", "--validate", "0", "--random-level", "0", "--no-plot", "-q"],
                   check=True)
    return out


def test_every_model_of_the_run_is_evaluated_and_averaged_per_episode(run, tmp_path):
    png = tmp_path / "progress.png"
    r = progress(str(run), "-s", KICK, "-o", str(png), "-n", "3", "--bin", TRAIN, "-j", "2",
                 "--reference", str(run))
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 10000
    rows = {line.split("|")[1].strip(): line for line in r.stdout.splitlines() if line.startswith("| ")}
    assert sorted(int(e) for e in rows if e.isdigit()) == [2, 4, 5]  # intermediate 2 and 4, final 5
    # Episode 4's row is the mean of the two trials' intermediate models as evaluate gives them.
    a = held_out(str(run / "intermediate" / "trial-01-episode-000004.h5"), 3)
    b = held_out(str(run / "intermediate" / "trial-02-episode-000004.h5"), 3)
    expected = (a["distance_error"]["mean"] + b["distance_error"]["mean"]) / 2
    assert f"{expected:.3f} +- " in rows["4"].split("|")[4]
    # The reference (here the run's own final models) is reached at the final episode at the latest.
    assert "first episode at or below the reference in both errors: " in r.stdout
    assert "first episode at or below the reference in both errors: None" not in r.stdout
    with open(run / "greedy_progress.csv", newline="") as f:
        cached = list(csv.DictReader(f))
    assert len(cached) == 6 and {c["seed"] for c in cached} == {"7"}


def test_cached_evaluations_are_not_run_again(run, tmp_path):
    assert progress(str(run), "-s", KICK, "-o", str(tmp_path / "a.png"), "-n", "3", "--bin", TRAIN).returncode == 0
    # With every evaluation cached, a missing fsrl-train is never called ...
    r = progress(str(run), "-s", KICK, "-o", str(tmp_path / "b.png"), "-n", "3", "--bin", "/nonexistent/fsrl-train")
    assert r.returncode == 0, r.stderr
    # ... but other starts need it.
    r = progress(str(run), "-s", KICK, "-o", str(tmp_path / "c.png"), "-n", "4", "--bin", "/nonexistent/fsrl-train")
    assert r.returncode != 0 and "nonexistent" in r.stderr
