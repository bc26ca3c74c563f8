"""fsrl from Python (docs/python.md).

- Policy: the runtime's validated load, decide, decide_batch (without the GIL), inspect.
- train: a training run of the trainer's core, the same files as `fsrl-train train`.
- ScenarioEnv: any scenario's world one step at a time with the Gymnasium API (reset, step,
  observation_space, action_space), for a learner of one's own; KickEnv is its name for the
  in-walk kick. Gymnasium itself is not needed
  (it is not in Debian 12): the spaces here follow gymnasium.spaces' Box, Discrete and
  MultiDiscrete, and tests/python/test_kick_env.py checks the contract as Gymnasium's
  env checker does.
- ParallelEnv: a decentralized scenario's agents, PettingZoo's parallel API (one reward each).
- Error (a RuntimeError) for bad input, ScriptError (an Error) for a bad scenario.
"""
import numpy as np

from ._fsrl import Error, Policy, ScenarioStepper, ScriptError, train
from ._fsrl import version as __version__

__all__ = ["Box", "Discrete", "Error", "KickEnv", "MultiDiscrete", "ParallelEnv", "Policy", "ScenarioEnv",
           "ScenarioStepper", "ScriptError", "train"]


class _Space:
    """What the spaces share: a numpy generator for sample(), seeded by seed()."""

    def __init__(self, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._rng = np.random.default_rng()

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class Box(_Space):
    """Real vectors between low and high (inclusive), as gymnasium.spaces.Box."""

    def __init__(self, low, high, dtype=np.float64):
        self.low = np.asarray(low, dtype=dtype)
        self.high = np.asarray(high, dtype=dtype)
        if self.low.shape != self.high.shape or np.any(self.low > self.high):
            raise ValueError("Box: low and high must have one shape, low <= high")
        super().__init__(self.low.shape, dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype)
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    def sample(self):
        """Uniform where both bounds are finite, else normal (shifted) or exponential, as
        Gymnasium's Box samples."""
        lo, hi = np.isfinite(self.low), np.isfinite(self.high)
        x = self._rng.normal(size=self.shape)
        both, below, above = lo & hi, lo & ~hi, ~lo & hi
        x[both] = self._rng.uniform(self.low[both], self.high[both])
        x[below] = self.low[below] + self._rng.exponential(size=int(below.sum()))
        x[above] = self.high[above] - self._rng.exponential(size=int(above.sum()))
        if self.dtype.kind in "iu":
            x = np.floor(x)
        return x.astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"


class Discrete(_Space):
    """One integer in [0, n), as gymnasium.spaces.Discrete."""

    def __init__(self, n):
        if n < 1:
            raise ValueError("Discrete: n must be at least 1")
        self.n = int(n)
        super().__init__((), np.int64)

    def contains(self, x):
        if isinstance(x, (int, np.integer)) or (isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "iu"):
            return 0 <= int(x) < self.n
        return False

    def sample(self):
        return np.int64(self._rng.integers(self.n))

    def __repr__(self):
        return f"Discrete({self.n})"


class MultiDiscrete(_Space):
    """One integer per entry i in [0, nvec[i]), as gymnasium.spaces.MultiDiscrete."""

    def __init__(self, nvec):
        self.nvec = np.asarray(nvec, dtype=np.int64)
        if self.nvec.ndim != 1 or np.any(self.nvec < 1):
            raise ValueError("MultiDiscrete: nvec must be a vector of counts >= 1")
        super().__init__(self.nvec.shape, np.int64)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype.kind in "iu"
                and bool(np.all(x >= 0)) and bool(np.all(x < self.nvec)))

    def sample(self):
        return self._rng.integers(self.nvec).astype(np.int64)

    def __repr__(self):
        return f"MultiDiscrete({self.nvec.tolist()})"


