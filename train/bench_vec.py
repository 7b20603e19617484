"""Does vectorising help? The batched env's raw steps/s beside the single env's, and SB3 training throughput.

1. Raw env steps per second under uniformly random actions (autoresets included): the batched vector env
   (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, one ``mujoco.batch.Batch``) at
   ``--sizes`` copies and 1 and 2 threads, each beside one single env (``gymnasium.make``) doing the same
   copies' work copy after copy (same seeds, same actions: the same trajectories and substeps), measured
   just before it; the ratio (median of the repeats) is comparable on a loaded machine, the rates are not.
2. SB3 PPO and DQN training throughput (env steps per second of ``model.learn``, median of ``--repeats``)
   on setup A: DummyVecEnv (one process) with 1, 4 and 8 envs, SubprocVecEnv with 2 (this machine has 2
   cores) and the batched env (``--vec batched`` of ``train.dqn`` / ``train.ppo``) with 4, 8 and 32 copies
   on 2 threads.

    python -m train.bench_vec [--timesteps 8192] [--repeats 3] [--raw-steps 4096] [--out results/bench_vec.md]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

from mjlumen.experiments.arguments import check_output_dir, int_in
from mjlumen.experiments.deep import _policy_kwargs, load_hyperparams, make_vec
from train._report import run_with_report

ENV_ID = "mjlumen/Bifurcation-A-v0"
RAW_ENV_IDS = ("mjlumen/Bifurcation-A-v0", "mjlumen/Bifurcation-v0")
SIZES = (8, 16, 32, 64)
THREADS = (1, 2)


def _actions(num_envs: int, steps: int, n_actions: int, seed: int) -> np.ndarray:
    """(steps // num_envs, num_envs) uniformly random actions: the same for the batched env and its baseline."""
    return np.random.default_rng(seed).integers(0, n_actions, (max(1, steps // num_envs), num_envs))


def _single_rate(env_id: str, actions: np.ndarray, seed: int) -> float:
    """Env steps/s of one single env (``gymnasium.make``) doing the batched copies' work, copy after copy.

    Copy i is the single env reset with ``seed + i`` and stepped with column i of ``actions``, resetting
    at the step after an episode's end (Gymnasium's NEXT_STEP autoreset, a step too): the same trajectories,
    substeps and resets as the batched env's copies, so the ratio measures the implementation only.
    """
    import gymnasium as gym

    env = gym.make(env_id)
    elapsed = 0.0
    for i, column in enumerate(actions.T.tolist()):
        env.reset(seed=seed + i)  # untimed, as the batched env's reset(seed=...)
        ended = False
        start = time.perf_counter()
        for action in column:
            if ended:
                env.reset()
                ended = False
            else:
                _, _, terminated, truncated, _ = env.step(action)
                ended = terminated or truncated
        elapsed += time.perf_counter() - start
    return actions.size / elapsed


def _batched_rate(env_id: str, actions: np.ndarray, nthread: int, seed: int, pipeline: bool = False) -> float:
    import gymnasium as gym

    num_envs = actions.shape[1]
    venv = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", nthread=nthread, pipeline=pipeline
    )
    venv.reset(seed=seed)
    start = time.perf_counter()
    for row in actions:
        venv.step(row)
    rate = actions.size / (time.perf_counter() - start)
    venv.close()
    return rate


def _raw(args: argparse.Namespace) -> None:
    configs = [(n, t, False) for n in args.sizes for t in THREADS]
    configs += [(n, t, True) for n in args.sizes if n == 32 for t in THREADS]
    print(
        f"Raw env steps/s under uniformly random actions, {args.raw_steps} env steps per measurement (autoresets "
        f"included), median of {args.repeats} repeats. Each batched configuration is compared with one single env "
        "(`gymnasium.make`) doing the same copies' work (the same seeds and actions, copy after copy), measured "
        "just before it; ratio = batched / single of the same repeat (median). threads: the batch's; "
        "`pipelined`: pipeline=True (the default is False).\n"
    )
    print("| env | copies | threads | single env steps/s | batched steps/s | ratio |")
    print("|---|---:|---|---:|---:|---:|")
    for env_id in RAW_ENV_IDS:
        for n, t, pipeline in configs:
            singles, rates, ratios = [], [], []
            for repeat in range(args.repeats):
                actions = _actions(n, args.raw_steps, 3, repeat)
                single = _single_rate(env_id, actions, repeat)
                rate = _batched_rate(env_id, actions, t, repeat, pipeline)
                singles.append(single)
                rates.append(rate)
                ratios.append(rate / single)
            threads = f"{t}" + (", pipelined" if pipeline else "")
            print(
                f"| {env_id.split('/')[1]} | {n} | {threads} | {statistics.median(singles):.0f} | "
                f"{statistics.median(rates):.0f} | {statistics.median(ratios):.2f} |"
            )
    print()


def _train_rate(algo: str, kind: str, n_envs: int, timesteps: int, seed: int) -> float:
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    params = load_hyperparams(algo, ENV_ID)
    for key in ("total_timesteps", "n_envs", "policy"):
        params.pop(key)
    params["policy_kwargs"] = _policy_kwargs(params.get("policy_kwargs"))
    if algo == "ppo":
        params["n_steps"] = max(32, params["n_steps"] * 4 // n_envs)  # the same rollout size in env steps
    if kind == "SubprocVecEnv":
        venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv)
    else:
        venv = make_vec(ENV_ID, n_envs, seed, "batched" if kind == "batched" else "dummy", nthread=2)
    model = {"dqn": DQN, "ppo": PPO}[algo]("MlpPolicy", venv, seed=seed, verbose=0, **params)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    elapsed = time.perf_counter() - start
    venv.close()
    return timesteps / elapsed


def _sb3(args: argparse.Namespace) -> None:
    configs = [
        ("DummyVecEnv", 1),
        ("DummyVecEnv", 4),
        ("DummyVecEnv", 8),
        ("SubprocVecEnv", 2),
        ("batched", 4),
        ("batched", 8),
        ("batched", 32),
    ]
    print(f"SB3 training throughput on {ENV_ID}, {args.timesteps} env steps, median of {args.repeats}\n")
    print("| algorithm | VecEnv | envs | env steps/s |")
    print("|---|---|---:|---:|")
    for algo in ("ppo", "dqn"):
        for kind, n_envs in configs:
            rates = [_train_rate(algo, kind, n_envs, args.timesteps, seed) for seed in range(args.repeats)]
            name = "batched (`--vec batched`, 2 threads)" if kind == "batched" else kind
            print(f"| {algo.upper()} | {name} | {n_envs} | {statistics.median(rates):.0f} |")


def _run(args: argparse.Namespace) -> None:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{os.cpu_count()} CPUs, 1-minute load average at the start: {load:.1f}\n")
    if args.raw_steps:
        _raw(args)
    if args.timesteps:
        _sb3(args)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int_in(0, 10**7), default=8192, help="SB3 env steps per run (0: skip)")
    parser.add_argument("--repeats", type=int_in(1, 100), default=3)
    parser.add_argument(
        "--raw-steps", type=int_in(0, 10**7), default=4096, help="env steps per raw measurement (0: skip)"
    )
    parser.add_argument("--sizes", type=int_in(1, 4096), nargs="+", default=list(SIZES), help="batched copies")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if args.out is not None:
        try:
            check_output_dir(args.out.parent, "--out")
        except (OSError, ValueError) as error:
            parser.error(str(error))
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
