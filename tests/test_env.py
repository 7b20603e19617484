"""LumenEnv: Gymnasium API, registration, determinism, stability, rewards and argument checks."""

from __future__ import annotations

import inspect
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjlumen
from mjlumen.env import LumenEnv, make_task
from mjlumen.lumen import SETUPS, LumenParams
from mjlumen.observation import OBSERVATION_NAMES
from mjlumen.physics import SimulationUnstableError
from mjlumen.policies import RandomPolicy
from mjlumen.robot import RobotParams

REWARD_TERMS = (
    "reward_progress",
    "reward_step",
    "reward_goal",
    "reward_wrong_branch",
    "reward_escape",
    "reward_wall_force",
)


@pytest.mark.parametrize("env_id", mjlumen.ENV_IDS)
def test_check_env_passes(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=64, height=64)
    check_env(env.unwrapped)
    frame = env.unwrapped.render()
    assert frame.shape == (64, 64, 3) and frame.dtype == np.uint8


def test_registered_ids_and_limits():
    for env_id in mjlumen.ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == mjlumen.MAX_EPISODE_STEPS
    assert gym.make("mjlumen/Bifurcation-C-v0").unwrapped.fixed_lumen == SETUPS["C"]
    assert gym.make("mjlumen/Bifurcation-v0").unwrapped.fixed_lumen is None


def test_spaces_and_observation_table():
    env = LumenEnv(lumen="A")
    assert env.action_space == gym.spaces.Discrete(3)
    assert LumenEnv(lumen="A", actions="extended").action_space == gym.spaces.Discrete(4)
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),)
    assert np.isfinite(env.observation_space.low).all() and np.isfinite(env.observation_space.high).all()
    assert env.observation_space.dtype == np.float32


