"""Stable-Baselines3 DQN on an mjlumen env: ``python -m train.dqn --help`` (hyperparameters: train/hyperparams/dqn.yml).

A thin entry point: the logic lives in :mod:`mjlumen.experiments.deep`.
"""

import sys

from mjlumen.experiments.deep import main

if __name__ == "__main__":
    sys.exit(main("dqn"))
