"""Property-based tests (hypothesis): every input is refused with an error naming it, or the env runs.

Env arguments, LumenParams fields and actions over arbitrary floats, ints, numpy scalars, nan/inf, huge and
tiny values and wrong types. The allowed ranges are read from the declared tables (``ENV_RANGES``), never
restated here. Example counts come from the hypothesis profile (``tests/conftest.py``): a few hundred in
``make test``, thousands with ``HYPOTHESIS_PROFILE=thorough`` (``make test-slow``).
"""

from __future__ import annotations

import dataclasses
import math
import re
import time

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from mjlumen.env import ENV_RANGES, LumenEnv
from mjlumen.lumen import SETUPS, LumenParams
from mjlumen.physics import SimulationUnstableError
from mjlumen.robot import ROBOT_RANGES, RobotParams
from mjlumen.validation import Range

pytestmark = pytest.mark.properties

STEPS = 6
"""Random steps run by every env that was accepted."""

STEP_SECONDS = 1.0
"""Longest wall-clock time of one step [s]."""

OPTIONAL = {"n_links", "joint_stiffness", "timestep"}
"""Arguments whose default is None (the robot's or the model's own value)."""

DEFAULT_ROBOT = RobotParams()



def _examples(weight: float) -> settings:
    """This test's share of the profile's examples (the profile sets the scale, the weight the mix)."""
    return settings(max_examples=max(1, round(weight * settings.default.max_examples)))


# -- strategies ---------------------------------------------------------------------------------------------

SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, 1e308, -1e308, 2**63, -(2**63), 10**400]

ANYTHING = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**80), max_value=2**80),
    st.sampled_from(SPECIAL),
    st.floats(width=32, allow_nan=True, allow_infinity=True).map(np.float32),
    st.floats(allow_nan=True, allow_infinity=True).map(np.float64),
    st.integers(min_value=-(2**63), max_value=2**63 - 1).map(np.int64),
    st.integers(min_value=0, max_value=255).map(np.uint8),
    st.booleans(),
    st.just(np.True_),
    st.none(),
    st.text(max_size=4),
    st.complex_numbers(max_magnitude=10, allow_nan=False),
    st.lists(st.integers(min_value=0, max_value=3), max_size=2),
    st.integers(min_value=0, max_value=3).map(lambda k: np.array([k])),
)
"""Any value at all: numbers of every kind, specials, and wrong types."""


def _inside(allowed: Range, robot: RobotParams = DEFAULT_ROBOT) -> st.SearchStrategy:
    """Values inside a declared range (with its bounds, log-spread magnitudes, numpy types)."""
    low, high = allowed.bounds(robot)
    if allowed.integer:
        values = st.integers(min_value=int(low), max_value=int(high))
        return st.one_of(values, st.sampled_from([int(low), int(high)]), values.map(np.int64), values.map(np.int32))
    floor = math.nextafter(low, math.inf) if allowed.open_low else low
    values = st.floats(min_value=floor, max_value=high)
    strategies = [values, st.sampled_from([floor, high]), values.map(np.float64)]
    if floor > 0.0:  # wide positive ranges: every decade, not just the top one
        strategies.append(st.floats(math.log10(floor), math.log10(high)).map(lambda e: min(max(10.0**e, floor), high)))
    float32 = values.map(np.float32).filter(lambda v: floor <= float(v) <= high)
    return st.one_of(*strategies, float32)


def _near(allowed: Range, robot: RobotParams = DEFAULT_ROBOT) -> st.SearchStrategy:
    """Values just outside and just inside the bounds."""
    low, high = allowed.bounds(robot)
    edges = [low, high, math.nextafter(low, -math.inf), math.nextafter(high, math.inf), low - 1, high + 1]
    if allowed.integer:
        edges += [float(low), float(high)]
    return st.sampled_from(edges)


# -- the oracle and the run -----------------------------------------------------------------------------------


def _expected(name: str, value: object, robot: RobotParams = DEFAULT_ROBOT) -> type[Exception] | None:
    """The error a numeric argument must raise (None: accepted), restated from the documented rules."""
    allowed = ENV_RANGES[name]
    if value is None and name in OPTIONAL:
        return None
    if isinstance(value, bool | np.bool_):
        return TypeError
    integers = (int, np.integer)
    if not isinstance(value, integers if allowed.integer else (*integers, float, np.floating)):
        return TypeError
    low, high = allowed.bounds(robot)
    if isinstance(value, int | np.integer):
        inside = low <= int(value) <= high
    else:
        inside = math.isfinite(value) and low <= float(value) <= high
    return None if inside and not (allowed.open_low and value == low) else ValueError


