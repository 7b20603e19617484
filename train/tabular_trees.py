"""Summarise tabular Q-learning runs on the airway trees (folders written by ``python -m train.tabular``).

    python -m train.tabular --env mjlumen/Tree-Depth2-v0 --episodes 2000 --eval-episodes 100 \\
        --out runs/tabular_tree_d2 --no-progress
    python -m train.tabular_trees runs/tabular_tree_d2 runs/tabular_tree_d4 --out results/tabular_trees.md

Per run: the env, training episodes and time, the first training success, the episodes to a 90% rolling success
rate, the final rolling success rate, the
greedy and epsilon-greedy success rates on the evaluation episodes (seeds disjoint from training), the mean
steps to the goal, the largest wall force and the states the table visited; and each run's command line
(its config.json).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

import numpy as np


def summarise(run: Path) -> dict:
    """The row of one run folder (eval.json, config.json, qtable.npz)."""
    missing = [name for name in ("eval.json", "config.json", "qtable.npz") if not (run / name).is_file()]
    if missing:
        raise ValueError(f"run folder {run}: no {', '.join(missing)} (not a finished train.tabular run)")
    report = json.loads((run / "eval.json").read_text())
    config = json.loads((run / "config.json").read_text())
    with np.load(run / "qtable.npz", allow_pickle=False) as archive:
        q = archive["q"]
    initial = config["config"]["agent"]["initial_q"]
    greedy, explore = report["greedy"], report["epsilon_greedy"]
    return {
        "env": report["env_id"],
        "episodes": report["episodes"],
        "train_s": report["train_seconds"],
        "first": report["episodes_to_first_success"],
        "to90": next(v for k, v in report.items() if k.startswith("episodes_to_90pct_rolling_")),
        "rolling": report["final_rolling_success"],
        "eval_episodes": greedy["episodes"],
        "greedy": greedy["success_rate"],
        "epsilon": explore["epsilon"],
        "explore": explore["success_rate"],
        "steps": greedy["mean_steps_to_goal"],
        "force_mN": 1e3 * greedy["peak_wall_force"],
        "visited": int(np.count_nonzero((q != initial).any(axis=1))),
        "states": q.shape[0],
        "command": config["command"],
    }


def markdown(rows: list[dict], command: str, note: str | None = None) -> str:
    lines = [
        "# Tabular Q-learning on the fixed airway trees",
        "",
        *([note, ""] if note else []),
        f"Written by `{command}` from the run folders below (load average at writing: "
        f"{os.getloadavg()[0]:.1f} on a shared 2-core machine, so training times are loaded wall-clock times).",
        "",
        "The discretiser's state is relative to the next bifurcation on the path (segment, carina distance in",
        "local diameters, lateral offset, heading error, bend, side of the next turn: `mjlumen/agents/tabular.py`).",
        "Success rates are over the evaluation episodes (seeds disjoint from training); greedy and epsilon-greedy.",
        "",
        "| env | training episodes | training time [s] | first success [episode] | 90% rolling success (50) [episode] "
        "| final rolling success (50) "
        "| eval episodes | greedy success | ε-greedy success (ε) | mean steps to goal | peak wall force [mN] "
        "| states visited |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['env']} | {r['episodes']} | {r['train_s']:.0f} | {r['first']} | {r['to90']} | {r['rolling']:.0%} "
            f"| {r['eval_episodes']} | {r['greedy']:.0%} | {r['explore']:.0%} ({r['epsilon']:g}) | {r['steps']:.1f} "
            f"| {r['force_mN']:.0f} | {r['visited']:,} of {r['states']:,} |"
        )
    lines += ["", "Commands of the runs:", ""]
    lines += [f"- `{r['command']}`" for r in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train.tabular_trees", description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="folders written by python -m train.tabular --out")
    parser.add_argument("--out", type=Path, default=Path("results/tabular_trees.md"))
    parser.add_argument("--note", help="a paragraph under the title (e.g. which robot the runs used)")
    args = parser.parse_args(argv)
    try:
        rows = [summarise(run) for run in args.runs]
    except ValueError as error:
        parser.error(str(error))
    command = "python -m train.tabular_trees " + shlex.join(sys.argv[1:] if argv is None else argv)
    text = markdown(rows, command, args.note)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
