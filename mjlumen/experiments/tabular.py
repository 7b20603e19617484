"""Train and evaluate the tabular Q-learning agent on one registered env.

    python -m train.tabular --env mjlumen/Bifurcation-A-v0 --episodes 1000 --seed 0 --out runs/tabular_A
    python -m train.tabular --env mjlumen/Bifurcation-A-v0 --evaluate runs/tabular_A/qtable.npz

Writes to ``--out``: ``qtable.npz`` (the table and its metadata), ``metrics.csv`` (per episode: return,
length, success, epsilon, peak wall force [N], wall-clock [s]), ``learning_curve.png`` (rolling success
rate and return against episodes), ``eval.json`` (greedy and epsilon-greedy evaluation), ``config.json``
(the configuration and the command line that ran it).

Evaluation runs ``eval_episodes`` episodes on seeds disjoint from training (see ``EVAL_SEED_OFFSET``), so the env's
start-state noise (insertion depth U(±0.25 advance steps) at every reset) makes success a rate: once
greedy, once epsilon-greedy with ``eval_epsilon`` as the paper does after learning (it keeps the agent out
of loops between states).
"""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import mjlumen
from mjlumen.agents.tabular import Discretiser, QLearningAgent, QLearningConfig
from mjlumen.experiments.arguments import check_output_dir, float_in, int_in
from mjlumen.rollout import as_policy, rollout

EVAL_SEED_OFFSET = 2_000_000_000
"""Evaluation episode k of run seed s resets with EVAL_SEED_OFFSET + 1000·s + k (k < 1000); training
episode k of run seed s with 100,003·s + k (k ≤ 100,000): the two sets never meet for s < 19,000, and
different runs draw different evaluation starts."""

ENV_IDS = mjlumen.ALL_ENV_IDS
"""The ids it trains on: the Bifurcation envs and the airway trees (the discretiser reads either observation)."""

BASELINE_SEED_OFFSET = EVAL_SEED_OFFSET + 19_000_000
"""Seeds of baseline evaluations (random, heuristic), disjoint from every run's."""


def eval_seed(run_seed: int, episode: int) -> int:
    """Reset seed of evaluation episode ``episode`` of the run with seed ``run_seed``."""
    return EVAL_SEED_OFFSET + 1000 * run_seed + episode


@dataclass(frozen=True)
class TabularConfig:
    """One training run.

    Attributes:
        env_id: a registered mjlumen id.
        episodes: training episodes.
        seed: seed of the agent and of the env resets (episode k resets with seed·100,003 + k); < 19,000.
        agent: Q-learning hyperparameters.
        eval_episodes: evaluation episodes (each of greedy and epsilon-greedy).
        eval_epsilon: exploration rate of the epsilon-greedy evaluation.
        window: episodes of the rolling success rate in the progress bar and the learning curve.
        env_kwargs: extra keyword arguments of ``gymnasium.make``.
    """

    env_id: str = "mjlumen/Bifurcation-A-v0"
    episodes: int = 1000
    seed: int = 0
    agent: QLearningConfig = field(default_factory=QLearningConfig)
    eval_episodes: int = 50
    eval_epsilon: float = 0.05
    window: int = 50
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.env_id not in ENV_IDS:
            raise ValueError(f"env_id={self.env_id!r}: must be one of {ENV_IDS}")
        for name, low, high in (("episodes", 1, 100_000), ("eval_episodes", 0, 1000), ("window", 1, 100_000)):
            value = getattr(self, name)
            if not (isinstance(value, int) and low <= value <= high):
                raise ValueError(f"{name}={value!r}: must be an integer in [{low}, {high}]")
        if not (isinstance(self.seed, int) and 0 <= self.seed < 19_000):
            raise ValueError(f"seed={self.seed!r}: must be an integer in [0, 19000) (disjoint from evaluation)")
        if not 0.0 <= self.eval_epsilon <= 1.0:
            raise ValueError(f"eval_epsilon={self.eval_epsilon!r}: must be in [0, 1]")
        object.__setattr__(self, "agent", self.agent.for_episodes(self.episodes))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def make_agent(env: gym.Env, config: TabularConfig) -> QLearningAgent:
    """A fresh agent whose discretiser matches the env's bend levels and observation table."""
    unwrapped = env.unwrapped
    discretiser = Discretiser.for_env(env)
    agent = QLearningAgent(discretiser, int(env.action_space.n), config.agent, seed=config.seed)
    lumen = getattr(unwrapped, "fixed_lumen", None)
    tree = getattr(unwrapped.task, "fixed_tree", None)
    agent.metadata = {
        "env_id": config.env_id,
        "lumen": lumen.to_dict() if lumen is not None else None,
        "env_kwargs": config.env_kwargs,
    }
    if discretiser.observation == "tree":
        agent.metadata["tree"] = tree.to_dict() if tree is not None else None
    return agent


