"""The founding paper's protocol: 50 independent tabular Q-learning runs over the four setups A-D.

    python -m train.paper [--runs 50] [--episodes 1000] [--workers 2] [--out results]

Run i trains on setup "ABCD"[i mod 4] with seed 1000 + i and the same episode budget, in parallel over a
process pool, then is evaluated (greedy and epsilon-greedy, ``eval_episodes`` each, start-state noise; see
:mod:`mjlumen.experiments.tabular`). Writes to ``--out``:

- ``paper.csv``: one row per run;
- ``paper.md``: per setup and overall, the success rate after learning (mean over runs, 95% bootstrap
  confidence interval over runs), median episodes to the first success, median wall-clock per run, and
  the configuration and command;
- ``paper_curves.png``: rolling success rate against episodes, median and interquartile range over the
  runs of each setup.

Per-run folders (Q-table, metrics, learning curve) go to ``--runs-dir`` (default ``runs/paper``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from mjlumen.agents.tabular import QLearningConfig
from mjlumen.experiments.tabular import TabularConfig, rolling_mean, train

SETUP_NAMES = "ABCD"
SEED_BASE = 1000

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
    """

    runs: int = 50
    episodes: int = 1000
    eval_episodes: int = 50
    eval_epsilon: float = 0.05
    agent: QLearningConfig = field(default_factory=QLearningConfig)
    window: int = 50


def _run(job: tuple[int, PaperConfig, str | None]) -> dict:
    index, config, runs_dir = job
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
    out = Path(runs_dir) / f"run_{index:02d}_{setup}" if runs_dir else None
    summary = train(tabular, out, progress=False, command=f"python -m train.paper (run {index})")
    curve = None
    if out is not None:
        with open(out / "metrics.csv") as file:
            curve = [int(row["success"]) for row in csv.DictReader(file)]
    return {"run": index, "setup": setup, "summary": summary, "curve": curve}


