"""Wall-clock of the quick benchmark on each backend, side by side: the process pool and a local Ray.

Each repeat runs ``python -m train.benchmark --quick --workers W --backend B`` as its own subprocess into a
fresh temporary folder, the backends alternating within a repeat (so a load that comes and goes hits both),
and times the whole command: interpreter start, Ray's start and stop, the 50 cells and the report. Prints the
median and the range over the repeats per backend, the median of the summed per-cell wall-clock (the
``wall_clock_s`` column: the work itself, without the start-up), and whether every run gave the same rows
(every column but the wall-clock).

    python -m train.bench_backends [--repeats 3] [--workers 2] [--backends process,ray] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mjlumen.experiments.arguments import choice_list, int_in
from mjlumen.experiments.backend import BACKENDS
from mjlumen.experiments.benchmark import cell_of, read_rows
from train._report import run_with_report

ROOT = Path(__file__).resolve().parents[1]


def _run(backend: str, workers: int, out: Path) -> float:
    """One quick benchmark in a subprocess; its wall-clock [s]."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONPATH": str(ROOT)}
    env.pop("RAY_ADDRESS", None)  # a local Ray, never a cluster found in the environment
    command = [sys.executable, "-m", "train.benchmark", "--quick", "--no-progress", "--workers", str(workers)]
    start = time.perf_counter()
    result = subprocess.run(
        [*command, "--backend", backend, "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True
    )
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(f"--backend {backend} failed ({result.returncode}):\n{result.stderr[-2000:]}")
    return elapsed


def _rows(csv_path: Path) -> tuple[list[str], float]:
    """The rows but their wall-clock, in cell order, and the summed per-cell wall-clock [s]."""
    rows = sorted(read_rows(csv_path), key=cell_of)
    kept = [repr({k: v for k, v in r.items() if k != "wall_clock_s"}) for r in rows]
    return kept, float(sum(r["wall_clock_s"] for r in rows))


def _report(args: argparse.Namespace) -> None:
    totals: dict[str, list[float]] = {b: [] for b in args.backends}
    cells: dict[str, list[float]] = {b: [] for b in args.backends}
    outcomes = set()
    with tempfile.TemporaryDirectory(prefix="mjlumen-bench-backends-") as folder:
        for repeat in range(args.repeats):
            for backend in args.backends:
                out = Path(folder) / f"{backend}-{repeat}"
                totals[backend].append(_run(backend, args.workers, out))
                rows, cell_time = _rows(out / "benchmark.csv")
                cells[backend].append(cell_time)
                outcomes.add(tuple(rows))
                print(f"repeat {repeat + 1}/{args.repeats}, {backend}: {totals[backend][-1]:.1f} s", file=sys.stderr)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"Quick benchmark (`python -m train.benchmark --quick --workers {args.workers}`, 50 cells), "
        f"{args.repeats} repeats per backend, alternating; {os.cpu_count()} CPUs ({platform.machine()}), "
        f"load average {load:.1f} at the end.\n"
    )
    print("| backend | whole command, median [s] | range [s] | summed cell wall-clock, median [s] | vs process |")
    print("|---|---:|---:|---:|---:|")
    reference = np.median(totals[args.backends[0]])
    for backend in args.backends:
        median = np.median(totals[backend])
        print(
            f"| {backend} | {median:.1f} | {min(totals[backend]):.1f}–{max(totals[backend]):.1f} "
            f"| {np.median(cells[backend]):.1f} | {median / reference:.2f}× |"
        )
    same = "the same rows (every column but the wall-clock)" if len(outcomes) == 1 else "DIFFERENT rows"
    print(f"\nEvery run gave {same}.")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int_in(1, 100), default=3, help="runs per backend (1 to 100)")
    parser.add_argument("--workers", type=int_in(1), default=2, help="pool processes and local Ray CPUs (>= 1)")
    parser.add_argument(
        "--backends",
        type=choice_list(BACKENDS),
        default=("process", "ray"),
        help=f"from {','.join(BACKENDS)}; the first is the reference of the ratio",
    )
    parser.add_argument("--out", type=Path, help="also write the report here (e.g. results/bench_backends.md)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _report(args), args.out, "train.bench_backends", argv)


if __name__ == "__main__":
    main()
