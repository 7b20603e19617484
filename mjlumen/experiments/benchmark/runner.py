"""A benchmark cell (train within the budget, evaluate at checkpoints, evaluate), and the cells over an executor."""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import Executor
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np

from mjlumen.experiments.backend import as_finished
from mjlumen.experiments.benchmark.config import (
    AGENTS,
    EVAL_SEED,
    HELDOUT_TREE_TASKS,
    TREE_TRANSFER,
    BenchmarkConfig,
    heldout_lumens,
    heldout_trees,
    task_env_id,
    task_env_kwargs,
)
from mjlumen.experiments.benchmark.results import cell_of, check_config, csv_line, open_results
from mjlumen.experiments.policy_spec import make_policy
from mjlumen.experiments.store import append_line
from mjlumen.rollout import rollout


def evaluate(task: str, policy, episodes: int, config: BenchmarkConfig, seed: int = 0) -> dict[str, float]:
    """A policy on the task's evaluation episodes (the held-out lumens or trees, for the generalisation tasks).

    ``policy`` is anything :func:`~mjlumen.experiments.policy_spec.make_policy` takes ("heuristic" and
    "random" are built on the evaluation env, the random one seeded with ``seed``). For the generalisation
    tasks (and the held-out depths of ``tree_generalisation``, :data:`~.config.TREE_TRANSFER`), ``episodes``
    is the number of held-out lumens or trees used (at most ``heldout_lumens`` / ``heldout_trees``).
    """
    env = gym.make(task_env_id(task, config.env_version), **task_env_kwargs(task))
    if task == "generalisation":
        options = [{"lumen": lumen} for lumen in heldout_lumens(config.heldout_lumens)[:episodes]]
    elif task in HELDOUT_TREE_TASKS:
        tree_task = env.unwrapped.task
        trees = heldout_trees(config.heldout_trees, tree_task.depth, tree_task.start_generation, tree_task.robot)
        options = [{"tree": tree} for tree in trees[:episodes]]
    else:
        options = None
    episodes = len(options) if options else episodes
    seeds = [EVAL_SEED + k for k in range(episodes)]
    records = rollout(env, make_policy(policy, env, seed=seed), seeds, options=options)
    steps = [r.steps for r in records if r.success]
    forces = np.concatenate([r.wall_forces for r in records])
    return {
        "success_rate": float(np.mean([r.success for r in records])),
        "mean_steps_to_goal": float(np.mean(steps)) if steps else float("nan"),
        "mean_wall_force_N": float(np.mean(forces)),
        "p95_wall_force_N": float(np.percentile(forces, 95)),
    }


def _train_tabular(task: str, seed: int, budget: int, checkpoint, config: BenchmarkConfig):
    from mjlumen.experiments.tabular import TabularConfig, make_agent, run_episode

    env_id = task_env_id(task, config.env_version)
    env = gym.make(env_id)
    agent = make_agent(env, TabularConfig(env_id=env_id, episodes=1, seed=seed, eval_episodes=0))
    # ε decays over 80% of the budget: episodes are counted as the steps fill it (about 40 steps each).
    agent.config = replace(agent.config, decay_episodes=max(1, int(0.8 * budget / 40)))
    steps, episode, next_checkpoint = 0, 0, budget / config.checkpoints
    while steps < budget:
        agent.start_episode(episode)
        result = run_episode(env, agent, seed * 100_003 + episode, None, learn=True, max_steps=budget - steps)
        steps += result["length"]
        episode += 1
        while steps >= next_checkpoint - 1e-9:
            checkpoint(next_checkpoint, agent)  # greedy, drawing ties from the agent's generator
            next_checkpoint += budget / config.checkpoints
    return agent


