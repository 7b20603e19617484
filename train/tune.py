"""Optuna search of DQN / PPO hyperparameters: ``python -m train.tune --help`` (also ``mjlumen tune``).

A thin entry point: the logic lives in :mod:`mjlumen.experiments.tune`.
"""

import sys

from mjlumen.experiments.tune import main

if __name__ == "__main__":
    sys.exit(main())
