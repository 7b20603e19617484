"""The benchmark's aggregates: per task group and agent, over the seeds (and setups) of its cells."""

from __future__ import annotations

import math

import numpy as np

from mjlumen.experiments.benchmark.config import AGENTS, BIFURCATION_TASKS, TREE_DEPTHS, TREE_TRANSFER
from mjlumen.experiments.statistics import censored_median, iqm, stratified_ci

GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("per-setup (A-D)", BIFURCATION_TASKS[:4]),
    ("generalisation (held-out lumens)", ("generalisation",)),
    *((f"fixed tree, depth {depth}", (f"tree_depth{depth}",)) for depth in TREE_DEPTHS),
    ("tree generalisation: random depth-4 trees, held-out depth-4 trees", ("tree_generalisation",)),
    *(
        (f"tree generalisation: the same policies on held-out depth-{depth} trees", (name,))
        for name, depth in TREE_TRANSFER.items()
    ),
)
"""(name, tasks) of each table: the per-setup tasks together, every other task apart."""


def groups(rows: list[dict] | None = None) -> list[tuple[str, tuple[str, ...]]]:
    """The groups of :data:`GROUPS` with a row among ``rows`` (all of them when None)."""
    present = None if rows is None else {r["task"] for r in rows}
    return [(name, tasks) for name, tasks in GROUPS if present is None or present & set(tasks)]


def summarise(rows: list[dict]) -> list[dict]:
    """Per task group and agent: seeds, mean, IQM and stratified 95% CI of success; forces; steps to 80%."""
    table = []
    for group, tasks in groups(rows):
        for agent in AGENTS:
            cells = [r for r in rows if r["agent"] == agent and r["task"] in tasks]
            if not cells:
                continue
            success = [r["success_rate"] for r in cells]
            low, high = stratified_ci([np.array([r["success_rate"] for r in cells if r["task"] == t]) for t in tasks])
            median80 = censored_median([r["steps_to_80pct"] for r in cells])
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
