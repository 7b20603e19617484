"""Energy-minimum check: settled states of rollouts against a direct minimisation of the paper's energy.

For settled states of heuristic and uniformly random episodes in setups A-D, with and without wall contact,
it minimises E = ½Σk1θ² + ½Σk2Δ² over the hinge angles with the actuators held
(:func:`mjlumen.equilibrium.minimize_energy`, scipy L-BFGS-B, from the settled and the straight state)
and compares the env's tip and ``info["energy_joint"]``, ``info["energy_wall"]`` with the minimum's; beside
them, the equilibrium the step's controls reach (:func:`mjlumen.equilibrium.equilibrium`). Issue 11 item 4
asks for the tip within 2% of the diameter and the energies within 5% (the wall energy to no less than
``WALL_FLOOR_FRACTION`` of the total). Δ counts every link-obstacle capsule pair (``--stacking pairs``: the
model's contacts, where a link on a wall polyline vertex meets two capsules, the stiffness map of docs/physics.md);
``--stacking wall`` counts one spring per link and wall polyline, the paper's model.

    python -m train.check_energy_minimum --out results/energy_minimum.md [--per-setup 4] [--stacking pairs]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjlumen.env import LumenEnv
from mjlumen.equilibrium import STACKING, equilibrium, minimize_energy
from mjlumen.policies import Heuristic, RandomPolicy
from train._report import run_with_report

TIP_TOLERANCE = 0.02
"""Tip of a settled state within this fraction of the lumen diameter of the minimum's (issue 11 item 4)."""

ENERGY_TOLERANCE = 0.05
"""Energies within this fraction of the minimum's (issue 11 item 4)."""

ENERGY_FLOOR = 1e-7
"""Energy [J] below which two energies are compared absolutely: 0.1 µJ is a graze of Δ ≈ 14 µm at k2 =
1000 N/m, or the 18 hinges of a nearly straight chain each 0.75 mrad from straight (k1 = 0.02 N·m/rad), the
residue the settle tolerance leaves (measured: a straight chain settled at 5.0 nJ against the minimum's
4.1 nJ, setup C random seed 1 step 17); the relative error of nearly nothing is meaningless."""

WALL_FLOOR_FRACTION = 0.005
"""The wall energy is compared relative to itself, but to no less than this fraction of the state's total
energy. Where the chain barely touches a wall (wall energy 1e-5-1e-3 of the total, the µJ of a 20 µm graze
beside mJ of bending), a 0.4 µm difference of penetration, within the settle criterion's 3% on the force, is
7-20% of the wall energy and 0.001% of the total: measured on 3 of 31 contact states (all at the sheath exit,
random seed 0 step 7), whose rest states (MuJoCo stepped on to rest) differ from the minimum as much."""

EPISODE_STEPS = 150

FIRST_STEP = 5
"""States are taken from this step on (before it the chain has barely left the sheath: E ≈ 0)."""


def energy_error(value: float, reference: float, floor: float = ENERGY_FLOOR) -> float:
    """Relative difference of an energy from its reference (absolute, over ``floor`` [J], below it)."""
    return abs(value - reference) / max(abs(reference), floor)


@dataclass(frozen=True)
class Case:
    """One settled state compared with the energy minimum (energies [J], distances [diameters])."""

    setup: str
    policy: str
    seed: int
    step: int
    contact: bool
    tip_error: float
    info_joint: float
    info_wall: float
    minimum_joint: float
    minimum_wall: float
    rest_joint: float
    rest_wall: float
    rest_tip_error: float
    start: str

    @property
    def joint_error(self) -> float:
        return energy_error(self.info_joint, self.minimum_joint)

    @property
    def wall_error(self) -> float:
        floor = max(ENERGY_FLOOR, WALL_FLOOR_FRACTION * (self.minimum_joint + self.minimum_wall))
        return energy_error(self.info_wall, self.minimum_wall, floor)

    @property
    def total_error(self) -> float:
        return energy_error(self.info_joint + self.info_wall, self.minimum_joint + self.minimum_wall)

    @property
    def passes(self) -> bool:
        errors = (self.joint_error, self.wall_error, self.total_error)
        return self.tip_error <= TIP_TOLERANCE and max(errors) <= ENERGY_TOLERANCE


def _episode_states(env: LumenEnv, policy_name: str, seed: int):
    """(step, info) of every settled step of one episode."""
    policy = Heuristic(env) if policy_name == "heuristic" else RandomPolicy(env, seed=seed)
    obs, _ = env.reset(seed=seed)
    for step in range(EPISODE_STEPS):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if info["settled"]:
            yield step, info
        if terminated or truncated:
            return