def _rollout(env_id: str, seed: int, steps: int) -> list:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    policy = RandomPolicy(env, seed=seed)
    trace = [(obs, 0.0, info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        trace.append((obs, reward, info))
        if terminated or truncated:
            obs, info = env.reset()
            trace.append((obs, 0.0, info))
    return trace


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("env_id", ["mjlumen/Bifurcation-v0", "mjlumen/Bifurcation-D-v0"])
def test_same_seed_same_trajectory_bit_for_bit(env_id):
    first, second = _rollout(env_id, 3, 200), _rollout(env_id, 3, 200)
    assert len(first) == len(second)
    for (obs_a, rew_a, info_a), (obs_b, rew_b, info_b) in zip(first, second, strict=True):
        assert obs_a.tobytes() == obs_b.tobytes()
        assert rew_a == rew_b
        assert _same(info_a, info_b)


def test_different_seeds_different_lumens():
    env = gym.make("mjlumen/Bifurcation-v0")
    lumens = set()
    for seed in range(5):
        env.reset(seed=seed)
        lumens.add(env.unwrapped.lumen.params)
    assert len(lumens) == 5


@pytest.mark.parametrize("env_id", mjlumen.ENV_IDS)
def test_random_steps_stay_finite_without_warnings(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=11)
    policy = RandomPolicy(env, seed=11)
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        assert env.observation_space.contains(obs)
        assert sum(w.number for w in env.unwrapped.data.warning) == 0
        assert not info["escaped"]
        if terminated or truncated:
            obs, _ = env.reset()


def test_reward_terms_sum_to_reward_and_follow_their_definitions():
    env = gym.make("mjlumen/Bifurcation-B-v0")
    unwrapped = env.unwrapped
    obs, info = env.reset(seed=0)
    policy = RandomPolicy(env, seed=0)
    seen = set()
    for _ in range(150):
        previous_distance = info["goal_distance"]
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        assert {k for k in info if k.startswith("reward_")} == set(REWARD_TERMS)
        assert reward == pytest.approx(sum(info[t] for t in REWARD_TERMS), abs=1e-12)
        assert info["reward_progress"] == pytest.approx(
            unwrapped.progress_weight * (previous_distance - info["goal_distance"]), abs=1e-12
        )
        assert info["reward_step"] == -unwrapped.step_cost
        excess = max(0.0, info["peak_wall_force"] - unwrapped.safe_wall_force)
        assert info["reward_wall_force"] == pytest.approx(-unwrapped.wall_force_weight * excess)
        seen.update(t for t in REWARD_TERMS if info[t] != 0.0)
        if terminated or truncated:
            obs, info = env.reset()
    assert {"reward_progress", "reward_step"} <= seen


def test_success_and_wrong_branch_terminate_with_their_terms():
    from mjlumen.policies import Heuristic

    env = gym.make("mjlumen/Bifurcation-A-v0")
    obs, _ = env.reset(seed=0)
    policy = Heuristic(env)
    for _ in range(150):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert terminated and info["is_success"] and info["reward_goal"] == env.unwrapped.goal_bonus
    # Advancing straight in setup A (branch to the left) ends in the main daughter: the wrong branch.
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        obs, reward, terminated, truncated, info = env.step(2)
        if terminated or truncated:
            break
    assert terminated and info["wrong_branch"] and not info["is_success"]
    assert info["reward_wrong_branch"] == -env.unwrapped.wrong_branch_penalty


def test_target_main_swaps_the_goal():
    env = LumenEnv(lumen="A", target="main")
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        obs, reward, terminated, truncated, info = env.step(2)
        if terminated:
            break
    assert info["is_success"], "advancing straight reaches the main daughter's goal in setup A"


def test_reset_options_override_the_lumen():
    env = gym.make("mjlumen/Bifurcation-A-v0")
    env.reset(seed=0, options={"lumen": SETUPS["D"]})
    assert env.unwrapped.lumen.params == SETUPS["D"]
    env.reset(seed=0)
    assert env.unwrapped.lumen.params == SETUPS["A"]
    with pytest.raises(ValueError, match="options\\['lumen'\\]"):
        env.reset(options={"lumen": 3})
    with pytest.raises(ValueError, match="options\\['lumen'\\]"):
        env.reset(options={"lumen": "E"})


def test_info_reports_energy_and_mechanics():
    """The paper's energy, recomputed from the state: ½Σk1θ² over the hinges, ½Σk2Δ² over wall contacts (as
    ½ΣF²/k2 from the contact forces; at a settled step every wall contact has F within 5% of k2·Δ)."""
    env = LumenEnv(lumen="D")
    env.reset(seed=0)
    for _ in range(30):
        _, _, terminated, _, info = env.step(2)
        if terminated:
            break
    theta = env.data.qpos[env.physics.hinge_qpos]
    assert info["energy_joint"] == pytest.approx(0.5 * env.robot.joint_stiffness * np.sum(theta**2))
    load = env.physics.wall_load()
    assert load.penetration.size > 0
    assert info["energy_wall"] == pytest.approx(0.5 * np.sum(load.force**2) / env.wall_stiffness)
    assert info["settled"]
    spring = env.wall_stiffness * load.penetration
    assert np.abs(load.force - spring).max() <= 0.05 * spring.max()
    assert info["energy_wall"] == pytest.approx(0.5 * env.wall_stiffness * np.sum(load.penetration**2), rel=0.1)
    assert info["peak_wall_force"] == pytest.approx(load.peak_force) and info["peak_wall_force"] > 0
    assert info["energy"] == pytest.approx(info["energy_joint"] + info["energy_wall"])
    assert isinstance(info["substeps"], int) and isinstance(info["settled"], bool)
    bend = OBSERVATION_NAMES.index("bend_measured")
    obs = env.task.observation(env.task.measure(env.physics))
    assert obs[bend] == pytest.approx(theta[-env.robot.bend_joints :].sum(), abs=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"lumen": "E"}, "lumen"),
        ({"lumen": 3}, "lumen"),
        ({"target": "left"}, "target"),
        ({"actions": "all"}, "actions"),
        ({"render_mode": "human"}, "render_mode"),
        ({"bend_step": 0.0}, "bend_step"),
        ({"advance_step": 1.0}, "advance_step"),
        ({"reset_noise_scale": 2.0}, "reset_noise_scale"),
        ({"width": 4000}, "width"),
        ({"wall_stiffness": -5.0}, "wall_stiffness"),
        ({"wall_stiffness": 1e9}, "wall_stiffness"),
        ({"n_links": 2}, "n_links"),
        ({"joint_stiffness": math.nan}, "joint_stiffness"),
        ({"timestep": 1.0}, "timestep"),
        ({"settle_tolerance": 0.0}, "settle_tolerance"),
        ({"max_substeps": 1}, "max_substeps"),
        ({"goal_past_carina": 3.0}, "goal_past_carina"),
        ({"commit_past_carina": -1.0}, "commit_past_carina"),
        ({"goal_bonus": -1.0}, "goal_bonus"),
        ({"step_cost": math.inf}, "step_cost"),
        ({"height": 8}, "height"),
        ({"lumen": None, "wall_stiffness": -1.0}, "wall_stiffness"),
        ({"robot": "x"}, "robot"),
        ({"robot": {"n_links": 10}}, "robot"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LumenEnv(**{"lumen": "A", **kwargs})


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("bend_step", True),
        ("bend_step", np.True_),
        ("wall_stiffness", "1000"),
        ("wall_stiffness", None),
        ("progress_weight", 1 + 0j),
        ("n_links", 10.0),
        ("n_links", np.float64(10)),
        ("max_substeps", 200.5),
        ("width", np.array([64])),
        ("timestep", "0.005"),
    ],
)
def test_numeric_arguments_of_the_wrong_type_are_refused(name, value):
    with pytest.raises(TypeError, match=f"^{name}=.*must be .* in \\[.*, not "):
        LumenEnv(lumen="A", **{name: value})


