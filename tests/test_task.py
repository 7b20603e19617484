"""LumenTask without the Gymnasium env: the observation table, reward terms, termination, the start state."""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np
import pytest

from mjlumen import observation
from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS, Lumen, LumenParams
from mjlumen.observation import INDEX, OBSERVATION, OBSERVATION_NAMES, RAY_ANGLES, RAY_RANGE, named
from mjlumen.physics import LumenPhysics
from mjlumen.policies import Heuristic
from mjlumen.robot import RobotParams
from mjlumen.task import REWARD_TERMS, LumenTask


def _task_and_physics(setup: str = "D", **task_kwargs) -> tuple[LumenTask, LumenPhysics]:
    task = LumenTask(RobotParams(), SETUPS[setup], **task_kwargs)
    lumen = Lumen(SETUPS[setup])
    physics = LumenPhysics.for_lumen(lumen, task.robot, 1000.0, task.goal_point(lumen))
    task.set_lumen(lumen)
    return task, physics


def _run(task: LumenTask, physics: LumenPhysics, seed: int, policy) -> list:
    """A front end of five lines: the episode as (observation, reward, terminated, info) per step."""
    state = task.initialize_episode(physics, np.random.default_rng(seed))
    obs, trace = task.observation(state), []
    for _ in range(150):
        task.before_step(policy(obs), physics)
        obs, reward, terminated, info = task.after_step(physics, *physics.settle())
        trace.append((obs, reward, terminated, info))
        if terminated:
            break
    return trace


def test_the_table_declares_every_entry_once():
    assert len(set(OBSERVATION_NAMES)) == len(OBSERVATION) == 24
    assert tuple(INDEX) == OBSERVATION_NAMES and all(INDEX[e.name] == i for i, e in enumerate(OBSERVATION))
    assert [e.name for e in OBSERVATION if e.name.startswith("ray_")] == [f"ray_{k}" for k in range(len(RAY_ANGLES))]
    assert all(e.doc and e.unit and e.bounds for e in OBSERVATION)
    for robot in (RobotParams(), RobotParams(n_links=30, bend_joints=5, bend_limit=math.radians(120))):
        low, high = observation.bounds(robot)
        assert np.isfinite(low).all() and np.isfinite(high).all() and (np.array(low) < np.array(high)).all()
        assert high[INDEX["insertion"]] == high[INDEX["insertion_measured"]] == robot.length
        assert high[INDEX["bend"]] == robot.bend_limit and high[INDEX["bend_measured"]] == robot.max_bend
        assert high[INDEX["ray_0"]] == RAY_RANGE


def test_the_env_spaces_come_from_the_table():
    robot = RobotParams(n_links=24)
    env = LumenEnv(lumen="A", robot=robot)
    low, high = observation.bounds(robot)
    assert np.array_equal(env.observation_space.low, np.array(low, np.float32))
    assert np.array_equal(env.observation_space.high, np.array(high, np.float32))
    assert env.action_space.n == env.task.n_actions == 3
    assert LumenEnv(lumen="A", actions="extended").action_space.n == 4


def test_the_env_docstring_shows_the_declared_table():
    doc = inspect.getdoc(LumenEnv)
    table = observation.markdown_table()
    assert table in doc, "regenerate the docstring table with mjlumen.observation.markdown_table()"
    assert f"``Box({len(OBSERVATION)},)`` float32" in doc


def test_flat_vector_is_the_named_values_of_the_table():
    task, physics = _task_and_physics("D")
    policy = Heuristic(task)
    state = task.initialize_episode(physics, np.random.default_rng(0))
    for _ in range(40):
        obs = task.observation(state)
        values = {
            e.name: min(max(float(e.value(state)), lo), hi)
            for e, lo, hi in zip(OBSERVATION, task.observation_low, task.observation_high, strict=True)
        }
        assert obs.dtype == np.float32 and obs.shape == (len(OBSERVATION),)
        assert np.array_equal(obs, np.array(list(values.values()), np.float32))
        assert named(obs) == {name: float(np.float32(value)) for name, value in values.items()}
        # The entries measure what their names say.
        tip_x, tip_y, cos_h, sin_h = physics.tip_pose()
        assert named(obs)["tip_x"] == np.float32(tip_x) and named(obs)["tip_heading_sin"] == np.float32(sin_h)
        assert obs[INDEX["bend_measured"]] == np.float32(physics.data.qpos[physics.bend_qpos].sum())
        rays = physics.rays(RAY_ANGLES, RAY_RANGE, cos_h, sin_h)
        assert np.array_equal(obs[INDEX["ray_0"] : INDEX["ray_4"] + 1], np.array(rays, np.float32))
        assert obs[INDEX["in_trunk"]] + obs[INDEX["in_target"]] + obs[INDEX["in_other"]] == 1.0
        task.before_step(policy(obs), physics)
        physics.settle()
        state = task.measure(physics)


