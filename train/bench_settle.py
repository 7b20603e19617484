"""Settling tolerance: substeps per env step against the distance from the true quasi-static state.

For each velocity tolerance this replays seeded rollouts (the heuristic and a uniformly random policy,
setups A-D) and, every few steps, copies the state and settles it far further (tolerance 1e-6 rad/s,
up to 5,000 substeps): the tip distance between the two is the error the tolerance leaves.

    python -m train.bench_settle [--tolerances 0.01 0.02 0.05 0.1] [--episodes 3]
"""

from __future__ import annotations

import argparse
import copy

import numpy as np

from mjlumen import mechanics
from mjlumen.env import LumenEnv
from mjlumen.policies import Heuristic, RandomPolicy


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
                    reference = mechanics.Mechanics(env.model, data, env.robot.n_links, env.wall_stiffness)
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
    args = parser.parse_args(argv)
    print(
        f"{'policy':>9} {'tol rad/s':>9} {'substeps med':>12} {'p95':>5} {'unsettled %':>11} "
        f"{'tip err med mm':>14} {'p95 mm':>7} {'max mm':>7}"
    )
    for policy in ("heuristic", "random"):
        for tolerance in args.tolerances:
            r = measure(tolerance, args.episodes, policy)
            print(
                f"{policy:>9} {tolerance:>9.3g} {r['substeps_median']:>12.0f} {r['substeps_p95']:>5.0f} "
                f"{r['unsettled_percent']:>11.1f} {r['error_median_mm']:>14.4f} {r['error_p95_mm']:>7.3f} "
                f"{r['error_max_mm']:>7.3f}"
            )


if __name__ == "__main__":
    main()
