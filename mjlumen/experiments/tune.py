"""Budgeted Optuna search of DQN / PPO hyperparameters on one env (``mjlumen tune``, ``python -m train.tune``).

    python -m train.tune --algo ppo --env mjlumen/Bifurcation-v0 --trials 20 --timesteps 60000 --out runs/tune_ppo
    python -m train.tune ... --write-hyperparams mjlumen/experiments/hyperparams/ppo.yml

rl-baselines3-zoo's recipe, trimmed to what the mjlumen agents use: a seeded TPE sampler proposes the
hyperparameters of :data:`SEARCH_SPACES` over the packaged ``<algo>.yml`` defaults; each trial trains one
seed for ``--timesteps`` env steps and is evaluated every ``--eval-freq`` steps on ``--eval-episodes``
episodes of an env seeded apart from training (:data:`mjlumen.experiments.deep.EVAL_SEED`, so new lumens or
trees for the random-geometry envs); the objective is the last evaluation's success rate (the mean episode
reward breaks no ties; it is kept as a trial attribute); a median pruner stops trials whose success trails
the median of earlier trials at the same evaluation. The study lives in an SQLite file in ``--out``, so an
interrupted search resumes where it stopped when run again with the same arguments (``--trials`` is the total of
the trials that ended; the one an interrupt cut off is kept as failed, marked ``interrupted``, and run anew).

Writes ``trials.csv`` (every trial: number, state, objective, mean reward, parameters), ``best.yml`` (the
packaged ``<algo>.yml`` with the env id's block replaced by the best trial's, under a comment saying how it
was found: ``--hyperparams best.yml`` trains with it) and ``config.json`` (the command
line and the search's settings) to ``--out``; ``--write-hyperparams FILE`` also replaces (or adds) the env
id's block in ``FILE``, keeping the rest of the file and its comments.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import shlex
import sys
from collections.abc import Callable
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import mjlumen
from mjlumen.experiments.arguments import int_in
from mjlumen.experiments.deep import ALGOS, EVAL_SEED, HYPERPARAMS, MAX_SEED, load_hyperparams, make_model

NET_ARCHS = {"small": [64, 64], "medium": [128, 128], "large": [256, 256]}
"""Named MLP sizes the search picks from (``policy_kwargs=dict(net_arch=...)``)."""


def _dqn_space(trial) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [32, 64, 128, 256]),
        "buffer_size": trial.suggest_categorical("buffer_size", [10_000, 50_000, 100_000]),
        "learning_starts": trial.suggest_categorical("learning_starts", [500, 1000, 5000]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "train_freq": trial.suggest_categorical("train_freq", [1, 4, 8]),
        "target_update_interval": trial.suggest_categorical("target_update_interval", [250, 500, 1000, 2000]),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.01, 0.1),
        "net_arch": trial.suggest_categorical("net_arch", list(NET_ARCHS)),
    }


def _ppo_space(trial) -> dict[str, Any]:
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 1e-3, log=True),
        "n_steps": trial.suggest_categorical("n_steps", [64, 128, 256, 512]),
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-4, 0.05, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "net_arch": trial.suggest_categorical("net_arch", list(NET_ARCHS)),
    }


SEARCH_SPACES: dict[str, Callable[[Any], dict[str, Any]]] = {"dqn": _dqn_space, "ppo": _ppo_space}
"""Per algorithm: trial → the sampled hyperparameters (``net_arch`` a key of :data:`NET_ARCHS`)."""


def trial_hyperparams(algo: str, env_id: str, sampled: dict[str, Any], base: Path | None = None) -> dict[str, Any]:
    """The packaged (or ``base``) hyperparameters of ``env_id`` with the sampled ones on top, as SB3 takes them."""
    params = load_hyperparams(algo, env_id, base)
    sampled = dict(sampled)
    arch = sampled.pop("net_arch", None)
    params.update(sampled)
    if arch is not None:
        params["policy_kwargs"] = f"dict(net_arch={NET_ARCHS[arch]})"
    if algo == "ppo":  # SB3 wants the rollout (n_steps × n_envs) divisible into minibatches
        rollout = int(params["n_steps"]) * int(params.get("n_envs", 1))
        params["batch_size"] = min(int(params["batch_size"]), rollout)
    return params


def _objective(algo: str, env_id: str, timesteps: int, eval_freq: int, eval_episodes: int, seed: int, base):
    """The Optuna objective: train one seed, evaluate along the way, report each success rate to the pruner."""
    import gymnasium as gym
    import numpy as np
    import optuna
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.monitor import Monitor

    class TrialEvalCallback(EvalCallback):
        """EvalCallback that reports each evaluation's success rate to the trial and stops pruned trials."""

        def __init__(self, eval_env, trial, **kwargs) -> None:
            super().__init__(eval_env, **kwargs)
            self.trial = trial
            self.evaluation = 0
            self.success_rate = math.nan
            self.pruned = False

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                super()._on_step()
                self.evaluation += 1
                # EvalCallback collects info["is_success"] of every finished evaluation episode here
                self.success_rate = float(np.mean(self._is_success_buffer)) if self._is_success_buffer else 0.0
                self.trial.report(self.success_rate, self.evaluation)
                if self.trial.should_prune():
                    self.pruned = True
                    return False
            return True

    def objective(trial) -> float:
        params = trial_hyperparams(algo, env_id, SEARCH_SPACES[algo](trial), base)
        model = make_model(algo, env_id, seed, params, None)
        eval_env = Monitor(gym.make(env_id), info_keywords=("is_success",))
        eval_env.reset(seed=EVAL_SEED + seed)
        callback = TrialEvalCallback(
            eval_env,
            trial,
            n_eval_episodes=eval_episodes,
            eval_freq=max(1, eval_freq // model.get_env().num_envs),
            deterministic=True,
            verbose=0,
        )
        try:
            model.learn(total_timesteps=timesteps, callback=callback)
        finally:
            model.get_env().close()
            eval_env.close()
        trial.set_user_attr("mean_reward", float(callback.last_mean_reward))
        if callback.pruned:
            raise optuna.TrialPruned()
        return callback.success_rate

    return objective


def hyperparams_block(env_id: str, params: dict[str, Any], comment: list[str]) -> str:
    """The YAML block ``env_id: {params}`` with ``comment`` lines above it (one key per line, sorted)."""
    import yaml

    body = yaml.safe_dump({env_id: params}, sort_keys=True, default_flow_style=False, width=200)
    return "".join(f"# {line}\n" for line in comment) + body


def replace_block(text: str, env_id: str, block: str) -> str:
    """``text`` (a hyperparameter YAML file) with ``env_id``'s top-level block and the comment right above it
    replaced by ``block``, or ``block`` appended when the file has none; every other line is kept."""
    lines = text.splitlines(keepends=True)
    key = re.compile(rf"^{re.escape(env_id)}\s*:")
    start = next((i for i, line in enumerate(lines) if key.match(line)), None)
    if start is None:
        return text + ("" if text.endswith("\n") or not text else "\n") + block
    end = start + 1
    while end < len(lines) and (lines[end].startswith((" ", "\t")) or not lines[end].strip()):
        end += 1
    while start > 0 and lines[start - 1].startswith("# tuned"):  # the comment a previous search wrote
        start -= 1
    return "".join(lines[:start]) + block + "".join(lines[end:])


def _write_trials(study, path: Path) -> None:
    names = sorted({name for trial in study.trials for name in trial.params})
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["number", "state", "success_rate", "mean_reward", *names])
        for trial in study.trials:
            writer.writerow(
                [
                    trial.number,
                    "INTERRUPTED" if trial.user_attrs.get("interrupted") else trial.state.name,
                    "" if trial.value is None else f"{trial.value:.4f}",
                    f"{trial.user_attrs['mean_reward']:.4f}" if "mean_reward" in trial.user_attrs else "",
                    *(trial.params.get(name, "") for name in names),
                ]
            )


