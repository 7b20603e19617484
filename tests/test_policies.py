"""Reference policies: the geometric heuristic solves every setup and nearly every sampled lumen."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from mjlumen.lumen import SETUPS
from mjlumen.policies import Heuristic, RandomPolicy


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
