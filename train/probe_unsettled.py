"""Probe the steps that end unsettled: how each candidate end of such a step does against its equilibrium.

For each case (an env, a random episode in the limit-cycle scan's numbering and a step of it; by default the
two steps that ended unsettled more than 1% of the diameter from their equilibrium before the half-timestep
end, ``results/limit_cycles.md``) it replays the episode to just before that step, runs the step with the
settle loop stopped where it stopped before (``HALF_TIMESTEP_SUBSTEPS`` = 0: the step ends unsettled), and
then continues it with each candidate until :func:`mjlumen.physics.is_quasi_static` or a budget: the rest of
the step at 1/2 or 1/4 of the timestep, or at the timestep with the joint damping raised 2, 4 or 10×. For each
it prints the extra substeps, whether the step settled, and the distance of the state it ends in from its
equilibrium (:func:`mjlumen.equilibrium.equilibrium`), in % of the diameter. The ``env`` row is what
``LumenEnv.step`` now returns.

    python -m train.probe_unsettled [--case ENV EPISODE STEP ...] [--budget 400]
"""

from __future__ import annotations

import argparse
import copy
from unittest import mock

import gymnasium
import mujoco

from mjlumen import physics as physics_module
from mjlumen.env import LumenEnv
from mjlumen.equilibrium import equilibrium
from mjlumen.physics import SETTLE_CHUNK, SETTLE_TOLERANCE, is_quasi_static
from mjlumen.policies import RandomPolicy

RANDOM_SEED_OFFSET = 10_000  # train.scan_limit_cycles: random episode e is reset with seed 10_000 + e

CASES = (("mjlumen/Bifurcation-C-v0", 4, 77), ("mjlumen/Bifurcation-v0", 24, 29))
"""(env, random episode, step from 1): the scan's two unsettled steps beyond 1% before the half-timestep end."""

CANDIDATES = (
    ("timestep / 2", 2.0, 1.0),
    ("timestep / 4", 4.0, 1.0),
    *((f"damping × {f:g}", 1.0, f) for f in (2, 4, 10)),
)
"""(name, timestep divisor, damping factor) of the continuations tried."""


def before_step(env_id: str, episode: int, step: int) -> tuple[LumenEnv, int]:
    """A fresh env replayed to just before ``step`` (from 1) of random episode ``episode``, and that step's action."""
    env = LumenEnv(**gymnasium.spec(env_id).kwargs)
    policy = RandomPolicy(env, seed=episode)
    obs, _ = env.reset(seed=RANDOM_SEED_OFFSET + episode)
    for i in range(step):
        action = policy(obs)
        if i == step - 1:
            return env, action
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break
    raise ValueError(f"episode {episode} of {env_id} ends before step {step}")


def continue_step(env: LumenEnv, divisor: float, damping: float, budget: int) -> tuple[int, bool]:
    """Step ``env``'s physics on at timestep / ``divisor`` with joint damping × ``damping`` (both restored after)
    until quasi-static or ``budget`` substeps; returns (substeps, settled)."""
    physics = env.physics
    model, data = physics.model, physics.data
    timestep, dof_damping = model.opt.timestep, model.dof_damping.copy()
    model.opt.timestep = timestep / divisor
    model.dof_damping[:] = dof_damping * damping
    tolerance = env.settle_tolerance
    run, settled = 0, False
    try:
        while run < budget and not settled:
            mujoco.mj_step(model, data, SETTLE_CHUNK)
            run += SETTLE_CHUNK
            settled = is_quasi_static(
                data,
                physics._hinge_slice,
                int(physics.slide_dof),
                tolerance,
                tolerance * physics.link_length,
                physics.geom_tissue,
                physics.wall_stiffness,
            )
    finally:
        model.opt.timestep, model.dof_damping[:] = timestep, dof_damping
    physics.finish_step()
    return run, settled


def probe(env_id: str, episode: int, step: int, budget: int) -> None:
    start, action = before_step(env_id, episode, step)
    diameter = start.lumen.params.diameter

    def row(name: str, env: LumenEnv, info: dict, extra: int | str, settled: bool) -> None:
        eq = equilibrium(env.physics, diameter)
        rest = "none found" if not eq.converged else ("at dt/2" if eq.timestep < env.model.opt.timestep else "at dt")
        print(
            f"| {env_id.removeprefix('mjlumen/')} ep {episode} step {step} | {name} | {info['substeps']} | {extra} "
            f"| {settled} | {rest} | {100 * eq.tip_fraction:.3f} | {100 * eq.max_fraction:.3f} |"
        )

    env = copy.deepcopy(start)
    *_, info = env.step(action)
    row("env (as it steps now)", env, info, "–", bool(info["settled"]))
    with mock.patch.object(physics_module, "HALF_TIMESTEP_SUBSTEPS", 0):
        env = copy.deepcopy(start)
        *_, before = env.step(action)
    row("end unsettled (before)", env, before, "–", bool(before["settled"]))
    for name, divisor, damping in CANDIDATES:
        env = copy.deepcopy(start)
        with mock.patch.object(physics_module, "HALF_TIMESTEP_SUBSTEPS", 0):
            *_, info = env.step(action)
        extra, settled = continue_step(env, divisor, damping, budget)
        row(name, env, info, extra, settled)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--case", nargs=3, action="append", metavar=("ENV", "EPISODE", "STEP"), help="default: the two of CASES"
    )
    parser.add_argument("--budget", type=int, default=400, help="substeps a continuation may take")
    args = parser.parse_args(argv)
    if args.budget < SETTLE_CHUNK:
        parser.error(f"--budget={args.budget}: must be >= {SETTLE_CHUNK}")
    cases = [(e, int(ep), int(s)) for e, ep, s in args.case] if args.case else CASES
    print(f"Settle tolerance {SETTLE_TOLERANCE} rad/s; continuations of up to {args.budget} substeps.\n")
    print("| case | end of the step | substeps at dt | extra substeps | settled | equilibrium | tip % D | max % D |")
    print("|---|---|---:|---:|---|---|---:|---:|")
    for case in cases:
        probe(*case, args.budget)


if __name__ == "__main__":
    main()
