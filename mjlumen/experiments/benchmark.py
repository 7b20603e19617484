"""One benchmark for every agent on the same tasks: tabular Q-learning, DQN, PPO, the heuristic, random.

    python -m train.benchmark [--quick] [--seeds 5] [--workers 2] [--out results]

Tasks: ``setup_A`` … ``setup_D`` (train and evaluate on one fixed setup, the paper's task) and
``generalisation`` (train on ``Bifurcation-v0``, a new lumen every episode; evaluate on 100 held-out lumens
drawn from seeds disjoint from every training seed). Every (agent, task, seed) cell is an independent job
submitted to an executor (a :class:`~mjlumen.experiments.backend.WorkerPool` by default: the seam where a
cluster backend can be plugged in); each finished cell is appended to ``benchmark.csv`` at once, whole and
fsynced, so an interrupted benchmark (Ctrl-C, a kill) resumes where it stopped. Budgets are env steps, the
same for every learning agent on a task.

The output folder is locked while a run uses it, and ``benchmark_config.json`` beside the CSV records the
configuration of its rows: rows of another configuration are refused, never averaged in. ``--quick`` writes
to ``runs/benchmark-quick`` unless told otherwise, apart from the full results.

Per cell: success rate on the evaluation episodes, mean steps to goal, mean and 95th-percentile wall force
(the per-step peak force over the evaluation episodes) [N], env steps until an evaluation checkpoint first
reaches 80% success, wall-clock [s]. Aggregates over seeds: mean, interquartile mean, 95% percentile
bootstrap intervals of the mean (scipy.stats.bootstrap, stratified by setup for the per-setup tasks).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import math
import os
import shlex
import sys
import time
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from pathlib import Path

import gymnasium as gym
import numpy as np

from mjlumen.experiments.arguments import check_output_dir, choice_list, int_in
from mjlumen.experiments.backend import INTERRUPTED, WorkerPool, as_finished
from mjlumen.experiments.store import ResultsError, append_line, locked_folder, repair_torn_tail, warn
from mjlumen.lumen import LumenParams

AGENTS = ("tabular", "dqn", "ppo", "heuristic", "random")
TASKS = ("setup_A", "setup_B", "setup_C", "setup_D", "generalisation")
HELDOUT_SEED = 50_000_000
"""Held-out lumen i of the generalisation task: LumenParams.sample(default_rng(HELDOUT_SEED + i))."""
EVAL_SEED = 60_000_000
"""Evaluation episode k of every cell resets with EVAL_SEED + k; training resets use the cell's seed."""
FULL_OUT = Path("results")
QUICK_OUT = Path("runs/benchmark-quick")
"""--quick's own default folder: a smoke test never touches the full results."""
CONFIG_FILE = "benchmark_config.json"
"""Beside benchmark.csv: the configuration of its rows (all but the seeds), checked before adding rows."""
MAX_SEEDS = 100
"""Training resets use seed·100,003 + episode: 100 seeds keep them far below HELDOUT_SEED and EVAL_SEED."""
FIELDS = (
    "agent",
    "task",
    "seed",
    "budget_steps",
    "success_rate",
    "mean_steps_to_goal",
    "mean_wall_force_N",
    "p95_wall_force_N",
    "steps_to_80pct",
    "wall_clock_s",
    "curve",
)


@dataclass(frozen=True)
class BenchmarkConfig:
    """Budgets [env steps] and evaluation sizes; :meth:`quick` is the smoke-test version."""

    seeds: int = 5
    setup_steps: int = 40_000
    generalisation_steps: int = 120_000
    eval_episodes: int = 50
    heldout_lumens: int = 100
    checkpoints: int = 8
    checkpoint_episodes: int = 10

    @classmethod
    def quick(cls) -> BenchmarkConfig:
        return cls(
            seeds=2,
            setup_steps=300,
            generalisation_steps=300,
            eval_episodes=3,
            heldout_lumens=3,
            checkpoints=2,
            checkpoint_episodes=2,
        )

    def budget(self, task: str) -> int:
        return self.generalisation_steps if task == "generalisation" else self.setup_steps


def task_env_id(task: str) -> str:
    """The registered env a task trains on."""
    return "mjlumen/Bifurcation-v0" if task == "generalisation" else f"mjlumen/Bifurcation-{task[-1]}-v0"


