"""Stable-Baselines3 DQN and PPO on the mjlumen envs (``mjlumen dqn|ppo``, ``python -m train.dqn|ppo``).

    python -m train.dqn --env mjlumen/Bifurcation-A-v0 --seed 0 --out runs/dqn_A [--timesteps N]
    mjlumen ppo --env mjlumen/Bifurcation-v0 --seed 0 --out runs/ppo_random [--hyperparams my_ppo.yml]

Hyperparameters come from ``<algo>.yml``, package data in ``mjlumen/experiments/hyperparams/`` (a
``default`` block, overridden per env id, rl-baselines3-zoo style), or from the file ``--hyperparams``
names. Training envs are wrapped in ``Monitor`` reading ``info["is_success"]`` and vectorised
(``n_envs``, a ``DummyVecEnv``: one process, as the env steps in a few hundred µs and a subprocess pipe
would cost more than it saves); an ``EvalCallback`` evaluates on a separate env with seeds disjoint from
training; TensorBoard logs go to ``<out>/tb``. Writes ``model.zip``, ``best_model.zip``,
``evaluations.npz``, ``config.json`` (the hyperparameters, their file and the command line) to ``--out``.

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
from collections.abc import Callable
from importlib import resources
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import gymnasium as gym

import mjlumen
from mjlumen.experiments.arguments import check_output_dir, int_in

HYPERPARAMS = resources.files("mjlumen.experiments") / "hyperparams"
"""The packaged hyperparameter files ``dqn.yml`` and ``ppo.yml`` (inside the installed package, also from a wheel)."""
ALGOS = ("dqn", "ppo")
VEC_KINDS = ("dummy", "batched")
"""Training VecEnvs: ``dummy`` (SB3's DummyVecEnv of single envs, each in a Monitor) or ``batched``
(:class:`mjlumen.sb3.BatchedVecEnv`, the copies settled on one ``mujoco.batch.Batch``, in a VecMonitor)."""
EVAL_SEED = 1_500_000_000
"""Seed of the evaluation env of EvalCallback (training envs use seed, seed + 1, ...)."""
MAX_SEED = 1_000_000_000
"""Largest ``--seed``: training seeds (seed + env index) stay below EVAL_SEED, the eval seed below 2**32."""


def hyperparams_source(algo: str, path: Path | None = None) -> str:
    """Where the hyperparameters come from, as recorded in config.json: the file, or the packaged resource."""
    return str(Path(path).resolve()) if path is not None else f"mjlumen/experiments/hyperparams/{algo}.yml (packaged)"


def load_hyperparams(algo: str, env_id: str, path: Path | None = None) -> dict[str, Any]:
    """The ``default`` block of ``<algo>.yml`` (packaged, or ``path``) updated by the env id's block."""
    import yaml

    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r}: must be one of {ALGOS}")
    source = HYPERPARAMS / f"{algo}.yml" if path is None else Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"hyperparameters {source}: no such file")
    try:
        table = yaml.safe_load(source.read_text()) or {}
    except yaml.YAMLError as error:
        raise ValueError(f"hyperparameters {source}: not valid YAML ({error})") from None
    if not isinstance(table, dict) or not isinstance(table.get("default"), dict):
        raise ValueError(f"hyperparameters {source}: needs a 'default' block (a mapping)")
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


def make_vec(env_id: str | Callable[[], gym.Env], n_envs: int, seed: int, vec: str = "dummy", nthread: int = 0):
    """The monitored training VecEnv of ``n_envs`` copies (``vec`` one of :data:`VEC_KINDS`), seeded from ``seed``.

    ``env_id``: a registered id, or for ``vec="dummy"`` a function that makes the env (an id with keywords or
    wrappers, as ``make_vec_env`` takes it). Both kinds give the same transitions (``tests/test_vector.py``);
    ``nthread`` is the batched env's thread count.
    """
    from stable_baselines3.common.env_util import make_vec_env

    if vec == "dummy":
        return make_vec_env(env_id, n_envs=n_envs, seed=seed, monitor_kwargs={"info_keywords": ("is_success",)})
    if vec != "batched":
        raise ValueError(f"vec={vec!r}: must be one of {VEC_KINDS}")
    if not isinstance(env_id, str):
        raise ValueError(f"env_id={env_id!r}: vec='batched' needs a registered id, not a function")
    from stable_baselines3.common.vec_env import VecMonitor

    from mjlumen.sb3 import BatchedVecEnv

    venv = BatchedVecEnv(env_id, n_envs, nthread=nthread)
    venv.action_space.seed(seed)  # as make_vec_env seeds each env's action space
    venv.seed(seed)
    return VecMonitor(venv, info_keywords=("is_success",))


