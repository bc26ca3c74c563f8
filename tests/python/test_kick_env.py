"""fsrl.KickEnv (python/fsrl/__init__.py over fsrl/run/scenario_stepper.h): the Gymnasium API's
contract, checked as gymnasium.utils.env_checker checks it (Gymnasium is not in Debian 12):
spaces, reset and step signatures and types, seeding, determinism, errors; and no memory
growth over 10,000 resets."""
import os

import numpy as np
import pytest

import fsrl

SCRIPTS = os.environ["FSRL_SCRIPTS"]
KICK = os.path.join(SCRIPTS, "inwalk_kick_sharp.lua")
CAR = os.path.join(SCRIPTS, "mountain_car_3d.lua")


def rollout(env, seed, action_seed, steps=200):
    """Observations, rewards and ends of up to `steps` steps under seeded random actions."""
    env.action_space.seed(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append(np.concatenate([obs, [reward, terminated, truncated], info["rewards"]]))
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return out


def test_spaces_describe_what_reset_and_step_return():
    env = fsrl.KickEnv(KICK, seed=0)
    assert isinstance(env.observation_space, fsrl.Box)
    assert env.observation_space.shape == (4,) and env.observation_space.dtype == np.float64
    assert isinstance(env.action_space, fsrl.MultiDiscrete)
    assert env.action_space.nvec.tolist() == [16, 15, 17]
    assert env.agent_names == ["vx", "vy", "vtheta"] and env.state_names == ["rho", "gamma", "phi", "phaseType"]
    low, high = env.state_ranges
    assert low.tolist() == [0, -70, -90, 0] and high.tolist() == [800, 70, 90, 1]
    env.action_space.seed(1)
    for _ in range(100):
        assert env.action_space.sample() in env.action_space
        assert env.observation_space.sample() in env.observation_space
    assert [16, 15, 17] not in env.action_space and [0, 0] not in env.action_space
    assert np.array([0.5, 0, 0, 0]) in env.observation_space
    assert np.array([0, 0, 0, 2.0]) not in env.observation_space  # phaseType is 0 or 1

    obs, info = env.reset(seed=3)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float64 and obs.shape == (4,)
    assert obs in env.observation_space and isinstance(info, dict)
    result = env.step(env.action_space.sample())
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert obs in env.observation_space
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert info["rewards"].shape == (3,) and np.isclose(info["rewards"].mean(), reward)


def test_seeding_and_determinism():
    a, b = fsrl.KickEnv(KICK, seed=0), fsrl.KickEnv(KICK, seed=123)
    first = a.reset(seed=7)[0]
    np.testing.assert_array_equal(a.reset(seed=7)[0], first)   # the same seed, the same start
    np.testing.assert_array_equal(b.reset(seed=7)[0], first)   # whatever the construction seed
    assert not np.array_equal(a.reset(seed=8)[0], first)
    second = a.reset()[0]                                      # the sequence goes on
    a.reset(seed=8)
    np.testing.assert_array_equal(a.reset()[0], second)
    ra, rb = rollout(a, 11, 5), rollout(b, 11, 5)
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb):
        np.testing.assert_array_equal(x, y)
    rc = rollout(b, 11, 6)
    assert any(not np.array_equal(x, y) for x, y in zip(ra, rc))


def test_episodes_end_with_the_environments_metrics():
    env = fsrl.KickEnv(KICK, seed=2)
    env.action_space.seed(2)
    env.reset()
    for _ in range(100_000):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    assert terminated or truncated
    assert set(info["metrics"]) == {"distance_error", "angle_error", "touched", "goal", "sim_time"}
    with pytest.raises(RuntimeError, match="the episode has ended or not started: call reset"):
        env.step(env.action_space.sample())
    # The Mountain Car: one reward per axis agent, and the step cap as truncation.
    car = fsrl.KickEnv(CAR, seed=1)
    assert car.action_space.nvec.tolist() == [3, 3]
    car.reset()
    steps = 0
    for _ in range(6000):
        obs, reward, terminated, truncated, info = car.step([1, 1])  # no push: never at the goal
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 5000
    assert info["rewards"].shape == (2,)


def test_bad_actions_and_scenarios_raise_with_the_reason(tmp_path):
    env = fsrl.KickEnv(KICK, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="action 15 of agent 'vy' is not in \\[0, 15\\)"):
        env.step([0, 15, 0])
    env.reset()
    with pytest.raises(ValueError, match="2 actions for 3 agents"):
        env.step([0, 0])
    with pytest.raises(ValueError, match="action -1 of agent 'vx'"):
        env.step([-1, 0, 0])
    # The engine underneath keeps its own checks (fsrl.Error), for callers of ScenarioStepper.
    with pytest.raises(fsrl.Error, match="action 15 of agent 'vy' is not in \\[0, 15\\)"):
        env._env.step(np.array([0, 15, 0], dtype=np.int64))
    env.reset()
    with pytest.raises(ValueError, match="one action index per agent"):
        env._env.step(np.zeros((1, 3), dtype=np.int64))
    with pytest.raises(fsrl.ScriptError, match="cannot read scenario file"):
        fsrl.KickEnv(tmp_path / "missing.lua")


def resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_ten_thousand_resets_do_not_grow_memory():
    env = fsrl.KickEnv(KICK, seed=4)
    for _ in range(1000):  # warm up: allocators and Lua's collector reach their steady state
        env.reset()
    before = resident_bytes()
    for _ in range(10_000):
        env.reset()
        env.step([0, 7, 8])
    growth = resident_bytes() - before
    assert growth < 4 << 20, f"resident memory grew by {growth} bytes over 10,000 resets"