class ScenarioEnv:
    """Any scenario's world one step at a time, with the Gymnasium API (the in-walk kick, the
    3-D Mountain Car, a behaviour of one's own).

    - observation: the scenario's state features, float64 [dims]. observation_space is a Box
      unbounded for continuous features (a script's features may lie outside the declared
      ranges: the kick's rho does, beyond 800 mm, and the runtime clamps them when deciding)
      and 0..count-1 for discrete ones; state_ranges holds the declared (low, high), which
      the model's basis covers.
    - action: one action index per agent (MultiDiscrete over the agents' action counts; a
      centralized scenario's single agent: Discrete over its joint actions).
    - reward: the step's share of the return (the agents' mean); info["rewards"] holds one
      reward per agent, which a decentralized learner uses as the paper's agents do.
    - terminated: the task's terminal (a goal, the ball out); truncated: the environment's own
      end (its time limit). info["metrics"] at the end of an episode: the environment's metrics
      (for the kick: distance_error, angle_error, touched, goal, sim_time), then those the
      scenario declares (metrics { metric { ... } }, its episode_metrics).
    - reset(seed=s) reseeds the starts: the same seed gives the same starts as
      `fsrl-train train --seed s` draws for its first trial.
    - render_mode "rgb_array": render() gives the episode so far top-down, the picture of
      `fsrl-train evaluate --svg` rasterized (uint8 [height, width, 3]; librsvg through
      PyGObject, Debian's gir1.2-rsvg-2.0 and python3-gi-cairo); "svg": the picture's SVG text.
      Only where the environment draws (the kick world and the soccer field; not the Mountain Car).
    """

    metadata = {"render_modes": ["rgb_array", "svg"], "render_fps": 4}  # a frame per half-step
    render_mode = None

    def __init__(self, scenario, seed=0, render_mode=None):
        self._env = ScenarioStepper(str(scenario), int(seed))
        if render_mode is not None:
            if render_mode not in self.metadata["render_modes"]:
                raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
            if not self._env.draws:
                raise ValueError(f"environment '{self._env.environment}' draws no pictures: render_mode must be None")
            self._env.set_recording(True)
        self.render_mode = render_mode
        dims = self._env.state
        continuous = [d["kind"] == "continuous" for d in dims]
        self.state_ranges = (np.array([d["min"] if c else 0.0 for d, c in zip(dims, continuous)]),
                             np.array([d["max"] if c else d["count"] - 1.0 for d, c in zip(dims, continuous)]))
        low = np.where(continuous, -np.inf, self.state_ranges[0])
        high = np.where(continuous, np.inf, self.state_ranges[1])
        self.observation_space = Box(low, high, dtype=np.float64)
        counts = self._env.action_counts
        self.action_space = Discrete(counts[0]) if len(counts) == 1 else MultiDiscrete(counts)
        self.state_names = [d["name"] for d in dims]
        self.agent_names = list(self._env.agent_names)
        self.spec = None
        self._np_random = None

    @property
    def unwrapped(self):
        """Gymnasium's base environment: this one (nothing wraps it)."""
        return self

    @property
    def np_random(self):
        """Gymnasium's generator for the environment's own draws (a numpy Generator), seeded by
        reset(seed=...). The starts are drawn by the scenario's seeded generator, not by this."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random = np.random.default_rng(int(seed))
        obs = self._env.reset(None if seed is None else int(seed))
        return obs, {}

    def step(self, action):
        actions = np.atleast_1d(np.asarray(action, dtype=np.int64))
        # A bad action is the caller's ValueError (Gymnasium's convention), named as the runtime names it.
        counts = self._env.action_counts
        if actions.ndim != 1 or actions.shape[0] != len(counts):
            raise ValueError(f"{actions.size} actions for {len(counts)} agents")
        for name, a, n in zip(self.agent_names, actions, counts):
            if not 0 <= a < n:
                raise ValueError(f"action {a} of agent '{name}' is not in [0, {n})")
        obs, reward, terminated, truncated, rewards = self._env.step(actions)
        info = {"rewards": rewards}
        if terminated or truncated:
            info["metrics"] = self._env.metrics()
        return obs, float(reward), bool(terminated), bool(truncated), info

    def render(self):
        """The episode so far (render_mode "rgb_array": an RGB array; "svg": SVG text); None
        without a render_mode or before the first reset."""
        if self.render_mode is None:
            return None
        svg = self._env.picture(f"{self._env.name}: the episode so far")
        if not svg:
            return None
        return svg if self.render_mode == "svg" else _rasterize(svg)

    def close(self):
        pass

    def __repr__(self):
        return (f"{type(self).__name__}({self._env.name}: {self._env.environment}, {self.observation_space}, "
                f"{self.action_space})")


def _rasterize(svg):
    """An SVG picture as an RGB array (uint8 [height, width, 3]) with librsvg and cairo."""
    try:
        import gi
        gi.require_version("Rsvg", "2.0")
        from gi.repository import Rsvg
        import cairo
    except (ImportError, ValueError) as e:
        raise Error("render_mode 'rgb_array' needs librsvg through PyGObject (Debian: gir1.2-rsvg-2.0 "
                    f"python3-gi-cairo): {e}") from e
    handle = Rsvg.Handle.new_from_data(svg.encode())
    _, w, h = handle.get_intrinsic_size_in_pixels()  # the picture's own width and height
    width, height = int(np.ceil(w)), int(np.ceil(h))
    surface = cairo.ImageSurface(cairo.FORMAT_RGB24, width, height)
    viewport = Rsvg.Rectangle()
    viewport.x, viewport.y, viewport.width, viewport.height = 0, 0, width, height
    handle.render_document(cairo.Context(surface), viewport)
    surface.flush()
    pixels = np.frombuffer(surface.get_data(), np.uint8).reshape(height, surface.get_stride() // 4, 4)
    return pixels[:, :width, 2::-1].copy()  # cairo's little-endian BGRX to RGB


class KickEnv(ScenarioEnv):
    """ScenarioEnv under the name of its first behaviour, the in-walk kick (any scenario file
    works here too)."""


class ParallelEnv:
    """A decentralized scenario's agents as a PettingZoo-style parallel environment (the
    `pettingzoo.ParallelEnv` API, written from its documentation: the package is not in Debian
    12 and not a dependency). Each agent is one of the scenario's (`vx`, `vy`, `vtheta` for the
    kick), acts with an index into its own actions, and observes the scenario's state; its
    reward is its own where the scenario gives one per agent, else the shared one.

    - reset(seed=None, options=None) -> (observations, infos), dicts keyed by agent.
    - step(actions: {agent: index}) -> (observations, rewards, terminations, truncations, infos);
      once an episode ends, `agents` is empty until the next reset. infos[agent]["metrics"] at
      the end: the episode's metrics (the environment's, then the scenario's).
    - observation_space(agent) and action_space(agent) return the same object on every call.
    """

    metadata = {"render_modes": [], "name": "fsrl_parallel_v0"}
    render_mode = None

    def __init__(self, scenario, seed=0):
        self._single = ScenarioEnv(scenario, seed=seed)
        self.possible_agents = list(self._single.agent_names)
        self.agents = []
        counts = self._single._env.action_counts
        obs_space = self._single.observation_space
        self._observation_spaces = {a: obs_space for a in self.possible_agents}
        self._action_spaces = {a: Discrete(int(n)) for a, n in zip(self.possible_agents, counts)}

    def observation_space(self, agent):
        return self._observation_spaces[agent]

    def action_space(self, agent):
        return self._action_spaces[agent]

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        obs, _ = self._single.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return {a: obs for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("step: the episode has ended or not started: call reset()")
        if set(actions) != set(self.agents):
            missing = sorted(set(self.agents) - set(actions))
            extra = sorted(set(actions) - set(self.agents))
            raise ValueError(f"step: one action per agent ({', '.join(self.agents)}); "
                             f"missing {missing}, unknown {extra}")
        obs, _, terminated, truncated, info = self._single.step([int(actions[a]) for a in self.agents])
        rewards = info["rewards"]
        per_agent = len(rewards) == len(self.agents)
        out = ({a: obs for a in self.agents},
               {a: float(rewards[i] if per_agent else rewards[0]) for i, a in enumerate(self.agents)},
               {a: bool(terminated) for a in self.agents},
               {a: bool(truncated) for a in self.agents},
               {a: ({"metrics": info["metrics"]} if "metrics" in info else {}) for a in self.agents})
        if terminated or truncated:
            self.agents = []
        return out

    def close(self):
        pass
