"""No limit cycles (issue 11 item 2): no step ends unsettled with its state more than 1% of the diameter from
the equilibrium its controls lead to (:func:`mjlumen.equilibrium.equilibrium`).

The fast cases are the scan's known bad ones on main (``python -m train.scan_limit_cycles``, results/
limit_cycles.md): setup A ``reset(seed=201)`` with ``[1, 1]`` (a 2.5 mm, 60 ms limit cycle), the 4 of the
first 60 seeds that do the same with ``[1, 1]`` and ``[0, 0]``, the worst two-action start of every env, the
worst random episodes, and the two steps that ended unsettled beyond 1% before a step that stops making
progress ended at half the timestep (``LumenPhysics.settle_at_half_timestep``). The full scan runs under
``make test-slow``.
"""

from __future__ import annotations

import copy
import pickle
from unittest import mock

import gymnasium
import numpy as np
import pytest

from mjlumen import physics as physics_module
from mjlumen.env import LumenEnv
from mjlumen.equilibrium import chain_points, equilibrium
from train import probe_unsettled
from train import scan_limit_cycles as scan

LIMIT = scan.LIMIT

KNOWN_PAIRS = [
    ("mjlumen/Bifurcation-A-v0", 201, (1, 1)),
    *(("mjlumen/Bifurcation-A-v0", seed, actions) for seed in (4, 10, 41, 51) for actions in ((1, 1), (0, 0))),
    ("mjlumen/Bifurcation-A-v0", 93, (1, 1)),
    ("mjlumen/Bifurcation-B-v0", 93, (0, 0)),
    ("mjlumen/Bifurcation-C-v0", 93, (0, 0)),
    ("mjlumen/Bifurcation-D-v0", 93, (0, 0)),
    ("mjlumen/Bifurcation-v0", 129, (1, 1)),
]
"""(env, reset seed, actions): two-action starts that end unsettled far from equilibrium on main."""

KNOWN_EPISODES = [
    ("mjlumen/Bifurcation-A-v0", 4, 82),
    ("mjlumen/Bifurcation-C-v0", 20, 72),
    ("mjlumen/Bifurcation-C-v0", 27, 105),
    ("mjlumen/Bifurcation-v0", 17, 85),
    ("mjlumen/Bifurcation-v0", 36, 18),
]
"""(env, random episode, steps): random episodes (scan numbering) with unsettled steps far from equilibrium on
main, and (the last) the scan's worst unsettled step since a step that stops making progress ends at half the
timestep: a chatter that does not settle there either, 0.27% of the diameter from where its copy ends."""


def _check(steps: list[scan.Step]) -> None:
    # A copy that finds no rest (a chatter above the rest finder's 10 µm peak to peak, for 6,000 substeps) is
    # measured from where it ends, within the chatter, and held to the same limit.
    bad = [s for s in steps if not s.settled and s.max_fraction > LIMIT]
    assert not bad, "unsettled steps far from equilibrium (% of the diameter): " + "; ".join(
        f"{s.env_id} seed {s.seed} {list(s.actions)[-4:]}: {100 * s.max_fraction:.2f}%"
        + ("" if s.converged else " (no rest found)")
        for s in bad
    )


@pytest.mark.parametrize(("env_id", "seed", "actions"), KNOWN_PAIRS, ids=lambda v: str(v))
def test_known_two_action_starts_end_settled_or_at_equilibrium(env_id, seed, actions):
    _check(scan.pair_starts(env_id, seed, actions))


@pytest.mark.parametrize(("env_id", "episode", "steps"), KNOWN_EPISODES, ids=lambda v: str(v))
def test_known_random_episodes_end_settled_or_at_equilibrium(env_id, episode, steps):
    """Every unsettled step of the episode's first ``steps`` (settled ones are not measured: cheaper)."""
    env = scan._env(env_id)
    policy = scan.RandomPolicy(env, seed=episode)
    obs, _ = env.reset(seed=scan.RANDOM_SEED_OFFSET + episode)
    measured = []
    for i in range(steps):
        action = policy(obs)
        obs, _, terminated, _, info = env.step(action)
        if not info["settled"]:
            measured.append(scan.measure_step(env, env_id, "random", episode, (i, action), info))
        if terminated:
            break
    _check(measured)