def bootstrap_ci(values: np.ndarray, seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of the mean over runs (scipy.stats.bootstrap, 10,000 resamples)."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=float)
    if values.size < 2 or np.all(values == values[0]):
        return float(values.mean()), float(values.mean())
    result = bootstrap(
        (values,),
        np.mean,
        confidence_level=0.95,
        n_resamples=10_000,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def _rows(results: list[dict]) -> list[dict]:
    rows = []
    for r in sorted(results, key=lambda r: r["run"]):
        s = r["summary"]
        rows.append(
            {
                "run": r["run"],
                "setup": r["setup"],
                "seed": s["seed"],
                "episodes": s["episodes"],
                "first_success_episode": s["first_success_episode"] if s["first_success_episode"] is not None else "",
                "success_greedy": s["greedy"]["success_rate"],
                "success_epsilon_greedy": s["epsilon_greedy"]["success_rate"],
                "mean_steps_to_goal": s["greedy"]["mean_steps_to_goal"],
                "mean_wall_force_N": s["greedy"]["mean_wall_force"],
                "peak_wall_force_N": s["greedy"]["peak_wall_force"],
                "wall_clock_s": s["wall_clock_s"],
            }
        )
    return rows


def _table(rows: list[dict]) -> list[str]:
    lines = [
        "| setup | runs | success after learning, ε-greedy (95% CI) | greedy (95% CI) "
        "| median episodes to first success | median wall-clock per run [s] | mean steps to goal "
        "| peak wall force [mN] |",
        "|---|---:|---|---|---:|---:|---:|---:|",
    ]
    groups = [(name, [r for r in rows if r["setup"] == name]) for name in SETUP_NAMES] + [("all", rows)]
    for name, group in groups:
        if not group:
            continue
        eps = np.array([r["success_epsilon_greedy"] for r in group])
        greedy = np.array([r["success_greedy"] for r in group])
        first = [r["first_success_episode"] for r in group if r["first_success_episode"] != ""]
        lo, hi = bootstrap_ci(eps)
        glo, ghi = bootstrap_ci(greedy)
        steps = [r["mean_steps_to_goal"] for r in group if not math.isnan(r["mean_steps_to_goal"])]
        first_median = np.median(first) if first else float("nan")
        clock = np.median([r["wall_clock_s"] for r in group])
        mean_steps = np.mean(steps) if steps else float("nan")
        peak = 1e3 * max(r["peak_wall_force_N"] for r in group)
        lines.append(
            f"| {name} | {len(group)} | {eps.mean():.1%} ({lo:.1%}–{hi:.1%}) | {greedy.mean():.1%} "
            f"({glo:.1%}–{ghi:.1%}) | {first_median:.0f} | {clock:.1f} | {mean_steps:.1f} | {peak:.0f} |"
        )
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


def run_protocol(
    config: PaperConfig, out: Path, runs_dir: Path | None, workers: int, command: str, progress: bool = True
) -> list[dict]:
    """Run every job over a process pool and write paper.csv, paper.md and paper_curves.png."""
    jobs = [(i, config, str(runs_dir) if runs_dir else None) for i in range(config.runs)]
    start = time.perf_counter()
    results = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        iterator = pool.map(_run, jobs)
        if progress:
            from tqdm import tqdm

            iterator = tqdm(iterator, total=len(jobs), desc="paper protocol", unit="run", dynamic_ncols=True)
        for result in iterator:
            results.append(result)
    elapsed = time.perf_counter() - start
    rows = _rows(results)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "paper.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    all_eps = np.array([r["success_epsilon_greedy"] for r in rows])
    lines = [
        f"<!-- written by `{command}` -->",
        "",
        "# The founding paper's protocol, reproduced",
        "",
        f"{config.runs} independent tabular Q-learning runs over setups A-D "
        f"({config.episodes} training episodes each), "
        f"each evaluated over {config.eval_episodes} episodes with start-state noise, epsilon-greedy "
        f"(ε = {config.eval_epsilon}, the paper's after-learning mode) and greedy. Success rates are means over runs; "
        "the intervals are 95% percentile bootstrap intervals over runs (scipy.stats.bootstrap, 10,000 resamples).",
        "",
        *_table(rows),
        "",
        f"The paper reports above {PAPER_SUCCESS:.0%} success after learning; here {all_eps.mean():.1%} over "
        f"{len(rows)} runs. Whole protocol: {elapsed / 60:.1f} min on {workers} worker processes.",
        "",
        "Configuration:",
        "",
        "```json",
        json.dumps({"protocol": _config_dict(config), "workers": workers}, indent=2),
        "```",
    ]
    (out / "paper.md").write_text("\n".join(lines) + "\n")
    if all(r["curve"] for r in results):
        plot_curves(results, config.window, out / "paper_curves.png")
    return results


def _config_dict(config: PaperConfig) -> dict:
    return asdict(config)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train.paper", description=__doc__.splitlines()[0])
    defaults = PaperConfig()
    parser.add_argument("--runs", type=int, default=defaults.runs)
    parser.add_argument("--episodes", type=int, default=defaults.episodes)
    parser.add_argument("--eval-episodes", type=int, default=defaults.eval_episodes)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--runs-dir", type=Path, default=Path("runs/paper"))
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    for name in ("runs", "episodes", "workers"):
        if getattr(args, name) < 1:
            parser.error(f"--{name}={getattr(args, name)}: must be >= 1")
    decay = min(defaults.agent.decay_episodes, max(1, int(0.8 * args.episodes)))
    config = replace(
        defaults,
        runs=args.runs,
        episodes=args.episodes,
        eval_episodes=args.eval_episodes,
        agent=replace(defaults.agent, decay_episodes=decay),
    )
    command = "python -m train.paper " + " ".join(sys.argv[1:] if argv is None else argv)
    results = run_protocol(config, args.out, args.runs_dir, args.workers, command.strip(), not args.no_progress)
    success = np.mean([r["summary"]["epsilon_greedy"]["success_rate"] for r in results])
    print(
        f"{len(results)} runs: success after learning {success:.1%} (paper: above {PAPER_SUCCESS:.0%}); "
        f"wrote {args.out / 'paper.md'}"
    )
    return 0