def _run(env: LumenEnv, seed: int) -> None:
    """N random steps: finite observations inside the space, no MuJoCo warning, none over STEP_SECONDS."""
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs) and np.isfinite(obs).all()
    actions = np.random.default_rng(seed).integers(env.action_space.n, size=STEPS)
    for action in actions.tolist():
        start = time.perf_counter()
        try:
            obs, reward, terminated, _, info = env.step(action)
        except SimulationUnstableError as error:
            raise AssertionError(f"an accepted env diverged: {error.summary}") from None
        elapsed = time.perf_counter() - start
        assert elapsed < STEP_SECONDS, f"a step took {elapsed:.2f} s ({info['substeps']} substeps)"
        assert np.isfinite(obs).all() and env.observation_space.contains(obs), obs
        assert math.isfinite(reward)
        assert sum(w.number for w in env.data.warning) == 0
        if terminated:
            obs, _ = env.reset()


def _refusal_names(error: Exception, names: object) -> bool:
    """The message names one of ``names`` (as a word: ``link_length/2`` names link_length)."""
    return any(re.search(rf"\b{name}\b", str(error)) for name in names)


# -- env arguments -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(ENV_RANGES))
@_examples(1.0)
@given(data=st.data(), seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_every_env_argument_is_refused_by_name_or_runs(name, data, seed):
    allowed = ENV_RANGES[name]
    value = data.draw(st.one_of(ANYTHING, _inside(allowed), _near(allowed)), label=name)
    expected = _expected(name, value)
    try:
        env = LumenEnv(lumen="A", **{name: value})
    except (TypeError, ValueError) as error:
        assert type(error) is expected, f"{name}={value!r} raised {error!r}, expected {expected}"
        assert str(error).startswith(f"{name}="), error
        return
    assert expected is None, f"{name}={value!r} was accepted, expected {expected.__name__}"
    event("accepted: env ran")
    _run(env, seed)


@_examples(2.0)
@given(data=st.data(), seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_accepted_env_arguments_together_run(data, seed):
    """Several arguments from their ranges at once (a random lumen): a relation between them may be refused,
    naming one of them (wall stiffness for the timestep, a lumen too narrow for the robot), or the env runs."""
    names = data.draw(st.sets(st.sampled_from(sorted(ENV_RANGES)), min_size=2, max_size=6))
    robot = DEFAULT_ROBOT
    kwargs = {}
    for name in ("n_links", "joint_stiffness", *sorted(names - {"n_links", "joint_stiffness"})):
        if name in names:
            kwargs[name] = data.draw(_inside(ENV_RANGES[name], robot), label=name)
            if name in ("n_links", "joint_stiffness"):
                robot = robot.replace(**{name: kwargs[name]})
    try:
        env = LumenEnv(lumen=None, **kwargs)
        _run(env, seed)
    except ValueError as error:
        assert _refusal_names(error, [*kwargs, "diameter", "branch_diameter"]), error


# -- robot parameters ---------------------------------------------------------------------------------------

ROBOT_FIELDS = [f.name for f in dataclasses.fields(RobotParams)]
ROBOT_INTEGERS = {"n_links", "bend_joints", "tip_links"}


def _robot_value(name: str) -> st.SearchStrategy:
    return st.one_of(ANYTHING, _inside(ROBOT_RANGES[name])) if name in ROBOT_RANGES else ANYTHING


@_examples(2.0)
@given(name=st.sampled_from(ROBOT_FIELDS), data=st.data(), seed=st.integers(min_value=0, max_value=2**16))
def test_robot_fields_are_refused_by_name_or_run(name, data, seed):
    value = data.draw(_robot_value(name), label=name)
    kinds = (int, np.integer) if name in ROBOT_INTEGERS else (int, float, np.integer, np.floating)
    number = isinstance(value, kinds) and not isinstance(value, bool | np.bool_)
    try:
        robot = RobotParams(**{name: value})
    except (TypeError, ValueError) as error:
        assert _refusal_names(error, [name]), error
        assert type(error) is (ValueError if number else TypeError), error
        return
    assert number, f"{name}={value!r} was accepted"
    assert type(getattr(robot, name)) is (int if name in ROBOT_INTEGERS else float)  # numpy numbers: plain ones
    try:
        env = LumenEnv(lumen="A", robot=robot)
    except ValueError as error:  # a lumen too narrow for a thick robot, links MuJoCo finds too light …
        assert str(error).startswith(("robot: ", "advance_step=", "bend_step=", "wall_stiffness=", "diameter=")), error
        return
    _run(env, seed)


# -- lumen parameters ---------------------------------------------------------------------------------------

LUMEN_FIELDS = [f.name for f in dataclasses.fields(LumenParams)]


def _magnitudes(low_exponent: float, high_exponent: float) -> st.SearchStrategy:
    return st.floats(low_exponent, high_exponent).map(lambda e: 10.0**e)


def _plausible(name: str) -> st.SearchStrategy:
    """Values around the valid ones of a LumenParams field (a few outside), including large radii."""
    if name.endswith("radius"):
        magnitude = st.one_of(_magnitudes(-3, 300), st.just(math.inf), st.floats(0.005, 0.5))
        return st.tuples(magnitude, st.sampled_from([1.0, -1.0])).map(lambda t: t[0] * t[1])
    if name == "bifurcation_angle":
        return st.floats(-1.7, 1.7)
    if name == "bifurcation_distance":
        return st.floats(0.0, 0.25)
    return st.floats(0.0005, 0.06)  # diameters


def _float32(value: float) -> np.float32:
    with np.errstate(over="ignore"):  # a radius beyond float32 becomes inf, as intended
        return np.float32(value)


def _lumen_value(name: str) -> st.SearchStrategy:
    numbers = _plausible(name)
    return st.one_of(ANYTHING, numbers, numbers.map(_float32), numbers.map(np.float64))


def _check_lumen(fields: dict, perturbed: list[str], seed: int) -> None:
    try:
        params = LumenParams(**fields)
    except TypeError as error:  # not a number: named
        event("lumen refused: TypeError")
        assert _refusal_names(error, perturbed), error
        return
    except ValueError as error:  # a range, or a relation between fields: named by one of them
        event("lumen refused: ValueError")
        assert _refusal_names(error, LUMEN_FIELDS) or "params=" in str(error), error
        return
    assert all(type(v) is float for v in params.to_dict().values())
    assert LumenParams.from_json(params.to_json()) == params
    try:
        env = LumenEnv(lumen=params)
    except ValueError as error:  # too narrow for the robot
        event("lumen too narrow for the robot")
        assert _refusal_names(error, ["diameter", "branch_diameter"]) and "robot" in str(error), error
        return
    event("lumen accepted: env ran")
    _run(env, seed)


@_examples(3.0)
@given(
    setup=st.sampled_from(sorted(SETUPS)),
    name=st.sampled_from(LUMEN_FIELDS),
    data=st.data(),
    seed=st.integers(min_value=0, max_value=2**16),
)
def test_a_lumen_field_is_refused_by_name_or_runs(setup, name, data, seed):
    value = data.draw(_lumen_value(name), label=name)
    fields = {**SETUPS[setup].to_dict(), name: value}
    if name == "diameter":  # keep the branch no wider than its parent where the value allows it
        fields["branch_diameter"] = None
    number = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)
    if not (number or isinstance(value, str) or (value is None and name == "branch_diameter")):
        with pytest.raises(TypeError, match=f"^{name}="):  # bools, None, lists …: not numbers
            LumenParams(**fields)
        return
    _check_lumen(fields, [name], seed)


@_examples(1.5)
@given(data=st.data(), ratio=st.floats(0.5, 1.05), seed=st.integers(min_value=0, max_value=2**16))
def test_whole_lumens_are_refused_by_name_or_run(data, ratio, seed):
    fields = {name: data.draw(_plausible(name), label=name) for name in LUMEN_FIELDS if name != "branch_diameter"}
    fields["branch_diameter"] = ratio * fields["diameter"]  # a few wider than the parent: refused
    _check_lumen(fields, LUMEN_FIELDS, seed)


# -- actions ------------------------------------------------------------------------------------------------

ACTIONS = st.one_of(
    ANYTHING,
    st.integers(min_value=-2, max_value=5),
    st.integers(min_value=-2, max_value=5).map(np.int8),
    st.integers(min_value=0, max_value=5).map(np.uint64),
    st.integers(min_value=-2, max_value=5).map(lambda k: np.array(k)),
    st.integers(min_value=-2, max_value=5).map(lambda k: np.array([k], dtype=np.int16)),
    st.floats(-1, 4).map(lambda k: np.array([k])),
    st.lists(st.integers(min_value=0, max_value=2), min_size=2, max_size=3).map(np.array),
)


@pytest.fixture(scope="module")
def stepping_env() -> LumenEnv:
    return LumenEnv(lumen="A", actions="extended")


@_examples(2.0)
@given(action=ACTIONS)
def test_actions_are_integers_of_the_space_or_refused(stepping_env, action):
    env = stepping_env
    env.reset(seed=0)
    integer = (isinstance(action, int | np.integer) and not isinstance(action, bool)) or (
        isinstance(action, np.ndarray) and action.shape in ((), (1,)) and np.issubdtype(action.dtype, np.integer)
    )
    try:
        env.step(action)
    except (TypeError, ValueError) as error:
        assert str(error).startswith("action=") and "Discrete(4)" in str(error), error
        inside = integer and 0 <= int(np.asarray(action).reshape(())) < 4
        assert type(error) is (TypeError if not integer else ValueError) and not inside, (action, error)
        assert env.episode_step == 0
        return
    assert integer and 0 <= int(np.asarray(action).reshape(())) < 4, f"action={action!r} was accepted"
