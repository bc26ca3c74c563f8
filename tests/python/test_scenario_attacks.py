"""Attack scripts through the Python bindings, as through fsrl-train: each hostile scenario ends
with fsrl.ScriptError naming the limit it hit, wherever it attacks (at load time, in reset, in a
step, in a training run), within seconds, and the interpreter goes on working. Each case runs
in a child interpreter with a timeout, so a hang fails the test instead of stopping the suite.

Run by ctest (python_policy): FSRL_SCRIPTS names the scenario folder."""
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import time

import pytest

SCRIPTS = os.environ["FSRL_SCRIPTS"]

# (name, Lua statement, what the error says: a regular expression)
ATTACKS = [
    ("backtracking pattern", 'local s = string.rep("a", 200000); s:find(".-.-.-.-.-.-.-.-.-.-b")',
     r"exceeded \(pattern matching in string.find\)"),
    ("backtracking gsub", 'string.gsub(("a"):rep(50000), "(.-)(.-)(.-)b", "%1")',
     r"exceeded \(pattern matching in string.gsub\)"),
    ("backtracking gmatch", 'for _ in ("a"):rep(50000):gmatch(".-.-.-b") do end',
     r"exceeded \(pattern matching in string.gmatch\)"),
    ("infinite loop", "while true do end", "instruction budget of 20000000 exceeded"),
    ("pcall swallowing the budget", "while true do pcall(function() while true do end end) end",
     "instruction budget of 20000000 exceeded"),
    ("memory bomb", 'local t = {} for i = 1, 1e9 do t[i] = ("x"):rep(1000) .. i end', "memory cap of 64 MiB exceeded"),
    ("string.rep bomb", 'local s = ("x"):rep(1 << 40)', "memory cap of 64 MiB exceeded"),
    ("callback loop in gsub", '("a"):rep(100):gsub(".", function() while true do end end)',
     "instruction budget of 20000000 exceeded"),
    ("deep recursion", "local function f() return 1 + f() end f()", "memory cap of 64 MiB exceeded|stack overflow"),
]

CHILD = textwrap.dedent("""
    import json, sys, time
    import fsrl
    path, place, out = sys.argv[1], sys.argv[2], sys.argv[3]
    t0 = time.monotonic()
    result = {"raised": None, "message": ""}
    try:
        if place == "train":
            fsrl.train(path, out, trials=1, seed=1, episodes=3, jobs=1, validate=0)
        else:
            env = fsrl.KickEnv(path, seed=1)
            env.reset()
            env.step(env.action_space.sample())
    except fsrl.ScriptError as e:
        result = {"raised": "ScriptError", "message": str(e)}
    except BaseException as e:
        result = {"raised": type(e).__name__, "message": str(e)}
    result["seconds"] = time.monotonic() - t0
    # The interpreter and the bindings still work.
    env = fsrl.KickEnv(sys.argv[4], seed=2)
    obs, _ = env.reset()
    result["after"] = len(obs)
    print(json.dumps(result))
""")


def scenario_with(tmp_path, place, statement):
    """The 3-D Mountain Car scenario with `statement` at load time, in reset or in reward."""
    shutil.copy(os.path.join(SCRIPTS, "mountain_car_common.lua"), tmp_path)
    text = open(os.path.join(SCRIPTS, "mountain_car_3d.lua")).read()
    if place == "load":
        text = statement + "\n" + text
    elif place == "reset":
        text += f"\nlocal plain_reset = reset\nfunction reset(...) {statement} return plain_reset(...) end\n"
    else:  # a step (reward runs on steps only), also for a training run
        text += f"\nlocal plain_reward = reward\nfunction reward(...) {statement} return plain_reward(...) end\n"
    path = tmp_path / "attack.lua"
    path.write_text(text)
    return path


@pytest.mark.parametrize("place", ["load", "reset", "step", "train"])
@pytest.mark.parametrize("name,statement,expected", ATTACKS, ids=[a[0] for a in ATTACKS])
def test_an_attack_script_raises_script_error_and_the_interpreter_lives(tmp_path, place, name, statement, expected):
    path = scenario_with(tmp_path, place, statement)
    t0 = time.monotonic()
    child = subprocess.run([sys.executable, "-c", CHILD, str(path), place, str(tmp_path / "run"),
                            os.path.join(SCRIPTS, "mountain_car_3d.lua")],
                           capture_output=True, text=True, timeout=60)
    assert child.returncode == 0, child.stderr
    r = json.loads(child.stdout.strip().splitlines()[-1])
    assert r["raised"] == "ScriptError", r
    assert re.search(expected, r["message"]), r["message"]
    assert "attack.lua" in r["message"]
    assert r["after"] == 4
    assert r["seconds"] < 10, r
    assert time.monotonic() - t0 < 30
    if place == "train":  # nothing half-written: no model from a failed run
        assert not (tmp_path / "run" / "model.h5").exists()
