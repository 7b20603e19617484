"""The accepted ranges of the physical parameters are the verified ones (:mod:`mjlumen.verification`).

At each range's ends and a middle value, in setups A-D (one heuristic episode, its default-setting actions
replayed and one random episode per setup): steps settle, no tunnelling, no divergence, the heuristic
reaches the goal, and for the timestep the settled shape stays within 2% of the lumen diameter of the
default's. Values just outside are refused, naming the parameter. The dense sweep over each range, with
three heuristic seeds and two random episodes per setup, is the slow test (``python -m train.verify_ranges``
prints it for every grid value, inside and outside).
"""

from __future__ import annotations

import math

import pytest

from mjlumen.contact import WALL_STIFFNESS_RANGE
from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS, Lumen
from mjlumen.model import TIMESTEP_RANGE, build_model
from mjlumen.robot import JOINT_STIFFNESS_RANGE, LINK_LENGTH_RANGE, LINK_RADIUS_RANGE, N_LINKS_RANGE, RobotParams
from mjlumen.verification import VERIFIED, measure, unchecked_ranges

QUICK = {"seeds": (0,), "random_seeds": (0,)}

RANGES = VERIFIED


def _setting(name: str, value: float) -> dict:
    if name in ("link_length", "link_radius"):
        return {"robot": RobotParams().replace(**{name: value})}
    return {name: value}


def _points(name: str) -> list[float]:
    """The ends and the (geometric, for the stiffnesses) middle of a range."""
    low, high = RANGES[name].bounds()
    if name == "n_links":
        return sorted({low, (low + high) // 2, high})
    middle = math.sqrt(low * high) if name.endswith("stiffness") else 0.5 * (low + high)
    return sorted({low, middle, high})


CASES = [(name, value) for name in RANGES for value in _points(name)]


@pytest.mark.parametrize(("name", "value"), CASES, ids=[f"{n}={v:g}" for n, v in CASES])
def test_model_is_verified_across_the_accepted_range(name, value):
    tally = measure(**QUICK, **_setting(name, value))
    assert tally.steps > 400
    # The timestep should not change the settled shape; k1, k2 and the link count and size do.
    assert tally.failures(shape=name == "timestep") == []


def test_the_verification_fails_outside_the_ranges():
    """The criteria can fail: at twice the timestep's upper end the shape changes and the heuristic fails, and a
    little further links leave the lumen (with issue 11's 1e-3 kg carriage and its progress rule past 200
    substeps, 6 ms passes and 10 ms no longer escapes; with 2.5e-4 kg the tip tunnelled at 6 ms)."""
    with unchecked_ranges():
        tally = measure(setups="D", seeds=(0, 1), random_seeds=(), timestep=0.01)
        assert tally.shape_error > 0.02
        assert any(f.startswith("heuristic success 0/") for f in tally.failures())
        tally = measure(setups="A", seeds=(0, 1), random_seeds=(), timestep=0.012)
    assert tally.outside
    assert any(f.startswith("escapes") for f in tally.failures())


OUTSIDE = [
    ("timestep", TIMESTEP_RANGE.low * 0.99, "s"),
    ("timestep", TIMESTEP_RANGE.high * 1.01, "s"),
    ("wall_stiffness", WALL_STIFFNESS_RANGE.low * 0.99, "N/m"),
    ("wall_stiffness", WALL_STIFFNESS_RANGE.high * 1.01, "N/m"),
    ("joint_stiffness", JOINT_STIFFNESS_RANGE.low * 0.99, "N·m/rad"),
    ("joint_stiffness", JOINT_STIFFNESS_RANGE.high * 1.01, "N·m/rad"),
    ("n_links", N_LINKS_RANGE.low - 1, ""),
    ("n_links", N_LINKS_RANGE.high + 1, ""),
    ("link_length", LINK_LENGTH_RANGE.low * 0.99, "m"),
    ("link_length", LINK_LENGTH_RANGE.high * 1.01, "m"),
    ("link_radius", LINK_RADIUS_RANGE.low * 0.99, "m"),
    ("link_radius", LINK_RADIUS_RANGE.high * 1.01, "m"),
]


@pytest.mark.parametrize(("name", "value", "unit"), OUTSIDE, ids=[f"{n}={v:g}" for n, v, _ in OUTSIDE])
def test_values_just_outside_are_refused_naming_the_parameter_and_range(name, value, unit):
    low, high = RANGES[name].bounds()
    pattern = rf"{name}={value!r}.*\[{low:g}, {high:g}\]"
    with pytest.raises(ValueError, match=pattern):
        LumenEnv(lumen=None, **_setting(name, value))  # refused before any model is built
    unit = f" {unit}" if unit else ""
    consumed = rf"{name}={value!r}: .*\[{low:g}, {high:g}\]{unit}"  # where it is consumed, with its SI unit
    with pytest.raises(ValueError, match=consumed):
        if name in ("timestep", "wall_stiffness"):
            build_model(Lumen(SETUPS["A"]), **{name: value})
        else:
            RobotParams(**{name: value})


def test_ranges_contain_the_defaults():
    robot = RobotParams()
    assert TIMESTEP_RANGE.low <= LumenEnv(lumen="A").model.opt.timestep <= TIMESTEP_RANGE.high
    assert WALL_STIFFNESS_RANGE.low <= LumenEnv(lumen="A").wall_stiffness <= WALL_STIFFNESS_RANGE.high
    for name in ("joint_stiffness", "n_links", "link_length", "link_radius"):
        low, high = RANGES[name].bounds()
        assert low <= getattr(robot, name) <= high, name


def _dense(name: str) -> list[float]:
    from train.verify_ranges import GRIDS

    low, high = RANGES[name].bounds()
    return sorted({*(v for v in GRIDS[name] if low <= v <= high), *_points(name)})


DENSE = [(name, value) for name in RANGES for value in _dense(name)]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "value"), DENSE, ids=[f"{n}={v:g}" for n, v in DENSE])
def test_model_is_verified_on_the_dense_grid_inside_the_ranges(name, value):
    assert measure(**_setting(name, value)).failures(shape=name == "timestep") == []
