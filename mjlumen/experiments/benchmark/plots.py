"""The benchmark's two figures: success against env steps, and success against tissue load."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mjlumen.experiments.benchmark.config import AGENTS, TREE_TRANSFER
from mjlumen.experiments.benchmark.summary import groups
from mjlumen.experiments.statistics import stratified_ci

COLORS = dict(zip(AGENTS, ("tab:blue", "tab:orange", "tab:green", "tab:gray", "tab:red"), strict=True))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_curves(rows: list[dict], path: Path) -> None:
    """Checkpoint success against env steps per task group: mean over cells, stratified 95% bootstrap band."""
    plt = _pyplot()
    panels = [(group, tasks) for group, tasks in groups(rows) if not set(tasks) & set(TREE_TRANSFER)]  # no curves
    columns = min(len(panels), 3) or 1
    lines = -(-len(panels) // columns) or 1
    fig, axes = plt.subplots(lines, columns, figsize=(5 * columns, 3.8 * lines), dpi=110, squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(panels) :]:
        ax.axis("off")
    for ax, (group, tasks) in zip(axes, panels, strict=False):
        for agent in AGENTS:
            cells = [r for r in rows if r["agent"] == agent and r["task"] in tasks]
            if not cells:
                continue
            curves = [json.loads(r["curve"]) for r in cells]
            steps = np.array([s for s, _ in curves[0]], dtype=float)
            keep = [i for i, c in enumerate(curves) if len(c) >= len(steps)]
            values = np.array([[v for _, v in curves[i]][: len(steps)] for i in keep])
            ax.plot(steps, 100 * values.mean(axis=0), color=COLORS[agent], label=agent)
            if len(values) > 1:  # the same stratified bootstrap interval of the mean as in the tables
                task_of = [cells[i]["task"] for i in keep]
                bands = [
                    stratified_ci([values[[t == task for t in task_of], j] for task in tasks])
                    for j in range(len(steps))
                ]
                low, high = np.array(bands).T
                ax.fill_between(steps, 100 * low, 100 * high, color=COLORS[agent], alpha=0.15)
        ax.set_title(f"{group}: mean, 95% CI", fontsize=9)
        ax.set_xlabel("env steps")
        ax.set_ylabel("success [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_safety(summary: list[dict], path: Path) -> None:
    """Mean success against the mean per-step peak wall force [mN], one point per agent and task group."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=110)
    for s in summary:
        marker = "o" if s["group"].startswith("per-setup") else "^" if "tree" in s["group"] else "s"
        ax.scatter(
            1e3 * s["mean_force"],
            100 * s["mean"],
            color=COLORS[s["agent"]],
            marker=marker,
            label=f"{s['agent']}, {s['group'].split(':')[0]}",
        )
    ax.set_xscale("log")  # random presses the walls ten times harder than any learned policy
    ax.set_xlabel("mean per-step peak wall force [mN]")
    ax.set_ylabel("success [%]")
    ax.set_title("success against tissue load", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