def test_numeric_arguments_name_value_and_range():
    with pytest.raises(ValueError, match=r"^settle_tolerance=nan: must be a finite number in \[1e-08, 10\] rad/s$"):
        LumenEnv(lumen="A", settle_tolerance=math.nan)
    with pytest.raises(ValueError, match=r"^bend_step=2.0: .* \[0.001, robot.bend_limit=1.5708\] rad$"):
        LumenEnv(lumen="A", bend_step=2.0)
    with pytest.raises(ValueError, match=r"^max_substeps=10000+: must be an integer in \[2, 5000\]$"):
        LumenEnv(lumen="A", max_substeps=10**400)
    with pytest.raises(ValueError, match="progress_weight"):
        LumenEnv(lumen="A", progress_weight=10**400)  # an int beyond the float range


def test_numpy_numbers_are_accepted_as_plain_numbers():
    env = LumenEnv(
        lumen="A",
        n_links=np.int64(16),
        joint_stiffness=np.float32(0.02),
        wall_stiffness=np.int32(800),
        bend_step=np.float32(0.25),
        max_substeps=np.uint16(300),
        width=np.int64(64),
        timestep=np.float64(0.004),
    )
    assert env.robot.n_links == 16 and type(env.robot.n_links) is int
    assert type(env.robot.joint_stiffness) is float and env.robot.joint_stiffness == pytest.approx(0.02)
    assert type(env.wall_stiffness) is float and env.wall_stiffness == 800.0
    assert type(env.bend_step) is float and type(env.max_substeps) is int and type(env.width) is int
    assert env.model.opt.timestep == 0.004
    env.reset(seed=0)
    assert env.step(np.int64(2))[4]["substeps"] > 0


def test_every_numeric_argument_has_one_declared_range():
    import inspect

    from mjlumen.env import ENV_RANGES

    parameters = inspect.signature(LumenEnv).parameters
    numeric = {n for n, p in parameters.items() if p.annotation in ("float", "int", "float | None", "int | None")}
    assert numeric == set(ENV_RANGES)


@pytest.mark.parametrize("action", [1, np.int64(1), np.uint8(1), np.array(1), np.array([1]), np.array([1], np.int8)])
def test_integer_actions_are_accepted(action):
    env = gym.make("mjlumen/Bifurcation-A-v0")
    env.reset(seed=0)
    env.step(action)
    assert env.unwrapped.task.bend == env.unwrapped.bend_step  # action 1: bend CCW


@pytest.mark.parametrize(
    ("action", "error"),
    [
        (0.9, TypeError),
        (2.7, TypeError),
        (np.float32(1.0), TypeError),
        ("1", TypeError),
        (True, TypeError),
        (np.True_, TypeError),
        (None, TypeError),
        (np.array(1.0), TypeError),
        (np.array([1, 2]), TypeError),
        (np.array([[1]]), TypeError),
        ([1], TypeError),
        (-1, ValueError),
        (3, ValueError),
        (np.array([3]), ValueError),
    ],
)
def test_other_actions_are_refused_naming_action_and_space(action, error):
    env = gym.make("mjlumen/Bifurcation-A-v0")
    env.reset(seed=0)
    before = env.unwrapped.data.qpos.copy()
    with pytest.raises(error, match=r"^action=.*Discrete\(3\)"):
        env.step(action)
    assert env.unwrapped.episode_step == 0 and np.array_equal(env.unwrapped.data.qpos, before)


