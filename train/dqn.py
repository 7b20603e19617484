"""Stable-Baselines3 DQN on an mjlumen env: ``python -m train.dqn --help`` (also ``mjlumen dqn``).

A thin entry point: the logic lives in :mod:`mjlumen.experiments.deep`; the hyperparameters are package data,
``mjlumen/experiments/hyperparams/dqn.yml`` (``--hyperparams FILE`` to use your own).
"""

import sys

from mjlumen.experiments.deep import main_dqn

if __name__ == "__main__":
    sys.exit(main_dqn())
