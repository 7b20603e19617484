"""Stable-Baselines3 PPO on an mjlumen env: ``python -m train.ppo --help`` (also ``mjlumen ppo``).

A thin entry point: the logic lives in :mod:`mjlumen.experiments.deep`; the hyperparameters are package data,
``mjlumen/experiments/hyperparams/ppo.yml`` (``--hyperparams FILE`` to use your own).
"""

import sys

from mjlumen.experiments.deep import main_ppo

if __name__ == "__main__":
    sys.exit(main_ppo())
