"""One benchmark for every agent on the same tasks: tabular Q-learning, DQN, PPO, the heuristic, random.

    python -m train.benchmark [--quick] [--seeds 5] [--workers 2] [--backend process|serial|ray] [--out results]

Tasks: ``setup_A`` … ``setup_D`` (train and evaluate on one fixed setup, the paper's task) and
``generalisation`` (train on ``Bifurcation-v0``, a new lumen every episode; evaluate on 100 held-out lumens
drawn from seeds disjoint from every training seed). Every (agent, task, seed) cell is an independent job
submitted to the executor of ``--backend`` (:func:`~mjlumen.experiments.backend.make_executor`: a process
pool by default, ``serial`` in this process, ``ray``: Ray tasks on a local Ray or the cluster of ``--address``,
DQN and PPO cells with ``--ray-gpus-per-deep-cell`` GPUs each); each
finished cell is appended to ``benchmark.csv`` at once, whole and fsynced, so an interrupted benchmark
(Ctrl-C, a kill) resumes where it stopped. Budgets are env steps, the
same for every learning agent on a task.

The output folder is locked while a run uses it, and ``benchmark_config.json`` beside the CSV records the
configuration of its rows: rows of another configuration are refused, never averaged in. ``--quick`` writes
to ``runs/benchmark-quick`` unless told otherwise, apart from the full results.

Per cell: success rate on the evaluation episodes, mean steps to goal, mean and 95th-percentile wall force
(the per-step peak force over the evaluation episodes) [N], env steps until an evaluation checkpoint first
reaches 80% success, wall-clock [s]. Aggregates over seeds: mean, interquartile mean, 95% percentile
bootstrap intervals of the mean (scipy.stats.bootstrap, stratified by setup for the per-setup tasks).

The package: :mod:`.config` (agents, tasks, budgets, seeds), :mod:`.runner` (a cell: training, checkpoints,
evaluation through the shared rollout; the cells over an executor), :mod:`.results` (benchmark.csv and the
configuration beside it), :mod:`.summary` (the aggregates), :mod:`.report` (benchmark.md with its kept
hand-written reading), :mod:`.plots` (the two figures), :mod:`.command` (``main``).
"""

from mjlumen.experiments.backend import WorkerPool
from mjlumen.experiments.benchmark.command import main
from mjlumen.experiments.benchmark.config import (
    AGENTS,
    BIFURCATION_TASKS,
    EVAL_SEED,
    HELDOUT_SEED,
    HELDOUT_TREE_SEED,
    TASKS,
    TREE_TASKS,
    TREE_TRANSFER,
    BenchmarkConfig,
    heldout_lumens,
    heldout_trees,
    task_env_id,
)
from mjlumen.experiments.benchmark.report import READING_END, READING_START, write_report
from mjlumen.experiments.benchmark.results import FIELDS, cell_of, check_config, open_results, read_rows
from mjlumen.experiments.benchmark.runner import evaluate, run_cell, run_cells
from mjlumen.experiments.benchmark.summary import summarise
from mjlumen.experiments.statistics import iqm, stratified_ci
from mjlumen.experiments.store import ResultsError

__all__ = [
    "AGENTS",
    "BIFURCATION_TASKS",
    "EVAL_SEED",
    "FIELDS",
    "HELDOUT_SEED",
    "HELDOUT_TREE_SEED",
    "READING_END",
    "READING_START",
    "TASKS",
    "TREE_TASKS",
    "TREE_TRANSFER",
    "BenchmarkConfig",
    "ResultsError",
    "WorkerPool",
    "cell_of",
    "check_config",
    "evaluate",
    "heldout_lumens",
    "heldout_trees",
    "iqm",
    "main",
    "open_results",
    "read_rows",
    "run_cell",
    "run_cells",
    "stratified_ci",
    "summarise",
    "task_env_id",
    "write_report",
]