def test_the_numpy_learner_example_learns_against_kick_env():
    import subprocess
    import sys
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "numpy_learner.py")
    r = subprocess.run([sys.executable, example, KICK, "--episodes", "12", "--seed", "2"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 6 and lines[-1].startswith("episode    12  epsilon")


def test_a_nul_byte_in_a_path_is_refused_not_cut(tmp_path):
    """KickEnv and train refuse a path with an embedded NUL instead of opening its prefix."""
    with pytest.raises(fsrl.Error, match="the path holds a NUL byte"):
        fsrl.KickEnv(KICK + "\0.ignored")
    with pytest.raises(fsrl.Error, match="holds a NUL byte"):
        fsrl.train(KICK, str(tmp_path / "run") + "\0x", episodes=1, validate=0)
    assert not (tmp_path / "run").exists()


def test_training_into_a_folder_that_holds_a_run_is_refused(tmp_path):
    out = str(tmp_path / "run")
    fsrl.train(KICK, out, episodes=2, validate=0)
    with pytest.raises(fsrl.Error, match="holds a run .*--resume.*--overwrite"):
        fsrl.train(KICK, out, episodes=2, validate=0)
    fsrl.train(KICK, out, episodes=2, validate=0, overwrite=True)


def test_scenario_env_runs_any_scenario_with_its_declared_metrics(tmp_path):
    """fsrl.ScenarioEnv takes any scenario; the metrics a scenario declares follow the
    environment's in info["metrics"] (KickEnv is the same class under the kick's name)."""
    import shutil
    shutil.copy(os.path.join(SCRIPTS, "mountain_car_common.lua"), tmp_path)
    text = open(CAR).read() + """
metrics { headline = { "pushes" }, metric { name = "pushes" }, metric { name = "moved", summary = "rate" } }
local pushes, moved = 0, false
local plain_reset, plain_reward = reset, reward
function reset(rng, world) pushes, moved = 0, false return plain_reset(rng, world) end
function reward(obs, event)
  pushes = pushes + 1
  moved = moved or math.abs(obs.vx) > 0.001
  return plain_reward(obs, event)
end
function episode_metrics(obs, event) return { pushes = pushes, moved = moved } end
"""
    (tmp_path / "car.lua").write_text(text)
    env = fsrl.ScenarioEnv(tmp_path / "car.lua", seed=3)
    assert repr(env).startswith("ScenarioEnv(mountain_car_3d")
    assert issubclass(fsrl.KickEnv, fsrl.ScenarioEnv)
    env.reset(seed=1)
    env.action_space.seed(2)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        if terminated or truncated:
            break
    assert list(info["metrics"])[-2:] == ["pushes", "moved"]  # after the environment's own
    assert info["metrics"]["pushes"] == steps
    assert info["metrics"]["moved"] in (0.0, 1.0)


def test_gymnasium_conventions_unwrapped_and_np_random():
    env = fsrl.KickEnv(KICK, seed=0)
    assert env.unwrapped is env
    env.reset(seed=5)
    a = env.np_random.integers(0, 1000, 5)
    env.reset(seed=5)
    assert (env.np_random.integers(0, 1000, 5) == a).all()  # seeded by reset(seed=...)
    assert env.metadata["render_modes"] == ["rgb_array", "svg"] and env.render_mode is None
    assert env.render() is None  # no render_mode: Gymnasium's None
    env.close()


def test_render_rgb_array_is_the_top_down_picture_rasterized():
    env = fsrl.KickEnv(KICK, seed=0, render_mode="rgb_array")
    assert env.render() is None  # nothing recorded before the first reset
    env.reset(seed=3)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    colours, counts = np.unique(first.reshape(-1, 3), axis=0, return_counts=True)
    assert tuple(colours[counts.argmax()]) == (0x2e, 0x7d, 0x32)  # the field's green fills most of it
    assert ((first == (0x15, 0x65, 0xc0)).all(axis=2)).sum() > 20  # the robot's blue arrow is drawn
    for _ in range(8):
        env.step(np.asarray(env.action_space.nvec) - 1)  # full speed forward, sideways and turning
    later = env.render()  # the walk so far: the frame grows with the paths
    assert later.shape != first.shape or (later != first).any(axis=2).sum() > 100
    svg_env = fsrl.KickEnv(KICK, seed=0, render_mode="svg")
    svg_env.reset(seed=3)
    svg = svg_env.render()
    assert svg.startswith("<svg") and "the episode so far" in svg
    width = np.ceil(float(svg.split("width='", 1)[1].split("'", 1)[0]))
    height = np.ceil(float(svg.split("height='", 1)[1].split("'", 1)[0]))
    assert first.shape[:2] == (height, width)  # the picture's own size, whole pixels


def test_render_refuses_what_it_cannot_draw():
    with pytest.raises(ValueError, match="render_mode 'human' is not one of"):
        fsrl.KickEnv(KICK, render_mode="human")
    with pytest.raises(ValueError, match="environment 'mountain_car_3d' draws no pictures"):
        fsrl.ScenarioEnv(CAR, render_mode="rgb_array")


def test_render_shades_what_the_scenario_highlights():
    env = fsrl.ScenarioEnv(os.path.join(SCRIPTS, "dribble.lua"), seed=1, render_mode="svg")
    env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    assert "fault state" in env.render()  # a random walk leaves the fault bounds at once
