"""Reference policies: the heuristic solves every setup and nearly every sampled lumen, reading only the task."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from mjlumen.lumen import SETUPS
from mjlumen.policies import Heuristic, RandomPolicy, is_start
from mjlumen.task import POLICY_VIEW


def _episode(env: gym.Env, policy, seed: int) -> dict:
    obs, info = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return info


@pytest.mark.parametrize("setup", sorted(SETUPS))
def test_heuristic_reaches_the_goal_in_every_setup(setup):
    env = gym.make(f"mjlumen/Bifurcation-{setup}-v0")
    for seed in range(3):
        info = _episode(env, Heuristic(env), seed)
        assert info["is_success"], f"setup {setup}, seed {seed}: ended in {info['segment']}"


def test_heuristic_solves_at_least_90_percent_of_random_lumens():
    env = gym.make("mjlumen/Bifurcation-v0")
    results = [_episode(env, Heuristic(env), 1000 + seed)["is_success"] for seed in range(100)]
    assert np.mean(results) >= 0.9, f"{np.mean(results):.0%} of 100 lumens"


def test_heuristic_also_steers_to_the_main_daughter():
    for setup in sorted(SETUPS):
        env = gym.make(f"mjlumen/Bifurcation-{setup}-v0", target="main")
        assert _episode(env, Heuristic(env), 0)["is_success"], setup


def test_random_policy_is_seeded_and_rarely_succeeds():
    env = gym.make("mjlumen/Bifurcation-A-v0")
    obs = env.observation_space.sample()
    first, second = RandomPolicy(env, seed=1), RandomPolicy(env, seed=1)
    actions = [first(obs) for _ in range(20)]
    assert actions == [second(obs) for _ in range(20)] and len(set(actions)) == 3
    policy = RandomPolicy(env, seed=0)
    successes = [_episode(env, policy, seed)["is_success"] for seed in range(10)]
    assert np.mean(successes) < 0.5


class _PolicyView:
    """Only what the task exposes to a policy: any other attribute the heuristic asked for would raise."""

    def __init__(self, task) -> None:
        for name in POLICY_VIEW:
            setattr(self, name, getattr(task, name))


def _actions(env: gym.Env, policy, seed: int) -> list[int]:
    obs, _ = env.reset(seed=seed)
    actions = []
    while True:
        actions.append(policy(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        if terminated or truncated:
            return actions


def test_heuristic_reads_only_the_policy_view_and_the_observation():
    env = gym.make("mjlumen/Bifurcation-D-v0")
    expected = _actions(env, Heuristic(env), 0)
    view = _PolicyView(env.unwrapped.task)
    assert _actions(env, Heuristic(view), 0) == expected
    assert _actions(env, Heuristic(env.unwrapped.task), 0) == expected


def test_heuristic_notices_a_new_episode_without_reset():
    """Reused over episodes without reset() it acts as a fresh one in each (new lumens included)."""
    env = gym.make("mjlumen/Bifurcation-v0")
    reused = Heuristic(env)
    for seed in range(4):
        assert _actions(env, reused, seed) == _actions(env, Heuristic(env), seed), seed


def test_only_start_observations_look_like_a_start():
    for env_id, policy_of in (("mjlumen/Bifurcation-C-v0", Heuristic), ("mjlumen/Bifurcation-v0", RandomPolicy)):
        env = gym.make(env_id)
        policy = policy_of(env)
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            assert is_start(obs)
            for _ in range(60):
                obs, _, terminated, truncated, _ = env.step(policy(obs))
                assert not is_start(obs)
                if terminated or truncated:
                    break
