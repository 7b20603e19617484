"""The founding paper's protocol: 50 independent tabular Q-learning runs over the four setups A-D.

    python -m train.paper [--runs 50] [--episodes 1000] [--workers 2] [--backend process] [--out results]

Run i trains on setup "ABCD"[i mod 4] with seed 1000 + i and the same episode budget, in parallel on the
``--backend`` (a process pool by default; ``serial`` runs every job in this process; ``ray``: Ray tasks on a
local Ray or the cluster of ``--address``), then is evaluated
(greedy and epsilon-greedy, ``eval_episodes`` each, start-state noise; see :mod:`mjlumen.experiments.tabular`).
Writes to ``--out``:

- ``paper.csv``: one row per run;
- ``paper.md``: per setup and overall, the success rate after learning (mean, a 95% bootstrap interval
  over runs and starts, an exact interval of the pooled starts), median episodes to the first success and
  to 90% rolling success, median wall-clock per run, baselines (random, heuristic), the configuration
  and the command;
- ``paper_baselines.csv``: the random and heuristic baselines per setup;
- ``paper_curves.png``: rolling success rate against episodes, median and interquartile range over the
  runs of each setup.

Per-run folders (Q-table, metrics, learning curve) go to ``--runs-dir`` (default ``runs/paper``); on the
``ray`` backend the driver writes them from the files each job returns (a cluster needs no shared file system).

While the protocol is unfinished, ``--out`` also holds ``paper_progress.jsonl``: every finished run and
baseline, so that an interrupted protocol (Ctrl-C, a kill) continues where it stopped when the same
command runs again. It is removed once the outputs above are written.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shlex
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import gymnasium as gym
import numpy as np

from mjlumen.agents.tabular import QLearningConfig
from mjlumen.experiments.arguments import check_output_dir, int_in
from mjlumen.experiments.backend import (
    INTERRUPTED,
    RayOptions,
    add_backend_arguments,
    as_finished,
    check_backend_arguments,
    make_executor,
    ray_options,
)
from mjlumen.experiments.policy_spec import make_policy
from mjlumen.experiments.statistics import censored_median, exact_ci, hierarchical_bootstrap_ci
from mjlumen.experiments.store import ResultsError, append_line, locked_folder, repair_torn_tail, warn
from mjlumen.experiments.tabular import BASELINE_SEED_OFFSET, TabularConfig, evaluate, rolling_mean, train

SETUP_NAMES = "ABCD"
SEED_BASE = 1000

PROGRESS_FILE = "paper_progress.jsonl"
"""In ``--out`` while a protocol is unfinished: one JSON line per finished run or baseline, for resuming."""

PAPER_SUCCESS = 0.70
"""The paper: "above 70%" success after learning, over 50 experiments in 4 lumen setups."""


@dataclass(frozen=True)
class PaperConfig:
    """The protocol's configuration (one documented config, saved beside its outputs).

    Attributes:
        runs: independent training runs, spread round-robin over setups A-D.
        episodes: training episodes per run (the same budget for every run).
        eval_episodes: evaluation episodes per run, greedy and epsilon-greedy each.
        eval_epsilon: exploration of the epsilon-greedy evaluation (the paper's after-learning mode).
        agent: Q-learning hyperparameters.
        window: episodes of the rolling success rate in the curves.
        baseline_episodes: starts per setup for the random and heuristic baselines.
    """

    runs: int = 50
    episodes: int = 1000
    eval_episodes: int = 50
    eval_epsilon: float = 0.05
    agent: QLearningConfig = field(default_factory=QLearningConfig)
    window: int = 50
    baseline_episodes: int = 100


def _run(job: tuple[int, PaperConfig, str | None, bool]) -> dict:
    """One training run, its folder in ``runs_dir`` (none if None). With ``ship_files`` (the ray backend: a
    worker's disk may be another machine's) the folder's files come back in the result instead (``files``,
    name to bytes) for the driver to write; a local worker writes them itself, and sends back no more than
    the summary."""
    index, config, runs_dir, ship_files = job
    setup = SETUP_NAMES[index % len(SETUP_NAMES)]
    tabular = TabularConfig(
        env_id=f"mjlumen/Bifurcation-{setup}-v0",
        episodes=config.episodes,
        seed=SEED_BASE + index,
        agent=config.agent,
        eval_episodes=config.eval_episodes,
        eval_epsilon=config.eval_epsilon,
        window=config.window,
    )
    command = f"python -m train.paper (run {index})"
    files = {}
    if runs_dir is not None and ship_files:
        with tempfile.TemporaryDirectory(prefix="mjlumen-paper-run-") as folder:
            summary = train(tabular, Path(folder), progress=False, command=command)
            files = {str(f.relative_to(folder)): f.read_bytes() for f in sorted(Path(folder).rglob("*")) if f.is_file()}
    else:
        out = run_folder(Path(runs_dir), index, setup) if runs_dir is not None else None
        summary = train(tabular, out, progress=False, command=command)
    return {"run": index, "setup": setup, "summary": summary, "curve": summary["training_successes"], "files": files}


def run_folder(runs_dir: Path, index: int, setup: str) -> Path:
    """Where run ``index`` (on ``setup``) keeps its Q-table, metrics and learning curve."""
    return runs_dir / f"run_{index:02d}_{setup}"


def _write_run_files(runs_dir: Path, result: dict) -> None:
    folder = run_folder(runs_dir, result["run"], result["setup"])
    for name, data in result["files"].items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)


def _baseline(job: tuple[str, str, int]) -> dict:
    """Random or heuristic policy on one setup, over ``episodes`` starts of the baseline seeds."""
    setup, name, episodes = job
    env = gym.make(f"mjlumen/Bifurcation-{setup}-v0")
    policy = make_policy(name, env, seed=0)
    seeds = [BASELINE_SEED_OFFSET + k for k in range(episodes)]
    return {"setup": setup, "policy": name, **evaluate(env, policy, episodes, 0.0, seeds)}


def _rows(results: list[dict], window: int) -> list[dict]:
    rows = []
    for r in sorted(results, key=lambda r: r["run"]):
        s = r["summary"]
        rows.append(
            {
                "run": r["run"],
                "setup": r["setup"],
                "seed": s["seed"],
                "episodes": s["episodes"],
                "episodes_to_first_success": s["episodes_to_first_success"] or "",
                "episodes_to_90pct_rolling": s[f"episodes_to_90pct_rolling_{window}"] or "",
                "success_greedy": s["greedy"]["success_rate"],
                "success_epsilon_greedy": s["epsilon_greedy"]["success_rate"],
                "mean_steps_to_goal": s["greedy"]["mean_steps_to_goal"],
                "mean_peak_wall_force_N": s["greedy"]["mean_peak_wall_force"],
                "peak_wall_force_N": s["greedy"]["peak_wall_force"],
                "wall_clock_s": s["wall_clock_s"],
                "epsilon_greedy_successes": "".join(str(x) for x in s["epsilon_greedy"]["successes"]),
            }
        )
    return rows


def _median_censored(values: list, budget: int) -> str:
    """Median of episode counts where '' means never within ``budget`` (counted as more than the budget)."""
    median = censored_median(values)
    return f"> {budget}" if math.isinf(median) or math.isnan(median) else f"{median:.0f}"


def _table(rows: list[dict], budget: int) -> list[str]:
    lines = [
        "| setup | runs | success after learning, ε-greedy: mean (95% CI runs × starts) [pooled exact CI] "
        "| greedy | median episodes to first success | median episodes to 90% rolling success "
        "| median wall-clock per run [s] | mean steps to goal | peak wall force [mN] |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    groups = [(name, [r for r in rows if r["setup"] == name]) for name in SETUP_NAMES] + [("all", rows)]
    for name, group in groups:
        if not group:
            continue
        matrix = np.array([[int(c) for c in r["epsilon_greedy_successes"]] for r in group])
        low, high = hierarchical_bootstrap_ci(matrix)
        pooled_low, pooled_high = exact_ci(int(matrix.sum()), matrix.size)
        greedy = np.mean([r["success_greedy"] for r in group])
        steps = [r["mean_steps_to_goal"] for r in group if not math.isnan(r["mean_steps_to_goal"])]
        clock = np.median([r["wall_clock_s"] for r in group])
        mean_steps = np.mean(steps) if steps else float("nan")
        peak = 1e3 * max(r["peak_wall_force_N"] for r in group)
        lines.append(
            f"| {name} | {len(group)} | {matrix.mean():.1%} ({low:.1%}–{high:.1%}) "
            f"[{pooled_low:.1%}–{pooled_high:.1%}] "
            f"| {greedy:.1%} | {_median_censored([r['episodes_to_first_success'] for r in group], budget)} "
            f"| {_median_censored([r['episodes_to_90pct_rolling'] for r in group], budget)} "
            f"| {clock:.1f} | {mean_steps:.1f} | {peak:.0f} |"
        )
    return lines


def _baseline_table(baselines: list[dict]) -> list[str]:
    lines = ["| policy | " + " | ".join(f"setup {n}" for n in SETUP_NAMES) + " | all |", "|---|" + "---:|" * 5]
    for name in ("random", "heuristic"):
        found = {b["setup"]: b for b in baselines if b["policy"] == name}
        rates = [found[n]["success_rate"] for n in SETUP_NAMES]
        lines.append(f"| {name} | " + " | ".join(f"{r:.0%}" for r in rates) + f" | {np.mean(rates):.0%} |")
    return lines


def plot_curves(results: list[dict], window: int, path: Path) -> None:
    """Rolling success against episodes: median and interquartile range over runs, one line per setup."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for name, color in zip(SETUP_NAMES, ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=True):
        curves = [rolling_mean(np.array(r["curve"]), window) for r in results if r["setup"] == name and r["curve"]]
        if not curves:
            continue
        stack = 100 * np.vstack(curves)
        episodes = np.arange(stack.shape[1])
        ax.plot(episodes, np.median(stack, axis=0), color=color, label=f"setup {name} ({len(curves)} runs)")
        ax.fill_between(episodes, *np.percentile(stack, [25, 75], axis=0), color=color, alpha=0.2)
    ax.axhline(100 * PAPER_SUCCESS, color="gray", ls="--", lw=1, label="paper: above 70%")
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"success [%], rolling {window}")
    ax.set_ylim(-3, 103)
    ax.set_title("tabular Q-learning, the paper's protocol: median and IQR over runs")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _job(job: tuple[str, tuple]) -> dict:
    kind, args = job
    return _run(args) if kind == "run" else _baseline(args)