def test_commanded_insertion_stays_in_the_observation_space_when_the_carriage_overshoots():
    """A lightly damped carriage swings back past its soft limit; the next advance must not command < 0."""
    env = LumenEnv(lumen="A", robot=RobotParams(insertion_damping=1e-4))
    policy_rng = np.random.default_rng(0)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for action in policy_rng.integers(3, size=30).tolist():
            obs, _, terminated, _, _ = env.step(action)
            assert env.observation_space.contains(obs), dict(zip(OBSERVATION_NAMES, obs.tolist(), strict=True))
            if terminated:
                break


def test_a_robot_mujoco_refuses_is_reported_by_its_link_size():
    from mjlumen.verification import unchecked_ranges

    # Inside the verified ranges MuJoCo builds every robot; the guard is for ranges widened later.
    refused = r"^robot: link_radius=5e-05 m, link_length=0.005 m.*MuJoCo refuses"
    with unchecked_ranges(), pytest.raises(ValueError, match=refused):
        LumenEnv(lumen="A", robot=RobotParams(link_radius=5e-5))


def test_lumen_too_narrow_for_the_robot_is_refused():
    narrow = LumenParams(
        diameter=0.003, main_radius=math.inf, bifurcation_distance=0.02, branch_radius=math.inf, bifurcation_angle=0.5
    )
    with pytest.raises(ValueError, match="robot"):
        LumenEnv(lumen=narrow)


def test_bad_action_and_step_before_reset():
    env = LumenEnv(lumen="A")
    with pytest.raises(RuntimeError, match="reset"):
        LumenEnv(lumen=None).step(0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)  # a fixed lumen has its model before reset, but not the episode's state
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(3)
    env.step(2)


def test_reset_options_must_be_a_dict_of_known_keys():
    env = LumenEnv(lumen="A")
    with pytest.raises(ValueError, match=r"options=.*must be a dict"):
        env.reset(options=["lumen", "B"])
    with pytest.raises(ValueError, match=r"unknown key.*'lumenn'.*\['lumen'\]"):
        env.reset(options={"lumenn": "B"})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)  # a refused reset did not start an episode
    env.reset(seed=0, options={})
    env.reset(seed=0, options={"lumen": "B"})
    assert env.lumen.params == SETUPS["B"]


@pytest.mark.parametrize("velocity", [math.nan, 1e30])
def test_unstable_simulation_is_reported_and_blocks_stepping_until_reset(velocity):
    env = gym.make("mjlumen/Bifurcation-A-v0")
    env.reset(seed=0)
    for _ in range(3):
        env.step(2)
    env.unwrapped.data.qvel[:] = velocity  # diverges whatever the accepted parameter ranges
    with pytest.raises(SimulationUnstableError, match="BADQVEL"):
        env.step(2)
    # MuJoCo reset the state after its warning: stepping on would silently restart from the initial pose.
    for action in (2, 0):
        with pytest.raises(SimulationUnstableError, match=r"diverged at step 4 .*call reset\(\)"):
            env.step(action)
    obs, _ = env.reset(seed=0)
    assert env.step(2)[4]["substeps"] > 0 and env.unwrapped.data.time > 0




def test_make_task_has_the_defaults_of_lumen_env():
    """One argument check for both front ends: its defaults are LumenEnv's."""
    env_parameters = inspect.signature(LumenEnv).parameters
    for name, parameter in inspect.signature(make_task).parameters.items():
        assert env_parameters[name].default == parameter.default, name


def test_the_bifurcation_env_leaves_truncation_to_its_time_limit():
    """The shared loop (mjlumen.env.ChainEnv) truncates only a task with a step limit (the tree task's): an
    unwrapped LumenEnv steps past the registered 150 steps without truncating or reporting a limit."""
    env = LumenEnv(lumen="A")
    _, info = env.reset(seed=0)
    assert env.task.max_steps is None and "max_steps" not in info
    for _ in range(160):
        _, _, terminated, truncated, info = env.step(0)  # bend CW only: reaches nothing
        assert not terminated and not truncated and "max_steps" not in info
    assert env.episode_step == 160
