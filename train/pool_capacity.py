"""Wall pool capacity: how many slots each wall body of ``compile_model`` needs over sampled lumens.

Draws ``--lumens`` lumens with ``LumenParams.sample`` (the env's sampler, default ranges; seeds 0, 1, ...)
and the fixed setups, and prints per wall the slots a lumen needs (its highest capsule index + 1: a wall's
edges left out at the carina's tip still take their slot) as a maximum and percentiles, beside
``POOL_CAPACITY`` and the capacity this rule gives: the maximum plus 20%, at least 3 more (caps and the
carina tip: one capsule each).

    python -m train.pool_capacity [--lumens 20000]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from mjlumen.lumen import SETUPS, Lumen, LumenParams
from mjlumen.model import POOL_CAPACITY, POOL_WALLS, slots_needed
from mjlumen.walls import CARINA_TIP
from train._report import run_with_report

SINGLE = ("wall_main_cap", "wall_branch_cap", CARINA_TIP)
"""Walls of one capsule in every lumen."""


def proposed(most: int, wall: str) -> int:
    """The capacity for a wall that needed at most ``most`` slots: +20%, at least 3 more; 1 for single walls."""
    return 1 if wall in SINGLE else max(math.ceil(1.2 * most), most + 3)


def _report(args: argparse.Namespace) -> None:
    params = [*SETUPS.values(), *(LumenParams.sample(np.random.default_rng(seed)) for seed in range(args.lumens))]
    needed = {wall: [] for wall in POOL_WALLS}
    for p in params:
        need = slots_needed(Lumen(p))
        for wall in POOL_WALLS:
            needed[wall].append(need[wall])
    totals = np.sum([needed[wall] for wall in POOL_WALLS], axis=0)
    print(f"{len(params)} lumens (setups A-D and LumenParams.sample seeds 0..{args.lumens - 1}), slots needed per wall")
    print("| wall | median | 99% | 99.9% | max | POOL_CAPACITY | max + 20% (>= +3) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for wall in POOL_WALLS:
        values = np.array(needed[wall])
        p50, p99, p999 = np.percentile(values, [50, 99, 99.9])
        print(
            f"| {wall} | {p50:.0f} | {p99:.0f} | {p999:.0f} | {values.max()} | {POOL_CAPACITY[wall]} | "
            f"{proposed(int(values.max()), wall)} |"
        )
    print(
        f"\nslots in use per lumen: median {np.median(totals):.0f}, max {totals.max()}, "
        f"of {sum(POOL_CAPACITY.values())} in the pool"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lumens", type=int, default=20000, help="sampled lumens")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