@lru_cache(maxsize=4)
def heldout_lumens(n: int) -> tuple[LumenParams, ...]:
    """The generalisation task's held-out lumens (drawn once per process, not at every evaluation)."""
    return tuple(LumenParams.sample(np.random.default_rng(HELDOUT_SEED + i)) for i in range(n))


def evaluate(task: str, make_policy, episodes: int, config: BenchmarkConfig) -> dict[str, float]:
    """A policy on the task's evaluation episodes (the held-out lumens, for generalisation).

    ``make_policy(env)`` returns the callable to evaluate on ``env`` (the heuristic reads the env it steps).
    For generalisation, ``episodes`` is the number of held-out lumens used (at most ``heldout_lumens``).
    """
    env = gym.make(task_env_id(task))
    policy = make_policy(env)
    lumens = heldout_lumens(config.heldout_lumens)[:episodes] if task == "generalisation" else None
    episodes = len(lumens) if lumens else episodes
    successes, steps, forces = [], [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED + k, options={"lumen": lumens[k]} if lumens else None)
        length = 0
        while True:
            obs, _, terminated, truncated, info = env.step(int(policy(obs)))
            length += 1
            forces.append(info["peak_wall_force"])
            if terminated or truncated:
                break
        successes.append(bool(info["is_success"]))
        if info["is_success"]:
            steps.append(length)
    return {
        "success_rate": float(np.mean(successes)),
        "mean_steps_to_goal": float(np.mean(steps)) if steps else float("nan"),
        "mean_wall_force_N": float(np.mean(forces)),
        "p95_wall_force_N": float(np.percentile(forces, 95)),
    }


def _train_tabular(task: str, seed: int, budget: int, checkpoint, config: BenchmarkConfig):
    from mjlumen.experiments.tabular import TabularConfig, make_agent

    env = gym.make(task_env_id(task))
    agent = make_agent(env, TabularConfig(env_id=task_env_id(task), episodes=1, seed=seed, eval_episodes=0))
    # ε decays over 80% of the budget: episodes are counted as the steps fill it (about 40 steps each).
    agent.config = replace(agent.config, decay_episodes=max(1, int(0.8 * budget / 40)))
    steps, episode, next_checkpoint = 0, 0, budget / config.checkpoints
    while steps < budget:
        agent.start_episode(episode)
        obs, _ = env.reset(seed=seed * 100_003 + episode)
        state = agent.discretiser(obs)
        while True:
            action = agent.act(state)
            obs, reward, terminated, truncated, _ = env.step(action)
            next_state = agent.discretiser(obs)
            agent.update(state, action, reward, next_state, terminated)
            state, steps = next_state, steps + 1
            if terminated or truncated or steps >= budget:
                break
        episode += 1
        while steps >= next_checkpoint - 1e-9:
            checkpoint(next_checkpoint, agent.policy(epsilon=0.0))
            next_checkpoint += budget / config.checkpoints
    return agent.policy(epsilon=0.0)