def _progress_header(config: PaperConfig) -> dict:
    """What a finished job's result depends on: everything but the number of runs (more runs extend it)."""
    protocol = json.loads(json.dumps({k: v for k, v in asdict(config).items() if k != "runs"}))
    return {"paper_progress": 1, "protocol": protocol}


def _open_progress(path: Path, config: PaperConfig) -> tuple[dict[int, dict], dict[tuple[str, str], dict]]:
    """The runs and baselines an interrupted protocol finished, from ``path`` (created if new).

    Cuts a torn last line (that job runs again); refuses, naming the line, anything else unreadable and
    the progress of another configuration.
    """
    if repair_torn_tail(path) is not None:
        warn(f"{path}: dropped an incomplete last line (a run was killed while writing it; that job runs again)")
    header = _progress_header(config)
    lines = path.read_bytes().splitlines() if path.exists() else []
    if not lines:
        with open(path, "wb") as file:
            append_line(file, json.dumps(header) + "\n")
        return {}, {}
    records = [_progress_record(path, number, line) for number, line in enumerate(lines, start=1)]
    if records[0] != header:
        raise ResultsError(
            f"{path} holds the unfinished protocol of another configuration ({records[0].get('protocol')}; this "
            f"run: {header['protocol']}); resume it with its own options, or delete the file to start this one"
        )
    runs = {
        r["run"]["run"]: {**r["run"], "curve": r["run"]["summary"]["training_successes"]}
        for r in records[1:]
        if "run" in r
    }
    baselines = {
        (r["baseline"]["setup"], r["baseline"]["policy"]): r["baseline"] for r in records[1:] if "baseline" in r
    }
    return runs, baselines