def run_episode(
    env: gym.Env, agent: QLearningAgent, seed: int, epsilon: float | None, learn: bool, max_steps: int | None = None
) -> dict:
    """One episode of ``agent`` acting epsilon-greedily (``epsilon`` None: its current rate); learns if ``learn``.

    The episode runs through the shared :func:`~mjlumen.rollout.rollout`, with the Q-update as its step hook
    (between the step and the next action, as in the textbook loop); ``max_steps`` cuts it short (a budget).
    Returns return, length, success, peak and mean wall force [N] and the segment the tip ended in.
    """
    discretise = agent.discretiser

    def update(observation, action, reward, next_observation, terminated) -> None:
        agent.update(discretise(observation), action, reward, discretise(next_observation), terminated)

    policy = lambda observation: agent.act(discretise(observation), epsilon)  # noqa: E731
    (episode,) = rollout(env, policy, [seed], max_steps=max_steps, on_step=update if learn else None)
    return {
        "return": episode.episode_return,
        "length": episode.steps,
        "success": episode.success,
        "peak_wall_force": float(episode.wall_forces.max()),
        "mean_peak_wall_force": float(episode.wall_forces.mean()),
        "segment": episode.last_info["segment"],
    }


def evaluate(env: gym.Env, policy, episodes: int, epsilon: float, seeds: list[int]) -> dict:
    """Evaluate ``policy`` on the first ``episodes`` of ``seeds``: anything :func:`~mjlumen.rollout.as_policy`
    takes (a QLearningAgent explores at ``epsilon``; a callable's ``reset()`` is called at every episode start).

    Returns the success rate, the per-episode successes, mean steps to the goal (successful episodes), the
    mean over steps of the peak wall force [N] and the largest wall force [N].
    """
    if episodes == 0:
        return {}
    records = rollout(env, as_policy(policy, epsilon=epsilon), seeds[:episodes])
    if len(records) < episodes:
        raise ValueError(f"episodes={episodes}: only {len(records)} seeds given")
    steps_to_goal = [r.steps for r in records if r.success]
    return {
        "episodes": episodes,
        "epsilon": epsilon,
        "success_rate": float(np.mean([r.success for r in records])),
        "successes": [int(r.success) for r in records],
        "mean_steps_to_goal": float(np.mean(steps_to_goal)) if steps_to_goal else float("nan"),
        "mean_peak_wall_force": float(np.mean([float(r.wall_forces.mean()) for r in records])),
        "peak_wall_force": float(np.max([r.wall_forces.max() for r in records])),
    }


def episodes_to(successes: list[int], level: float, window: int) -> int | None:
    """Training episodes (1-based count) until the rolling success rate first reaches ``level``; None if never."""
    rolling = rolling_mean(np.array(successes), window)
    reached = np.flatnonzero((rolling >= level) & (np.arange(1, len(successes) + 1) >= window))
    return int(reached[0]) + 1 if reached.size else None


