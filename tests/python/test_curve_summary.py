"""trainer/curve_summary.py and plot_curves.py's --level on a real run of fsrl-train (the
dribbling scenario, 3 trials of 30 episodes): the last fraction's means per trial, averaged,
as computed here from the curves file; the episode from which the mean curve stays below a
threshold, checked against hand-made curves; bad arguments refused; the reference level drawn.

Run by ctest (python_policy): FSRL_TRAIN_CLI names fsrl-train, FSRL_SCRIPTS the scenario folder."""
import importlib.util
import os
import re
import subprocess
import sys

import h5py
import numpy as np
import pytest

TRAIN = os.environ["FSRL_TRAIN_CLI"]
DRIBBLE = os.path.join(os.environ["FSRL_SCRIPTS"], "dribble.lua")
TOOLS = os.path.join(os.path.dirname(__file__), "..", "..", "trainer")
SUMMARY = os.path.join(TOOLS, "curve_summary.py")
PLOT = os.path.join(TOOLS, "plot_curves.py")


def summary(*args):
    return subprocess.run([sys.executable, SUMMARY, *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def curves(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    subprocess.run([TRAIN, "train", DRIBBLE, "-o", str(out), "--trials", "3", "--seed", "4", "--episodes", "30",
                    "--validate", "0", "--random-level", "0", "--no-plot", "-q"], check=True)
    return str(out / "curves.h5")


def test_the_last_fraction_is_averaged_per_trial_then_over_trials(curves):
    r = summary("--last", "0.3", f"d={curves}")
    assert r.returncode == 0, r.stderr
    assert "d: 3 trials of 30 episodes, means over episodes 22..30" in r.stdout
    with h5py.File(curves) as f:
        for name in ("fitness", "speed", "faults", "goal"):  # dribble.lua's headline
            per_trial = np.asarray(f[name][()])[:, 21:].mean(axis=1)
            se = per_trial.std(ddof=1) / np.sqrt(3)
            line = re.search(rf"^  {name} +(\S+) \+- (\S+)", r.stdout, re.M)
            assert line, r.stdout
            assert float(line.group(1)) == pytest.approx(per_trial.mean(), abs=5e-4)
            assert float(line.group(2)) == pytest.approx(se, abs=5e-4)


def test_stays_below_is_the_episode_from_which_the_average_never_rises_again():
    spec = importlib.util.spec_from_file_location("curve_summary", SUMMARY)
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    curve = np.array([50, 40, 10, 10, 30, 10, 10, 10, 10, 10], dtype=float)
    assert m.stays_below(curve, 20, 1) == 6        # 30 at episode 5, then 10s from episode 6
    assert m.stays_below(curve, 20, 2) == 7        # the pairs' means: ... 20 (5-6), 10 (6-7), ...
    assert m.stays_below(curve, 5, 1) is None      # never
    assert m.stays_below(np.full(10, 1.0), 20, 3) == 3  # from the first full window
    assert m.stays_below(curve[:2], 20, 3) is None  # shorter than the window
    assert m.first_below(curve, 20, 1) == 3
    assert m.first_below(curve, 20, 2) == 4        # (10 + 10) / 2 at episodes 3-4
    assert m.first_below(curve, 5, 1) is None
    trials = np.array([curve, np.full(10, 30.0), [10] * 10, [30, 30, 30, 30, 10, 10, 10, 10, 10, 10]], dtype=float)
    assert m.per_trial_first(trials, 20, 1) == "median episode 3 (1 to 5) over 3 trials, never in 1"
    assert m.per_trial_first(trials[1:2], 20, 1) == "never in all 1 trials"


def test_bad_arguments_are_refused(curves, tmp_path):
    assert "has no metric nope" in summary("--metrics", "nope", curves).stderr
    assert "has no metric nope" in summary("--below", "nope=3", curves).stderr
    assert "--last must be in (0, 1]" in summary("--last", "0", curves).stderr
    bad = subprocess.run([sys.executable, PLOT, "-o", str(tmp_path / "x.png"), "--level", "fitness=abc:x",
                          curves], capture_output=True, text=True)
    assert bad.returncode != 0 and "expected METRIC=VALUE:TEXT with a number VALUE" in bad.stderr


def test_plot_draws_the_reference_level(curves, tmp_path):
    png = tmp_path / "c.png"
    r = subprocess.run([sys.executable, PLOT, "-o", str(png), "--window", "5", "--level",
                        "fitness=20.44:the authors' log", f"d={curves}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 10000
