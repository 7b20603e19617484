"""Settling tolerance: substeps per env step against the distance from the true quasi-static state.

For each velocity tolerance this replays seeded rollouts (the heuristic and a uniformly random policy,
setups A-D) and, every few steps, copies the state and settles it far further (tolerance 1e-6 rad/s,
up to 5,000 substeps): the tip distance between the two is the error the tolerance leaves.

    python -m train.bench_settle [--tolerances 0.01 0.02 0.05 0.1] [--episodes 3]
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np

from mjlumen.env import LumenEnv
from mjlumen.physics import LumenPhysics
from mjlumen.policies import Heuristic, RandomPolicy
from train._report import run_with_report


def measure(tolerance: float, episodes: int, policy_name: str) -> dict[str, float]:
    substeps, errors, unsettled = [], [], 0
    for setup in "ABCD":
        env = LumenEnv(lumen=setup, settle_tolerance=tolerance)
        for episode in range(episodes):
            policy = Heuristic(env) if policy_name == "heuristic" else RandomPolicy(env, seed=episode)
            obs, _ = env.reset(seed=episode)
            for step in range(150):
                obs, _, terminated, truncated, info = env.step(policy(obs))
                substeps.append(info["substeps"])
                unsettled += not info["settled"]
                if step % 3 == 0:
                    data = copy.copy(env.data)
                    reference = LumenPhysics(env.model, data, env.robot.n_links, env.wall_stiffness)
                    reference.settle(max_substeps=5000, tolerance=1e-6)
                    errors.append(
                        np.linalg.norm(data.site_xpos[reference.tip_site] - env.data.site_xpos[reference.tip_site])
                    )
                if terminated or truncated:
                    break
    errors_mm = 1e3 * np.array(errors)
    return {
        "substeps_median": float(np.median(substeps)),
        "substeps_p95": float(np.percentile(substeps, 95)),
        "unsettled_percent": 100.0 * unsettled / len(substeps),
        "error_median_mm": float(np.median(errors_mm)),
        "error_p95_mm": float(np.percentile(errors_mm, 95)),
        "error_max_mm": float(errors_mm.max()),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerances", type=float, nargs="+", default=[0.01, 0.02, 0.05, 0.1])
    parser.add_argument("--episodes", type=int, default=3, help="episodes per setup and policy")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


def _run(args: argparse.Namespace) -> None:
    print(
        "| policy | tolerance [rad/s] | substeps median | substeps p95 | unsettled % | tip error median [mm] "
        "| p95 [mm] | max [mm] |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for policy in ("heuristic", "random"):
        for tolerance in args.tolerances:
            r = measure(tolerance, args.episodes, policy)
            print(
                f"| {policy} | {tolerance:.3g} | {r['substeps_median']:.0f} | {r['substeps_p95']:.0f} | "
                f"{r['unsettled_percent']:.1f} | {r['error_median_mm']:.4f} | {r['error_p95_mm']:.3f} | "
                f"{r['error_max_mm']:.3f} |"
            )


if __name__ == "__main__":
    main()
