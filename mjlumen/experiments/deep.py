"""Stable-Baselines3 DQN and PPO on the mjlumen envs (``python -m train.dqn``, ``python -m train.ppo``).

    python -m train.dqn --env mjlumen/Bifurcation-A-v0 --seed 0 --out runs/dqn_A [--timesteps N]
    python -m train.ppo --env mjlumen/Bifurcation-v0 --seed 0 --out runs/ppo_random

Hyperparameters come from ``train/hyperparams/<algo>.yml`` (a ``default`` block, overridden per env id,
rl-baselines3-zoo style). Training envs are wrapped in ``Monitor`` reading ``info["is_success"]`` and
vectorised (``n_envs``, a ``DummyVecEnv``: one process, as the env steps in a few hundred µs and a
subprocess pipe would cost more than it saves); an ``EvalCallback`` evaluates on a separate env with seeds
disjoint from training; TensorBoard logs go to ``<out>/tb``. Writes ``model.zip``, ``best_model.zip``,
``evaluations.npz``, ``config.json`` (the hyperparameters and the command line) to ``--out``.

Needs the ``train`` extra (stable-baselines3, torch, tensorboard, pyyaml); on the reference machine install
``torch==2.13.0`` (a CPU build on local disk) first: ``make train-deps``.
"""

from __future__ import annotations

import argparse
import ast
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

import mjlumen

HYPERPARAMS = Path(__file__).resolve().parents[2] / "train" / "hyperparams"
EVAL_SEED = 1_500_000_000
"""Seed of the evaluation env of EvalCallback (training envs use seed, seed + 1, ...)."""


def load_hyperparams(algo: str, env_id: str, path: Path | None = None) -> dict[str, Any]:
    """The ``default`` block of ``<algo>.yml`` updated by the env id's block."""
    import yaml

    path = path or HYPERPARAMS / f"{algo}.yml"
    if not path.exists():
        raise FileNotFoundError(f"hyperparameters {path}: no such file")
    table = yaml.safe_load(path.read_text()) or {}
    if "default" not in table:
        raise ValueError(f"hyperparameters {path}: needs a 'default' block")
    params = dict(table["default"])
    params.update(table.get(env_id) or {})
    return params


def _policy_kwargs(text: str | dict | None) -> dict | None:
    """``"dict(net_arch=[128, 128])"`` → a dict, without eval of arbitrary code."""
    if text is None or isinstance(text, dict):
        return text
    node = ast.parse(text, mode="eval").body
    if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict" and not node.args):
        raise ValueError(f"policy_kwargs={text!r}: must look like dict(key=literal, ...)")
    return {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords}


def make_model(algo: str, env_id: str, seed: int, params: dict[str, Any], out: Path | None):
    """The SB3 model with its vectorised, monitored training envs."""
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env

    params = dict(params)
    params.pop("total_timesteps", None)
    n_envs = int(params.pop("n_envs", 1))
    policy = params.pop("policy", "MlpPolicy")
    params["policy_kwargs"] = _policy_kwargs(params.get("policy_kwargs"))
    venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, monitor_kwargs={"info_keywords": ("is_success",)})
    cls = {"dqn": DQN, "ppo": PPO}[algo]
    return cls(policy, venv, seed=seed, verbose=0, tensorboard_log=str(out / "tb") if out else None, **params)


def train(
    algo: str,
    env_id: str,
    seed: int,
    out: Path,
    timesteps: int | None = None,
    progress: bool = True,
    eval_freq: int = 5000,
    eval_episodes: int = 20,
    command: str | None = None,
) -> dict[str, Any]:
    """Train, evaluate along the way, and write the model, the best model and the config to ``out``."""
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.monitor import Monitor

    if env_id not in mjlumen.ENV_IDS:
        raise ValueError(f"env_id={env_id!r}: must be one of {mjlumen.ENV_IDS}")
    params = load_hyperparams(algo, env_id)
    total = int(timesteps or params["total_timesteps"])
    out.mkdir(parents=True, exist_ok=True)
    model = make_model(algo, env_id, seed, params, out)
    eval_env = Monitor(gym.make(env_id), info_keywords=("is_success",))
    eval_env.reset(seed=EVAL_SEED + seed)
    n_envs = model.get_env().num_envs
    callback = EvalCallback(
        eval_env,
        n_eval_episodes=eval_episodes,
        eval_freq=max(1, eval_freq // n_envs),
        best_model_save_path=str(out),
        log_path=str(out),
        deterministic=True,
        verbose=0,
    )
    (out / "config.json").write_text(
        json.dumps(
            {
                "algo": algo,
                "env_id": env_id,
                "seed": seed,
                "total_timesteps": total,
                "hyperparams": params,
                "command": command or shlex.join(sys.argv),
                "mjlumen_version": mjlumen.__version__,
            },
            indent=2,
        )
        + "\n"
    )
    start = time.perf_counter()
    model.learn(total_timesteps=total, callback=callback, progress_bar=progress, tb_log_name=algo)
    seconds = time.perf_counter() - start
    model.save(out / "model.zip")
    return {
        "algo": algo,
        "env_id": env_id,
        "seed": seed,
        "timesteps": total,
        "train_seconds": seconds,
        "best_mean_reward": float(callback.best_mean_reward),
    }


def main(algo: str, argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=f"python -m train.{algo}", description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="mjlumen/Bifurcation-A-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--timesteps", type=int, help="override total_timesteps of the hyperparameters")
    parser.add_argument("--eval-freq", type=int, default=5000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.env not in mjlumen.ENV_IDS:
        parser.error(f"--env={args.env!r}: must be one of {', '.join(mjlumen.ENV_IDS)}")
    command = shlex.join(["python", "-m", f"train.{algo}", *(sys.argv[1:] if argv is None else argv)])
    summary = train(
        algo,
        args.env,
        args.seed,
        args.out,
        args.timesteps,
        not args.no_progress,
        args.eval_freq,
        args.eval_episodes,
        command,
    )
    print(json.dumps(summary, indent=2))
    return 0
