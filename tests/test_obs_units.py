"""The v1 Bifurcation ids (``observation_units="diameters"``): lengths observed in target diameters.

v1 is v0 with every length divided by the target diameter D (and D by the robot's diameter): the same
trajectories and SI infos, the spaces' bounds from the one table, and everything that reads observations
(heuristic, tabular discretiser and saved tables, dm_control suite, vector env, SB3 adapter, benchmark) works on it.
"""

from __future__ import annotations

import inspect
import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import mjlumen
from mjlumen import observation
from mjlumen.agents.tabular import Discretiser, QLearningAgent
from mjlumen.env import LumenEnv
from mjlumen.experiments.tabular import TabularConfig, make_agent
from mjlumen.observation import INDEX, OBSERVATION
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import RobotParams

LENGTHS = [i for i, e in enumerate(OBSERVATION) if e.scale == "diameter"]


def _episode(env_id: str, seed: int, policy: str = "random", steps: int = 150, **kwargs):
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    act = Heuristic(env) if policy == "heuristic" else RandomPolicy(env, seed=seed)
    trace = [(obs, info)]
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(act(obs))
        trace.append((obs, info))
        if terminated or truncated:
            break
    return env, trace


def test_v1_ids_are_the_v0_ids_in_diameters():
    assert mjlumen.env_ids("v0") + mjlumen.env_ids("v1") == mjlumen.ENV_IDS
    for v0, v1 in zip(mjlumen.env_ids("v0"), mjlumen.env_ids("v1"), strict=True):
        assert v1 == v0.removesuffix("-v0") + "-v1"
        a, b = gym.make(v0).unwrapped, gym.make(v1).unwrapped
        assert (a.observation_units, b.observation_units) == ("si", "diameters")
        assert a.fixed_lumen == b.fixed_lumen
        assert gym.spec(v1).max_episode_steps == gym.spec(v0).max_episode_steps
        assert gym.spec(v1).vector_entry_point == mjlumen.VECTOR_ENTRY_POINT
    with pytest.raises(ValueError, match="version='v2'"):
        mjlumen.env_ids("v2")


def test_v0_is_not_reported_out_of_date():
    """Gymnasium calls an id with a higher version "out of date"; mjlumen filters that for its v0 ids (pytest
    resets the filters per test, so this runs in a fresh interpreter with deprecations as errors)."""
    make = "gymnasium.make('mjlumen/Bifurcation-A-v0'); gymnasium.make('mjlumen/Bifurcation-v0')"
    code = f"import gymnasium, mjlumen; {make}"
    result = subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
    # without mjlumen's filter the same make fails: the check above can fail
    reset = "warnings.resetwarnings(); warnings.simplefilter('error')"
    unfiltered = f"import gymnasium, mjlumen, warnings; {reset}; {make}"
    result = subprocess.run([sys.executable, "-c", unfiltered], capture_output=True, text=True, timeout=120)
    assert result.returncode != 0 and "is out of date" in result.stderr


@pytest.mark.parametrize("name", ["A", "D", None])
def test_v1_observation_is_v0_divided_with_the_same_trajectory_and_si_info(name):
    suffix = f"{name}-" if name else ""
    env0, trace0 = _episode(f"mjlumen/Bifurcation-{suffix}v0", seed=4)
    env1, trace1 = _episode(f"mjlumen/Bifurcation-{suffix}v1", seed=4)
    assert len(trace0) == len(trace1) > 10
    task = env1.unwrapped.task
    d = 2 * task.lumen.half_width(task.target)
    divisor = np.ones(len(OBSERVATION))
    divisor[LENGTHS] = d
    divisor[INDEX["target_diameter"]] = task.robot.diameter
    assert divisor.tolist() == observation.divisors("diameters", d, task.robot)
    for (obs0, info0), (obs1, info1) in zip(trace0, trace1, strict=True):
        assert obs1.dtype == np.float32 and env1.observation_space.contains(obs1)
        np.testing.assert_allclose(obs1, obs0.astype(np.float64) / divisor, rtol=1e-6, atol=0)
        assert info0.keys() == info1.keys()
        for key in info0:  # SI info, bit for bit
            assert np.array_equal(np.asarray(info0[key]), np.asarray(info1[key])), key
    assert obs1[INDEX["target_diameter"]] == np.float32(d / task.robot.diameter)


