"""Settled states are minima of the paper's energy (issue 11 item 4), by a minimiser of our own.

E = ½Σk1θ² + ½Σk2Δ² is minimised over the hinge angles with the carriage and the bending section's sum held
(:func:`mjlumen.equilibrium.minimize_energy`; ``python -m train.check_energy_minimum`` prints the table).
First the instrument is checked against MuJoCo itself (kinematics, energies, gradient, and the rest state
MuJoCo reaches with MuJoCo's own contact stacking); then the env's settled states are held to it: tip within
2% of the diameter, ``info["energy_joint"]``, ``info["energy_wall"]`` and their sum within 5%.
"""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest

from mjlumen.env import LumenEnv
from mjlumen.equilibrium import ChainEnergy, chain_in_lumen, chain_points, equilibrium, minimize_energy, physics_view
from mjlumen.policies import Heuristic, RandomPolicy
from train import check_energy_minimum as check


@functools.cache
def _states(setup: str) -> list[LumenEnv]:
    """Copies of envs in settled states with wall contact: in setup ``setup``, from a heuristic and a random
    episode, the first such state at or after each of the steps ``AFTER``."""
    env = LumenEnv(lumen=setup)
    found = []
    for policy_name, seed in (("heuristic", 0), ("random", 1)):
        policy = Heuristic(env) if policy_name == "heuristic" else RandomPolicy(env, seed=seed)
        obs, _ = env.reset(seed=seed)
        after = list(AFTER)
        for step in range(150):
            obs, _, terminated, _, info = env.step(policy(obs))
            if after and step >= after[0] and info["settled"] and info["energy_wall"] > 0.0:
                found.append(copy.deepcopy(env))
                after.pop(0)
            if terminated or not after:
                break
    assert found, f"setup {setup}: no settled state with wall contact"
    return found


AFTER = (15, 40)


def _fresh(env: LumenEnv):
    """The env's physics with its derived quantities recomputed from its qpos (after ``mj_step`` they are
    those of the state before the last substep)."""
    return physics_view(env.physics, env.model, copy.copy(env.data))


@pytest.mark.parametrize("setup", "ABCD")
def test_chain_energy_is_mujocos_at_the_same_angles(setup):
    """Kinematics, joint energy and (with MuJoCo's stacking) the wall contacts' ½k2Σdist² as MuJoCo has them,
    and the analytic gradient as finite differences."""
    for env in _states(setup):
        physics = _fresh(env)
        chain = ChainEnergy(physics, "pairs")
        theta = physics.data.qpos[physics.hinge_qpos].copy()
        np.testing.assert_allclose(chain.points(theta), chain_points(physics), atol=1e-12)
        joint, wall, sheath = chain.energies(theta)
        assert joint == pytest.approx(physics.joint_energy(), rel=1e-9)
        d = physics.data
        contacts = [d.contact[i] for i in range(d.ncon)]
        # ½k2Σdist² of MuJoCo's wall contacts (physics.wall_energy is ½ΣF²/k2, the same only at rest)
        wall_dist = [c.dist for c in contacts if physics.geom_tissue[c.geom].any()]
        assert wall == pytest.approx(0.5 * physics.wall_stiffness * np.sum(np.square(wall_dist)), rel=1e-6)
        sheath_dist = [c.dist for c in contacts if not physics.geom_tissue[c.geom].any()]
        assert sheath == pytest.approx(0.5 * physics.wall_stiffness * np.sum(np.square(sheath_dist)), rel=1e-6)
        x = theta[chain.free]
        _, grad = chain(x)
        h = 1e-7
        numeric = np.array([(chain(x + e)[0] - chain(x - e)[0]) / (2 * h) for e in np.eye(len(x)) * h])
        # central differences of an energy of ~1e-3 J at h = 1e-7 carry ~1e-11 of round-off: rtol 1e-4
        np.testing.assert_allclose(grad, numeric, rtol=1e-4, atol=1e-6 * np.abs(grad).max())


@pytest.mark.parametrize("setup", "ABCD")
def test_minimiser_finds_mujocos_rest_state(setup):
    """With MuJoCo's contact stacking and the actuators held where MuJoCo's rest state has them, the
    minimum is MuJoCo's rest state (``equilibrium``): tip within 0.5% of the diameter, energies within 5%."""
    for env in _states(setup):
        diameter = env.lumen.params.diameter
        rest = equilibrium(env.physics, diameter)
        assert rest.converged
        data = copy.copy(env.data)
        data.qpos[:] = rest.qpos
        data.qvel[:] = 0.0
        at_rest = physics_view(env.physics, env.model, data)
        minimum = minimize_energy(at_rest, "pairs", env.lumen)
        assert np.linalg.norm(minimum.tip - rest.points[-1]) / diameter < 0.005
        assert minimum.energy_joint == pytest.approx(at_rest.joint_energy(), rel=0.05)
        assert check.energy_error(at_rest.wall_energy(), minimum.energy_wall) <= 0.05


def test_minimum_stays_in_the_lumen_and_in_its_daughter():
    """From straight, the chain's energy has a lower minimum down the other daughter (less bending), one the
    chain cannot reach past the carina: without the lumen the minimiser takes it, with it it refuses it."""
    env = LumenEnv(lumen="A")
    policy = Heuristic(env)
    obs, _ = env.reset(seed=1)
    for _ in range(35):
        obs, *_, info = env.step(policy(obs))
    physics = _fresh(env)
    diameter = env.lumen.params.diameter
    anywhere = minimize_energy(physics, "wall")
    assert anywhere.start == "straight" and np.linalg.norm(anywhere.tip - info["tip_position"]) > diameter
    assert env.lumen.project(anywhere.tip).segment != env.lumen.project(info["tip_position"]).segment
    inside = minimize_energy(physics, "wall", env.lumen)
    assert inside.energy > anywhere.energy
    assert np.linalg.norm(inside.tip - info["tip_position"]) < 0.02 * diameter
    assert chain_in_lumen(inside.points, env.lumen)


def test_bad_stacking_is_refused():
    env = _states("A")[0]
    with pytest.raises(ValueError, match="stacking='both'"):
        ChainEnergy(env.physics, "both")


@pytest.mark.parametrize("setup", "ABCD")
def test_settled_states_are_energy_minima(setup):
    """Issue 11 item 4: settled states of heuristic and random rollouts, with and without wall contact,
    against the minimum of the paper's energy (one spring per link and wall polyline): tip within 2% of
    the diameter, joint, wall and total energy within 5% (``train.check_energy_minimum``'s criteria)."""
    cases = check.cases(setups=setup, per_setup=1, stacking="pairs")
    assert {c.contact for c in cases} == {True, False}
    bad = [c for c in cases if not c.passes]
    assert not bad, "; ".join(
        f"{c.policy} seed {c.seed} step {c.step}: tip {100 * c.tip_error:.2f}% D, joint {100 * c.joint_error:.1f}%, "
        f"wall {100 * c.wall_error:.0f}% ({1e6 * c.info_wall:.4f} vs {1e6 * c.minimum_wall:.4f} µJ), "
        f"total {100 * c.total_error:.1f}%"
        for c in bad
    )


@pytest.mark.slow
def test_settled_states_are_energy_minima_many():
    cases = check.cases(per_setup=4, stacking="pairs", seeds=(0, 1, 2))
    bad = [c for c in cases if not c.passes]
    assert not bad, f"{len(bad)} of {len(cases)} settled states are not at the energy minimum"