def make_model(
    algo: str,
    env_id: str | Callable[[], gym.Env],
    seed: int,
    params: dict[str, Any],
    out: Path | None,
    vec: str = "dummy",
    nthread: int = 0,
):
    """The SB3 model with its vectorised, monitored training envs (``env_id`` and ``vec``: see :func:`make_vec`)."""
    from stable_baselines3 import DQN, PPO

    params = dict(params)
    params.pop("total_timesteps", None)
    n_envs = int(params.pop("n_envs", 1))
    policy = params.pop("policy", "MlpPolicy")
    params["policy_kwargs"] = _policy_kwargs(params.get("policy_kwargs"))
    venv = make_vec(env_id, n_envs, seed, vec, nthread)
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
    hyperparams: Path | None = None,
    vec: str = "dummy",
    n_envs: int | None = None,
    nthread: int = 0,
) -> dict[str, Any]:
    """Train, evaluate along the way, and write the model, the best model and the config to ``out``.

    ``timesteps`` None trains for the hyperparameters' ``total_timesteps``; ``hyperparams`` None reads the
    packaged ``<algo>.yml``; ``vec`` and ``nthread`` pick the training VecEnv (:func:`make_vec`); ``n_envs``
    None keeps the hyperparameters' ``n_envs``.
    """
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.monitor import Monitor

    if env_id not in mjlumen.ALL_ENV_IDS:
        raise ValueError(f"env_id={env_id!r}: must be one of {mjlumen.ALL_ENV_IDS}")
    params = load_hyperparams(algo, env_id, hyperparams)
    if vec not in VEC_KINDS:
        raise ValueError(f"vec={vec!r}: must be one of {VEC_KINDS}")
    if n_envs is not None:
        params["n_envs"] = n_envs
    total = _total_timesteps(params, timesteps, hyperparams_source(algo, hyperparams))
    for name, value in (("eval_freq", eval_freq), ("eval_episodes", eval_episodes)):
        if not (isinstance(value, int) and value >= 1):
            raise ValueError(f"{name}={value!r}: must be an integer >= 1")
    out.mkdir(parents=True, exist_ok=True)
    model = make_model(algo, env_id, seed, params, out, vec, nthread)
    if vec == "dummy":
        eval_env = Monitor(gym.make(env_id), info_keywords=("is_success",))
        eval_env.reset(seed=EVAL_SEED + seed)
    else:  # a VecMonitor like the training env's, so that EvalCallback finds the types alike
        from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

        eval_env = VecMonitor(DummyVecEnv([lambda: gym.make(env_id)]), info_keywords=("is_success",))
        eval_env.seed(EVAL_SEED + seed)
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
                "hyperparams_file": hyperparams_source(algo, hyperparams),
                "vec": vec,
                "nthread": nthread,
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


def _total_timesteps(params: dict[str, Any], timesteps: int | None, source: str) -> int:
    """``timesteps``, or the hyperparameters' ``total_timesteps`` when None; either must be an integer >= 1."""
    if timesteps is not None:  # not `timesteps or ...`: 0 must be refused, not replaced by the file's budget
        name, value = "timesteps", timesteps
    else:
        name, value = f"total_timesteps in {source}", params.get("total_timesteps")
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
        raise ValueError(f"{name}={value!r}: must be an integer >= 1")
    return value


def _missing_train_extra() -> list[str]:
    """The ``train`` extra's modules that are not installed (looked up without importing torch)."""
    return [name for name in ("stable_baselines3", "torch", "tensorboard", "yaml") if find_spec(name) is None]


def main(algo: str, argv: list[str] | None = None, prog: str | None = None) -> int:
    """``python -m train.dqn`` / ``mjlumen dqn`` (and ppo): every argument is checked before training starts."""
    prog = prog or f"python -m train.{algo}"
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="mjlumen/Bifurcation-A-v0", help="registered env id")
    parser.add_argument("--seed", type=int_in(0, MAX_SEED), default=0)
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--timesteps",
        type=int_in(1, 10**9),
        help="env steps to train (default: total_timesteps of the hyperparameters)",
    )
    parser.add_argument(
        "--hyperparams", type=Path, metavar="YML", help=f"hyperparameter file (default: packaged {algo}.yml)"
    )
    parser.add_argument("--eval-freq", type=int_in(1), default=5000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int_in(1, 1000), default=20, help="episodes per evaluation")
    parser.add_argument(
        "--vec",
        choices=VEC_KINDS,
        default="dummy",
        help="training VecEnv: SB3's DummyVecEnv of single envs, or the batched env (mujoco.batch)",
    )
    parser.add_argument("--n-envs", type=int_in(1, 4096), help="training envs (default: n_envs of the hyperparameters)")
    parser.add_argument("--nthread", type=int_in(0, 256), default=0, help="batch threads, --vec batched (0: all CPUs)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.env not in mjlumen.ALL_ENV_IDS:
        parser.error(f"--env={args.env!r}: must be one of {', '.join(mjlumen.ALL_ENV_IDS)}")
    if missing := _missing_train_extra():
        parser.error(f"needs the train extra, missing {', '.join(missing)}: pip install 'mjlumen[train]'")
    try:
        params = load_hyperparams(algo, args.env, args.hyperparams)
        _total_timesteps(params, args.timesteps, hyperparams_source(algo, args.hyperparams))
        check_output_dir(args.out, "--out")
    except (OSError, ValueError) as error:
        parser.error(str(error))
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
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
        args.hyperparams,
        args.vec,
        args.n_envs,
        args.nthread,
    )
    print(json.dumps(summary, indent=2))
    return 0


def main_dqn(argv: list[str] | None = None, prog: str = "python -m train.dqn") -> int:
    return main("dqn", argv, prog)


def main_ppo(argv: list[str] | None = None, prog: str = "python -m train.ppo") -> int:
    return main("ppo", argv, prog)