def tune(
    algo: str,
    env_id: str,
    out: Path,
    trials: int,
    timesteps: int,
    eval_freq: int,
    eval_episodes: int,
    seed: int = 0,
    progress: bool = True,
    command: str | None = None,
    write_hyperparams: Path | None = None,
    apply_to: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Run (or resume) the search in ``out`` until ``trials`` trials have ended; write its outputs; the summary.

    ``apply_to``: other env ids whose blocks get the same values (e.g. the fixed trees, tuned on random trees)."""
    import optuna

    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r}: must be one of {ALGOS}")
    if env_id not in mjlumen.ALL_ENV_IDS:
        raise ValueError(f"env_id={env_id!r}: must be one of {mjlumen.ALL_ENV_IDS}")
    if unknown := [other for other in apply_to if other not in mjlumen.ALL_ENV_IDS or other == env_id]:
        raise ValueError(f"apply_to={unknown}: must be other registered ids than env_id={env_id!r}")
    if eval_freq > timesteps:
        raise ValueError(f"eval_freq={eval_freq}: must be <= timesteps={timesteps} (trials are scored by evaluations)")
    out.mkdir(parents=True, exist_ok=True)
    settings = {
        "algo": algo,
        "env_id": env_id,
        "timesteps": timesteps,
        "eval_freq": eval_freq,
        "eval_episodes": eval_episodes,
        "seed": seed,
    }
    config_path = out / "config.json"
    if config_path.is_file():  # resuming: the stored search must be this one
        stored = json.loads(config_path.read_text())
        differing = {k: (stored.get(k), v) for k, v in settings.items() if stored.get(k) != v}
        if differing:
            raise ValueError(f"{out} holds another search (stored vs asked: {differing}); use a new --out")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=f"{algo}:{env_id}",
        storage=f"sqlite:///{(out / 'study.db').resolve()}",
        load_if_exists=True,
        direction="maximize",
        sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(5, trials)),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=1),
    )
    command = command or shlex.join(sys.argv)
    config_path.write_text(json.dumps({**settings, "trials": trials, "command": command}, indent=2) + "\n")
    if study.trials:  # resumed: a sampler seeded as at the start would propose the start's parameters again
        study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.trials), n_startup_trials=min(5, trials))
    for trial in study.trials:  # a search is one process: a trial still RUNNING was cut off by an interrupt
        if trial.state == optuna.trial.TrialState.RUNNING:
            optuna.Trial(study, trial._trial_id).set_user_attr("interrupted", True)
            study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)
    ended = [t for t in study.trials if t.state in finished and not t.user_attrs.get("interrupted")]
    remaining = trials - len(ended)
    if remaining > 0:
        import torch

        torch.set_num_threads(1)  # small MLPs gain nothing from more, and searches run side by side on the cores
        objective = _objective(algo, env_id, timesteps, eval_freq, eval_episodes, seed, None)
        study.optimize(objective, n_trials=remaining, show_progress_bar=progress, gc_after_trial=True)
    _write_trials(study, out / "trials.csv")
    complete = [trial for trial in study.trials if trial.state == optuna.trial.TrialState.COMPLETE]
    if not complete:
        raise RuntimeError(f"no trial of {out} completed (all pruned or failed): see {out / 'trials.csv'}")
    best = study.best_trial
    sampled = dict(best.params)
    params = trial_hyperparams(algo, env_id, sampled)
    params["total_timesteps"] = load_hyperparams(algo, env_id).get("total_timesteps", timesteps)
    comment = [
        f"tuned by `{command}`:",
        f"tuned best of {len(complete)} completed trials ({len(study.trials)} run, TPE seed {seed}, median pruner),",
        f"tuned trial {best.number}: success {best.value:.2f} on {eval_episodes} held-out episodes, {timesteps} steps",
    ]
    blocks = {env_id: hyperparams_block(env_id, params, comment)}
    for other in apply_to:
        blocks[other] = hyperparams_block(other, params, [*comment, f"tuned on {env_id}, used as is for {other}"])

    def replace_all(text: str) -> str:
        for block_id, block in blocks.items():
            text = replace_block(text, block_id, block)
        return text

    (out / "best.yml").write_text(replace_all((HYPERPARAMS / f"{algo}.yml").read_text()))
    if write_hyperparams is not None:
        write_hyperparams.write_text(replace_all(write_hyperparams.read_text()))
    return {
        "algo": algo,
        "env_id": env_id,
        "trials": sum(not trial.user_attrs.get("interrupted") for trial in study.trials),
        "interrupted": sum(bool(trial.user_attrs.get("interrupted")) for trial in study.trials),
        "completed": len(complete),
        "best_trial": best.number,
        "best_success_rate": best.value,
        "best_params": sampled,
    }


def main(argv: list[str] | None = None, prog: str = "python -m train.tune") -> int:
    """``python -m train.tune`` / ``mjlumen tune``: every argument is checked before the search starts."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=ALGOS, required=True)
    parser.add_argument("--env", default="mjlumen/Bifurcation-v0", help="registered env id")
    parser.add_argument("--out", type=Path, required=True, help="output folder (holds the resumable study)")
    parser.add_argument("--trials", type=int_in(1, 10_000), default=20, help="trials in all (resumed ones count)")
    parser.add_argument("--timesteps", type=int_in(100, 10**9), default=60_000, help="env steps per trial")
    parser.add_argument("--eval-freq", type=int_in(1), default=10_000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int_in(1, 10_000), default=50, help="episodes per evaluation")
    parser.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="sampler and training seed")
    parser.add_argument("--write-hyperparams", type=Path, metavar="YML", help="replace the env's block in this file")
    parser.add_argument(
        "--apply-to",
        type=lambda text: tuple(filter(None, text.split(","))),
        default=(),
        metavar="IDS",
        help="comma-separated other env ids given the same tuned values (e.g. the fixed trees)",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.env not in mjlumen.ALL_ENV_IDS:
        parser.error(f"--env={args.env!r}: must be one of {', '.join(mjlumen.ALL_ENV_IDS)}")
    from mjlumen.experiments.deep import _missing_train_extra

    missing = [*_missing_train_extra(), *(["optuna"] if find_spec("optuna") is None else [])]
    if missing:
        parser.error(f"needs the train and tune extras, missing {', '.join(missing)}: pip install 'mjlumen[tune]'")
    if args.eval_freq > args.timesteps:
        parser.error(f"--eval-freq={args.eval_freq}: must be <= --timesteps={args.timesteps}")
    if args.write_hyperparams is not None and not args.write_hyperparams.is_file():
        parser.error(f"--write-hyperparams={str(args.write_hyperparams)!r}: no such file")
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
    try:
        summary = tune(
            args.algo,
            args.env,
            args.out,
            args.trials,
            args.timesteps,
            args.eval_freq,
            args.eval_episodes,
            args.seed,
            not args.no_progress,
            command,
            args.write_hyperparams,
            args.apply_to,
        )
    except ValueError as error:
        parser.error(str(error))
    print(json.dumps(summary, indent=2))
    return 0