def _progress_record(path: Path, number: int, line: bytes) -> dict:
    """One line of a progress file, checked for what the protocol reads from it."""
    try:
        record = json.loads(line)
        if number > 1:
            ((kind, value),) = record.items()
            keys = {"run": ("run", "setup", "summary"), "baseline": ("setup", "policy", "success_rate")}[kind]
            missing = [k for k in keys if k not in value]
            if missing or (kind == "run" and "training_successes" not in value["summary"]):
                raise ValueError(f"{kind} record without {missing or 'training_successes'}")
        elif not isinstance(record, dict):
            raise ValueError("not a header")
        return record
    except (ValueError, KeyError, TypeError, AttributeError) as error:  # json's errors are ValueErrors
        raise ResultsError(
            f"{path}, line {number}: unreadable ({type(error).__name__}: {error}); fix or delete that line "
            "(the other finished jobs are kept), or delete the file to start anew"
        ) from None


class ProtocolIncomplete(RuntimeError):
    """Some jobs raised; the others are kept in the progress file and the next run retries the failed ones."""


def run_protocol(
    config: PaperConfig,
    out: Path,
    runs_dir: Path | None,
    workers: int,
    command: str,
    progress: bool = True,
    backend: str = "process",
    ray: RayOptions | None = None,
) -> list[dict]:
    """Run every job on ``backend`` (:func:`~mjlumen.experiments.backend.make_executor`: ``workers`` processes,
    in this process, or Ray tasks with the options ``ray``) and write paper.csv, paper_baselines.csv, paper.md
    and paper_curves.png.

    Each finished run or baseline is written to ``paper_progress.jsonl`` in ``out`` at once, so that an
    interrupted protocol (Ctrl-C, a kill) resumes with its finished jobs; the file is removed once the
    outputs are written. Raises ResultsError before any job runs when ``out`` is in use by another run or
    holds the progress of another configuration, and ProtocolIncomplete when jobs failed.
    """
    out.mkdir(parents=True, exist_ok=True)
    with locked_folder(out, "paper"):
        progress_path = out / PROGRESS_FILE
        runs, baselines = _open_progress(progress_path, config)
        resumed = sum(i < config.runs for i in runs)
        pairs = [(n, p) for n in SETUP_NAMES for p in ("random", "heuristic")]
        runs_at = str(runs_dir) if runs_dir is not None else None
        jobs = [("run", (i, config, runs_at, backend == "ray")) for i in range(config.runs) if i not in runs]
        jobs += [("baseline", (n, p, config.baseline_episodes)) for n, p in pairs if (n, p) not in baselines]
        start = time.perf_counter()
        failures = []
        executor = make_executor(backend, max(1, min(workers, len(jobs))), ray=ray)
        with executor as pool, open(progress_path, "ab") as file:
            iterator = as_finished(pool, _job, jobs)
            if progress:
                from tqdm import tqdm

                total = config.runs + len(pairs)
                iterator = tqdm(
                    iterator,
                    total=total,
                    initial=total - len(jobs),
                    desc="paper protocol",
                    unit="job",
                    dynamic_ncols=True,
                )
            for (kind, args), future in iterator:
                try:
                    result = future.result()
                except Exception as error:  # the others go on; the next run retries this one
                    failures.append(f"{kind} {args[:2]}: {type(error).__name__}: {error}")
                    continue
                if kind == "run":
                    if result["files"]:  # before the progress line: a kill between the two reruns the run
                        _write_run_files(runs_dir, result)
                    result.pop("files")
                    runs[result["run"]] = result
                    record = {k: result[k] for k in ("run", "setup", "summary")}  # the curve is in the summary
                else:
                    baselines[result["setup"], result["policy"]] = record = result
                append_line(file, json.dumps({kind: record}) + "\n")
        if failures:
            raise ProtocolIncomplete(f"{len(failures)} jobs failed (the others are kept): " + "; ".join(failures))
        results = [runs[i] for i in range(config.runs)]
        elapsed = time.perf_counter() - start
        where = (backend, workers if backend != "serial" else 1, executor.where)
        _write_outputs(config, out, results, [baselines[p] for p in pairs], where, command, elapsed, resumed)
        progress_path.unlink()
    return results


