"""The ``mjlumen`` command: ``mjlumen tabular|paper|render|bench ...`` (``python -m train.X`` runs the same code)."""

from __future__ import annotations

import sys

COMMANDS = {
    "tabular": ("mjlumen.experiments.tabular", "train and evaluate tabular Q-learning on one env"),
    "paper": ("mjlumen.experiments.paper", "the founding paper's protocol: 50 runs over setups A-D"),
    "render": ("mjlumen.experiments.render", "render a policy's rollout to MP4 and a snapshot strip, headless"),
    "bench": ("mjlumen.experiments.benchmark", "tabular Q-learning, DQN, PPO, heuristic, random on the same tasks"),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        lines = [f"  {name:<9} {help_}" for name, (_, help_) in COMMANDS.items()]
        print("usage: mjlumen COMMAND [ARGS]\n\ncommands:\n" + "\n".join(lines))
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    module = __import__(COMMANDS[argv[0]][0], fromlist=["main"])
    return module.main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