def test_v1_entries_are_of_order_one():
    """Over random episodes every entry of v1 that varies spreads by 0.1–3; in v0 the lengths by under 0.03."""
    values = {v: [] for v in ("v0", "v1")}
    for version in values:
        for seed in range(6):
            _, trace = _episode(f"mjlumen/Bifurcation-{version}", seed=seed)
            values[version] += [obs for obs, _ in trace]
    std = {v: np.std(np.array(rows, dtype=np.float64), axis=0) for v, rows in values.items()}
    assert (std["v0"][LENGTHS] < 0.03).all()
    varying = std["v1"] > 0
    assert varying.sum() >= 22
    assert (std["v1"][varying] > 0.1).all() and (std["v1"][varying] < 3).all()
    spread = {v: s[varying].max() / s[varying].min() for v, s in std.items()}
    assert spread["v1"] < 20 < spread["v0"]


def test_spaces_come_from_the_table_in_either_units():
    robot = RobotParams(n_links=24)
    env = LumenEnv(lumen="B", robot=robot, observation_units="diameters")
    low, high = observation.bounds(robot, "diameters")
    si_low, si_high = observation.bounds(robot)
    assert np.array_equal(env.observation_space.low, np.array(low, np.float32))
    assert np.array_equal(env.observation_space.high, np.array(high, np.float32))
    for i, entry in enumerate(OBSERVATION):
        divisor = {"none": 1.0, "diameter": 1e-3, "robot": robot.diameter}[entry.scale]
        assert (low[i], high[i]) == (si_low[i] / divisor, si_high[i] / divisor)
    # A tip far outside the lumen clamps to the SI bound: in v1 it stays inside the (wider) space.
    state = env.task.measure(env.physics)
    state.tip_x, state.goal_distance = 10.0, 10.0
    obs = env.task.observation(state)
    assert env.observation_space.contains(obs)
    assert obs[INDEX["tip_x"]] == np.float32(observation.POSITION_BOUND / env.task.target_diameter)


def test_the_env_docstring_shows_both_tables():
    doc = inspect.getdoc(LumenEnv)
    assert observation.markdown_table("si") in doc and observation.markdown_table("diameters") in doc
    v1 = observation.markdown_table("diameters")
    assert "| 0–1 | tip_x, tip_y | tip position, entry frame | D | ±0.25/D |" in v1
    assert "| 20 | target_diameter | diameter of the target daughter (the lumen's scale) | d | [0, 0.05]/d |" in v1
    assert "- v1 (issue 12" in doc


def test_bad_units_are_refused_by_name():
    with pytest.raises(ValueError, match=r"observation_units='cm': must be one of \['si', 'diameters'\]"):
        LumenEnv(lumen="A", observation_units="cm")
    with pytest.raises(ValueError, match="observation_units='cm'"):
        observation.bounds(RobotParams(), "cm")
    with pytest.raises(ValueError, match="observation_units='cm'"):
        Discretiser(observation_units="cm")
    with pytest.raises(ValueError, match="scale='length'"):
        observation.Entry("x", "x", "m", "±1", -1.0, 1.0, lambda s: 0.0, "length")
    with pytest.raises(ValueError, match="lengths need one"):
        observation.Entry("x", "x", "m", "±1", -1.0, 1.0, lambda s: 0.0)


@pytest.mark.parametrize("name", ["A", "B", "C", "D"])
def test_heuristic_steers_v1_as_v0(name):
    for seed in (0, 1):
        _, trace0 = _episode(f"mjlumen/Bifurcation-{name}-v0", seed, "heuristic")
        _, trace1 = _episode(f"mjlumen/Bifurcation-{name}-v1", seed, "heuristic")
        assert trace1[-1][1]["is_success"]
        # the tip position it reads is the SI one up to float32 rounding: the same actions, the same episode
        assert len(trace0) == len(trace1)
        assert np.array_equal(trace0[-1][1]["tip_position"], trace1[-1][1]["tip_position"])


def test_heuristic_solves_random_v1_lumens():
    wins = [_episode("mjlumen/Bifurcation-v1", seed, "heuristic")[1][-1][1]["is_success"] for seed in range(10)]
    assert sum(wins) >= 9


def test_discretiser_gives_v1_the_states_of_v0():
    env0, env1 = gym.make("mjlumen/Bifurcation-v0"), gym.make("mjlumen/Bifurcation-v1")
    d0, d1 = Discretiser.for_env(env0), Discretiser.for_env(env1)
    assert (d0.observation_units, d1.observation_units) == ("si", "diameters")
    assert d1.to_dict()["observation_units"] == "diameters" and Discretiser.from_dict(d1.to_dict()) == d1
    states = 0
    for seed in range(4):
        _, trace0 = _episode("mjlumen/Bifurcation-v0", seed)
        _, trace1 = _episode("mjlumen/Bifurcation-v1", seed)
        for (obs0, _), (obs1, _) in zip(trace0, trace1, strict=True):
            assert d0(obs0) == d1(obs1)
            states += 1
    assert states > 100
    # read as v0, a v1 observation would bin the carina distance in (target diameters)/(robot diameters)
    assert any(d0(obs1) != d1(obs1) for obs1, _ in trace1)