def checkpoint_steps(budget: int, checkpoints: int) -> list[int]:
    """The env steps of a learning cell's checkpoints: every ``budget // checkpoints`` steps, and ``budget``."""
    chunk = max(1, budget // checkpoints)
    return [*range(chunk, budget, chunk), budget]


def _train_deep(algo: str, task: str, seed: int, budget: int, checkpoint, config: BenchmarkConfig):
    """One ``learn(total_timesteps=budget)``, as ``train.dqn|ppo`` and the tuner train (so the progress-based
    schedules, DQN's ε and any learning-rate or clip schedule, run over the whole budget), with a callback that
    evaluates at each checkpoint (:func:`checkpoint_steps`).

    A checkpoint at ``s`` steps is taken at the first env step of the VecEnv whose ``num_timesteps`` reaches
    ``s`` (with ``n_envs`` envs it counts ``n_envs`` at a time, so up to ``n_envs - 1`` steps past ``s``) and
    recorded at ``s``; PPO's policy there is that of its last whole rollout (it updates only at a rollout's
    end). The last one, at ``budget``, is taken once, after ``learn`` returns: past DQN's last gradient step,
    and past PPO's last rollout, which ``learn`` completes (up to ``n_steps·n_envs - 1`` steps past the
    budget, as ``train.ppo`` and the tuner train). The evaluation acts deterministically on envs of its own
    and draws on no global generator, so the training is that of a ``learn`` without the callback
    (tests/test_benchmark_training.py).
    """
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    from mjlumen.experiments.deep import load_hyperparams, make_model

    class Checkpoints(BaseCallback):
        def __init__(self, steps: list[int]) -> None:
            super().__init__()
            self.steps = steps  # ascending; the callback pops them as num_timesteps reaches them

        def _on_step(self) -> bool:
            while self.steps and self.num_timesteps >= self.steps[0]:
                checkpoint(self.steps.pop(0), self.model)  # its deterministic action
            return True

    torch.set_num_threads(1)  # one core per cell: the pool runs cells side by side
    env_id = task_env_id(task, config.env_version)
    model = make_model(algo, env_id, seed, load_hyperparams(algo, env_id), None)
    *steps, last = checkpoint_steps(budget, config.checkpoints)
    callback = Checkpoints(steps)
    model.learn(total_timesteps=budget, callback=callback)
    if callback.steps or model.num_timesteps < last:  # learn stops at the budget or past it, never before
        raise RuntimeError(f"{algo} trained {model.num_timesteps} of {budget} steps, checkpoints {callback.steps} left")
    checkpoint(last, model)
    return model


def run_cell(agent: str, task: str, seed: int, config: BenchmarkConfig) -> dict:
    """Train (learning agents) within the task's budget, evaluating at checkpoints, then evaluate."""
    start = time.perf_counter()
    budget = config.budget(task)
    curve: list[tuple[int, float]] = []

    def checkpoint(steps: float, policy) -> None:
        rate = evaluate(task, policy, config.checkpoint_episodes, config)["success_rate"]
        curve.append((round(steps), rate))

    if agent == "tabular":
        policy = _train_tabular(task, seed, budget, checkpoint, config)
    elif agent in ("dqn", "ppo"):
        policy = _train_deep(agent, task, seed, budget, checkpoint, config)
    elif agent in ("heuristic", "random"):
        policy = agent  # built on the evaluation env; random seeded with the cell's seed
    else:
        raise ValueError(f"agent={agent!r}: must be one of {AGENTS}")
    result = evaluate(task, policy, config.final_episodes(task), config, seed=seed)
    if not curve:  # no training: the same success at every budget
        curve = [(0, result["success_rate"]), (budget, result["success_rate"])]
    reached = [s for s, rate in curve if rate >= 0.8]
    row = {
        "agent": agent,
        "task": task,
        "seed": seed,
        "budget_steps": budget,
        **result,
        "steps_to_80pct": reached[0] if reached else "",
        "wall_clock_s": time.perf_counter() - start,
        "curve": json.dumps(curve),
    }
    if task == "tree_generalisation":  # the same policy on deeper held-out trees: rows of their own
        row["transfer_rows"] = []
        for name in TREE_TRANSFER:
            transfer = evaluate(name, policy, config.heldout_trees, config, seed=seed)
            rate = transfer["success_rate"]
            row["transfer_rows"].append(
                {
                    **row,
                    "task": name,
                    **transfer,
                    "steps_to_80pct": "",  # scored once, at the end of training: no curve of its own
                    "curve": json.dumps([[budget, rate]]),
                }
            )
            row["transfer_rows"][-1].pop("transfer_rows")
    return row


def _job(args: tuple[str, str, int, BenchmarkConfig]) -> list[dict]:
    """A cell's rows: its own last (so that a kill between the writes leaves the cell to be run again)."""
    row = run_cell(*args)
    return [*row.pop("transfer_rows", []), row]


def run_cells(
    cells: list[tuple[str, str, int]],
    config: BenchmarkConfig,
    csv_path: Path,
    executor: Executor,
    progress: bool = True,
) -> list[tuple[tuple[str, str, int], str]]:
    """Submit every cell not yet in ``csv_path``; append each result as soon as it ends.

    Before anything is submitted, the CSV is checked (:func:`~.results.open_results`) and its configuration
    compared with ``config`` (:func:`~.results.check_config`); both raise ResultsError. Each row is written
    whole and fsynced, so a kill loses at most the row being written. A cell that raises does not stop the
    others: it is left out of the CSV (so that the next run retries it) and returned with its error.
    """
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    rows = open_results(csv_path)
    check_config(csv_path, rows, config)
    done = {cell_of(r) for r in rows}
    todo = [c for c in dict.fromkeys(cells) if c not in done]
    failures: list[tuple[tuple[str, str, int], str]] = []
    with open(csv_path, "ab") as file:
        iterator = as_finished(executor, _job, [(*cell, config) for cell in todo])
        if progress:
            from tqdm import tqdm

            iterator = tqdm(iterator, total=len(todo), desc="benchmark cells", unit="cell")
        for job, future in iterator:
            try:
                cell_rows = future.result()
            except Exception as error:  # reported below, and retried by the next run
                failures.append((job[:3], f"{type(error).__name__}: {error}"))
                print(f"cell {job[:3]} failed: {type(error).__name__}: {error}", file=sys.stderr)
                continue
            for row in cell_rows:  # a re-run cell's transfer rows are duplicates, which load() leaves out
                append_line(file, csv_line(row))
    return failures
