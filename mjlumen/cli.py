"""The ``mjlumen`` command: ``mjlumen COMMAND [ARGS]``; ``python -m train.COMMAND`` runs the same code.

Each command's help names the way it was started (``usage: mjlumen tabular`` here, ``usage: python -m
train.tabular`` from the entry script): the command's ``main`` takes the program name as ``prog``.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable

COMMANDS = {
    "tabular": ("mjlumen.experiments.tabular:main", "train and evaluate tabular Q-learning on one env"),
    "dqn": ("mjlumen.experiments.deep:main_dqn", "train Stable-Baselines3 DQN on one env (the train extra)"),
    "ppo": ("mjlumen.experiments.deep:main_ppo", "train Stable-Baselines3 PPO on one env (the train extra)"),
    "tune": ("mjlumen.experiments.tune:main", "Optuna search of DQN / PPO hyperparameters on one env (tune extra)"),
    "paper": ("mjlumen.experiments.paper:main", "the founding paper's protocol: 50 runs over setups A-D"),
    "render": ("mjlumen.experiments.render:main", "render a policy's rollout to MP4 and a snapshot strip, headless"),
    "bench": (
        "mjlumen.experiments.benchmark:main",
        "tabular Q-learning, DQN, PPO, heuristic and random on the same tasks",
    ),
}


def command_main(name: str) -> Callable[..., int]:
    """The ``main`` function of command ``name`` (its module is imported only now: torch loads only for dqn)."""
    module, function = COMMANDS[name][0].split(":")
    return getattr(importlib.import_module(module), function)


def _usage() -> str:
    lines = [f"  {name:<9} {help_}" for name, (_, help_) in COMMANDS.items()]
    return "usage: mjlumen COMMAND [ARGS]   (mjlumen COMMAND --help for its options)\n\ncommands:\n" + "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if not argv or argv[0] not in COMMANDS:
        problem = f"unknown command {argv[0]!r}" if argv else "a command is required"
        print(f"{_usage()}\nmjlumen: error: {problem}", file=sys.stderr)
        return 2
    return command_main(argv[0])(argv[1:], prog=f"mjlumen {argv[0]}")


if __name__ == "__main__":
    sys.exit(main())
