"""The one episode loop: roll a policy out over seeded episodes and keep what every experiment reads.

Rendering, the tabular evaluation and training, the benchmark and the paper protocol all run their
episodes through :func:`rollout`, and turn what they are given into a policy with :func:`as_policy`.

A *policy* is a callable from an observation to an action, with an optional ``reset()`` that the rollout
calls at the start of every episode (after the env's reset), so that a policy that remembers the previous
step (the heuristic) never needs to look into the env to notice a new episode.

This module steps any Gymnasium env by duck typing: it imports neither the env, the reference policies nor
the renderer (the renderer's recorders import it, and the env imports the renderer's scene callback).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """Observation → action; may also have ``reset()``, called at every episode start."""

    def __call__(self, observation: np.ndarray) -> int: ...


Step = Callable[[np.ndarray, int, float, np.ndarray, bool], None]
"""``on_step(observation, action, reward, next_observation, terminated)``: a learner's hook."""


@dataclass
class Episode:
    """What one episode leaves behind.

    Attributes:
        seed: the reset seed (None: the env's random stream continued).
        success: ``info["is_success"]`` of the last step.
        steps: env steps taken.
        episode_return: the sum of the rewards.
        wall_forces: the per-step peak wall force ``info["peak_wall_force"]`` [N], shape (steps,)
            (NaN for an env that does not report it).
        last_info: the info of the last step.
        infos: every step's info, when asked for.
        frames: (H, W, 3) uint8 frames, the initial state's first, when rendering.
    """

    seed: int | None
    success: bool
    steps: int
    episode_return: float
    wall_forces: np.ndarray
    last_info: dict[str, Any]
    infos: list[dict[str, Any]] | None = None
    frames: list[np.ndarray] | None = field(default=None, repr=False)


def as_policy(policy: Any, epsilon: float = 0.0) -> Policy:
    """The callable from observation to action that ``policy`` stands for.

    Args:
        policy: one of
            - a model with ``predict(observation, deterministic=True)``, such as a Stable-Baselines3 model:
              its deterministic action;
            - an agent with ``policy(epsilon)`` returning a callable, such as the tabular
              ``QLearningAgent``: that callable (greedy at ``epsilon`` = 0; it draws on the agent's own
              seeded generator, so a seeded agent gives the same actions every time);
            - any other callable (the heuristic, the random policy, a function): itself, ``reset`` included.
        epsilon: the exploration rate of an agent's policy (refused for the other kinds).

    Spec strings ("heuristic", "random", a ``qtable.npz`` path) need the env and the files, which sit above
    this module: :func:`mjlumen.experiments.policy_spec.make_policy` turns them into one of the above.
    """
    if isinstance(policy, str):
        raise TypeError(
            f"policy={policy!r}: a spec string is resolved by mjlumen.experiments.policy_spec.make_policy(spec, env)"
        )
    if hasattr(policy, "predict"):  # checked first: an SB3 model's own `policy` attribute is a torch module
        _no_epsilon(policy, epsilon)
        return lambda observation: int(policy.predict(observation, deterministic=True)[0])
    if callable(getattr(policy, "policy", None)):
        return policy.policy(epsilon=epsilon)
    if callable(policy):
        _no_epsilon(policy, epsilon)
        return policy
    raise TypeError(
        f"policy={policy!r}: must be a callable from observation to action, have predict() (a Stable-Baselines3 "
        "model) or policy(epsilon) (a Q-learning agent)"
    )


def _no_epsilon(policy: Any, epsilon: float) -> None:
    if epsilon != 0.0:
        raise ValueError(f"epsilon={epsilon!r}: only an agent with policy(epsilon) explores; {policy!r} does not")


def rollout(
    env: Any,
    policy: Any,
    seeds: Iterable[int | None],
    *,
    options: Sequence[dict[str, Any] | None] | None = None,
    render: bool = False,
    keep_infos: bool = False,
    max_steps: int | None = None,
    on_step: Step | None = None,
) -> list[Episode]:
    """Run one episode per seed, in order, on ``env``; return their records.

    Args:
        env: a Gymnasium env (wrapped or not); with ``render``, made with ``render_mode="rgb_array"``.
        policy: anything :func:`as_policy` takes; its ``reset()``, if any, is called after every env reset.
        seeds: reset seed of each episode (None continues the env's random stream).
        options: reset options of each episode (e.g. ``{"lumen": params}``), as many as the seeds.
        render: keep a frame of the initial state and of every step.
        keep_infos: keep every step's info.
        max_steps: end an episode after this many steps even if the env has not (None: only the env ends it).
        on_step: called after every step with ``(observation, action, reward, next_observation, terminated)``,
            before the next action is chosen (a learner updates there).
    """
    if render and (mode := getattr(env, "render_mode", None)) != "rgb_array":
        raise ValueError(f"render_mode={mode!r}: record with render_mode='rgb_array'")
    if max_steps is not None and not (isinstance(max_steps, int) and max_steps >= 1):
        raise ValueError(f"max_steps={max_steps!r}: must be an integer >= 1, or None")
    seeds = list(seeds)
    if options is not None and len(options) != len(seeds):
        raise ValueError(f"options: {len(options)} given for {len(seeds)} seeds; one per episode")
    act = as_policy(policy)
    reset = getattr(act, "reset", None)
    episodes = []
    for seed, option in zip(seeds, options if options is not None else itertools.repeat(None), strict=False):
        observation, info = env.reset(seed=seed, options=option)
        if callable(reset):
            reset()
        frames = [env.render()] if render else None
        infos: list[dict[str, Any]] | None = [] if keep_infos else None
        forces, total, steps = [], 0.0, 0
        while True:
            action = act(observation)
            next_observation, reward, terminated, truncated, info = env.step(action)
            if on_step is not None:
                on_step(observation, action, reward, next_observation, terminated)
            observation = next_observation
            total += reward
            steps += 1
            forces.append(info.get("peak_wall_force", np.nan))
            if frames is not None:
                frames.append(env.render())
            if infos is not None:
                infos.append(info)
            if terminated or truncated or (max_steps is not None and steps >= max_steps):
                break
        episodes.append(
            Episode(
                seed=seed,
                success=bool(info.get("is_success", False)),
                steps=steps,
                episode_return=float(total),
                wall_forces=np.asarray(forces, dtype=float),
                last_info=info,
                infos=infos,
                frames=frames,
            )
        )
    return episodes
