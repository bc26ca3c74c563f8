"""fsrl.Policy from Python (python/fsrl_module.cc): the runtime's load with its errors, decisions
one at a time and in batches equal to the C++ runtime's bit for bit, what a model holds.

Run by ctest (python_policy): PYTHONPATH names the build's module folder, FSRL_RUNTIME_CLI the
fsrl-runtime binary, FSRL_MODEL a model file (the shipped kick)."""
import json
import os
import re
import shutil
import subprocess
import sys
import threading

import h5py
import numpy as np
import pytest

import fsrl

CLI = os.environ["FSRL_RUNTIME_CLI"]
MODEL = os.environ["FSRL_MODEL"]


def random_states(policy, n, seed):
    """n states inside the model's ranges (and a little beyond, which the runtime clamps)."""
    rng = np.random.default_rng(seed)
    cols = []
    for d in policy.inspect()["state"]:
        if d["kind"] == "continuous":
            span = d["max"] - d["min"]
            cols.append(rng.uniform(d["min"] - 0.05 * span, d["max"] + 0.05 * span, n))
        else:
            cols.append(rng.integers(0, d["count"], n).astype(np.float64))
    return np.stack(cols, axis=1)


def cli_decide(states):
    """The C++ runtime's decisions: fsrl-runtime decide --q, action values then Q-values."""
    text = "\n".join(",".join(repr(float(v)) for v in row) for row in states) + "\n"
    out = subprocess.run([CLI, "decide", MODEL, "--q"], input=text, capture_output=True, text=True, check=True)
    return np.array([[float(v) for v in line.split(",")] for line in out.stdout.splitlines()])


def test_batch_decisions_equal_the_cxx_runtimes_bit_for_bit():
    p = fsrl.Policy.load(MODEL)
    states = random_states(p, 2000, seed=11)
    actions, q = p.decide_batch(states)
    assert actions.shape == (2000, p.num_agents) and actions.dtype == np.int32
    assert q.shape == (2000, p.total_actions) and q.dtype == np.float32
    ref = cli_decide(states)
    outputs = [p.action_values(k) for k in range(p.num_agents)]
    values = np.concatenate([outputs[k][actions[:, k]] for k in range(p.num_agents)], axis=1)
    width = values.shape[1]
    np.testing.assert_array_equal(values, ref[:, :width])
    # %.9g round-trips a float32: the CLI's Q-values are the runtime's bits.
    np.testing.assert_array_equal(q, ref[:, width:].astype(np.float32))
    # One at a time gives the same, and so do a strided view and another dtype (copied once).
    for i in range(0, 2000, 97):
        a1, q1 = p.decide(states[i])
        np.testing.assert_array_equal(a1, actions[i])
        np.testing.assert_array_equal(q1, q[i])
    wide = np.zeros((2000, 2 * states.shape[1]))
    wide[:, ::2] = states
    np.testing.assert_array_equal(p.decide_batch(wide[:, ::2])[1], q)
    np.testing.assert_array_equal(p.decide_batch(states.astype(np.float32).astype(np.float64))[0],
                                  p.decide_batch(states.astype(np.float32))[0])


def test_threads_decide_on_one_policy_at_once():
    p = fsrl.Policy.load(MODEL)
    states = random_states(p, 20000, seed=3)
    expected = p.decide_batch(states)[1]
    results = [None] * 4

    def work(i):
        results[i] = p.decide_batch(states)[1]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, expected)


def test_inspect_is_what_the_cli_prints():
    p = fsrl.Policy.load(MODEL)
    out = subprocess.run([CLI, "inspect", MODEL, "--json"], capture_output=True, text=True, check=True)
    assert p.inspect() == json.loads(out.stdout)
    info = p.inspect()
    assert [a["name"] for a in info["agents"]] == ["vx", "vy", "vtheta"]
    assert p.state_dims == len(info["state"]) == 4
    assert p.total_actions == sum(a["actions"] for a in info["agents"])
    with pytest.raises(IndexError, match="agent 3 of 3"):
        p.action_values(3)


def cli_error(path, *flags):
    """What `fsrl-runtime check` says: isolated as Policy.load, or with "--in-process" as
    Policy.load(trusted=True)."""
    out = subprocess.run([CLI, "check", *flags, path], capture_output=True, text=True)
    assert out.returncode == 1
    return out.stderr.strip().removeprefix("invalid: ")


