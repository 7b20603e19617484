"""Spread of every observation entry under random rollouts, v0 (SI) beside v1 (lengths in target diameters).

Seeded episodes of a uniformly random policy on ``mjlumen/Bifurcation-v0`` and ``-v1`` (a new lumen every
reset), the same seeds in both: the actions do not depend on the observation, so both versions run the same
trajectories (the script checks that their SI ``info`` agrees bit for bit) and differ only in the units of what
they observe. Every observation (the start one and one per step) counts once. Per entry: its unit, standard
deviation and 5th/50th/95th percentiles; at the bottom the largest over the smallest standard deviation of the
entries that vary (the spread a network without input normalisation sees).

    python -m train.obs_scale [--episodes 200] [--out results/obs_scale.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import mjlumen  # noqa: F401 (registers the envs)
from mjlumen.experiments.arguments import int_in
from mjlumen.observation import OBSERVATION, VERSION_UNITS
from mjlumen.policies import RandomPolicy
from train._report import run_with_report

ENV = "mjlumen/Bifurcation-{version}"


def observations(version: str, episodes: int, seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """(every observation of ``episodes`` random episodes, stacked; the SI tip positions of every step)."""
    env = gym.make(ENV.format(version=version))
    rows, tips = [], []
    for episode in range(episodes):
        policy = RandomPolicy(env, seed=seed + episode)
        obs, info = env.reset(seed=seed + episode)
        rows.append(obs)
        tips.append(info["tip_position"])
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            rows.append(obs)
            tips.append(info["tip_position"])
            if terminated or truncated:
                break
    return np.array(rows, dtype=np.float64), tips


def spread(values: np.ndarray) -> list[dict[str, float]]:
    """Per entry: std, p5, p50, p95."""
    p5, p50, p95 = np.percentile(values, [5, 50, 95], axis=0)
    return [
        {"std": float(s), "p5": float(a), "p50": float(b), "p95": float(c)}
        for s, a, b, c in zip(values.std(axis=0), p5, p50, p95, strict=True)
    ]


def _ratio(stats: list[dict[str, float]]) -> tuple[float, str, str]:
    varying = [(s["std"], e.name) for s, e in zip(stats, OBSERVATION, strict=True) if s["std"] > 0]
    (low, low_name), (high, high_name) = min(varying), max(varying)
    return high / low, high_name, low_name


def run(episodes: int, seed: int) -> None:
    data = {version: observations(version, episodes, seed) for version in VERSION_UNITS}
    tips = [np.array(data[v][1]) for v in VERSION_UNITS]
    if not all(t.shape == tips[0].shape and np.array_equal(t, tips[0]) for t in tips):
        raise RuntimeError("the versions ran different trajectories on the same seeds (their SI info differs)")
    stats = {version: spread(values) for version, (values, _) in data.items()}
    n = len(data["v0"][0])
    print(f"# Observation spread, random rollouts ({episodes} episodes, seeds {seed}…{seed + episodes - 1}, {n} "
          "observations per version, the same trajectories in both)\n")
    print("v0: `mjlumen/Bifurcation-v0` (`observation_units=\"si\"`); v1: `mjlumen/Bifurcation-v1` "
          "(`\"diameters\"`: lengths in target diameters D, the target diameter in robot diameters).\n")
    print("| idx | entry | v0 unit | v0 std | v0 p5 / p50 / p95 | v1 unit | v1 std | v1 p5 / p50 / p95 |")
    print("|---:|---|---|---:|---|---|---:|---|")
    for i, entry in enumerate(OBSERVATION):
        a, b = stats["v0"][i], stats["v1"][i]
        print(
            f"| {i} | {entry.name} | {entry.unit_in('si')} | {a['std']:.3g} | {a['p5']:.3g} / {a['p50']:.3g} / "
            f"{a['p95']:.3g} | {entry.unit_in('diameters')} | {b['std']:.3g} | {b['p5']:.3g} / {b['p50']:.3g} / "
            f"{b['p95']:.3g} |"
        )
    print()
    for version in VERSION_UNITS:
        ratio, high, low = _ratio(stats[version])
        lengths = [s["std"] for s, e in zip(stats[version], OBSERVATION, strict=True) if e.scale != "none"]
        print(
            f"- {version}: std of the length entries {min(lengths):.3g}–{max(lengths):.3g}; largest / smallest std "
            f"of the entries that vary: {ratio:.1f} ({high} / {low})"
        )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m train.obs_scale", description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int_in(1, 10_000), default=200, help="random episodes per version")
    parser.add_argument("--seed", type=int_in(0, 10**9), default=0, help="seed of the first episode")
    parser.add_argument("--out", type=Path, help="also write the report here (e.g. results/obs_scale.md)")
    args = parser.parse_args(argv)
    run_with_report(lambda: run(args.episodes, args.seed), args.out, "train.obs_scale", argv)


if __name__ == "__main__":
    main()