@pytest.mark.parametrize(("env_id", "episode", "step"), probe_unsettled.CASES, ids=lambda v: str(v))
def test_a_step_that_stops_making_progress_ends_at_half_the_timestep(env_id, episode, step):
    """The scan's worst cases before (``python -m train.probe_unsettled``): setup C random episode 4 step 77, a
    carriage limit cycle that ended unsettled 3.7% of the diameter from its rest, and Bifurcation-v0 episode 24
    step 29, a chatter that ended 1.1% away. Without the half-timestep end (``HALF_TIMESTEP_SUBSTEPS`` = 0) they
    still end so; with it each settles within 1% of its equilibrium, the model's timestep is restored, and
    the step is the same bit for bit from a deep copy and from a pickled copy."""
    start, action = probe_unsettled.before_step(env_id, episode, step)
    diameter = start.lumen.params.diameter
    timestep = start.model.opt.timestep
    with mock.patch.object(physics_module, "HALF_TIMESTEP_SUBSTEPS", 0):
        before = copy.deepcopy(start)
        *_, stopped = before.step(action)
    assert not stopped["settled"] and equilibrium(before.physics, diameter).max_fraction > LIMIT
    stepped = []
    for env in (copy.deepcopy(start), pickle.loads(pickle.dumps(start))):
        obs, reward, _, _, info = env.step(action)
        # the step runs at the model's timestep up to where it stopped before, then on at half of it
        assert info["settled"] and env.physics.half_timestep_substeps > 0
        assert info["substeps"] - env.physics.half_timestep_substeps == stopped["substeps"]
        assert env.model.opt.timestep == timestep
        assert equilibrium(env.physics, diameter).max_fraction < LIMIT
        stepped.append((obs, reward, info["substeps"], env.data.qpos.copy(), env.data.qvel.copy()))
        obs, *_ = env.step(action)  # and the next step from it goes on alike
        stepped[-1] += (obs,)
    for a, b in zip(*stepped, strict=True):
        np.testing.assert_array_equal(a, b)


def test_equilibrium_leaves_the_env_alone_and_is_where_the_chain_rests():
    """The copy is stepped, not the env: it continues bit for bit as an untouched copy; the rest state found
    is at rest (a further step of the copy moves nothing) and the distances are those of its points."""
    env = LumenEnv(lumen="A")
    env.reset(seed=3)
    for action in (2, 2, 1, 2):
        env.step(action)
    twin = copy.deepcopy(env)
    eq = equilibrium(env.physics, env.lumen.params.diameter)
    assert eq.converged
    returned = chain_points(env.physics)
    assert eq.tip_distance == pytest.approx(np.linalg.norm(eq.points[-1] - returned[-1]))
    assert eq.max_distance == pytest.approx(np.linalg.norm(eq.points - returned, axis=1).max())
    assert eq.max_fraction == pytest.approx(eq.max_distance / env.lumen.params.diameter)
    for action in (2, 0):
        a, b = env.step(action), twin.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[4]["energy"] == b[4]["energy"]
    # Resting: from the rest state, the same controls move no link end by more than a micrometre.
    rest = copy.deepcopy(env)
    rest.data.qpos[:] = eq.qpos
    rest.data.qvel[:] = 0.0
    again = equilibrium(rest.physics, env.lumen.params.diameter)
    assert again.converged


def test_equilibrium_finds_the_rest_of_a_step_that_ends_mid_motion():
    """A step cut short by a tiny substep cap ends far from where it goes: the instrument sees it."""
    env = LumenEnv(lumen="A", max_substeps=2)
    env.reset(seed=0)
    for action in (2, 2, 2, 2, 1):
        *_, info = env.step(action)
    assert not info["settled"]  # the bend takes about 10 substeps
    eq = equilibrium(env.physics, env.lumen.params.diameter)
    assert eq.converged and eq.max_fraction > 0.05


def test_equilibrium_of_an_env_is_that_of_its_physics():
    env = gymnasium.make("mjlumen/Bifurcation-B-v0")
    env.reset(seed=5)
    env.step(1)
    inner = env.unwrapped
    a, b = equilibrium(env), equilibrium(inner.physics, inner.lumen.params.diameter)
    np.testing.assert_array_equal(a.qpos, b.qpos)
    assert (a.tip_distance, a.max_distance, a.diameter) == (b.tip_distance, b.max_distance, b.diameter)


def test_equilibrium_refuses_a_bad_diameter():
    env = LumenEnv(lumen="A")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="diameter"):
        equilibrium(env.physics, 0.0)


@pytest.mark.slow
def test_full_scan_has_no_unsettled_step_far_from_equilibrium():
    """The issue's scan: 200 seeds × every two-action start and 50 random episodes in every env."""
    # the v0 ids: v1 differs only in the observation's units, its steps are the same
    _check(scan.scan(scan.mjlumen.env_ids("v0"), seeds=200, episodes=50, backend="process", workers=2))


def test_the_half_timestep_end_refuses_bad_arguments_and_restores_the_timestep_on_a_fault():
    """settle_at_half_timestep checks its arguments as settle_from does (each error naming the parameter), and a
    fault inside it (here mj_step raising) leaves the model at its own timestep."""
    env = gymnasium.make("mjlumen/Bifurcation-C-v0").unwrapped
    env.reset(seed=0)
    physics = env.physics
    timestep = physics.model.opt.timestep
    for kwargs, pattern in (
        ({"substeps": -50}, "substeps=-50"),
        ({"substeps": 201}, "substeps=201"),
        ({"substeps": 200, "max_substeps": 0}, "max_substeps"),
        ({"substeps": 200, "tolerance": -1.0}, "tolerance"),
        ({"substeps": 200, "relax_walls": "yes"}, "relax_walls"),
    ):
        with pytest.raises((ValueError, TypeError), match=pattern):
            physics.settle_at_half_timestep(**kwargs)
    assert physics.model.opt.timestep == timestep

    def failing(*_args, **_kwargs):
        raise RuntimeError("a fault in mj_step")

    with mock.patch.object(physics_module.mujoco, "mj_step", failing), pytest.raises(RuntimeError, match="fault"):
        physics.settle_at_half_timestep(200)
    assert physics.model.opt.timestep == timestep