def _train_deep(algo: str, task: str, seed: int, budget: int, checkpoint, config: BenchmarkConfig):
    import torch

    from mjlumen.experiments.deep import load_hyperparams, make_model

    torch.set_num_threads(1)  # one core per cell: the pool runs cells side by side
    model = make_model(algo, task_env_id(task), seed, load_hyperparams(algo, task_env_id(task)), None)
    chunk, done = max(1, budget // config.checkpoints), 0
    policy = lambda obs: int(model.predict(obs, deterministic=True)[0])  # noqa: E731
    while done < budget:
        step = min(chunk, budget - done)
        model.learn(total_timesteps=step, reset_num_timesteps=done == 0)
        done += step
        checkpoint(done, policy)
    return policy


def run_cell(agent: str, task: str, seed: int, config: BenchmarkConfig) -> dict:
    """Train (learning agents) within the task's budget, evaluating at checkpoints, then evaluate."""
    from mjlumen.policies import Heuristic, RandomPolicy

    start = time.perf_counter()
    budget = config.budget(task)
    curve: list[tuple[int, float]] = []

    def checkpoint(steps: float, policy) -> None:
        rate = evaluate(task, lambda env: policy, config.checkpoint_episodes, config)["success_rate"]
        curve.append((round(steps), rate))

    if agent == "tabular":
        policy = _train_tabular(task, seed, budget, checkpoint, config)
        make_policy = lambda env: policy  # noqa: E731
    elif agent in ("dqn", "ppo"):
        policy = _train_deep(agent, task, seed, budget, checkpoint, config)
        make_policy = lambda env: policy  # noqa: E731
    elif agent == "heuristic":
        make_policy = Heuristic
    elif agent == "random":
        make_policy = lambda env: RandomPolicy(env, seed=seed)  # noqa: E731
    else:
        raise ValueError(f"agent={agent!r}: must be one of {AGENTS}")
    final_episodes = config.heldout_lumens if task == "generalisation" else config.eval_episodes
    result = evaluate(task, make_policy, final_episodes, config)
    if not curve:  # no training: the same success at every budget
        curve = [(0, result["success_rate"]), (budget, result["success_rate"])]
    reached = [s for s, rate in curve if rate >= 0.8]
    return {
        "agent": agent,
        "task": task,
        "seed": seed,
        "budget_steps": budget,
        **result,
        "steps_to_80pct": reached[0] if reached else "",
        "wall_clock_s": time.perf_counter() - start,
        "curve": json.dumps(curve),
    }


def _job(args: tuple[str, str, int, BenchmarkConfig]) -> dict:
    return run_cell(*args)


_FLOAT_FIELDS = ("success_rate", "mean_steps_to_goal", "mean_wall_force_N", "p95_wall_force_N", "wall_clock_s")
_FIX = "fix or delete that line (the cells of the other lines are kept), or move the file away to start anew"


def _parse_row(values: list[str]) -> dict:
    """One CSV row with its numbers parsed; ValueError saying what is wrong with it."""
    if len(values) != len(FIELDS):
        raise ValueError(f"{len(values)} fields, expected {len(FIELDS)}")
    row: dict = dict(zip(FIELDS, values, strict=True))
    if row["agent"] not in AGENTS:
        raise ValueError(f"agent={row['agent']!r} is not one of {AGENTS}")
    if row["task"] not in TASKS:
        raise ValueError(f"task={row['task']!r} is not one of {TASKS}")
    for key in ("seed", "budget_steps"):
        row[key] = int(row[key])
    for key in _FLOAT_FIELDS:
        row[key] = float(row[key])
    if row["steps_to_80pct"] != "":
        row["steps_to_80pct"] = int(row["steps_to_80pct"])
    curve = json.loads(row["curve"])
    if not (isinstance(curve, list) and curve and all(isinstance(p, list) and len(p) == 2 for p in curve)):
        raise ValueError(f"curve={row['curve']!r} is not a list of [steps, success] pairs")
    return row


def _cell(row: dict) -> tuple[str, str, int]:
    return row["agent"], row["task"], row["seed"]


def _load(path: Path) -> tuple[list[dict], str | None, list[str]]:
    """(rows, the torn last line or None, notes on the duplicate rows left out) of a benchmark.csv.

    Raises ResultsError naming the line of anything else that cannot be read: rows are written whole, one
    at a time, so only the last line can be torn by a kill; a bad line elsewhere is damage to look at.
    """
    if not path.exists():
        return [], None, []
    data = path.read_bytes()
    torn = None
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        torn, data = data[cut:].decode(errors="replace"), data[:cut]
    try:
        text = data.decode()
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise ResultsError(f"{path}, line {line}: not text ({error.reason}); {_FIX}") from None
    if not text:
        return [], torn, []
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, first_line, duplicates = [], {}, []
    try:
        if tuple(header := next(reader)) != FIELDS:
            raise ResultsError(f"{path}, line 1: the header is {header}, expected {list(FIELDS)}")
        for values in reader:
            try:
                row = _parse_row(values)
            except (ValueError, KeyError) as error:
                raise ResultsError(f"{path}, line {reader.line_num}: {error}; {_FIX}") from None
            if (cell := _cell(row)) in first_line:
                duplicates.append(f"{cell} on line {reader.line_num} (kept line {first_line[cell]})")
                continue
            first_line[cell] = reader.line_num
            rows.append(row)
    except csv.Error as error:
        raise ResultsError(f"{path}, line {reader.line_num}: {error}; {_FIX}") from None
    return rows, torn, duplicates


def _warn_duplicates(path: Path, duplicates: list[str]) -> None:
    if duplicates:
        warn(f"{path}: left out {len(duplicates)} duplicate cells (each cell counts once): {'; '.join(duplicates)}")


def _unique_cells(rows: list[dict]) -> list[dict]:
    first: dict[tuple[str, str, int], dict] = {}
    for row in rows:
        first.setdefault(_cell(row), row)
    if len(first) < len(rows):
        extra = sorted({_cell(r) for r in rows if first[_cell(r)] is not r})
        warn(f"left out {len(rows) - len(first)} duplicate rows of cells {extra} (each cell counts once)")
    return list(first.values())


def read_rows(path: Path) -> list[dict]:
    """Rows of an existing benchmark.csv (numbers parsed), or [] if there is none (or it is empty).

    A torn last row is left out and a duplicate cell keeps its first row, each with a ResultsWarning; any
    other damage raises ResultsError naming the line.
    """
    rows, torn, duplicates = _load(path)
    if torn is not None:
        warn(f"{path}: left out an incomplete last row (a run was killed while writing it): {torn[:60]!r}")
    _warn_duplicates(path, duplicates)
    return rows


def open_results(path: Path) -> list[dict]:
    """Make benchmark.csv ready to append to, before any work; returns its rows.

    Cuts a torn last row (its cell runs again), refuses a damaged line elsewhere (ResultsError), and
    starts a missing or empty file with the header.
    """
    rows, torn, duplicates = _load(path)  # raises before the file is touched
    if torn is not None:
        repair_torn_tail(path)
        warn(
            f"{path}: dropped an incomplete last row (a run was killed while writing it; that cell runs "
            f"again): {torn[:60]!r}"
        )
    _warn_duplicates(path, duplicates)
    if not path.exists() or path.stat().st_size == 0:
        with open(path, "ab") as file:
            append_line(file, _csv_line(dict(zip(FIELDS, FIELDS, strict=True))))
    return rows


def _csv_line(row: dict) -> str:
    buffer = io.StringIO(newline="")
    csv.DictWriter(buffer, fieldnames=FIELDS).writerow(row)
    return buffer.getvalue()


def _comparable_config(config: BenchmarkConfig) -> dict:
    """What makes two rows comparable: every setting but the number of seeds (more seeds extend a run)."""
    return {k: v for k, v in asdict(config).items() if k != "seeds"}


def _config_differences(csv_path: Path, rows: list[dict], config: BenchmarkConfig) -> list[str]:
    saved_path = csv_path.with_name(CONFIG_FILE)
    if saved_path.exists():
        try:
            saved = json.loads(saved_path.read_text())
        except (OSError, ValueError) as error:
            raise ResultsError(
                f"{saved_path}: unreadable ({error}); it records the configuration of the rows of "
                f"{csv_path.name}: restore it, or delete it to compare the rows' budgets instead"
            ) from None
        wanted = _comparable_config(config)
        return [f"{k}={saved.get(k)!r} there, {v!r} here" for k, v in wanted.items() if saved.get(k) != v]
    # results from before the configuration was saved beside them: their budgets are all the rows record
    budgets = sorted({(r["task"], r["budget_steps"]) for r in rows})
    return [f"{t} budget_steps={b} there, {config.budget(t)} here" for t, b in budgets if b != config.budget(t)]


def check_config(csv_path: Path, rows: list[dict], config: BenchmarkConfig) -> None:
    """Refuse to add rows of another configuration to ``csv_path``'s; save the configuration beside it.

    Rows of different budgets in one table would be averaged together (a --quick run over the full
    results once did exactly that).
    """
    if rows and (differences := _config_differences(csv_path, rows, config)):
        raise ResultsError(
            f"{csv_path} holds results of another configuration ({'; '.join(differences)}); they cannot be "
            f"mixed with this run's. Use another --out (--quick writes to {QUICK_OUT} by default), or the "
            "options that wrote them."
        )
    saved_path = csv_path.with_name(CONFIG_FILE)
    if not rows or not saved_path.exists():
        partial = saved_path.with_name(f".{saved_path.name}.partial")
        partial.write_text(json.dumps(_comparable_config(config), indent=2) + "\n")
        os.replace(partial, saved_path)  # atomic: never a half-written configuration


def run_cells(
    cells: list[tuple[str, str, int]],
    config: BenchmarkConfig,
    csv_path: Path,
    executor: Executor,
    progress: bool = True,
) -> list[tuple[tuple[str, str, int], str]]:
    """Submit every cell not yet in ``csv_path``; append each result as soon as it ends.

    Before anything is submitted, the CSV is checked (:func:`open_results`) and its configuration
    compared with ``config`` (:func:`check_config`); both raise ResultsError. Each row is written whole
    and fsynced, so a kill loses at most the row being written. A cell that raises does not stop the
    others: it is left out of the CSV (so that the next run retries it) and returned with its error.
    """
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    rows = open_results(csv_path)
    check_config(csv_path, rows, config)
    done = {_cell(r) for r in rows}
    todo = [c for c in dict.fromkeys(cells) if c not in done]
    failures: list[tuple[tuple[str, str, int], str]] = []
    with open(csv_path, "ab") as file:
        iterator = as_finished(executor, _job, [(*cell, config) for cell in todo])
        if progress:
            from tqdm import tqdm

            iterator = tqdm(iterator, total=len(todo), desc="benchmark cells", unit="cell")
        for job, future in iterator:
            try:
                row = future.result()
            except Exception as error:  # reported below, and retried by the next run
                failures.append((job[:3], f"{type(error).__name__}: {error}"))
                print(f"cell {job[:3]} failed: {type(error).__name__}: {error}", file=sys.stderr)
                continue
            append_line(file, _csv_line(row))
    return failures


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50% (scipy.stats.trim_mean, 25% cut at each end)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(values, dtype=float), 0.25))