def _write_outputs(
    config: PaperConfig,
    out: Path,
    results: list[dict],
    baselines: list[dict],
    where: tuple[str, int, str],
    command: str,
    elapsed: float,
    resumed: int,
) -> None:
    rows = _rows(results, config.window)
    backend, workers, ran_on = where
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "paper.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    all_eps = np.array([r["success_epsilon_greedy"] for r in rows])
    with open(out / "paper_baselines.csv", "w", newline="") as file:
        fields = ["setup", "policy", "episodes", "success_rate", "mean_steps_to_goal"]
        writer = csv.DictWriter(file, fieldnames=fields)
        writer.writeheader()
        writer.writerows({k: b[k] for k in writer.fieldnames} for b in baselines)
    lines = [
        f"<!-- written by `{command}` -->",
        "",
        "# The founding paper's protocol, reproduced",
        "",
        f"{config.runs} independent tabular Q-learning runs over setups A-D "
        f"({config.episodes} training episodes each), "
        f"each evaluated over {config.eval_episodes} starts of its own (start-state noise), epsilon-greedy "
        f"(ε = {config.eval_epsilon}, the paper's after-learning mode) and greedy. Success is the mean over runs "
        "and starts; the first interval resamples runs, then starts within runs (10,000 resamples, percentile), "
        "the second is the exact (Clopper-Pearson) interval of all starts pooled, which stays informative when "
        "every start succeeds. Episode counts are 1-based; a run that never gets there counts as more than "
        "the budget.",
        "",
        *_table(rows, config.episodes),
        "",
        f"Baselines on the same setups ({config.baseline_episodes} starts each, seeds disjoint from every run): "
        "a uniformly random policy, and the geometric heuristic that reads the lumen geometry.",
        "",
        *_baseline_table(baselines),
        "",
        f"The paper reports above {PAPER_SUCCESS:.0%} success after learning; here {all_eps.mean():.1%} over "
        f"{len(rows)} runs. Whole protocol: {elapsed / 60:.1f} min {ran_on}"
        + (f" (this session; {resumed} runs came from an interrupted earlier one)." if resumed else "."),
        "",
        "Configuration:",
        "",
        "```json",
        json.dumps({"protocol": asdict(config), "backend": backend, "workers": workers}, indent=2),
        "```",
    ]
    (out / "paper.md").write_text("\n".join(lines) + "\n")
    plot_curves(results, config.window, out / "paper_curves.png")


