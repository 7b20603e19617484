"""The benchmark's generalisation task in v0 (SI observation) beside v1 (lengths in target diameters).

Reads benchmark CSVs written by ``python -m train.benchmark`` (each folder's ``benchmark_config.json`` says
its env version and budgets; rows of other budgets are refused) and writes, per agent and version: the cells,
the success on the held-out lumens per seed, its median, mean with the benchmark's 95% bootstrap interval, IQM,
and the v1 − v0 difference of the means with a 95% bootstrap interval (seeds resampled within each version).

    python -m train.benchmark --agents dqn,ppo --tasks generalisation --env-version v1 --out results/obs_scale/v1
    python -m train.obs_scale_benchmark --v0 results/benchmark.csv --v1 results/obs_scale/v1/benchmark.csv \
        [--v0-rerun results/obs_scale/v0/benchmark.csv] --out results/obs_scale_benchmark.md

Each option takes one or more CSVs (folders of the same version run side by side); a cell (agent, seed) found
in two of them counts once, from the first file given, and the report lists the other value.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mjlumen.experiments.benchmark import BenchmarkConfig, read_rows
from mjlumen.experiments.benchmark.results import SAVED_BEFORE
from mjlumen.experiments.statistics import iqm, stratified_ci
from train._report import run_with_report

AGENTS = ("dqn", "ppo")
TASK = "generalisation"


def _version(csv_path: Path) -> str:
    """The env version of a benchmark folder's rows; its budgets must be the benchmark's defaults."""
    config = {**SAVED_BEFORE, **json.loads(csv_path.with_name("benchmark_config.json").read_text())}
    wanted = BenchmarkConfig()
    for key in ("generalisation_steps", "heldout_lumens", "checkpoints", "checkpoint_episodes"):
        if config[key] != getattr(wanted, key):
            raise ValueError(f"{csv_path}: {key}={config[key]} there, the benchmark's is {getattr(wanted, key)}")
    return config["env_version"]


def _success(paths: list[Path], agent: str) -> tuple[dict[int, float], list[str]]:
    """(success on the held-out lumens by seed, from the CSVs of one version, the first file's where a seed is
    in several; notes on the repeats left out)."""
    found: dict[int, tuple[float, Path]] = {}
    repeats = []
    for path in paths:
        for r in read_rows(path):
            if r["agent"] != agent or r["task"] != TASK:
                continue
            if r["seed"] in found:
                kept, first = found[r["seed"]]
                repeats.append(
                    f"{agent} seed {r['seed']} also in `{path}`: {r['success_rate']:.0%} (kept `{first}`: {kept:.0%})"
                )
                continue
            found[r["seed"]] = (r["success_rate"], path)
    return {seed: found[seed][0] for seed in sorted(found)}, repeats


def _difference_ci(a: np.ndarray, b: np.ndarray) -> tuple[float, float] | None:
    """95% percentile bootstrap interval of mean(b) − mean(a), each sample resampled on its own (None: a sample
    of fewer than 2 seeds)."""
    from scipy.stats import bootstrap

    if min(a.size, b.size) < 2:
        return None
    if np.all(np.concatenate([a, b]) == a[0]):
        return 0.0, 0.0
    result = bootstrap(
        (a, b),
        lambda x, y, axis=-1: y.mean(axis=axis) - x.mean(axis=axis),
        n_resamples=10_000,
        method="percentile",
        random_state=np.random.default_rng(0),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def run(sources: dict[str, list[Path]]) -> None:
    print("# Observation scale on the generalisation task: v0 (SI) beside v1 (lengths in target diameters)\n")
    print(
        "Train 120,000 env steps on a new lumen every episode, score the final policy on the 100 held-out lumens "
        "(the benchmark's generalisation cell, `python -m train.benchmark --tasks generalisation`); one value per "
        "seed. Mean: 95% percentile bootstrap interval (the benchmark's). Sources: "
        + "; ".join(f"{label} = " + ", ".join(f"`{p}`" for p in paths) for label, paths in sources.items())
        + ".\n"
    )
    print("| agent | version | cells | success per seed | median | mean (95% CI) | IQM |")
    print("|---|---|---:|---|---:|---|---:|")
    means: dict[tuple[str, str], np.ndarray] = {}
    notes: list[str] = []
    for agent in AGENTS:
        for label, paths in sources.items():
            success, repeats = _success(paths, agent)
            notes += [f"{label}: {note}" for note in repeats]
            if not success:
                continue
            values = np.array(list(success.values()))
            means[(agent, label)] = values
            low, high = stratified_ci([values])
            seeds = ", ".join(f"{s}: {v:.0%}" for s, v in success.items())
            print(
                f"| {agent} | {label} | {len(values)} | {seeds} | {np.median(values):.1%} | {values.mean():.1%} "
                f"({low:.1%}–{high:.1%}) | {iqm(values):.1%} |"
            )
    print()
    for agent in AGENTS:
        if (agent, "v0") in means and (agent, "v1") in means:
            a, b = means[(agent, "v0")], means[(agent, "v1")]
            ci = _difference_ci(a, b)
            interval = "no interval: fewer than 2 seeds" if ci is None else f"95% CI {ci[0]:+.1%} to {ci[1]:+.1%}"
            print(f"- {agent}: v1 − v0 mean success {b.mean() - a.mean():+.1%} ({interval})")
    for note in notes:
        print(f"- repeated cell, left out: {note}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m train.obs_scale_benchmark", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--v0", type=Path, nargs="+", default=[Path("results/benchmark.csv")], help="benchmark CSVs of v0 rows"
    )
    parser.add_argument(
        "--v1", type=Path, nargs="+", default=[Path("results/obs_scale/v1/benchmark.csv")], help="of v1 rows"
    )
    parser.add_argument("--v0-rerun", type=Path, nargs="+", help="of v0 rows re-run beside the v1 run")
    parser.add_argument("--out", type=Path, help="also write the report here (e.g. results/obs_scale_benchmark.md)")
    args = parser.parse_args(argv)
    sources = {"v0": args.v0, "v1": args.v1}
    if args.v0_rerun is not None:
        sources["v0 re-run"] = args.v0_rerun
    expected = {"v0": "v0", "v1": "v1", "v0 re-run": "v0"}
    for label, paths in sources.items():
        option = f"--{label.replace(' ', '-')}"
        for path in paths:
            if not path.is_file():
                parser.error(f"{option}={path}: no such file")
            try:
                version = _version(path)
            except (OSError, ValueError) as error:
                parser.error(str(error))
            if version != expected[label]:
                parser.error(f"{option}={path}: holds {version} rows, not {expected[label]}")
    run_with_report(lambda: run(sources), args.out, "train.obs_scale_benchmark", argv)


if __name__ == "__main__":
    main()
