"""Which lumens can the default robot enter? Heuristic success against the branch turn.

Runs the geometric heuristic on lumens drawn with the sampler's ranges but without its bound on the branch
turn (the heading change from the entry axis to the branch, ``LumenParams.branch_turn``), and prints the
success rate per turn bin; then on the default sampler (seeds 1000-1099, as ``tests/test_policies.py``).
This is the measurement behind ``SamplerRanges.max_branch_turn``.

    python -m train.study_branch_turn [--lumens 200] [--out results/branch_turn.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import mjlumen  # noqa: F401  (registers the environments)
from mjlumen.lumen import DEFAULT_RANGES, LumenParams
from mjlumen.policies import Heuristic
from mjlumen.rollout import rollout
from train._report import run_with_report

BINS = (0.0, 0.6, 0.8, 1.0, 1.2, math.pi)


def _success(env: gym.Env, seed: int, lumen: LumenParams | None = None) -> bool:
    (episode,) = rollout(env, Heuristic(env), [seed], options=[{"lumen": lumen} if lumen else None])
    return episode.success


def _run(args: argparse.Namespace) -> None:
    env = gym.make("mjlumen/Bifurcation-v0")
    unbounded = dataclasses.replace(DEFAULT_RANGES, max_branch_turn=math.pi)
    rng = np.random.default_rng(5000)
    turns, successes = [], []
    for seed in tqdm(range(args.lumens), desc="unbounded sampler", leave=False):
        lumen = LumenParams.sample(rng, unbounded)
        turns.append(abs(lumen.branch_turn))
        successes.append(_success(env, seed, lumen))
    turns, successes = np.array(turns), np.array(successes)
    print(f"heuristic success by branch turn, {args.lumens} lumens without the sampler's turn bound:\n")
    print("| branch turn [rad] | lumens | success |")
    print("|---|---:|---:|")
    for low, high in itertools.pairwise(BINS):
        chosen = (turns >= low) & (turns < high)
        if chosen.any():
            print(f"| {low:.1f}–{high:.1f} | {chosen.sum()} | {successes[chosen].mean():.0%} |")
    default = [_success(env, 1000 + seed) for seed in tqdm(range(100), desc="default sampler", leave=False)]
    print(
        f"\ndefault sampler (turn ≤ {DEFAULT_RANGES.max_branch_turn} rad), seeds 1000-1099: "
        f"{np.mean(default):.0%} success"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lumens", type=int, default=200)
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
