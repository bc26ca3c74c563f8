"""fsrl.train from Python (python/fsrl_module.cc): the trainer's core as `fsrl-train train` runs
it, the same files bit for bit; scenario errors as fsrl.ScriptError; Ctrl-C checkpoints and
raises KeyboardInterrupt, and resume=True finishes the same run.

Run by ctest (python_policy): FSRL_TRAIN_CLI names fsrl-train, FSRL_SCRIPTS the scenario folder."""
import os
import signal
import subprocess
import threading
import time

import pytest

import fsrl

KICK = os.path.join(os.environ["FSRL_SCRIPTS"], "inwalk_kick.lua")


def read(path):
    with open(path, "rb") as f:
        return f.read()


@pytest.fixture(autouse=True)
def fixed_date(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")  # model files record this date


def test_train_writes_what_the_command_line_writes(tmp_path):
    r = fsrl.train(KICK, str(tmp_path / "py"), trials=3, seed=5, episodes=15, jobs=2, validate=4)
    assert r["seeds"] == [5, 6, 7]
    assert r["model"] == str(tmp_path / "py" / "model.h5")
    assert len(r["validation_score"]) == 3 and 1 <= r["best_trial"] <= 3
    # numbered as the files are: model.h5 is a copy of trial-<best_trial>.h5
    assert read(tmp_path / "py" / "model.h5") == read(tmp_path / "py" / f"trial-{r['best_trial']:02d}.h5")
    subprocess.run([os.environ["FSRL_TRAIN_CLI"], "train", KICK, "-o", str(tmp_path / "cli"), "--trials", "3",
                    "--seed", "5", "--episodes", "15", "-j", "1", "--validate", "4", "-q", "--no-plot"],
                   check=True, capture_output=True)
    for name in ("model.h5", "curves.h5", "trial-01.h5", "trial-02.h5", "trial-03.h5"):
        assert read(tmp_path / "py" / name) == read(tmp_path / "cli" / name), name
    p = fsrl.Policy.load(r["model"])  # and the runtime takes it
    assert p.num_agents == 3


def test_intermediate_models_are_the_command_lines(tmp_path):
    fsrl.train(KICK, str(tmp_path / "py"), trials=2, seed=3, episodes=5, jobs=2, validate=0, models_every=2)
    subprocess.run([os.environ["FSRL_TRAIN_CLI"], "train", KICK, "-o", str(tmp_path / "cli"), "--trials", "2",
                    "--seed", "3", "--episodes", "5", "-j", "1", "--validate", "0", "--models-every", "2", "-q",
                    "--no-plot"], check=True, capture_output=True)
    names = sorted(os.listdir(tmp_path / "py" / "intermediate"))
    assert names == ["trial-01-episode-000002.h5", "trial-01-episode-000004.h5",
                     "trial-02-episode-000002.h5", "trial-02-episode-000004.h5"]
    for name in names:
        assert read(tmp_path / "py" / "intermediate" / name) == read(tmp_path / "cli" / "intermediate" / name), name
    assert fsrl.Policy.load(str(tmp_path / "py" / "intermediate" / names[-1])).num_agents == 3
    with pytest.raises(ValueError, match="models_every must be 0"):
        fsrl.train(KICK, str(tmp_path / "o"), models_every=-1)


def test_a_bad_scenario_raises_script_error_naming_file_and_line(tmp_path):
    bad = tmp_path / "bad.lua"
    bad.write_text("scenario { name = 'x', environment = 'inwalk_kick' }\nstate {\n"
                   "  continuous { name = 'rho', min = 0, max = 1, core = 3 },\n}\n")
    with pytest.raises(fsrl.ScriptError, match="bad.lua:3: continuous: unknown key 'core'"):
        fsrl.train(str(bad), str(tmp_path / "o"))
    assert issubclass(fsrl.ScriptError, fsrl.Error)
    with pytest.raises(fsrl.ScriptError, match="cannot read scenario file '.*missing.lua': No such file"):
        fsrl.train(str(tmp_path / "missing.lua"), str(tmp_path / "o2"))
    with pytest.raises(ValueError, match="trials must be at least 1"):
        fsrl.train(KICK, str(tmp_path / "o3"), trials=0)


def test_ctrl_c_checkpoints_then_resume_finishes_the_same_run(tmp_path):
    args = dict(trials=2, seed=9, episodes=1500, jobs=2, validate=0)

    def interrupt_mid_run():  # once a trial has logged 50 episodes, however loaded the machine
        log = tmp_path / "run" / "trial-01.progress.csv"
        for _ in range(600):
            if log.exists() and log.read_text().count("\n") > 50:
                break
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Thread(target=interrupt_mid_run)
    timer.start()
    with pytest.raises(KeyboardInterrupt, match="continue with resume=True"):
        fsrl.train(KICK, str(tmp_path / "run"), **args)
    timer.join()
    assert not (tmp_path / "run" / "model.h5").exists()
    assert len(list((tmp_path / "run" / "checkpoints").glob("trial-*.ckpt.h5"))) == 2
    fsrl.train(KICK, str(tmp_path / "run"), resume=True, **args)
    fsrl.train(KICK, str(tmp_path / "straight"), **args)
    for name in ("model.h5", "curves.h5"):
        assert read(tmp_path / "run" / name) == read(tmp_path / "straight" / name), name


def test_overrides_set_the_scenarios_declarations(tmp_path):
    fsrl.train(KICK, str(tmp_path / "run"), episodes=2, validate=0, overrides=["learning.alpha=0.2"])
    info = fsrl.Policy.load(str(tmp_path / "run" / "model.h5")).inspect()
    assert info["provenance"]["overrides"] == "learning.alpha=0.2"
    with pytest.raises(fsrl.ScriptError, match=r"alpha must be in \(0, 1\]"):
        fsrl.train(KICK, str(tmp_path / "bad"), episodes=2, validate=0, overrides=["learning.alpha=3"])