def test_values_outside_the_bounds_are_clamped():
    task, physics = _task_and_physics("A")
    state = task.initialize_episode(physics, np.random.default_rng(0))
    far = dataclasses.replace(state, tip_x=3.0, lateral=-1.0, goal_distance=7.0, carina_distance=-1.0)
    obs = task.observation(far)
    assert obs[INDEX["tip_x"]] == np.float32(observation.POSITION_BOUND)
    assert obs[INDEX["lateral_offset"]] == -2.0 and obs[INDEX["goal_distance"]] == np.float32(0.5)
    assert obs[INDEX["carina_distance"]] == np.float32(-observation.POSITION_BOUND)


def test_a_front_end_over_task_and_physics_gives_the_env_s_trajectory():
    """LumenEnv adds nothing to the episode: the same seed gives the same observations, rewards and infos."""
    task, physics = _task_and_physics("C")
    env = LumenEnv(lumen="C")
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        direct = _run(task, physics, seed, Heuristic(task))
        policy = Heuristic(env)
        for expected_obs, expected_reward, expected_end, expected_info in direct:
            obs, reward, terminated, _, info = env.step(policy(obs))
            assert np.array_equal(obs, expected_obs) and reward == expected_reward and terminated == expected_end
            assert info.keys() == expected_info.keys()
            assert all(np.array_equal(info[k], expected_info[k]) for k in info)
        assert terminated and info["is_success"]


def test_reward_terms_sum_to_the_reward():
    task, physics = _task_and_physics("D", progress_weight=50.0, step_cost=0.1, wall_force_weight=20.0)
    previous = task.initialize_episode(physics, np.random.default_rng(3)).goal_distance
    rng = np.random.default_rng(3)
    for _ in range(60):
        task.before_step(int(rng.choice(3, p=[0.2, 0.2, 0.6])), physics)
        obs, reward, terminated, info = task.after_step(physics, *physics.settle())
        terms = {k: info[k] for k in REWARD_TERMS}
        assert reward == sum(terms.values())
        assert terms["reward_progress"] == pytest.approx(50.0 * (previous - info["goal_distance"]), abs=1e-12)
        assert terms["reward_step"] == -0.1
        assert terms["reward_wall_force"] == pytest.approx(-20.0 * max(0.0, info["peak_wall_force"] - 0.05))
        previous = info["goal_distance"]
        if terminated:
            break


def test_termination_success_wrong_branch_and_escape():
    task, physics = _task_and_physics("A")
    state = task.initialize_episode(physics, np.random.default_rng(0))
    assert task.termination(state) == (False, False, False)
    at_goal = dataclasses.replace(state, segment=task.target, arclength=task.goal_arclength)
    assert task.termination(at_goal) == (True, False, False)
    before_goal = dataclasses.replace(at_goal, arclength=task.goal_arclength - 1e-6)
    assert task.termination(before_goal) == (False, False, False)
    committed = dataclasses.replace(state, segment=task.other, arclength=task.commit_arclength)
    assert task.termination(committed) == (False, True, False)
    # Through the wall: lateral beyond the half-width and the centre outside the lumen by more than the margin.
    outside = dataclasses.replace(state, tip_x=0.01, tip_y=0.02, lateral=0.02)
    assert task.termination(outside) == (False, False, True)
    pressed = dataclasses.replace(state, tip_x=0.01, tip_y=state.half_width + 1e-4, lateral=state.half_width + 1e-4)
    assert task.termination(pressed) == (False, False, False), "a wall deformation is not an escape"
    terms = task.reward_terms(at_goal, True, False, False)
    assert terms["reward_goal"] == task.goal_bonus and terms["reward_escape"] == 0.0
    assert task.reward_terms(outside, False, False, True)["reward_escape"] == -task.escape_penalty


def test_start_state_and_lumen_choice():
    task = LumenTask(RobotParams(), None, advance_step=0.002, reset_noise_scale=0.5)
    rng = np.random.default_rng(0)
    sampled = task.choose_lumen(rng)
    assert sampled == LumenParams.sample(np.random.default_rng(0))
    assert task.choose_lumen(rng, {"lumen": "B"}) == SETUPS["B"]
    with pytest.raises(ValueError, match=r"options\['lumen'\]='E'"):
        task.choose_lumen(rng, {"lumen": "E"})
    with pytest.raises(ValueError, match=r"options\['lumen'\]=3"):
        task.choose_lumen(rng, {"lumen": 3})
    fixed, physics = _task_and_physics("B")
    for seed in range(5):
        state = fixed.initialize_episode(physics, np.random.default_rng(seed))
        noise = 0.5 * (np.random.default_rng(seed).uniform() - 0.5)
        assert fixed.insertion == 0.002 * (1.0 + noise) == state.insertion_measured == physics.measured_insertion()
        assert fixed.bend == state.bend_measured == 0.0 and physics.data.time == 0.0
    assert fixed.choose_lumen(rng) == SETUPS["B"]


def test_the_env_and_the_task_share_their_defaults():
    """LumenEnv spells out the task's arguments (Gymnasium documents an env by its kwargs): same defaults."""
    import inspect

    task = inspect.signature(LumenTask).parameters
    env = inspect.signature(LumenEnv).parameters
    shared = [name for name in task if name in env and name not in ("robot", "lumen")]
    # target, actions, 2 action steps, 7 reward weights, 2 carina distances, reset noise, observation units
    assert len(shared) == 15
    for name in shared:
        assert env[name].default == task[name].default, name
