"""benchmark.md: one table per task group, the configuration, and the hand-written reading kept across runs."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict
from pathlib import Path

from mjlumen.experiments.benchmark.config import TREE_TRANSFER, BenchmarkConfig
from mjlumen.experiments.benchmark.plots import plot_curves, plot_safety
from mjlumen.experiments.benchmark.results import unique_cells
from mjlumen.experiments.benchmark.summary import groups, summarise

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


def _missing_lines(missing: list[tuple[str, str, int]]) -> list[str]:
    """The asked cells not in the CSV, one line per (agent, task) with its seeds."""
    seeds: dict[tuple[str, str], list[int]] = {}
    for agent, task, seed in missing:
        seeds.setdefault((agent, task), []).append(seed)
    return [
        f"**Not run yet: {len(missing)} of the asked cells** (the same command without `--report-only` runs them):",
        "",
        *(f"- {agent}, {task}: seeds {', '.join(map(str, sorted(s)))}" for (agent, task), s in seeds.items()),
        "",
    ]


def write_report(
    rows: list[dict], out: Path, config: BenchmarkConfig, command: str, missing: list[tuple[str, str, int]] = ()
) -> None:
    """benchmark.md (one table per task group, the kept hand-written reading) and the two figures.

    A cell given more than once counts once (its first row; a ResultsWarning names the others): a
    duplicate would narrow the intervals as if it were another seed. ``missing``: asked cells that are not in
    the rows (``--report-only`` on an unfinished run), listed under the tables.
    """
    rows = unique_cells(rows)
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
        f"generalisation, {config.tree_steps} per tree task; {config.seeds} seeds per agent and task; "
        f"{config.eval_episodes} evaluation episodes per cell ({config.heldout_lumens} held-out lumens for "
        f"generalisation, {config.heldout_trees} held-out trees per depth for tree generalisation). Success: mean "
        "over seeds (and setups), interquartile mean, 95% percentile bootstrap interval of the mean "
        "(stratified by setup). Wall force: the per-step peak force on one link [mN]. Env steps to 80% and "
        f"the curves come from {config.checkpoints} checkpoint evaluations per cell of "
        f"{config.checkpoint_episodes} episodes each (for generalisation the first {config.checkpoint_episodes} "
        "held-out lumens), so they are coarser and noisier than the final evaluation in the tables.",
        "",
    ]
    for group, tasks in groups(rows):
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
        transfer = bool(set(tasks) & set(TREE_TRANSFER))  # scored once after training: no curve, no own clock
        for s in part:
            to80 = "–" if transfer else "never" if math.isinf(s["steps_to_80"]) else f"{s['steps_to_80']:.0f}"
            clock = "–" if transfer else f"{s['wall_clock']:.1f}"
            lines.append(
                f"| {s['agent']} | {s['cells']} | {s['mean']:.1%} ({s['ci_low']:.1%}–{s['ci_high']:.1%}) | "
                f"{s['iqm']:.1%} | {s['steps_to_goal']:.1f} | {1e3 * s['mean_force']:.1f} / "
                f"{1e3 * s['p95_force']:.1f} | {to80} | {clock} |"
            )
        lines.append("")
    if missing:
        lines += _missing_lines(list(missing))
    if reading:
        lines += [*reading, ""]
    else:
        lines += [
            f"No reading yet: write one between `{READING_START.format(digest=digest)}` and `{READING_END}`.",
            "",
        ]
    lines += ["Configuration:", "", "```json", json.dumps(asdict(config), indent=2), "```"]
    (out / "benchmark.md").write_text("\n".join(lines) + "\n")
    plot_curves(rows, out / "benchmark_curves.png")
    plot_safety(summary, out / "benchmark_safety.png")
