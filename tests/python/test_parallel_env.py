"""fsrl.ParallelEnv: a decentralized scenario's agents with PettingZoo's parallel API, checked
against its documented contract (the package is not in Debian 12): agents named as the
scenario's, spaces returned as the same objects, reset and step returning dicts keyed by the
live agents, agents emptied at the end, one reward per agent where the scenario gives them,
and the same trajectory as the single-agent view for the same seed and actions."""
import os
import shutil

import numpy as np
import pytest

import fsrl

SCRIPTS = os.environ["FSRL_SCRIPTS"]
KICK = os.path.join(SCRIPTS, "inwalk_kick_sharp.lua")
CAR = os.path.join(SCRIPTS, "mountain_car_3d.lua")


def test_the_parallel_api_contract():
    env = fsrl.ParallelEnv(KICK, seed=0)
    assert env.possible_agents == ["vx", "vy", "vtheta"]
    assert env.agents == []
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
    assert [env.action_space(a).n for a in env.possible_agents] == [16, 15, 17]
    obs, infos = env.reset(seed=3)
    assert set(obs) == set(infos) == set(env.possible_agents) == set(env.agents)
    for a in env.agents:
        assert env.observation_space(a).contains(obs[a])
        env.action_space(a).seed(7)
    steps = 0
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
        steps += 1
        for d in (obs, rewards, terminations, truncations, infos):
            assert set(d) == set(actions)
        assert all(isinstance(r, float) for r in rewards.values())
        assert len(set(terminations.values())) == 1 and len(set(truncations.values())) == 1
    assert steps > 1
    assert all("metrics" in i for i in infos.values())  # the episode's end
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({"vx": 0, "vy": 0, "vtheta": 0})
    env.reset(seed=3)
    with pytest.raises(ValueError, match=r"missing \['vtheta'\]"):
        env.step({"vx": 0, "vy": 0})
    with pytest.raises(ValueError, match="action 99 of agent 'vy'"):
        env.step({"vx": 0, "vy": 99, "vtheta": 0})


def test_one_reward_per_agent_and_the_same_trajectory_as_the_single_view(tmp_path):
    # The Mountain Car with a reward of its own per agent (each axis's speed, one of them negated).
    shutil.copy(os.path.join(SCRIPTS, "mountain_car_common.lua"), tmp_path)
    (tmp_path / "car.lua").write_text(open(CAR).read() +
                                      "\nfunction reward(obs, event) return { fx = obs.vx, fy = -obs.vy } end\n")
    car = str(tmp_path / "car.lua")
    parallel, single = fsrl.ParallelEnv(car, seed=1), fsrl.ScenarioEnv(car, seed=1)
    obs_p, _ = parallel.reset(seed=5)
    obs_s, _ = single.reset(seed=5)
    rng = np.random.default_rng(2)
    differed = False
    for _ in range(300):
        a = rng.integers(0, 3, 2)
        obs_p, rewards, term, trunc, _ = parallel.step({"fx": a[0], "fy": a[1]})
        obs_s, _, term_s, trunc_s, info = single.step(a)
        assert (obs_p["fx"] == obs_s).all() and (obs_p["fy"] == obs_s).all()
        assert [rewards["fx"], rewards["fy"]] == list(info["rewards"])  # the scenario's per-axis rewards
        differed = differed or rewards["fx"] != rewards["fy"]
        assert term["fx"] == term_s and trunc["fx"] == trunc_s
        if term_s or trunc_s:
            break
    assert differed, "the per-axis rewards never differed: the test proves nothing"
