"""The dm_control suite (mjlumen.suite): conformance, the same trajectories as LumenEnv, errors, copies."""

from __future__ import annotations

import copy
import math
import os
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from absl.testing import absltest
from dm_control.rl import control
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env
from shimmy import DmControlCompatibilityV0

from mjlumen import MAX_EPISODE_STEPS, suite
from mjlumen.model import POOL_CAPACITY
from mjlumen.observation import OBSERVATION_NAMES
from mjlumen.physics import LumenPhysics, SimulationUnstableError
from mjlumen.policies import Heuristic
from mjlumen.robot import RobotParams
from mjlumen.suite.bifurcation import GYMNASIUM_IDS
from mjlumen.suite.control import PhysicsDivergedError
from mjlumen.task import POLICY_VIEW

TASKS = [task for _, task in suite.ALL_TASKS]


def _flat(observation) -> np.ndarray:
    return np.array([observation[name] for name in OBSERVATION_NAMES], dtype=np.float32)


def test_the_tasks_are_the_registered_envs():
    expected = tuple(("bifurcation", task) for task in GYMNASIUM_IDS)
    assert expected == suite.ALL_TASKS
    assert set(suite.BENCHMARKING) == set(suite.ALL_TASKS) and suite.EXTRA == ()
    assert suite.TASKS_BY_DOMAIN["bifurcation"] == tuple(GYMNASIUM_IDS) and len(suite.TASKS_BY_DOMAIN) == 1
    assert set(GYMNASIUM_IDS.values()) == set(__import__("mjlumen").env_ids("v0"))  # v1: observation_units


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_trajectory_as_lumen_env(task):
    """Three episodes (a seed, then reset() twice) of seeded random actions: every observation, reward, end,
    discount and info equal to the Gymnasium env's, bit for bit."""
    env = suite.load("bifurcation", task, task_kwargs={"random": 7})
    gym_env = gym.make(GYMNASIUM_IDS[task])
    rng = np.random.default_rng(3)
    steps = 0
    for episode in range(3):
        time_step = env.reset()
        obs, info = gym_env.reset(seed=7 if episode == 0 else None)
        assert time_step.first() and np.array_equal(_flat(time_step.observation), obs)
        assert env.task.last_info.keys() == info.keys()
        while not time_step.last():
            action = int(rng.integers(3))
            time_step = env.step(action)
            obs, reward, terminated, truncated, info = gym_env.step(action)
            steps += 1
            assert np.array_equal(_flat(time_step.observation), obs)
            assert time_step.reward == reward
            assert time_step.last() == (terminated or truncated)
            for key, value in info.items():
                assert np.array_equal(env.task.last_info[key], value), key
        assert time_step.discount == (0.0 if terminated else 1.0)
        assert env.task.last_info["is_success"] == info["is_success"]
    assert steps > 50


@pytest.mark.parametrize("task", ["setup_a", "random"])
def test_step_limit_is_a_truncation_with_discount_one(task):
    env = suite.load("bifurcation", task, task_kwargs={"random": 1, "max_episode_steps": 4})
    gym_env = gym.make(GYMNASIUM_IDS[task], max_episode_steps=4)
    time_step, _ = env.reset(), gym_env.reset(seed=1)
    for step in range(4):
        assert not time_step.last(), step
        time_step = env.step(1)
        obs, reward, terminated, truncated, _ = gym_env.step(1)
        assert np.array_equal(_flat(time_step.observation), obs) and time_step.reward == reward
    assert truncated and not terminated
    assert time_step.last() and time_step.discount == 1.0
    assert env.step(1).first()  # dm_env: the step after LAST starts a new episode


def test_termination_has_discount_zero_and_the_terms_are_readable():
    env = suite.load("bifurcation", "setup_a", task_kwargs={"random": 0})
    time_step = env.reset()
    while not time_step.last():
        time_step = env.step(2)  # advance only: into the main daughter, the wrong branch
    info = env.task.last_info
    assert time_step.discount == 0.0 and info["wrong_branch"] and not info["is_success"]
    terms = [key for key in info if key.startswith("reward_")]
    assert len(terms) == 6 and math.isclose(sum(info[key] for key in terms), time_step.reward)
    assert info["substeps"] > 0 and info["energy"] == info["energy_joint"] + info["energy_wall"]
    assert info["peak_wall_force"] >= 0.0