def train(config: TabularConfig, out: Path | None = None, progress: bool = True, command: str | None = None) -> dict:
    """Train, evaluate, and (if ``out``) write every output file. Returns the summary."""
    env = gym.make(config.env_id, **config.env_kwargs)
    agent = make_agent(env, config)
    rows, successes = [], []
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.episodes, desc=config.env_id.removeprefix("mjlumen/"), unit="ep", dynamic_ncols=True)
    for episode in range(config.episodes):
        agent.start_episode(episode)
        result = run_episode(env, agent, config.seed * 100_003 + episode, None, learn=True)
        successes.append(result["success"])
        rows.append(
            {
                "episode": episode,
                "return": result["return"],
                "length": result["length"],
                "success": int(result["success"]),
                "epsilon": agent.epsilon,
                "peak_wall_force": result["peak_wall_force"],
                "wall_clock_s": time.perf_counter() - start,
            }
        )
        if bar is not None:
            rolling = float(np.mean(successes[-config.window :]))
            bar.set_postfix(
                ret=f"{result['return']:.1f}", success=f"{rolling:.0%}", eps=f"{agent.epsilon:.3f}", refresh=False
            )
            bar.update()
    if bar is not None:
        bar.close()
    train_seconds = time.perf_counter() - start
    first = next((i + 1 for i, s in enumerate(successes) if s), None)
    seeds = [eval_seed(config.seed, k) for k in range(config.eval_episodes)]
    summary = {
        "env_id": config.env_id,
        "seed": config.seed,
        "episodes": config.episodes,
        "episodes_to_first_success": first,
        f"episodes_to_90pct_rolling_{config.window}": episodes_to([int(s) for s in successes], 0.9, config.window),
        "final_rolling_success": float(np.mean(successes[-config.window :])),
        "train_seconds": train_seconds,
        "greedy": evaluate(env, agent, config.eval_episodes, 0.0, seeds),
        "epsilon_greedy": evaluate(env, agent, config.eval_episodes, config.eval_epsilon, seeds),
        "training_successes": [int(s) for s in successes],
    }
    summary["wall_clock_s"] = time.perf_counter() - start
    if out is not None:
        write_outputs(out, config, agent, rows, summary, command)
    env.close()
    return summary


