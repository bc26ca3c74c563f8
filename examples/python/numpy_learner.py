#!/usr/bin/env python3
"""A learner of one's own against fsrl.KickEnv, in numpy: decentralized Sarsa(0) as in the paper
(one agent per action dimension, each with its own table over a coarse grid of the state, all
learning at once from their own rewards), epsilon-greedy with a decaying epsilon. A sketch of how
to plug a Python learner into the simulator and the scenario's features and rewards, not a
substitute for fsrl-train (which learns the kick far better with finite-support bases).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/numpy_learner.py \\
        scripts/inwalk_kick_sharp.lua --episodes 300 --seed 1
"""
import argparse

import numpy as np

import fsrl


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--bins", type=int, default=6, help="grid cells per continuous state dimension")
    ap.add_argument("--alpha", type=float, default=0.2)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    env = fsrl.KickEnv(a.scenario, seed=a.seed)
    rng = np.random.default_rng(a.seed)
    low, high = env.state_ranges
    # Continuous dimensions get `bins` cells; discrete ones (Box bounds finite) one per value.
    finite = np.isfinite(env.observation_space.high)
    sizes = [int(h) + 1 if f else a.bins for h, f in zip(high, finite)]
    counts = np.atleast_1d(env.action_space.nvec if hasattr(env.action_space, "nvec") else [env.action_space.n])
    q = [np.zeros(sizes + [int(n)]) for n in counts]  # one table per agent

    def cell(obs):
        idx = []
        for x, l, h, n, f in zip(obs, low, high, sizes, finite):
            idx.append(int(x) if f else int(np.clip((x - l) / (h - l) * n, 0, n - 1)))
        return tuple(idx)

    def choose(c, epsilon):
        return [int(rng.integers(n)) if rng.random() < epsilon else int(np.argmax(t[c])) for t, n in zip(q, counts)]

    returns, touches = [], []
    for episode in range(a.episodes):
        epsilon = np.exp(-5.0 * episode / a.episodes)
        obs, _ = env.reset()
        c = cell(obs)
        act = choose(c, epsilon)
        ret = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(act)
            ret += reward
            c2 = cell(obs)
            act2 = choose(c2, epsilon)
            for k, t in enumerate(q):  # each agent from its own reward
                target = info["rewards"][k] + (0.0 if terminated else a.gamma * t[c2 + (act2[k],)])
                t[c + (act[k],)] += a.alpha * (target - t[c + (act[k],)])
            if terminated or truncated:
                break
            c, act = c2, act2
        returns.append(ret)
        touches.append(info["metrics"].get("touched", 0.0))
        if (episode + 1) % max(1, a.episodes // 6) == 0:
            last = slice(-max(1, a.episodes // 6), None)
            print(f"episode {episode + 1:5d}  epsilon {epsilon:.3f}  return {np.mean(returns[last]):8.2f}"
                  f"  touched {np.mean(touches[last]):.2f}")


if __name__ == "__main__":
    main()