def test_physics_is_dm_control_physics_on_the_shared_model_and_data():
    env = suite.load("bifurcation", "setup_b", task_kwargs={"random": 0})
    env.reset()
    for _ in range(5):
        env.step(1)
    physics = env.physics
    lumen = physics.lumen
    assert physics.model.ptr is lumen.model and physics.data.ptr is lumen.data  # wrapped, not copied
    qpos = physics.named.data.qpos["hinge_3"]
    assert qpos.shape == (1,) and qpos[0] == lumen.data.qpos[lumen.hinge_qpos[3]] != 0.0
    assert np.shares_memory(physics.data.qpos, lumen.data.qpos)
    bend = sum(physics.named.data.qpos[f"hinge_{i}"][0] for i in range(15, 18))
    assert bend == pytest.approx(lumen.measured_bend())
    assert env.task.last_info["substeps"] == physics.substeps > 0


def test_a_lumen_beyond_the_pool_rebinds_the_physics_to_a_model_of_its_own():
    """Setup C (curved walls) in a pool too small: load_lumen gives it a model of its own, and the
    dm_control physics wraps that model and data."""
    env = suite.load("bifurcation", "setup_c", task_kwargs={"random": 0})
    full = env.physics.lumen
    small = LumenPhysics.for_robot(RobotParams(), full.wall_stiffness, None, dict(POOL_CAPACITY, wall_main_outer=2))
    env.task.lumen_task.lumen = None  # the task takes the lumen anew
    env.physics.bind(small)
    assert env.physics.data.ptr is small.data
    time_step = env.reset()
    rebound = env.physics.lumen
    assert rebound is not small and env.physics.model.ptr is rebound.model and env.physics.data.ptr is rebound.data
    assert env.physics.named.data.qpos["insertion"][0] == rebound.measured_insertion() > 0.0
    gym_env = gym.make(GYMNASIUM_IDS["setup_c"])
    assert np.array_equal(_flat(time_step.observation), gym_env.reset(seed=0)[0])
    for action in (2, 1, 2, 2):
        assert np.array_equal(_flat(env.step(action).observation), gym_env.step(action)[0])


def test_one_environment_step_is_one_lumen_physics_settle(monkeypatch):
    """The step runs LumenPhysics.settle itself (the code LumenEnv runs), once, with the task's settings."""
    calls = []
    settle = LumenPhysics.settle

    def counted(self, max_substeps, tolerance):
        calls.append((max_substeps, tolerance))
        return settle(self, max_substeps, tolerance)

    monkeypatch.setattr(LumenPhysics, "settle", counted)
    env = suite.load("bifurcation", "setup_a", {"max_substeps": 150, "settle_tolerance": 0.04})
    env.reset()
    time = env.physics.data.time
    env.step(2)
    assert calls == [(150, 0.04)]
    assert env.physics.data.time == pytest.approx(time + env.task.last_info["substeps"] * env.physics.timestep())


def test_flat_observation_is_the_gymnasium_vector():
    env = suite.load("bifurcation", "setup_c", {"random": 2}, {"flat_observation": True})
    gym_env = gym.make(GYMNASIUM_IDS["setup_c"])
    time_step, (obs, _) = env.reset(), gym_env.reset(seed=2)
    assert list(time_step.observation) == [control.FLAT_OBSERVATION_KEY]
    assert np.array_equal(time_step.observation["observations"], obs)
    assert np.array_equal(env.step(0).observation["observations"], gym_env.step(0)[0])


@pytest.mark.parametrize("task", ["setup_a", "setup_b", "setup_c", "setup_d"])
def test_the_heuristic_reaches_the_goal_through_the_suite(task):
    """The README's policy example: the heuristic reads the task's policy view and the flat observation."""
    env = suite.load("bifurcation", task, {"random": 0}, {"flat_observation": True})
    heuristic = Heuristic(env.task)
    assert set(POLICY_VIEW) <= set(dir(env.task))
    time_step = env.reset()
    while not time_step.last():
        time_step = env.step(heuristic(time_step.observation["observations"]))
    assert env.task.last_info["is_success"] and time_step.discount == 0.0


def test_a_random_task_draws_a_new_lumen_every_episode():
    env = suite.load("bifurcation", "random", task_kwargs={"random": 0})
    lumens = []
    for _ in range(3):
        env.reset()
        lumens.append(env.task.lumen_task.lumen.params)
    assert len(set(lumens)) == 3


