"""Stable-Baselines3 PPO on an mjlumen env: ``python -m train.ppo --help`` (hyperparameters: train/hyperparams/ppo.yml).

A thin entry point: the logic lives in :mod:`mjlumen.experiments.deep`.
"""

import sys

from mjlumen.experiments.deep import main

if __name__ == "__main__":
    sys.exit(main("ppo"))