def write_outputs(
    out: Path, config: TabularConfig, agent: QLearningAgent, rows: list[dict], summary: dict, command: str | None
) -> None:
    out.mkdir(parents=True, exist_ok=True)
    agent.save(out / "qtable.npz", seed=config.seed, episodes=config.episodes)
    with open(out / "metrics.csv", "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    report = {k: v for k, v in summary.items() if k != "training_successes"}  # metrics.csv has them
    (out / "eval.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "config.json").write_text(
        json.dumps({"config": config.to_dict(), "command": command or " ".join(sys.argv)}, indent=2) + "\n"
    )
    plot_learning_curve(rows, config.window, out / "learning_curve.png", title=config.env_id)


def rolling_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start)."""
    cumulative = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    index = np.arange(1, len(values) + 1)
    return (cumulative[index] - cumulative[np.maximum(index - window, 0)]) / np.minimum(index, window)


def plot_learning_curve(rows: list[dict], window: int, path: Path, title: str) -> None:
    """Rolling success rate and return against episodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    episodes = np.array([r["episode"] for r in rows])
    success = rolling_mean(np.array([r["success"] for r in rows]), window)
    returns = rolling_mean(np.array([r["return"] for r in rows]), window)
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    ax.plot(episodes, 100 * success, color="tab:blue", label=f"success rate (rolling {window})")
    ax.set_xlabel("episode")
    ax.set_ylabel("success [%]", color="tab:blue")
    ax.set_ylim(-3, 103)
    twin = ax.twinx()
    twin.plot(episodes, returns, color="tab:orange", alpha=0.8, label=f"return (rolling {window})")
    twin.set_ylabel("return", color="tab:orange")
    ax.set_title(f"tabular Q-learning, {title}")
    ax.grid(alpha=0.3)
    fig.legend(loc="lower right", bbox_to_anchor=(0.88, 0.2), fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _evaluate_saved(args: argparse.Namespace) -> int:
    """Evaluate a saved table on ``--env``: greedy and epsilon-greedy; writes eval.json to ``--out`` if given."""
    try:
        kwargs = QLearningAgent.read_metadata(args.evaluate).get("env_kwargs") or {}
        try:
            env = gym.make(args.env, **kwargs)
        except (TypeError, ValueError) as error:  # unknown names or bad values: not a traceback
            message = f"Q-table {args.evaluate}: its env_kwargs {kwargs} do not make {args.env}: {error}"
            raise ValueError(message) from None
        agent = QLearningAgent.load(args.evaluate, env=env, seed=args.seed)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    seeds = [BASELINE_SEED_OFFSET + k for k in range(args.eval_episodes)]
    report = {
        "qtable": str(args.evaluate),
        "env_id": args.env,
        "greedy": evaluate(env, agent, args.eval_episodes, 0.0, seeds),
        "epsilon_greedy": evaluate(env, agent, args.eval_episodes, args.eval_epsilon, seeds),
    }
    print(json.dumps(report, indent=2))
    if args.out is not None:
        (args.out / "eval.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


def _parser(prog: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    defaults, agent_defaults = TabularConfig(), QLearningConfig()
    parser.add_argument("--env", default=defaults.env_id, help="registered env id")
    parser.add_argument("--episodes", type=int_in(1, 100_000), default=defaults.episodes)
    parser.add_argument("--seed", type=int_in(0, 18_999), default=defaults.seed, help="< 19000: see EVAL_SEED_OFFSET")
    parser.add_argument("--out", type=Path, help="output folder (required to train)")
    parser.add_argument("--evaluate", type=Path, metavar="QTABLE", help="evaluate a saved table instead of training")
    parser.add_argument("--alpha", type=float_in(0, 1), default=agent_defaults.alpha, help="in (0, 1]")
    parser.add_argument("--gamma", type=float_in(0, 1), default=agent_defaults.gamma)
    parser.add_argument("--epsilon-start", type=float_in(0, 1), default=agent_defaults.epsilon_start)
    parser.add_argument("--epsilon-end", type=float_in(0, 1), default=agent_defaults.epsilon_end, help="in (0, 1]")
    parser.add_argument(
        "--decay-episodes", type=int_in(1), default=agent_defaults.decay_episodes, help="default: 80%% of --episodes"
    )
    parser.add_argument(
        "--eval-episodes", type=int_in(0, 1000), default=defaults.eval_episodes, help="0: no evaluation"
    )
    parser.add_argument("--eval-epsilon", type=float_in(0, 1), default=defaults.eval_epsilon)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv: list[str] | None = None, prog: str = "python -m train.tabular") -> int:
    """``python -m train.tabular`` / ``mjlumen tabular``: every argument is checked before training starts."""
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if args.env not in ENV_IDS:
        parser.error(f"--env={args.env!r}: must be one of {', '.join(ENV_IDS)}")
    if args.evaluate is None and args.out is None:
        parser.error("--out is required to train (or pass --evaluate QTABLE)")
    try:
        config = TabularConfig(
            env_id=args.env,
            episodes=args.episodes,
            seed=args.seed,
            agent=QLearningConfig(
                alpha=args.alpha,
                gamma=args.gamma,
                epsilon_start=args.epsilon_start,
                epsilon_end=args.epsilon_end,
                decay_episodes=args.decay_episodes,
            ),
            eval_episodes=args.eval_episodes,
            eval_epsilon=args.eval_epsilon,
        )
        if args.evaluate is not None and not args.evaluate.is_file():
            raise ValueError(f"--evaluate={args.evaluate}: no such file")
        if args.out is not None:
            check_output_dir(args.out, "--out")
    except ValueError as error:
        parser.error(str(error))
    if args.evaluate is not None:
        return _evaluate_saved(args)
    command = shlex.join([*shlex.split(prog), *(sys.argv[1:] if argv is None else argv)])
    summary = train(config, args.out, progress=not args.no_progress, command=command)
    greedy, explore = summary["greedy"], summary["epsilon_greedy"]
    print(
        f"{config.env_id}: first success after {summary['episodes_to_first_success']} episodes, "
        f"training {summary['train_seconds']:.1f} s; evaluation over {config.eval_episodes} episodes: "
        f"greedy {greedy.get('success_rate', float('nan')):.0%}, "
        f"epsilon={config.eval_epsilon} {explore.get('success_rate', float('nan')):.0%}, "
        f"mean steps to goal {greedy.get('mean_steps_to_goal', float('nan')):.1f}, "
        f"peak wall force {1e3 * greedy.get('peak_wall_force', float('nan')):.0f} mN; wrote {args.out}"
    )
    return 0