def test_task_kwargs_reach_the_task_and_are_checked():
    env = suite.load("bifurcation", "setup_a", {"wall_stiffness": 800, "actions": "extended", "target": "main"})
    assert env.action_spec().num_values == 4 and env.task.lumen_task.target == "main"
    assert env.physics.lumen.wall_stiffness == 800.0
    with pytest.raises(ValueError, match=r"wall_stiffness=5000.*\[300, 2000\] N/m"):
        suite.load("bifurcation", "setup_a", {"wall_stiffness": 5000})
    with pytest.raises(ValueError, match=r"max_episode_steps=0"):
        suite.load("bifurcation", "setup_a", {"max_episode_steps": 0})
    with pytest.raises(ValueError, match=r"\['lumen'\]: not task arguments"):
        suite.load("bifurcation", "setup_a", {"lumen": "B"})
    with pytest.raises(TypeError, match=r"random='seed'"):
        suite.load("bifurcation", "setup_a", {"random": "seed"})
    with pytest.raises(ValueError, match=r"random=-1: must be a seed >= 0"):
        suite.load("bifurcation", "setup_a", {"random": -1})
    with pytest.raises(ValueError, match=r"environment_kwargs \['time_limit'\].*max_episode_steps"):
        suite.load("bifurcation", "setup_a", environment_kwargs={"time_limit": 10.0})
    with pytest.raises(ValueError, match=r"domain_name='cartpole'"):
        suite.load("cartpole", "balance")
    with pytest.raises(ValueError, match=r"task_name='setup_e'.*setup_d"):
        suite.load("bifurcation", "setup_e")
    with pytest.raises(ValueError, match="visualize_reward"):
        suite.load("bifurcation", "setup_a", visualize_reward=True)
    with pytest.raises(ValueError, match=r"task='setup_e'.*bifurcation/setup_a"):
        suite.load("setup_e")


def test_a_task_alone_names_the_same_environment():
    first = suite.load("bifurcation", "setup_b", {"random": 3}).reset().observation
    for task in ("bifurcation/setup_b", "setup_b"):
        observation = suite.load(task, task_kwargs={"random": 3}).reset().observation
        assert all(np.array_equal(observation[key], first[key]) for key in first)


def test_actions_are_checked_as_lumen_env_checks_them():
    env = suite.load("bifurcation", "setup_a")
    env.reset()
    for action in (np.int64(1), np.array(2), np.array([0], dtype=np.int32), 1):
        assert env.step(action).mid()
    with pytest.raises(TypeError, match=r"action=1\.0"):
        env.step(1.0)
    with pytest.raises(ValueError, match=r"action=3: must be in \[0, 2\]"):
        env.step(3)


def test_divergence_raises_and_blocks_stepping_until_reset():
    env = suite.load("bifurcation", "setup_a", task_kwargs={"random": 0})
    env.reset()
    for _ in range(3):
        env.step(2)
    env.physics.data.qvel[:] = math.nan
    with pytest.raises(PhysicsDivergedError, match="BADQVEL") as raised:
        env.step(2)
    assert isinstance(raised.value, SimulationUnstableError) and isinstance(raised.value, control.PhysicsError)
    for action in (2, 0):
        with pytest.raises(PhysicsDivergedError, match=r"diverged at step 4 .*call reset\(\)"):
            env.step(action)
    env.reset()
    assert env.step(2).mid() and env.physics.data.time > 0


