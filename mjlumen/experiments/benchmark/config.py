"""The benchmark's agents, tasks, budgets and seeds."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from mjlumen.lumen import LumenParams

AGENTS = ("tabular", "dqn", "ppo", "heuristic", "random")
BIFURCATION_TASKS = ("setup_A", "setup_B", "setup_C", "setup_D", "generalisation")
"""The founding paper's tasks (the default ``--tasks``): setups A-D, and held-out lumens."""
TREE_DEPTHS = (2, 4, 6, 8)
TREE_TASKS = (*(f"tree_depth{depth}" for depth in TREE_DEPTHS), "tree_generalisation")
"""The airway-tree tasks (issue 12): the fixed trees ``mjlumen/Tree-Depth<d>-<version>``, and training on random
depth-4 trees (``mjlumen/Tree-<version>``) scored on held-out trees of depths 4, 6 and 8."""
TREE_TRANSFER = {"tree_heldout6": 6, "tree_heldout8": 8}
"""Rows that a ``tree_generalisation`` cell writes beside its own: the same policy scored on held-out trees
of depth 6 and 8 (not tasks of their own: never trained, never submitted)."""
TASKS = (*BIFURCATION_TASKS, *TREE_TASKS)
ROW_TASKS = (*TASKS, *TREE_TRANSFER)
"""Every task a row of benchmark.csv may name."""
HELDOUT_SEED = 50_000_000
"""Held-out lumen i of the generalisation task: LumenParams.sample(default_rng(HELDOUT_SEED + i))."""
HELDOUT_TREE_SEED = 70_000_000
"""Held-out trees: TreeParams(depth=d, seed=HELDOUT_TREE_SEED + i) for i = 0, 1, …, the first ``heldout_trees``
of those the tree env would draw (:func:`heldout_trees`); training draws its seeds from the env's generator."""
EVAL_SEED = 60_000_000
"""Evaluation episode k of every cell resets with EVAL_SEED + k; training resets use the cell's seed."""
FULL_OUT = Path("results")
QUICK_OUT = Path("runs/benchmark-quick")
"""--quick's own default folder: a smoke test never touches the full results."""
CONFIG_FILE = "benchmark_config.json"
"""Beside benchmark.csv: the configuration of its rows (all but the seeds), checked before adding rows."""
ENV_VERSIONS = ("v0", "v1")
"""Versions of the envs a benchmark can run on (``--env-version``; the default is v0): the Bifurcation v0 observes
SI, v1 lengths in target diameters (:data:`mjlumen.observation.VERSION_UNITS`); the tree v1 has
``wall_force_weight=1`` and ``bifurcations_left`` capped at 2 (:data:`mjlumen.TREE_V1_KWARGS`)."""
MAX_SEEDS = 100
"""Training resets use seed·100,003 + episode: 100 seeds keep them far below HELDOUT_SEED and EVAL_SEED."""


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
    tree_steps: int = 100_000
    heldout_trees: int = 100
    env_version: str = "v0"

    def __post_init__(self) -> None:
        if self.env_version not in ENV_VERSIONS:
            raise ValueError(f"env_version={self.env_version!r}: must be one of {list(ENV_VERSIONS)}")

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
            tree_steps=300,
            heldout_trees=3,
        )

    def budget(self, task: str) -> int:
        if task in TREE_TASKS:
            return self.tree_steps
        return self.generalisation_steps if task == "generalisation" else self.setup_steps

    def final_episodes(self, task: str) -> int:
        """Evaluation episodes of a cell's final score: every held-out lumen or tree, else ``eval_episodes``."""
        if task == "generalisation":
            return self.heldout_lumens
        return self.heldout_trees if task == "tree_generalisation" else self.eval_episodes


def task_env_id(task: str, version: str = "v0") -> str:
    """The registered env a task trains on (and evaluates on; held-out lumens and trees come as reset options)
    in the env ``version`` (one of :data:`ENV_VERSIONS`): ``mjlumen/Bifurcation-<setup>-<version>`` and
    ``mjlumen/Bifurcation-<version>`` for the Bifurcation tasks, ``mjlumen/Tree-Depth<d>-<version>`` for the fixed
    trees and ``mjlumen/Tree-<version>`` for the random trees (``tree_generalisation`` and its transfer rows)."""
    if version not in ENV_VERSIONS:
        raise ValueError(f"version={version!r}: must be one of {list(ENV_VERSIONS)}")
    if task in TREE_TASKS or task in TREE_TRANSFER:
        fixed = task.startswith("tree_depth")
        return f"mjlumen/Tree-Depth{task[10:]}-{version}" if fixed else f"mjlumen/Tree-{version}"
    return f"mjlumen/Bifurcation-{version}" if task == "generalisation" else f"mjlumen/Bifurcation-{task[-1]}-{version}"


HELDOUT_TREE_TASKS = ("tree_generalisation", *TREE_TRANSFER)
"""The tasks scored on held-out trees (:func:`heldout_trees`)."""


def task_env_kwargs(task: str) -> dict[str, int]:
    """Keyword arguments of the task's env beside its id: the target depth of a transfer row's env (the
    catheter of the sheath design is as long as that depth's paths need; the observation layout is that of
    every depth, so the policy trained at depth 4 runs there)."""
    return {"depth": TREE_TRANSFER[task]} if task in TREE_TRANSFER else {}


@lru_cache(maxsize=4)
def heldout_lumens(n: int) -> tuple[LumenParams, ...]:
    """The generalisation task's held-out lumens (drawn once per process, not at every evaluation)."""
    return tuple(LumenParams.sample(np.random.default_rng(HELDOUT_SEED + i)) for i in range(n))


@lru_cache(maxsize=8)
def heldout_trees(n: int, depth: int, start_generation: int, robot) -> tuple:
    """The first ``n`` held-out trees that a tree env simulating ``depth`` bifurcations from ``start_generation``
    (its task's, after the sheath design's parking) with ``robot`` would draw (:func:`mjlumen.tree_task.drawable`;
    seeds from :data:`HELDOUT_TREE_SEED` on)."""
    from mjlumen.tree import TreeParams, generate
    from mjlumen.tree_task import drawable

    trees, seed = [], HELDOUT_TREE_SEED
    while len(trees) < n:
        params = TreeParams(start_generation=start_generation, depth=depth, seed=seed)
        if drawable(generate(params), robot):
            trees.append(params)
        seed += 1
    return tuple(trees)
