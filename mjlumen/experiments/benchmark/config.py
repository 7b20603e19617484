"""The benchmark's agents, tasks, budgets and seeds."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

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
ENV_VERSIONS = ("v0", "v1")
"""Versions of the Bifurcation envs a benchmark can run on (``--env-version``): v0 observes SI, v1 lengths in
target diameters (:data:`mjlumen.observation.VERSION_UNITS`); the default is v0."""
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
        )

    def budget(self, task: str) -> int:
        return self.generalisation_steps if task == "generalisation" else self.setup_steps


def task_env_id(task: str, version: str = "v0") -> str:
    """The registered env a task trains on, in the env ``version`` (one of :data:`ENV_VERSIONS`)."""
    if version not in ENV_VERSIONS:
        raise ValueError(f"version={version!r}: must be one of {list(ENV_VERSIONS)}")
    return f"mjlumen/Bifurcation-{version}" if task == "generalisation" else f"mjlumen/Bifurcation-{task[-1]}-{version}"


@lru_cache(maxsize=4)
def heldout_lumens(n: int) -> tuple[LumenParams, ...]:
    """The generalisation task's held-out lumens (drawn once per process, not at every evaluation)."""
    return tuple(LumenParams.sample(np.random.default_rng(HELDOUT_SEED + i)) for i in range(n))