def test_deepcopy_and_pickle_continue_bit_identically():
    env = suite.load("bifurcation", "random", task_kwargs={"random": 4})
    env.reset()
    for _ in range(6):
        env.step(1)
    clones = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    for clone in clones:
        assert clone.physics.lumen is not env.physics.lumen and clone.physics.data.ptr is clone.physics.lumen.data
    rng = np.random.default_rng(0)
    for _ in range(2 * MAX_EPISODE_STEPS // 10):
        action = int(rng.integers(3))
        expected = env.step(action)
        for clone in clones:
            time_step = clone.step(action)
            assert time_step.step_type == expected.step_type and time_step.reward == expected.reward
            assert np.array_equal(_flat(time_step.observation), _flat(expected.observation))
            assert clone.task.last_info["substeps"] == env.task.last_info["substeps"]


def test_renders_the_top_camera():
    env = suite.load("bifurcation", "setup_d")
    env.reset()
    frame = env.physics.render(height=64, width=64, camera_id="top")
    assert frame.shape == (64, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0


# -- the Gymnasium view through shimmy -----------------------------------------------------------------
@pytest.mark.parametrize("task", TASKS)
def test_shimmy_view_passes_gymnasium_check_env(task):
    env = DmControlCompatibilityV0(suite.load("bifurcation", task, task_kwargs={"random": 0}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # check_env's warnings are failures too
        check_env(env, skip_render_check=True)


@pytest.mark.filterwarnings("ignore:.*alternative render modes")  # check_env wants a gymnasium.make id for that
def test_shimmy_view_renders_and_passes_check_env_with_rendering():
    env = DmControlCompatibilityV0(
        suite.load("bifurcation", "setup_a"), render_mode="rgb_array", render_kwargs={"camera_id": "top"}
    )
    check_env(env)
    env.reset(seed=0)
    assert env.render().shape == (240, 320, 3)


@pytest.mark.parametrize("task", ["setup_d", "random"])
def test_shimmy_reset_seed_gives_the_lumen_env_episode(task):
    """shimmy's reset(seed=s) sets a RandomState(s), which the task reads as the seed s."""
    env = DmControlCompatibilityV0(suite.load("bifurcation", task))
    gym_env = gym.make(GYMNASIUM_IDS[task])
    for seed in (0, 11):
        obs, _ = env.reset(seed=seed)
        expected, _ = gym_env.reset(seed=seed)
        assert np.array_equal(_flat(obs), expected)
        for action in (2, 2, 1, 2, 0):
            assert np.array_equal(_flat(env.step(action)[0]), gym_env.step(action)[0])


def test_a_used_random_state_seeds_a_reproducible_generator():
    from mjlumen.suite.control import generator

    used = np.random.RandomState(5)
    used.random()
    first = generator(copy.deepcopy(used)).random()
    assert first == generator(copy.deepcopy(used)).random()
    assert first != generator(5).random()  # not mistaken for the fresh RandomState(5)


# -- dm_env's conformance tests, for every task --------------------------------------------------------
class _Conformance(test_utils.EnvironmentTestMixin):
    task_name = ""
    max_episode_steps = MAX_EPISODE_STEPS

    def make_object_under_test(self):
        return suite.load(
            "bifurcation", self.task_name, {"random": 0, "max_episode_steps": self.max_episode_steps}
        )

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(60):
            yield np.int64(2 if rng.random() < 0.8 else rng.integers(2))  # mostly advance: episodes end

    def test_an_episode_ends(self):
        self.reset_environment()
        for action in self.make_action_sequence():
            step = self.step_environment(action)
            if step.last():
                self.assertIn(step.discount, (0.0, 1.0))
                return
        self.fail("no episode ended within the action sequence")


for _task in TASKS:
    for _limit, _suffix in ((MAX_EPISODE_STEPS, ""), (5, "_truncated")):
        _name = f"TestConformance_{_task}{_suffix}"
        globals()[_name] = type(
            _name, (_Conformance, absltest.TestCase), {"task_name": _task, "max_episode_steps": _limit}
        )
del _task, _limit, _suffix, _name


def test_conformance_classes_cover_every_task():
    classes = _Conformance.__subclasses__()
    assert {cls.task_name for cls in classes} == set(TASKS) and len(classes) == 2 * len(TASKS)


def test_the_viewer_runtime_steps_the_env_with_a_policy():
    """What dm_control.viewer.launch(env, policy) runs, without its window: its Runtime, ticked. In a
    subprocess, as the viewer loads GLFW."""
    script = """
from dm_control.viewer import runtime
from mjlumen import suite
from mjlumen.policies import Heuristic
from mjlumen.robot import RobotParams
env = suite.load("bifurcation", "setup_a", {"random": 0}, {"flat_observation": True})
heuristic = Heuristic(env.task)
viewer_runtime = runtime.Runtime(env, lambda time_step: heuristic(time_step.observation["observations"]))
for _ in range(100):
    viewer_runtime.tick(0.05, paused=False)
assert viewer_runtime.state == runtime.State.STOPPED, viewer_runtime.state
assert env.task.last_info["is_success"] and env.task.episode_step > 20
"""
    environ = {**os.environ, "MUJOCO_GL": "egl"}
    environ.pop("DISPLAY", None)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, env=environ)
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_readme_example_runs():
    """The first code block of the README's dm_control section, as it stands."""
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    section = readme[readme.index("## dm_control\n") :]
    example = section[section.index("```python\n") + len("```python\n") : section.index("```\n", 1)]
    assert "suite.load" in example
    environ = {**os.environ, "MUJOCO_GL": "egl"}
    result = subprocess.run([sys.executable, "-c", example], capture_output=True, text=True, timeout=300, env=environ)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0.0 True" in result.stdout  # the heuristic reached the goal: discount 0, is_success
