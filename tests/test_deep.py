"""Deep agents (Stable-Baselines3): env compatibility, tiny DQN/PPO trainings, save and reload."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import mjlumen

sb3 = pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")

from mjlumen.experiments import deep  # noqa: E402


@pytest.mark.parametrize("env_id", mjlumen.ENV_IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    check_env(gym.make(env_id).unwrapped, warn=True)


def test_hyperparams_merge_default_and_env_block():
    params = deep.load_hyperparams("ppo", "mjlumen/Bifurcation-v0")
    assert params["total_timesteps"] == 150000 and params["n_envs"] == 4
    assert deep.load_hyperparams("ppo", "mjlumen/Bifurcation-A-v0")["total_timesteps"] == 60000
    assert deep._policy_kwargs("dict(net_arch=[64, 64])") == {"net_arch": [64, 64]}
    with pytest.raises(ValueError, match="policy_kwargs"):
        deep._policy_kwargs("__import__('os')")


@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_tiny_training_writes_model_config_logs_and_reloads(algo, tmp_path):
    out = tmp_path / algo
    summary = deep.train(
        algo,
        "mjlumen/Bifurcation-A-v0",
        0,
        out,
        timesteps=600,
        progress=False,
        eval_freq=300,
        eval_episodes=2,
        command="test",
    )
    assert summary["timesteps"] == 600
    assert {"model.zip", "best_model.zip", "evaluations.npz", "config.json"} <= {p.name for p in out.iterdir()}
    assert list((out / "tb").rglob("events.out.tfevents.*")), "TensorBoard logs"
    config = json.loads((out / "config.json").read_text())
    assert config["algo"] == algo and config["command"] == "test"
    assert config["hyperparams_file"] == f"mjlumen/experiments/hyperparams/{algo}.yml (packaged)"
    cls = {"dqn": sb3.DQN, "ppo": sb3.PPO}[algo]
    model = cls.load(out / "model.zip")
    again = cls.load(out / "model.zip")
    env = gym.make("mjlumen/Bifurcation-A-v0")
    obs, _ = env.reset(seed=0)
    observations = [obs]
    for _ in range(10):
        obs, *_ = env.step(int(model.predict(obs, deterministic=True)[0]))
        observations.append(obs)
    first = [int(model.predict(o, deterministic=True)[0]) for o in observations]
    assert first == [int(again.predict(o, deterministic=True)[0]) for o in observations]
    assert all(0 <= a < 3 for a in first)
    assert np.isfinite(np.load(out / "evaluations.npz")["results"]).all()


def test_the_tree_envs_train_and_unknown_ids_are_refused(tmp_path):
    # The CLI, train() and the tuner take every registered id (mjlumen.ALL_ENV_IDS), the tree ids included.
    summary = deep.train(
        "dqn",
        "mjlumen/Tree-Depth2-v0",
        0,
        tmp_path / "tree",
        timesteps=300,
        progress=False,
        eval_freq=300,
        eval_episodes=1,
    )
    assert summary["timesteps"] == 300 and (tmp_path / "tree" / "model.zip").is_file()
    with pytest.raises(ValueError, match=r"env_id='mjlumen/Tree-v9'.*mjlumen/Tree-v0"):
        deep.train("dqn", "mjlumen/Tree-v9", 0, tmp_path / "x", timesteps=300, progress=False)