def test_saved_tables_refuse_the_other_version(tmp_path):
    v0, v1 = gym.make("mjlumen/Bifurcation-A-v0"), gym.make("mjlumen/Bifurcation-A-v1")
    path = make_agent(v1, TabularConfig(env_id="mjlumen/Bifurcation-A-v1", episodes=1)).save(tmp_path / "v1.npz")
    assert QLearningAgent.load(path, env=v1).discretiser.observation_units == "diameters"
    with pytest.raises(ValueError, match="trained on mjlumen/Bifurcation-A-v1, not mjlumen/Bifurcation-A-v0"):
        QLearningAgent.load(path, env=v0)
    # an env without a registered id: the units decide
    with pytest.raises(ValueError, match="observations in 'diameters' units, the env observes 'si'"):
        QLearningAgent.load(path, env=LumenEnv(lumen="A"))
    old = make_agent(v0, TabularConfig(episodes=1)).save(tmp_path / "v0.npz")
    with pytest.raises(ValueError, match="observations in 'si' units, the env observes 'diameters'"):
        QLearningAgent.load(old, env=LumenEnv(lumen="A", observation_units="diameters"))
    # a table saved before the units were recorded is an SI one
    with np.load(old) as archive:
        q, meta = archive["q"], json.loads(str(archive["metadata"]))
    del meta["discretiser"]["observation_units"]
    legacy = tmp_path / "legacy.npz"
    np.savez_compressed(legacy, q=q, metadata=np.array(json.dumps(meta)))
    assert QLearningAgent.load(legacy, env=v0).discretiser.observation_units == "si"
    with pytest.raises(ValueError, match="observations in 'si' units"):
        QLearningAgent.load(legacy, env=LumenEnv(lumen="A", observation_units="diameters"))


def test_suite_task_in_diameters_is_the_v1_env():
    from mjlumen import suite

    env = suite.load("bifurcation", "setup_c", task_kwargs={"random": 5, "observation_units": "diameters"})
    gym_env = gym.make("mjlumen/Bifurcation-C-v1")
    spec = env.observation_spec()
    assert [float(s.maximum) for s in spec.values()] == gym_env.observation_space.high.tolist()
    time_step = env.reset()
    obs, _ = gym_env.reset(seed=5)
    heuristic = Heuristic(env.task)
    steps = 0
    while not time_step.last():
        flat = np.array(list(time_step.observation.values()), dtype=np.float32)
        assert np.array_equal(flat, obs)
        action = heuristic(flat)
        time_step = env.step(action)
        obs, *_ = gym_env.step(action)
        steps += 1
    assert env.task.last_info["is_success"] and steps > 10


def test_vector_env_and_sb3_adapter_in_v1():
    from gymnasium.utils.env_checker import data_equivalence

    batched = gym.make_vec("mjlumen/Bifurcation-v1", num_envs=3, vectorization_mode="vector_entry_point", nthread=1)
    sync = gym.make_vec("mjlumen/Bifurcation-v1", num_envs=3, vectorization_mode="sync")
    assert batched.single_observation_space == sync.single_observation_space
    rng = np.random.default_rng(2)
    for x, y in zip(batched.reset(seed=9), sync.reset(seed=9), strict=True):
        assert data_equivalence(x, y, exact=True)
    for _ in range(60):
        actions = rng.integers(0, 3, 3)
        for x, y in zip(batched.step(actions), sync.step(actions), strict=True):
            assert data_equivalence(x, y, exact=True)
    assert batched.envs[0].observation_units == "diameters"

    pytest.importorskip("stable_baselines3", reason="the train extra is not installed")
    from mjlumen.sb3 import BatchedVecEnv

    venv = BatchedVecEnv("mjlumen/Bifurcation-A-v1", 2, nthread=1)
    venv.seed(0)
    obs = venv.reset()
    reference, _ = gym.make("mjlumen/Bifurcation-A-v1").reset(seed=0)
    assert np.array_equal(obs[0], reference)
    assert venv.get_attr("observation_units") == ["diameters"] * 2