def compare(env: LumenEnv, setup: str, policy: str, seed: int, step: int, info: dict, stacking: str) -> Case:
    """The settled state ``env`` is in against the energy minimum with its actuators held."""
    diameter = env.lumen.params.diameter
    minimum = minimize_energy(env.physics, stacking, env.lumen)
    rest = equilibrium(env.physics, diameter)
    return Case(
        setup,
        policy,
        seed,
        step,
        info["energy_wall"] > 0.0,
        float(np.linalg.norm(info["tip_position"] - minimum.tip)) / diameter,
        info["energy_joint"],
        info["energy_wall"],
        minimum.energy_joint,
        minimum.energy_wall,
        rest.energy_joint,
        rest.energy_wall,
        float(np.linalg.norm(rest.points[-1] - minimum.tip)) / diameter,
        minimum.start,
    )


def cases(
    setups: str = "ABCD", per_setup: int = 4, stacking: str = "pairs", seeds: tuple[int, ...] = (0, 1)
) -> list[Case]:
    """Per setup and policy (heuristic, random), ``per_setup`` settled states with wall contact and as many
    without, from step ``FIRST_STEP`` on (evenly spread over the episodes of ``seeds``)."""
    found = []
    for setup in setups:
        env = LumenEnv(lumen=setup)
        for policy in ("heuristic", "random"):
            states = {True: [], False: []}
            for seed in seeds:
                for step, info in _episode_states(env, policy, seed):
                    if step >= FIRST_STEP:
                        states[info["energy_wall"] > 0.0].append((seed, step))
            for candidates in states.values():
                picks = np.linspace(0, len(candidates) - 1, per_setup).round().astype(int) if candidates else []
                for seed, step in (candidates[i] for i in np.unique(picks)):
                    found.append(_replay(env, setup, policy, seed, step, stacking))
        env.close()
    return found


def _replay(env: LumenEnv, setup: str, policy_name: str, seed: int, target: int, stacking: str) -> Case:
    """Run the episode to step ``target`` again (the rollout is deterministic) and compare its state."""
    for step, info in _episode_states(env, policy_name, seed):
        if step == target:
            return compare(env, setup, policy_name, seed, step, info, stacking)
    raise RuntimeError(f"setup {setup} {policy_name} seed {seed}: step {target} not reached again")


def report(found: list[Case], stacking: str) -> None:
    print(f"# Settled states against the energy minimum (stacking={stacking!r})\n")
    print(
        "E = ½Σk1θ² + ½Σk2Δ² minimised over the hinge angles, carriage and bend-section sum held at the settled "
        "values (`mjlumen.equilibrium.minimize_energy`). Tip: the env's `info['tip_position']` from the "
        "minimum's, % of the diameter; energies in µJ: the env's info, the minimum's, and the rest state the "
        "step's controls reach (`equilibrium`); errors of the info against the minimum (relative; absolute over "
        f"{ENERGY_FLOOR:g} J below it). Criteria: tip ≤ {100 * TIP_TOLERANCE:.0f}%, energies ≤ "
        f"{100 * ENERGY_TOLERANCE:.0f}%.\n"
    )
    print(
        "| setup | policy | seed | step | contact | tip % | rest tip % | joint info / min / rest | "
        "wall info / min / rest | joint err % | wall err % | total err % | start | pass |"
    )
    print("|---|---|---:|---:|---|---:|---:|---|---|---:|---:|---:|---|---|")
    for c in found:
        print(
            f"| {c.setup} | {c.policy} | {c.seed} | {c.step} | {'yes' if c.contact else 'no'} | "
            f"{100 * c.tip_error:.2f} | {100 * c.rest_tip_error:.2f} | "
            f"{1e6 * c.info_joint:.1f} / {1e6 * c.minimum_joint:.1f} / {1e6 * c.rest_joint:.1f} | "
            f"{1e6 * c.info_wall:.4f} / {1e6 * c.minimum_wall:.4f} / {1e6 * c.rest_wall:.4f} | "
            f"{100 * c.joint_error:.2f} | {100 * c.wall_error:.1f} | {100 * c.total_error:.2f} | {c.start} | "
            f"{'yes' if c.passes else 'no'} |"
        )
    contact = [c for c in found if c.contact]
    print(
        f"\n{len(found)} states ({len(contact)} with wall contact): {sum(c.passes for c in found)} pass. Tip error "
        f"max {100 * max(c.tip_error for c in found):.2f}%; joint energy error max "
        f"{100 * max(c.joint_error for c in found):.2f}%; wall energy error (contact states) median "
        f"{100 * np.median([c.wall_error for c in contact]) if contact else float('nan'):.0f}%, max "
        f"{100 * max((c.wall_error for c in contact), default=float('nan')):.0f}%; rest state's wall energy "
        f"against the minimum's, median "
        f"{100 * np.median([energy_error(c.rest_wall, c.minimum_wall) for c in contact]) if contact else 0:.1f}%."
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-setup", type=int, default=4, help="states with and without contact, per setup, policy")
    parser.add_argument("--stacking", choices=STACKING, default="pairs")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    if args.per_setup < 1:
        parser.error(f"--per-setup={args.per_setup}: must be >= 1")
    found = lambda: report(cases(per_setup=args.per_setup, stacking=args.stacking), args.stacking)  # noqa: E731
    run_with_report(found, args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