MAX_RUNS = 19_000 - SEED_BASE
"""Run i trains with seed SEED_BASE + i, and TabularConfig takes seeds below 19,000."""


def main(argv: list[str] | None = None, prog: str = "python -m train.paper") -> int:
    """Every check (arguments, output folders, the lock, the progress file) before any run starts.

    Ctrl-C stops the workers at once; the finished runs are kept, and the same command resumes.
    """
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    defaults = PaperConfig()
    parser.add_argument("--runs", type=int_in(1, MAX_RUNS), default=defaults.runs)
    parser.add_argument("--episodes", type=int_in(1, 100_000), default=defaults.episodes)
    parser.add_argument(
        "--eval-episodes", type=int_in(1, 1000), default=defaults.eval_episodes, help="per run, greedy and ε-greedy"
    )
    parser.add_argument(
        "--baseline-episodes", type=int_in(1, 100_000), default=defaults.baseline_episodes, help="per setup and policy"
    )
    parser.add_argument(
        "--workers", type=int_in(1), default=os.cpu_count() or 1, help="worker processes, or a local Ray's CPUs (>= 1)"
    )
    add_backend_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--runs-dir", type=Path, default=Path("runs/paper"))
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    check_backend_arguments(parser, args)
    try:
        check_output_dir(args.out, "--out")
        check_output_dir(args.runs_dir, "--runs-dir")
    except ValueError as error:
        parser.error(str(error))
    config = replace(
        defaults,
        runs=args.runs,
        episodes=args.episodes,
        eval_episodes=args.eval_episodes,
        baseline_episodes=args.baseline_episodes,
    )
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
    try:
        results = run_protocol(
            config,
            args.out,
            args.runs_dir,
            args.workers,
            command,
            not args.no_progress,
            backend=args.backend,
            ray=ray_options(args),
        )
    except ResultsError as error:  # raised before any job was submitted
        parser.error(str(error))
    except ProtocolIncomplete as error:
        print(f"{error}\nrun the command again to retry them: {command}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: {_finished_runs(args.out / PROGRESS_FILE)} of {config.runs} runs are done and kept in "
            f"{args.out / PROGRESS_FILE}; to resume, run again: {command}",
            file=sys.stderr,
        )
        return INTERRUPTED
    success = np.mean([r["summary"]["epsilon_greedy"]["success_rate"] for r in results])
    print(
        f"{len(results)} runs: success after learning {success:.1%} (paper: above {PAPER_SUCCESS:.0%}); "
        f"wrote {args.out / 'paper.md'}"
    )
    return 0


def _finished_runs(path: Path) -> int:
    """Runs recorded in a progress file (for the message after Ctrl-C; 0 if it cannot be read)."""
    try:
        return sum(line.startswith('{"run"') for line in path.read_text().splitlines())
    except OSError:
        return 0
