"""Does vectorising the training envs help? SB3 PPO and DQN training throughput by VecEnv kind and size.

Trains for ``--timesteps`` env steps on setup A with each configuration and prints env steps per second
of ``model.learn`` (median of ``--repeats``): DummyVecEnv (one process) with 1, 4 and 8 envs, and
SubprocVecEnv (one process per env) with 2 envs, this machine having 2 cores.

    python -m train.bench_vec [--timesteps 8192] [--repeats 3] [--out results/bench_vec.md]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from mjlumen.experiments.deep import _policy_kwargs, load_hyperparams
from train._report import run_with_report

ENV_ID = "mjlumen/Bifurcation-A-v0"


def _rate(algo: str, n_envs: int, subprocess: bool, timesteps: int, seed: int) -> float:
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    params = load_hyperparams(algo, ENV_ID)
    for key in ("total_timesteps", "n_envs", "policy"):
        params.pop(key)
    params["policy_kwargs"] = _policy_kwargs(params.get("policy_kwargs"))
    if algo == "ppo":
        params["n_steps"] = max(32, params["n_steps"] * 4 // n_envs)  # the same rollout size in env steps
    venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv if subprocess else DummyVecEnv)
    model = {"dqn": DQN, "ppo": PPO}[algo]("MlpPolicy", venv, seed=seed, verbose=0, **params)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    elapsed = time.perf_counter() - start
    venv.close()
    return timesteps / elapsed


def _run(args: argparse.Namespace) -> None:
    configs = [
        ("DummyVecEnv", 1, False),
        ("DummyVecEnv", 4, False),
        ("DummyVecEnv", 8, False),
        ("SubprocVecEnv", 2, True),
    ]
    print(f"SB3 training throughput on {ENV_ID}, {args.timesteps} env steps, median of {args.repeats}\n")
    print("| algorithm | VecEnv | envs | env steps/s |")
    print("|---|---|---:|---:|")
    for algo in ("ppo", "dqn"):
        for kind, n_envs, subprocess in configs:
            rates = [_rate(algo, n_envs, subprocess, args.timesteps, seed) for seed in range(args.repeats)]
            print(f"| {algo.upper()} | {kind} | {n_envs} | {statistics.median(rates):.0f} |")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=8192)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
