"""Verify the accepted ranges of the physical parameters: settling, no tunnelling, shape, stability.

For each parameter (one at a time, the others at their defaults) and each value of its grid,
:func:`mjlumen.verification.measure` runs, in setups A-D, seeded heuristic episodes, the default
setting's heuristic actions replayed, and seeded random-action episodes. The table gives the fraction of
steps that settled (did not hit the substep cap), the substeps per step, escapes (episodes ended by the
tip through the wall) and steps with a link outside the lumen by more than the 4 mm wall thickness, the
largest wall depth beyond the modelled deformation 1.25·F/k2, diverged episodes (MuJoCo warnings), the
heuristic's successes, the shape error (the replayed settled tip positions against the default's, in % of
the lumen diameter) and the settle error (a settled tip against a copy settled to 1e-6 rad/s). The last
column names the criteria a value fails (see :mod:`mjlumen.verification`); the shape criterion applies
to the timestep only, which should not change the shape (k1, k2, the link count and size do).

    python -m train.verify_ranges [--params timestep joint_stiffness ...] [--quick] [--out results/ranges.md]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mjlumen.robot import RobotParams
from mjlumen.verification import VERIFIED, measure, unchecked_ranges
from train._report import run_with_report

GRIDS: dict[str, list[float]] = {
    "timestep": [1e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3, 4e-3, 5e-3, 5.5e-3, 6e-3, 7e-3, 8e-3, 1e-2, 1.5e-2, 2e-2],
    "joint_stiffness": [1e-5, 1e-4, 1e-3, 3e-3, 5e-3, 7.5e-3, 1e-2, 2e-2, 2.5e-2, 3e-2, 4e-2, 5e-2, 0.1, 0.3, 1, 10],
    "wall_stiffness": [1.0, 10.0, 30.0, 100.0, 200.0, 300.0, 500.0, 1e3, 2e3, 3e3, 4e3, 5e3, 1e4, 1.98e4],
    "n_links": [4, 6, 8, 10, 12, 14, 15, 16, 17, 18, 24, 30, 40, 50, 60],
    "link_length": [0.0025, 0.003, 0.0035, 0.004, 0.0045, 0.005, 0.0055, 0.006, 0.008, 0.01],
    "link_radius": [5e-4, 7.5e-4, 8.75e-4, 1e-3, 1.25e-3, 1.5e-3, 1.75e-3, 2e-3],
}
"""The values swept, each parameter alone with the others at their defaults."""

ROBOT_FIELDS = ("link_length", "link_radius")
"""Parameters passed through ``robot=RobotParams(...)`` (the others are env kwargs)."""

ACCEPTED = VERIFIED
"""The ranges the package accepts, to mark each row in or out."""



def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", nargs="+", choices=sorted(GRIDS), default=list(GRIDS))
    parser.add_argument("--quick", action="store_true", help="one heuristic seed and one random episode per setup")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    if args.out is not None and args.out.exists() and args.out.is_dir():
        parser.error(f"--out {args.out}: is a directory")
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


def _setting(name: str, value: float) -> dict:
    if name in ROBOT_FIELDS:
        return {"robot": RobotParams().replace(**{name: value})}
    return {name: value}


def _run(args: argparse.Namespace) -> None:
    budget = {"seeds": (0,), "random_seeds": (0,)} if args.quick else {}
    print(
        "| parameter | value | accepted | settled % | substeps median | p95 | escapes | links outside "
        "| depth beyond F/k2 [mm] | diverged | heuristic success | shape error [% D] | settle error p95 / max [% D] "
        "| fails |"
    )
    print("|---|---:|:---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    started = time.perf_counter()
    for name in args.params:
        low, high = ACCEPTED[name].bounds()
        for value in GRIDS[name]:
            try:
                with unchecked_ranges():
                    tally = measure(**budget, **_setting(name, value))
            except ValueError as error:  # a RobotParams field refused before measure()
                tally = None
                refused = str(error)
            accepted = "yes" if low <= value <= high else "no"
            label = f"{value:g}"
            if tally is None or tally.refused is not None:
                message = refused if tally is None else tally.refused
                print(f"| {name} | {label} | {accepted} | refused: {message.split(':', 1)[-1].strip()} |" + " |" * 10)
                continue
            fails = "; ".join(tally.failures(shape=name == "timestep")) or "–"
            substeps = np.array(tally.substeps)
            settle_max = max(tally.settle_errors, default=0.0)
            print(
                f"| {name} | {label} | {accepted} | {100 * tally.settled_fraction:.1f} | {np.median(substeps):.0f} | "
                f"{np.percentile(substeps, 95):.0f} | {tally.escapes} | {tally.outside} | "
                f"{max(1e3 * tally.excess, 0.0):.2f} | {tally.unstable} | {tally.successes}/{tally.episodes} | "
                f"{100 * tally.shape_error:.1f} | {100 * tally.settle_error:.1f} / {100 * settle_max:.1f} "
                f"| {fails} |",
                flush=True,
            )
    print(f"\n{time.perf_counter() - started:.0f} s.")


if __name__ == "__main__":
    main()