def stratified_ci(groups: list[np.ndarray], seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of the mean over all values, resampling within each group."""
    from scipy.stats import bootstrap

    groups = [np.asarray(g, dtype=float) for g in groups if len(g)]
    values = np.concatenate(groups)
    if values.size < 2 or np.all(values == values[0]):
        return float(values.mean()), float(values.mean())
    if all(g.size < 2 for g in groups):
        groups = [values]

    def statistic(*samples, axis=-1):
        return np.concatenate(samples, axis=axis).mean(axis=axis)

    result = bootstrap(
        tuple(g for g in groups if g.size >= 2) if len(groups) > 1 else (values,),
        statistic,
        n_resamples=10_000,
        confidence_level=0.95,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def _groups() -> list[tuple[str, tuple[str, ...]]]:
    return [("per-setup (A-D)", TASKS[:4]), ("generalisation (held-out lumens)", ("generalisation",))]


def summarise(rows: list[dict]) -> list[dict]:
    """Per task group and agent: seeds, mean, IQM and stratified 95% CI of success; forces; steps to 80%."""
    table = []
    for group, tasks in _groups():
        for agent in AGENTS:
            cells = [r for r in rows if r["agent"] == agent and r["task"] in tasks]
            if not cells:
                continue
            success = [r["success_rate"] for r in cells]
            low, high = stratified_ci([np.array([r["success_rate"] for r in cells if r["task"] == t]) for t in tasks])
            to80 = [float(r["steps_to_80pct"]) if r["steps_to_80pct"] != "" else math.inf for r in cells]
            median80 = float(np.median(to80))
            table.append(
                {
                    "group": group,
                    "agent": agent,
                    "cells": len(cells),
                    "mean": float(np.mean(success)),
                    "iqm": iqm(success),
                    "ci_low": low,
                    "ci_high": high,
                    "steps_to_goal": float(np.nanmean([r["mean_steps_to_goal"] for r in cells]))
                    if any(not math.isnan(r["mean_steps_to_goal"]) for r in cells)
                    else float("nan"),
                    "mean_force": float(np.mean([r["mean_wall_force_N"] for r in cells])),
                    "p95_force": float(np.mean([r["p95_wall_force_N"] for r in cells])),
                    "steps_to_80": median80,
                    "wall_clock": float(np.median([r["wall_clock_s"] for r in cells])),
                }
            )
    return table


READING_START = "<!-- reading: written by hand for benchmark.csv sha256 {digest} -->"
READING_END = "<!-- /reading -->"
_READING_PREFIX = READING_START.partition("{digest}")[0]


def _kept_reading(report: Path, digest: str) -> list[str]:
    """The hand-written reading of an existing report (kept when the tables are regenerated).

    The reading records the digest of the CSV it was written for; when the results changed since, the
    reading is kept but flagged, so that a stale interpretation never passes for a current one.
    """
    if not report.exists():
        return []
    lines = report.read_text().splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith(_READING_PREFIX)]
    ends = [i for i, line in enumerate(lines) if line == READING_END]
    if not starts or not ends or ends[-1] < starts[0]:
        return []
    header = lines[starts[0]]
    body = [line for line in lines[starts[0] + 1 : ends[-1]] if not line.startswith("> **Stale:")]
    if digest not in header:
        body = [
            "> **Stale:** this reading was written for other results than the tables above; re-read and "
            "update it (then put the new digest in the comment line).",
            *body,
        ]
    return [header, *body, READING_END]


def write_report(rows: list[dict], out: Path, config: BenchmarkConfig, command: str) -> None:
    """benchmark.md (one table per task group, the kept hand-written reading) and the two figures.

    A cell given more than once counts once (its first row; a ResultsWarning names the others): a
    duplicate would narrow the intervals as if it were another seed.
    """
    rows = _unique_cells(rows)
    summary = summarise(rows)
    csv_path = out / "benchmark.csv"
    digest = hashlib.sha256(csv_path.read_bytes()).hexdigest()[:16] if csv_path.exists() else "none"
    reading = _kept_reading(out / "benchmark.md", digest)
    lines = [
        f"<!-- written by `{command}` -->",
        "",
        "# Benchmark: tabular Q-learning, DQN, PPO, heuristic, random",
        "",
        f"Budgets: {config.setup_steps} env steps per setup task, {config.generalisation_steps} for "
        f"generalisation; {config.seeds} seeds per agent and task; {config.eval_episodes} evaluation "
        f"episodes per cell ({config.heldout_lumens} held-out lumens for generalisation). Success: mean "
        "over seeds (and setups), interquartile mean, 95% percentile bootstrap interval of the mean "
        "(stratified by setup). Wall force: the per-step peak force on one link [mN]. Env steps to 80% and "
        f"the curves come from {config.checkpoints} checkpoint evaluations per cell of "
        f"{config.checkpoint_episodes} episodes each (for generalisation the first {config.checkpoint_episodes} "
        "held-out lumens), so they are coarser and noisier than the final evaluation in the tables.",
        "",
    ]
    for group, _ in _groups():
        part = [s for s in summary if s["group"] == group]
        if not part:
            continue
        lines += [
            f"## {group}",
            "",
            "| agent | cells | success mean (95% CI) | IQM | steps to goal "
            "| wall force mean / p95 [mN] | env steps to 80% (median) | wall-clock per cell [s] |",
            "|---|---:|---|---:|---:|---:|---:|---:|",
        ]
        for s in part:
            to80 = "never" if math.isinf(s["steps_to_80"]) else f"{s['steps_to_80']:.0f}"
            lines.append(
                f"| {s['agent']} | {s['cells']} | {s['mean']:.1%} ({s['ci_low']:.1%}–{s['ci_high']:.1%}) | "
                f"{s['iqm']:.1%} | {s['steps_to_goal']:.1f} | {1e3 * s['mean_force']:.1f} / "
                f"{1e3 * s['p95_force']:.1f} | {to80} | {s['wall_clock']:.1f} |"
            )
        lines.append("")
    if reading:
        lines += [*reading, ""]
    else:
        lines += [
            f"No reading yet: write one between `{READING_START.format(digest=digest)}` and `{READING_END}`.",
            "",
        ]
    lines += ["Configuration:", "", "```json", json.dumps(asdict(config), indent=2), "```"]
    (out / "benchmark.md").write_text("\n".join(lines) + "\n")
    _plot(rows, summary, out)


def _plot(rows: list[dict], summary: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = dict(zip(AGENTS, ("tab:blue", "tab:orange", "tab:green", "tab:gray", "tab:red"), strict=True))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), dpi=110)
    for ax, (group, tasks) in zip(axes, _groups(), strict=True):
        for agent in AGENTS:
            cells = [r for r in rows if r["agent"] == agent and r["task"] in tasks]
            if not cells:
                continue
            curves = [json.loads(r["curve"]) for r in cells]
            steps = np.array([s for s, _ in curves[0]], dtype=float)
            keep = [i for i, c in enumerate(curves) if len(c) >= len(steps)]
            values = np.array([[v for _, v in curves[i]][: len(steps)] for i in keep])
            ax.plot(steps, 100 * values.mean(axis=0), color=colors[agent], label=agent)
            if len(values) > 1:  # the same stratified bootstrap interval of the mean as in the tables
                task_of = [cells[i]["task"] for i in keep]
                bands = [
                    stratified_ci([values[[t == task for t in task_of], j] for task in tasks])
                    for j in range(len(steps))
                ]
                low, high = np.array(bands).T
                ax.fill_between(steps, 100 * low, 100 * high, color=colors[agent], alpha=0.15)
        ax.set_title(f"{group}: mean, 95% CI", fontsize=9)
        ax.set_xlabel("env steps")
        ax.set_ylabel("success [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "benchmark_curves.png")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=110)
    for s in summary:
        marker = "o" if s["group"].startswith("per-setup") else "s"
        ax.scatter(
            1e3 * s["mean_force"],
            100 * s["mean"],
            color=colors[s["agent"]],
            marker=marker,
            label=f"{s['agent']}, {s['group'].split(' ')[0]}",
        )
    ax.set_xscale("log")  # random presses the walls ten times harder than any learned policy
    ax.set_xlabel("mean per-step peak wall force [mN]")
    ax.set_ylabel("success [%]")
    ax.set_title("success against tissue load", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "benchmark_safety.png")
    plt.close(fig)


def _parser(prog: str = "python -m train.benchmark") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tiny version of everything (CI smoke test)")
    parser.add_argument(
        "--seeds", type=int_in(1, MAX_SEEDS), help=f"seeds per agent and task, 1 to {MAX_SEEDS} (default 5; quick 2)"
    )
    parser.add_argument("--agents", type=choice_list(AGENTS), default=AGENTS, help=f"from {','.join(AGENTS)}")
    parser.add_argument("--tasks", type=choice_list(TASKS), default=TASKS, help=f"from {','.join(TASKS)}")
    parser.add_argument("--workers", type=int_in(1), default=os.cpu_count() or 1, help="worker processes (>= 1)")
    parser.add_argument(
        "--out",
        type=Path,
        help=f"output folder (default {FULL_OUT}; with --quick {QUICK_OUT}, apart from the full results)",
    )
    parser.add_argument("--no-progress", action="store_true")
    return parser


def main(argv: list[str] | None = None, prog: str = "python -m train.benchmark") -> int:
    """Every check (arguments, output folder, its lock, the CSV and its configuration) before any cell runs.

    Ctrl-C stops the workers at once; the finished cells stay in the CSV, and the same command resumes.
    """
    parser = _parser(prog)
    args = parser.parse_args(argv)
    config = BenchmarkConfig.quick() if args.quick else BenchmarkConfig()
    if args.seeds is not None:
        config = replace(config, seeds=args.seeds)
    out = args.out if args.out is not None else QUICK_OUT if args.quick else FULL_OUT
    try:
        check_output_dir(out, "--out")
    except ValueError as error:
        parser.error(str(error))
    cells = [(a, t, s) for t in args.tasks for a in args.agents for s in range(config.seeds)]
    csv_path = out / "benchmark.csv"
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
    start = time.perf_counter()
    try:
        with locked_folder(out, "benchmark"), WorkerPool(min(args.workers, len(cells))) as pool:
            failures = run_cells(cells, config, csv_path, pool, progress=not args.no_progress)
            rows = _load(csv_path)[0]  # its warnings were given before the run
            write_report(rows, out, config, command)
    except ResultsError as error:  # raised before any cell was submitted
        parser.error(str(error))
    except KeyboardInterrupt:
        kept = len({_cell(r) for r in _load(csv_path)[0]} & set(cells)) if csv_path.exists() else 0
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
