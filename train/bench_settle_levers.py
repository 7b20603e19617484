"""Settle levers: substeps per env step of ``Bifurcation-v0`` under settings that could make a step settle sooner.

Issue 11 item 6 asks for fewer or cheaper substeps. Substep counts do not depend on the machine's load, so
this compares the counts (not the time) of seeded rollouts, each setting in a fresh process (the compiled
model is cached per robot and settings): the heuristic with 20% random actions and a uniformly random
policy, ``--seeds`` × ``--steps`` steps each, with resets. Per setting: mean and median substeps, the means
of steps with and without wall contact, and how many steps ended unsettled. The limit-cycle scan
(``python -m train.scan_limit_cycles``) then tells whether a setting that saves substeps keeps issue 11
item 2.

    python -m train.bench_settle_levers [--seeds 3] [--steps 1000] [--settings main zeta-1.1 ...]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
from pathlib import Path

import numpy as np

SETTINGS = {
    "main": {},
    "zeta-1.1": {"dampratio": 1.1},
    "zeta-1.0": {"dampratio": 1.0},
    "damping-0.85e-3": {"joint_damping": 0.85e-3},
    "damping-0.73e-3": {"joint_damping": 0.73e-3},
}
"""Setting name → changes: ``dampratio`` the contact damping ratio ζ (``mjlumen.contact.CONTACT_DAMPRATIO``,
1.2; k2 is kept, the impedance is solved for it), ``joint_damping`` the hinge damping [N·m·s/rad] (1e-3,
1.6× critical; 0.73e-3 gives the fastest decay of one hinge's discrete implicit-damping map at 5 ms)."""


def _run(name: str, seeds: int, steps: int) -> str:
    from mjlumen import contact

    change = SETTINGS[name]
    if "dampratio" in change:
        contact.CONTACT_DAMPRATIO = change["dampratio"]
    from mjlumen.env import LumenEnv
    from mjlumen.policies import Heuristic, RandomPolicy
    from mjlumen.robot import RobotParams

    robot = RobotParams(joint_damping=change.get("joint_damping", RobotParams.joint_damping))
    env = LumenEnv(lumen=None, robot=robot)
    cells = []
    for policy in ("heuristic", "random"):
        substeps, contact_steps, unsettled = [], [], 0
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            obs, _ = env.reset(seed=seed)
            heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=seed)
            for _ in range(steps):
                explore = policy == "random" or rng.random() < 0.2
                obs, _, terminated, truncated, info = env.step(random_policy(obs) if explore else heuristic(obs))
                substeps.append(info["substeps"])
                contact_steps.append(info["peak_wall_force"] > 0.0)
                unsettled += not info["settled"]
                if terminated or truncated or env.unwrapped.task.insertion >= env.robot.length:
                    obs, _ = env.reset()
                    heuristic.reset()
        n, touching = np.array(substeps), np.array(contact_steps)
        cells.append(
            f"{n.mean():.1f} | {np.median(n):.0f} | {n[touching].mean():.1f} / {n[~touching].mean():.1f} | {unsettled}"
        )
    return f"| {name} | " + " | ".join(cells) + " |"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=1000, help="env steps per seed and policy")
    parser.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.steps < 1:
        parser.error(f"--seeds={args.seeds} and --steps={args.steps}: must be >= 1")
    from train._report import run_with_report

    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


def _report(args: argparse.Namespace) -> None:
    print(f"Bifurcation-v0, {args.seeds} seeds × {args.steps} steps per policy, with resets; substeps per env step\n")
    print(
        "| setting | heuristic mean | median | contact / free mean | unsettled "
        "| random mean | median | contact / free mean | unsettled |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    context = multiprocessing.get_context("spawn")  # a fresh interpreter per setting: no cached model leaks
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context, max_tasks_per_child=1) as pool:
        for row in pool.map(_run, args.settings, [args.seeds] * len(args.settings), [args.steps] * len(args.settings)):
            print(row)


if __name__ == "__main__":
    main()
