"""The v1 tree ids: ``wall_force_weight=1`` and ``bifurcations_left`` capped at 2, the v0 ids unchanged."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjlumen
from mjlumen.experiments import benchmark
from mjlumen.experiments.benchmark.command import _parser
from mjlumen.experiments.benchmark.config import task_env_kwargs
from mjlumen.experiments.deep import load_hyperparams
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.tree_env import FIXED_TREES, TreeEnv
from mjlumen.tree_observation import TREE_INDEX

LEFT = TREE_INDEX["bifurcations_left"]


@pytest.mark.parametrize("env_id", mjlumen.TREE_V1_ENV_IDS)
def test_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


def test_the_ids_and_their_kwargs():
    assert mjlumen.TREE_V1_ENV_IDS == (
        "mjlumen/Tree-v1",
        "mjlumen/Tree-Depth2-v1",
        "mjlumen/Tree-Depth4-v1",
        "mjlumen/Tree-Depth6-v1",
        "mjlumen/Tree-Depth8-v1",
    )
    assert mjlumen.ALL_ENV_IDS[-10:] == (*mjlumen.TREE_ENV_IDS, *mjlumen.TREE_V1_ENV_IDS)
    trees = (None, *(FIXED_TREES[depth] for depth in mjlumen.TREE_DEPTHS))
    for v0, v1, tree in zip(mjlumen.TREE_ENV_IDS, mjlumen.TREE_V1_ENV_IDS, trees, strict=True):
        assert gym.spec(v0).kwargs == {"tree": tree}  # v0 as it was
        assert gym.spec(v1).kwargs == {"tree": tree, "wall_force_weight": 1.0, "bifurcations_cap": 2}
        env0, env1 = gym.make(v0).unwrapped, gym.make(v1).unwrapped
        assert (env0.wall_force_weight, env0.bifurcations_cap) == (10.0, None)
        assert (env1.wall_force_weight, env1.bifurcations_cap) == (1.0, 2)
        high0, high1 = env0.observation_space.high, env1.observation_space.high
        assert high0[LEFT] == 8.0 and high1[LEFT] == 2.0  # the entry's bound follows the cap
        assert np.array_equal(np.delete(high0, LEFT), np.delete(high1, LEFT))
        assert np.array_equal(env0.observation_space.low, env1.observation_space.low)
    with pytest.raises(ValueError, match=r"version='v2': must be one of \['v0', 'v1'\]"):
        mjlumen.tree_env_ids("v2")


def _episode(env_id: str, seed: int, policy: str = "heuristic"):
    env = gym.make(env_id)
    make = Heuristic if policy == "heuristic" else lambda e: RandomPolicy(e, seed=seed)
    obs, info = env.reset(seed=seed)
    act = make(env)
    steps = [(obs, 0.0, info)]
    while True:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        steps.append((obs, reward, info))
        if terminated or truncated:
            return steps


def test_v1_is_v0_with_the_cap_and_the_weight():
    """The heuristic's depth-8 episode (it reads the tree, not the observation): the same trajectory in both
    versions; v1's bifurcations_left entry is min(info's, 2), its wall-force term −1 × the excess force [N]."""
    v0, v1 = _episode("mjlumen/Tree-Depth8-v0", 0), _episode("mjlumen/Tree-Depth8-v1", 0)
    assert len(v0) == len(v1) and v1[-1][2]["is_success"]
    lefts = [info["bifurcations_left"] for _, _, info in v1]
    assert max(lefts) == 6 and min(lefts) == 0  # info stays uncapped: the catheter's 6 bifurcations
    excess = []
    for (obs0, reward0, info0), (obs1, reward1, info1) in zip(v0, v1, strict=True):
        assert obs1[LEFT] == min(info1["bifurcations_left"], 2) and obs0[LEFT] == info0["bifurcations_left"]
        assert np.array_equal(np.delete(obs0, LEFT), np.delete(obs1, LEFT))
        assert info0["peak_wall_force"] == info1["peak_wall_force"]
        if "reward_wall_force" in info1:  # not in the reset info
            force = max(0.0, info1["peak_wall_force"] - 0.05)  # safe_wall_force 50 mN, both versions
            assert info1["reward_wall_force"] == pytest.approx(-1.0 * force, rel=1e-12, abs=0.0)
            assert info0["reward_wall_force"] == pytest.approx(-10.0 * force, rel=1e-12, abs=0.0)
            assert reward1 - info1["reward_wall_force"] == pytest.approx(reward0 - info0["reward_wall_force"])
            excess.append(force)
    assert max(excess) > 0.1  # the distal airways' rest force (study: 83-272 mN peak per step)


def test_the_cap_is_a_keyword_of_any_tree():
    env = TreeEnv(depth=8, bifurcations_cap=4)
    assert env.observation_space.high[LEFT] == 4.0
    obs, info = env.reset(seed=3)
    assert info["bifurcations_left"] == 6 and obs[LEFT] == 4.0


@pytest.mark.parametrize(
    ("cap", "error", "pattern"),
    [
        (0, ValueError, r"bifurcations_cap=0: must be an integer in \[1, 8\]"),
        (9, ValueError, r"bifurcations_cap=9: must be an integer in \[1, 8\]"),
        (-1, ValueError, r"bifurcations_cap=-1: must be an integer in \[1, 8\]"),
        (2.5, TypeError, r"bifurcations_cap=2.5: must be an integer in \[1, 8\], not float"),
        (2.0, TypeError, r"bifurcations_cap=2.0: must be an integer in \[1, 8\], not float"),
        ("2", TypeError, r"bifurcations_cap='2': must be an integer in \[1, 8\], not str"),
        (True, TypeError, r"bifurcations_cap=True: must be an integer in \[1, 8\], not bool"),
    ],
)
def test_bad_caps_are_refused_by_name(cap, error, pattern):
    with pytest.raises(error, match=pattern):
        TreeEnv(bifurcations_cap=cap)
    with pytest.raises(error, match=pattern):
        gym.make("mjlumen/Tree-Depth4-v1", bifurcations_cap=cap)


def test_bad_weights_are_refused_by_name():
    with pytest.raises(ValueError, match=r"wall_force_weight=-1.0: must be a finite number in \[0, 1e\+09\] 1/N"):
        gym.make("mjlumen/Tree-v1", wall_force_weight=-1.0)


def test_same_seed_same_trajectory():
    """Random trees and a seeded random policy: bit for bit (observations, rewards, every numeric info)."""

    def numbers(steps):
        out = []
        for obs, reward, info in steps:
            values = [v for _, v in sorted(info.items()) if isinstance(v, int | float | bool)]
            out.append(np.concatenate([obs.astype(np.float64), [reward], np.asarray(values, dtype=np.float64)]))
        return np.concatenate(out)

    first, again = _episode("mjlumen/Tree-v1", 7, "random"), _episode("mjlumen/Tree-v1", 7, "random")
    assert numbers(first).tobytes() == numbers(again).tobytes()
    assert numbers(first).tobytes() != numbers(_episode("mjlumen/Tree-v1", 8, "random")).tobytes()


def test_the_benchmark_runs_the_tree_tasks_on_the_version():
    for version in ("v0", "v1"):
        for depth in mjlumen.TREE_DEPTHS:
            assert benchmark.task_env_id(f"tree_depth{depth}", version) == f"mjlumen/Tree-Depth{depth}-{version}"
        for task in ("tree_generalisation", *benchmark.TREE_TRANSFER):
            assert benchmark.task_env_id(task, version) == f"mjlumen/Tree-{version}"
    args = _parser().parse_args(["--env-version", "v1", "--tasks", "tree_depth8,tree_generalisation"])
    assert args.env_version == "v1"
    env = gym.make(benchmark.task_env_id("tree_heldout8", "v1"), **task_env_kwargs("tree_heldout8"))
    assert (env.unwrapped.task.depth, env.unwrapped.wall_force_weight, env.unwrapped.bifurcations_cap) == (6, 1.0, 2)


@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_v1_ids_have_the_v0_hyperparameters(algo):
    for v0, v1 in zip(mjlumen.TREE_ENV_IDS, mjlumen.TREE_V1_ENV_IDS, strict=True):
        assert load_hyperparams(algo, v1) == load_hyperparams(algo, v0) != load_hyperparams(algo, "nope")


def test_v0_models_are_refused_on_v1(tmp_path):
    """A Q-table (by its env id) and an SB3 model (by its observation space) trained on v0 are refused on v1."""
    from stable_baselines3 import DQN

    from mjlumen.agents.tabular import QLearningAgent
    from mjlumen.experiments.tabular import TabularConfig, make_agent

    v0 = gym.make("mjlumen/Tree-Depth4-v0")
    agent = make_agent(v0, TabularConfig(env_id="mjlumen/Tree-Depth4-v0", episodes=1, seed=0, eval_episodes=0))
    path = agent.save(tmp_path / "qtable.npz")
    QLearningAgent.load(path, env=v0)
    with pytest.raises(ValueError, match="trained on mjlumen/Tree-Depth4-v0, not mjlumen/Tree-Depth4-v1"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Tree-Depth4-v1"))
    DQN("MlpPolicy", v0, learning_starts=0, buffer_size=100, seed=0).save(tmp_path / "dqn")
    DQN.load(tmp_path / "dqn", env=v0)
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        DQN.load(tmp_path / "dqn", env=gym.make("mjlumen/Tree-Depth4-v1"))
