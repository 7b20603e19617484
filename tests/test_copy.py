"""copy.deepcopy and pickle round trips of the env: the copy continues bit-identically to the original."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

from mjlumen.env import LumenEnv

STEPS = 60


def _make(kind: str, **kwargs) -> gym.Env:
    """The wrapped env of a registered id ("A", None = random lumens) or the raw LumenEnv ("raw-…")."""
    if kind.startswith("raw-"):
        lumen = kind.removeprefix("raw-")
        return LumenEnv(lumen=None if lumen == "random" else lumen, **kwargs)
    return gym.make(f"mjlumen/Bifurcation-{'' if kind == 'random' else kind + '-'}v0", **kwargs)


def _round_trip(env: gym.Env, how: str) -> gym.Env:
    return copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


def _run(env: gym.Env, actions: list[int]) -> list:
    """Every step's (obs, reward, terminated, truncated, info), resetting (without a seed) at episode ends."""
    trace = []
    for action in actions:
        result = env.step(action)
        trace.append(result)
        if result[2] or result[3]:
            trace.append(env.reset())
    return trace


def _actions(seed: int) -> list[int]:
    # Mostly advances, so that episodes end (success, wrong branch, time limit) and resets draw lumens.
    return np.random.default_rng(seed).choice(3, size=STEPS, p=[0.2, 0.2, 0.6]).tolist()


def _rng_state(env: gym.Env) -> dict:
    return env.unwrapped.np_random.bit_generator.state


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
@pytest.mark.parametrize("kind", ["A", "random", "raw-A", "raw-random"])
def test_copy_after_reset_continues_bit_identically(kind, how):
    env = _make(kind)
    env.reset(seed=3)
    _run(env, _actions(0)[:10])
    clone = _round_trip(env, how)
    assert _rng_state(clone) == _rng_state(env)
    actions = _actions(1)
    # The original runs on first: the copy must not share any state with it.
    original = _run(env, actions)
    copied = _run(clone, actions)
    assert [step[4]["substeps"] for step in copied if len(step) == 5] == [
        step[4]["substeps"] for step in original if len(step) == 5
    ]
    assert _same(copied, original)
    assert _rng_state(clone) == _rng_state(env)
    # Both go on side by side, through further resets with and without a seed.
    for seed in (None, 5):
        first, second = env.reset(seed=seed), clone.reset(seed=seed)
        assert _same(first, second)
        assert _same(_run(env, actions[:20]), _run(clone, actions[:20]))


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
@pytest.mark.parametrize("kind", ["A", "random", "raw-A", "raw-random"])
def test_copy_before_reset_behaves_like_the_original(kind, how):
    env = _make(kind)
    clone = _round_trip(env, how)
    with pytest.raises(RuntimeError, match="reset"):
        clone.unwrapped.step(0)
    assert _same(clone.reset(seed=7), env.reset(seed=7))
    actions = _actions(2)
    assert _same(_run(clone, actions), _run(env, actions))


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copy_views_follow_the_copy_s_own_data(how):
    """The cached views are rebuilt on the copy's MjData, not shared with or detached from it."""
    env = LumenEnv(lumen="A")
    env.reset(seed=0)
    clone = _round_trip(env, how)
    for holder, name, array in (
        (clone.physics, "_hinge_qvel", clone.data.qvel),
        (clone.physics, "_hinge_angles", clone.data.qpos),
        (clone.physics, "_slide_qvel", clone.data.qvel),
        (clone.physics, "_slide_qpos", clone.data.qpos),
        (clone.physics, "_bend_angles", clone.data.qpos),
    ):
        assert np.shares_memory(getattr(holder, name), array), name
    assert clone.physics.data is clone.data and clone.physics.model is clone.model
    assert clone.data is not env.data
    clone.data.warning[1].number += 1  # a copy's warning counters are its own data's
    assert clone.physics._warning_count() == 1 and env.physics._warning_count() == 0


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copy_of_a_rendering_env_renders_the_same_frames(how):
    env = _make("A", render_mode="rgb_array", width=64, height=64)
    env.reset(seed=0)
    _run(env, [2, 2, 1])
    env.render()  # the original has a renderer (an OpenGL context): not copied
    clone = _round_trip(env, how)
    assert clone.unwrapped._renderer is None
    actions = [2, 1, 2, 2]
    assert _same(_run(clone, actions), _run(env, actions))
    frame = clone.render()
    assert frame.shape == (64, 64, 3) and np.array_equal(frame, env.render())
    clone.close()
    assert env.render().shape == (64, 64, 3)  # closing the copy leaves the original's renderer alone


def test_copy_of_a_diverged_env_still_refuses_to_step():
    from mjlumen.physics import SimulationUnstableError

    env = LumenEnv(lumen="A")
    env.reset(seed=0)
    env.data.qvel[:] = np.nan
    with pytest.raises(SimulationUnstableError):
        env.step(2)
    for clone in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        with pytest.raises(SimulationUnstableError, match="diverged at step 1"):
            clone.step(2)
        clone.reset(seed=0)
        clone.step(2)
