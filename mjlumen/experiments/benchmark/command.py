"""``python -m train.benchmark`` / ``mjlumen bench``: every check first, then the cells, then the report."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from mjlumen.experiments.arguments import check_output_dir, choice_list, float_in, int_in
from mjlumen.experiments.backend import (
    INTERRUPTED,
    add_backend_arguments,
    check_backend_arguments,
    make_executor,
    ray_options,
)
from mjlumen.experiments.benchmark.config import (
    AGENTS,
    BIFURCATION_TASKS,
    ENV_VERSIONS,
    FULL_OUT,
    MAX_SEEDS,
    QUICK_OUT,
    TASKS,
    TREE_TASKS,
    BenchmarkConfig,
)
from mjlumen.experiments.benchmark.report import write_report
from mjlumen.experiments.benchmark.results import cell_of, check_config, load
from mjlumen.experiments.benchmark.runner import run_cells
from mjlumen.experiments.store import ResultsError, locked_folder

DEEP_AGENTS = ("dqn", "ppo")
"""The agents whose cells may ask Ray for a GPU share (``--ray-gpus-per-deep-cell``)."""
MAX_GPUS = 8.0

DESCRIPTION = "One benchmark for every agent on the same tasks: tabular Q-learning, DQN, PPO, the heuristic, random."


def cell_resources(gpus: float) -> Callable[[tuple], dict[str, float]]:
    """The Ray resources of a cell's job ``(agent, task, seed, config)`` besides its CPU: ``gpus`` for DQN and
    PPO (a GPU in its task makes SB3 train there), none for the others."""
    return lambda job: {"num_gpus": gpus} if gpus and job[0] in DEEP_AGENTS else {}


def _parser(prog: str = "python -m train.benchmark") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    parser.add_argument("--quick", action="store_true", help="a tiny version of everything (CI smoke test)")
    parser.add_argument(
        "--seeds", type=int_in(1, MAX_SEEDS), help=f"seeds per agent and task, 1 to {MAX_SEEDS} (default 5; quick 2)"
    )
    parser.add_argument("--agents", type=choice_list(AGENTS), default=AGENTS, help=f"from {','.join(AGENTS)}")
    parser.add_argument(
        "--tasks",
        type=choice_list(TASKS),
        default=BIFURCATION_TASKS,
        help=f"from {','.join(TASKS)} (default: the Bifurcation tasks; the tree tasks: {','.join(TREE_TASKS)})",
    )
    parser.add_argument(
        "--env-version",
        choices=ENV_VERSIONS,
        default="v0",
        help="version of the envs: Bifurcation v0 observes SI units, v1 lengths in target diameters; Tree v1 has "
        "wall_force_weight 1 and bifurcations_left capped at 2 (default v0; recorded in benchmark_config.json, so "
        "v0 and v1 rows never share an output folder)",
    )
    parser.add_argument(
        "--workers", type=int_in(1), default=os.cpu_count() or 1, help="worker processes, or a local Ray's CPUs (>= 1)"
    )
    add_backend_arguments(parser)
    parser.add_argument(
        "--ray-gpus-per-deep-cell",
        type=float_in(0.0, MAX_GPUS),
        metavar="GPUS",
        help="with --backend ray: the GPUs each DQN or PPO cell asks for, a fraction (0.25: four cells share one "
        "GPU) or a whole number (default 0: CPU only)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        help=f"output folder (default {FULL_OUT}; with --quick {QUICK_OUT}, apart from the full results)",
    )
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run no cell: write benchmark.md and the figures from the CSV as it is, listing the asked cells it lacks",
    )
    return parser


def _report_only(parser, cells: list[tuple[str, str, int]], config, out: Path, command: str) -> int:
    """``--report-only``: the report of the CSV's rows (checked as a run checks them), no cell run."""
    csv_path = out / "benchmark.csv"
    try:
        rows = load(csv_path)[0]
        if not rows:
            raise ResultsError(f"{csv_path}: no rows to report")
        check_config(csv_path, rows, config)
    except ResultsError as error:
        parser.error(str(error))
    done = {cell_of(row) for row in rows}
    missing = [cell for cell in cells if cell not in done]
    with locked_folder(out, "benchmark"):
        write_report(rows, out, config, command, missing)
    report = out / "benchmark.md"
    print(f"{len(rows)} rows in {csv_path}, {len(missing)} of {len(cells)} asked cells not run; wrote {report}")
    return 0


def main(argv: list[str] | None = None, prog: str = "python -m train.benchmark") -> int:
    """Every check (arguments, output folder, its lock, the CSV and its configuration) before any cell runs.

    Ctrl-C stops the workers at once; the finished cells stay in the CSV, and the same command resumes.
    """
    parser = _parser(prog)
    args = parser.parse_args(argv)
    check_backend_arguments(parser, args)
    gpus = args.ray_gpus_per_deep_cell or 0.0
    if gpus > 1 and not gpus.is_integer():
        parser.error(f"--ray-gpus-per-deep-cell={gpus:g}: Ray takes a fraction below 1 or a whole number of GPUs")
    config = BenchmarkConfig.quick() if args.quick else BenchmarkConfig()
    if args.seeds is not None:
        config = replace(config, seeds=args.seeds)
    config = replace(config, env_version=args.env_version)
    out = args.out if args.out is not None else QUICK_OUT if args.quick else FULL_OUT
    try:
        check_output_dir(out, "--out")
    except ValueError as error:
        parser.error(str(error))
    cells = [(a, t, s) for t in args.tasks for a in args.agents for s in range(config.seeds)]
    csv_path = out / "benchmark.csv"
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
    start = time.perf_counter()
    if args.report_only:  # the report names the command that ran (and resumes) the cells, not this one
        run_command = shlex.join(word for word in shlex.split(command) if word != "--report-only")
        return _report_only(parser, cells, config, out, run_command)
    try:
        ray = ray_options(args, resources=cell_resources(gpus))
        executor = make_executor(args.backend, min(args.workers, len(cells)), ray=ray)
        with locked_folder(out, "benchmark"), executor as pool:
            failures = run_cells(cells, config, csv_path, pool, progress=not args.no_progress)
            rows = load(csv_path)[0]  # its warnings were given before the run
            write_report(rows, out, config, command)
    except ResultsError as error:  # raised before any cell was submitted
        parser.error(str(error))
    except KeyboardInterrupt:
        kept = len({cell_of(r) for r in load(csv_path)[0]} & set(cells)) if csv_path.exists() else 0
        print(
            f"\ninterrupted: {kept} of {len(cells)} cells are done and kept in {csv_path}; "
            f"to resume, run again: {command}",
            file=sys.stderr,
        )
        return INTERRUPTED
    print(
        f"{len(rows)} cells in {csv_path} ({time.perf_counter() - start:.0f} s this run); wrote "
        f"{out / 'benchmark.md'}, benchmark_curves.png, benchmark_safety.png"
    )
    if failures:
        print(f"{len(failures)} cells failed (not in the CSV; run the command again to retry them):", file=sys.stderr)
        for cell, error in failures:
            print(f"  {cell}: {error}", file=sys.stderr)
        return 1
    return 0
