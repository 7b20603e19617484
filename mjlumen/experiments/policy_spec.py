"""Policies named on a command line: ``heuristic``, ``random`` or the path of a saved Q-table.

The second half of the one policy adapter: this turns a name into the object it stands for (it needs the
env and the file, which sit above :mod:`mjlumen.rollout`), then :func:`mjlumen.rollout.as_policy` turns
any object into the callable that the rollout steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from mjlumen.agents.tabular import QLearningAgent
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.rollout import Policy, as_policy

POLICIES = ("heuristic", "random")
"""The built-in policies; any other spec is the path of a Q-table (``.npz``)."""


def check_policy(spec: str) -> None:
    """Refuse a spec that is neither a built-in nor an existing .npz, before any env is built."""
    if spec in POLICIES:
        return
    path = Path(spec)
    if path.suffix != ".npz":
        raise ValueError(f"--policy={spec!r}: must be 'heuristic', 'random' or a Q-table file (.npz)")
    if not path.is_file():
        raise ValueError(f"--policy={spec}: no such file")


def make_policy(policy: Any, env: gym.Env, seed: int | None = 0, epsilon: float = 0.0) -> Policy:
    """The callable from observation to action that ``policy`` stands for, on ``env``.

    Args:
        policy: ``"heuristic"`` (reads ``env``'s lumen), ``"random"`` (seeded with ``seed``), the path of a
            saved Q-table (``str`` or ``Path``; it must fit ``env``; its tie-breaking and exploration are
            seeded with ``seed``), or any object :func:`~mjlumen.rollout.as_policy` takes.
        env: the env the policy will act on.
        seed: seed of the random policy's or the Q-table agent's generator.
        epsilon: exploration rate of a Q-table agent (0: greedy).
    """
    if isinstance(policy, Path):
        policy = str(policy)
    if isinstance(policy, str):
        check_policy(policy)
        if policy == "heuristic":
            policy = Heuristic(env)
        elif policy == "random":
            policy = RandomPolicy(env, seed=seed)
        else:
            policy = QLearningAgent.load(Path(policy), env=env, seed=seed)
    return as_policy(policy, epsilon=epsilon)