def test_bad_files_raise_the_runtimes_message(tmp_path):
    missing = str(tmp_path / "missing.h5")
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(open(MODEL, "rb").read()[:3000])
    tampered = tmp_path / "tampered.h5"
    shutil.copy(MODEL, tampered)
    with h5py.File(tampered, "r+") as f:  # a golden Q-value the weights do not give
        name = next(k for k in f["golden"].keys() if "q" in k)
        q = f["golden"][name]
        q[0] = q[0] + 1.0
    text = tmp_path / "text.h5"
    text.write_text("not a model\n")
    for path in (missing, str(truncated), str(tampered), str(text)):
        with pytest.raises(fsrl.Error) as e:
            fsrl.Policy.load(path)
        assert str(e.value) == cli_error(path)
        assert path in str(e.value)
        with pytest.raises(fsrl.Error) as e:
            fsrl.Policy.load(path, trusted=True)
        assert str(e.value) == cli_error(path, "--in-process")
    assert issubclass(fsrl.Error, RuntimeError)


def test_bad_states_raise_value_error_naming_the_row():
    p = fsrl.Policy.load(MODEL)
    good = random_states(p, 5, seed=1)
    bad = good.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="state 3: state value is NaN or infinite"):
        p.decide_batch(bad)
    with pytest.raises(ValueError, match="wrong number of values"):
        p.decide_batch(good[:, :3])
    with pytest.raises(ValueError, match=r"states must be \[n, dims\]"):
        p.decide_batch(good[0])
    with pytest.raises(ValueError, match="a state is one row"):
        p.decide(good)
    with pytest.raises(TypeError):
        p.decide_batch("400,10,-20,1")
    empty_a, empty_q = p.decide_batch(np.zeros((0, 4)))
    assert empty_a.shape == (0, 3) and empty_q.shape == (0, p.total_actions)


def test_the_q_slice_example_draws_its_maps(tmp_path):
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "q_slice.py")
    out = tmp_path / "slice.png"
    r = subprocess.run([sys.executable, example, MODEL, "--points", "20",
                        "--fix", "phaseType=1", "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([sys.executable, example, MODEL, "--x", "phaseType"], capture_output=True, text=True)
    assert bad.returncode == 2 and "phaseType is not a continuous dimension" in bad.stderr


def test_a_nul_byte_in_a_path_is_refused_not_cut(tmp_path):
    """A path with an embedded NUL names no file: the load is refused, never of the prefix."""
    shutil.copy(MODEL, tmp_path / "m.h5")
    for path in (str(tmp_path / "m.h5") + "\0.ignored", "\0" + str(tmp_path / "m.h5")):
        with pytest.raises(fsrl.Error, match="the path holds a NUL byte"):
            fsrl.Policy.load(path)


def corpus_files(folder):
    return sorted(os.path.join(folder, sub, name) for sub in ("cvefiles", "fuzzerfiles")
                  for name in os.listdir(os.path.join(folder, sub)) if not name.endswith(".md"))


def test_the_cve_corpus_raises_and_never_kills_the_interpreter():
    """The HDF Group's CVE corpus (tests/data/cve_hdf5): five of its files crash libhdf5 when read
    in process; Policy.load reads untrusted files through the validator child by default, so each
    is an fsrl.Error naming the file."""
    files = corpus_files(os.environ["FSRL_CVE_CORPUS"])
    assert len(files) >= 145
    for path in files:
        with pytest.raises(fsrl.Error) as e:
            fsrl.Policy.load(path)
        assert path in str(e.value)
    assert fsrl.Policy.load(MODEL).num_agents == 3  # and the interpreter goes on


def test_the_generated_hostile_corpus_raises_with_each_files_reason(tmp_path):
    """tests/runtime/make_hostile_corpus.py's files, each refused with the reason its manifest names."""
    maker = os.path.join(os.path.dirname(__file__), "..", "runtime", "make_hostile_corpus.py")
    subprocess.run([sys.executable, maker, "--cli", CLI, "--out", str(tmp_path / "corpus")], check=True,
                   stdout=subprocess.DEVNULL)
    entries = json.load(open(tmp_path / "corpus" / "manifest.json"))
    assert len(entries) >= 50
    for entry in entries:
        if entry["may_pass"]:
            continue
        with pytest.raises(fsrl.Error) as e:
            fsrl.Policy.load(entry["file"])
        assert re.search(entry["expect"], str(e.value)), (entry["file"], str(e.value))


def test_the_version_is_the_runtimes():
    """fsrl.__version__ is what `fsrl-runtime --version` says (one version, from CMakeLists.txt)."""
    out = subprocess.run([CLI, "--version"], capture_output=True, text=True, check=True).stdout
    assert out == f"fsrl-runtime {fsrl.__version__}\n"
    assert re.fullmatch(r"\d+\.\d+\.\d+", fsrl.__version__)
