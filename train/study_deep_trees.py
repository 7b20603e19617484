"""Why the learners score 0% on the fixed depth-8 tree, measured; and the levers that move it (issue 12, §4).

Part 1, the diagnosis: the heuristic (:class:`mjlumen.policies.Heuristic`) and the levers' seed-0 policies, first
DQN trained as the benchmark trained its ``tree_depth8`` cells before the one-learn fix (merge ad77646; ``python -m
train.benchmark``: the ``mjlumen/Tree-Depth8-v0`` block of ``train/hyperparams/dqn.yml``, 100,000 env steps in 8
``learn`` calls of 12,500), roll out on ``mjlumen/Tree-Depth8-v0`` (the benchmark's evaluation seeds); per episode:
the bifurcations passed on the path, how it ended (success / wrong branch / left the lumen / truncated, and a
truncated one jammed, stopped or moving: :func:`truncation_mode`), whether the tip was stalled at the end (commanded
− measured insertion, tip travel per advance, progress per step over the last 20 steps), the last 20 actions, and
the reward terms summed, with the discounted return at γ 0.98. Then the reward terms per path airway along the
heuristic's episode, what stopping short is worth (:class:`StopShort`) against reaching the goal at γ 0.95, 0.98,
0.99, the observation entries (the range the depth-4 training trees show against the held-out depth-8 trees', and
how often an entry sits at its clamp bound), and the random-tree policies diagnosed on held-out depth-8 trees.

Part 2, the levers (:data:`LEVERS`), each trained with ``--seeds`` seeds and scored on the benchmark's evaluation
episodes: 50 episodes of ``Tree-Depth8-v0``, or for the random-tree levers (``mjlumen/Tree-v0``) the benchmark's
100 held-out depth-4 and depth-8 trees (:func:`~mjlumen.experiments.benchmark.config.heldout_trees`), below the
benchmark's own DQN and PPO cells (``--benchmark``). A lever is env keywords (the registered envs keep their
behaviour), hyperparameter overrides, the algorithm, or an observation wrapper of this module
(:class:`ClipObservation`). Training is chunked into 8 ``learn`` calls as the benchmark's was before the fix (SB3's
ε schedule is a fraction of each call's own ``total_timesteps``, so in 8 chunks DQN's ε reaches its floor after
0.108 × 12,500 = 1,350 steps, not 10,800: ``tests/test_study_deep_trees.py`` holds that behaviour of SB3).

    python -m train.study_deep_trees --levers baseline,wall1,ppo_wall1,ppo_wall1_g99,t_baseline,t_clip,t8_wall1 \
        --seeds 2 --out results/study_deep_trees.md     # 14 trainings of 3-7 min on a loaded core, 8 min of scoring
    python -m train.study_deep_trees --levers baseline,wall1 --seeds 1 --steps 20000 --runs runs/quick

Trained models are kept in ``--runs`` (``<lever>_s<seed>_<steps>.zip``) and loaded by later runs of the same
lever, seed and budget (delete them to retrain). Seeds are fixed (training seed = the lever's seed, evaluation
resets the benchmark's ``EVAL_SEED + k``); training on one CPU thread (``torch.set_num_threads(1)``) reproduced
the benchmark's (chunked) DQN cells 0 and 1 of ``tree_generalisation`` exactly here. One process, one core.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import mjlumen  # noqa: F401  (registers the envs)
from mjlumen.experiments.benchmark.config import EVAL_SEED, heldout_trees
from mjlumen.policies import Heuristic
from mjlumen.rollout import rollout
from mjlumen.tree_observation import TREE_INDEX, TREE_OBSERVATION
from train._report import run_with_report

DEPTH8 = "mjlumen/Tree-Depth8-v0"
RANDOM_TREES = "mjlumen/Tree-v0"
ACTION_LETTERS = "cwar"
"""Actions in the last-steps column: c bend CW, w bend CCW, a advance, r retract."""
STALL_FRACTION = 0.2
"""An advance that moves the tip less than this fraction of an advance step is a stall (the heuristic's rule)."""
LAST = 20
"""Steps at an episode's end that the stall columns and the action string look at."""


# -- part 1: what one episode shows ------------------------------------------------------------------------
@dataclass
class EpisodeDiagnosis:
    """What one episode shows (lengths in mm)."""

    passed: int
    """Bifurcations passed on the path (the deepest path airway the tip's projection reached)."""
    depth: int
    end: str
    """success / wrong_branch / escaped / truncated."""
    steps: int
    max_steps: int
    insertion_lag_mm: float
    """Commanded − measured insertion at the end [mm]: a stalled carriage lags its target."""
    stalled_advances: float
    """Fraction of the advances of the last ``LAST`` steps that moved the tip less than ``STALL_FRACTION`` step."""
    progress_mm_per_step: float
    """Decrease of the centerline distance to the goal per step over the last ``LAST`` steps [mm]."""
    last_actions: str
    terms: dict[str, float]
    discounted: float
    """Return discounted at the learner's gamma from the first step."""
    generation_end: float
    """Diameter [mm] of the airway the tip ended in."""
    heading_error_end: float
    """|tip heading − airway tangent| at the end [rad] (a jammed tip lies tilted across the airway)."""
    peak_force_mN: float = 0.0
    forces_mN: list[float] = field(default_factory=list, repr=False)
    rewards: list[float] = field(default_factory=list, repr=False)


def truncation_mode(episode: EpisodeDiagnosis) -> str:
    """What a truncated episode was doing over its last ``LAST`` steps: ``jammed`` (at least half of them advances,
    at least 80% of those stalled: pushing against a wall), ``stopped`` (no advance: bending in place), else
    ``moving``; the other episodes: their end."""
    if episode.end != "truncated":
        return episode.end
    advances = episode.last_actions.count("a")
    if advances >= len(episode.last_actions) / 2 and episode.stalled_advances >= 0.8:
        return "jammed"
    return "stopped" if advances == 0 else "moving"


def end_reason(info: dict[str, Any], truncated_at: int, steps: int) -> str:
    """How an episode ended, from its last info."""
    if info.get("is_success"):
        return "success"
    if info.get("wrong_branch"):
        return "wrong_branch"
    if info.get("escaped"):
        return "escaped"
    return "truncated" if steps >= truncated_at else "stopped"


def passed_bifurcations(segments: list[int], path: tuple[int, ...]) -> int:
    """Bifurcations passed on ``path``: the largest path index among the visited ``segments`` (off-path: none)."""
    index = {segment: k for k, segment in enumerate(path)}
    return max((index[s] for s in segments if s in index), default=0)


def discounted_return(rewards: list[float], gamma: float) -> float:
    """sum_t gamma^t r_t."""
    return float(sum(r * gamma**t for t, r in enumerate(rewards)))


def stall_fraction(tips: list[tuple[float, float]], actions: list[int], advance_step: float) -> float:
    """Fraction of the advances (action 2) in ``actions`` whose tip moved less than STALL_FRACTION × advance_step;
    ``tips[k]`` is the tip before action k and ``tips[k + 1]`` after it (NaN when there was no advance)."""
    moves = [math.dist(tips[k], tips[k + 1]) for k, a in enumerate(actions) if a == 2]
    return float(np.mean([m < STALL_FRACTION * advance_step for m in moves])) if moves else float("nan")


def diagnose(env: gym.Env, policy: Any, seeds: list[int], options: list | None = None, gamma: float = 0.98):
    """Roll ``policy`` out on ``env`` (one episode per seed and option) and diagnose every episode."""
    actions: list[int] = []
    tips: list[tuple[float, float]] = []
    act_of = policy if callable(policy) and not hasattr(policy, "predict") else None

    class Recorder:
        def __call__(self, observation):
            action = act_of(observation) if act_of else int(policy.predict(observation, deterministic=True)[0])
            actions.append(action)
            return action

        def reset(self):
            if hasattr(act_of, "reset"):
                act_of.reset()

    out = []
    task = env.unwrapped.task
    for k, seed in enumerate(seeds):
        actions.clear()
        record = rollout(env, Recorder(), [seed], options=None if options is None else [options[k]], keep_infos=True)
        record = record[0]
        infos = record.infos
        physics = env.unwrapped.physics
        lag = task.insertion - physics.measured_insertion()  # read before the reset of _start_tip below
        last_observation = task.observation(task.measure(physics))
        # the tip before each action: the start state's (a reset again with the same seed: deterministic), then
        # each step's
        tips = [_start_tip(env, seed, None if options is None else options[k])]
        tips += [tuple(i["tip_position"]) for i in infos]
        last = slice(max(0, len(actions) - LAST), len(actions))
        distances = [i["goal_distance"] for i in infos]
        before = infos[last.start - 1]["goal_distance"] if last.start > 0 else None
        window = distances[last]
        progress = ((before if before is not None else window[0]) - window[-1]) / len(window)
        terms = {name: sum(i[name] for i in infos) for name in infos[0] if name.startswith("reward_")}
        rewards = [sum(i[name] for name in terms) for i in infos]
        path = task.path
        last_info = infos[-1]
        out.append(
            EpisodeDiagnosis(
                passed=passed_bifurcations([i["segment"] for i in infos], path),
                depth=len(path) - 1,
                end=end_reason(last_info, task.max_steps, record.steps),
                steps=record.steps,
                max_steps=task.max_steps,
                insertion_lag_mm=1e3 * lag,
                stalled_advances=stall_fraction(tips[last.start : last.stop + 1], actions[last], task.advance_step),
                progress_mm_per_step=1e3 * progress,
                last_actions="".join(ACTION_LETTERS[a] for a in actions[last]),
                terms=terms,
                discounted=discounted_return(rewards, gamma),
                generation_end=1e3 * last_info["local_diameter"],
                heading_error_end=abs(float(last_observation[TREE_INDEX["heading_error"]])),
                peak_force_mN=1e3 * float(np.max(record.wall_forces)),
                forces_mN=list(1e3 * record.wall_forces),
                rewards=rewards,
            )
        )
    return out


def _start_tip(env: gym.Env, seed: int, option) -> tuple[float, float]:
    """The tip position of an episode's start state (a reset with the same seed and option: deterministic)."""
    _, info = env.reset(seed=seed, options=option)
    return tuple(info["tip_position"])


def summary_row(name: str, episodes: list[EpisodeDiagnosis]) -> str:
    """One markdown row summing up a policy's diagnosed episodes."""
    ends = Counter(e.end for e in episodes)
    modes = Counter(truncation_mode(e) for e in episodes)
    jammed = [e.heading_error_end for e in episodes if truncation_mode(e) == "jammed"]
    n = len(episodes)
    passed = Counter(e.passed for e in episodes)
    terms = {k: statistics.fmean(e.terms[k] for e in episodes) for k in episodes[0].terms}
    stalls = [e.stalled_advances for e in episodes if not math.isnan(e.stalled_advances)]
    return (
        f"| {name} | {n} | {ends['success']} / {ends['wrong_branch']} / {ends['escaped']} / {ends['truncated']} | "
        f"{modes['jammed']} / {modes['stopped']} / {modes['moving']} | "
        f"{(statistics.fmean(jammed) if jammed else float('nan')):.2f} | "
        f"{', '.join(f'{k}: {v}' for k, v in sorted(passed.items()))} | "
        f"{statistics.fmean(e.steps for e in episodes):.0f} / {episodes[0].max_steps} | "
        f"{statistics.fmean(e.generation_end for e in episodes):.2f} | "
        f"{statistics.fmean(e.insertion_lag_mm for e in episodes):.2f} | "
        f"{(statistics.fmean(stalls) if stalls else float('nan')):.2f} | "
        f"{statistics.fmean(e.progress_mm_per_step for e in episodes):.3f} | "
        f"{statistics.fmean(statistics.fmean(e.forces_mN) for e in episodes):.0f} / "
        f"{statistics.fmean(e.peak_force_mN for e in episodes):.0f} | "
        f"{terms['reward_progress']:.2f} / {terms['reward_step']:.2f} / {terms['reward_goal']:.1f} / "
        f"{terms['reward_wall_force']:.2f} | {statistics.fmean(sum(e.terms.values()) for e in episodes):.2f} | "
        f"{statistics.fmean(e.discounted for e in episodes):.2f} | {episodes[0].last_actions} |"
    )


SUMMARY_HEAD = (
    "| policy | episodes | success / wrong branch / left lumen / truncated | truncated: jammed / stopped / moving | "
    "jammed: tip heading error at the end [rad] | bifurcations passed (of the path's): "
    "episodes | steps / limit | airway at the end [mm] | insertion lag at the end [mm] | stalled advances, last 20 "
    "steps | progress per step, last 20 [mm] | wall force mean / peak [mN] | reward progress / step / goal / wall "
    "force (sums) | return | discounted return (γ 0.98) | last 20 actions (episode 1; c CW, w CCW, a advance) |\n"
    "|---|---:|---|---|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---|"
)


def reward_per_airway(env: gym.Env, seed: int) -> str:
    """The heuristic's episode on ``env``: steps, reward terms and wall force per path airway the tip was in."""
    episode = rollout(env, Heuristic(env), [seed], keep_infos=True)[0]
    task = env.unwrapped.task
    rows = ["| path airway (bifurcations passed) | diameter [mm] | steps | reward progress | reward step | reward wall "
            "force | sum | wall force mean / max [mN] |", "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    index = {segment: k for k, segment in enumerate(task.path)}
    by: dict[int, list[dict]] = {}
    for info in episode.infos:
        by.setdefault(index.get(info["segment"], -1), []).append(info)
    for k in sorted(by):
        infos = by[k]
        progress = sum(i["reward_progress"] for i in infos)
        step = sum(i["reward_step"] for i in infos)
        wall = sum(i["reward_wall_force"] for i in infos)
        forces = [1e3 * i["peak_wall_force"] for i in infos]
        total = progress + step + wall + sum(i["reward_goal"] for i in infos)
        rows.append(
            f"| {k} | {1e3 * infos[0]['local_diameter']:.2f} | {len(infos)} | {progress:.2f} | {step:.2f} | "
            f"{wall:.2f} | {total:.2f} | {statistics.fmean(forces):.0f} / {max(forces):.0f} |"
        )
    return "\n".join(rows)


class StopShort:
    """The heuristic until the tip has passed ``passed`` bifurcations of the path, then it only bends (CW, CCW in
    turn: it never advances again) until the episode ends: what stopping short is worth under the env's reward."""

    def __init__(self, env: gym.Env, passed: int) -> None:
        self.heuristic, self.task, self.passed = Heuristic(env), env.unwrapped.task, passed
        self.reset()

    def reset(self) -> None:
        self.heuristic.reset()
        self.stopped, self.flip = False, 0

    def __call__(self, observation: np.ndarray) -> int:
        task = self.task
        x, y = (float(v) * task.path_length for v in observation[:2])
        segment = task.tree.project((x, y)).segment
        if segment in task.path and task.path.index(segment) >= self.passed:
            self.stopped = True
        if not self.stopped:
            return self.heuristic(observation)
        self.flip ^= 1
        return self.flip  # 1 CCW, 0 CW: the bend returns where it was every other step


def stop_short_table(env: gym.Env, seed: int, gammas: tuple[float, ...] = (0.95, 0.98, 0.99)) -> str:
    """Return and discounted returns (PPO's gamma 0.95, DQN's and the tabular agent's 0.98, 0.99) of :class:`StopShort`
    for every stop point, against the heuristic's."""
    rows = ["| policy | ends | steps | reward progress / step / goal / wall force | return | "
            + " | ".join(f"discounted return (γ {g:g})" for g in gammas) + " |",
            "|---|---|---:|---|---:|" + "---:|" * len(gammas)]
    env.reset(seed=seed)
    depth = len(env.unwrapped.task.path) - 1
    for passed in [*range(depth), None]:
        policy = Heuristic(env) if passed is None else StopShort(env, passed)
        e = diagnose(env, policy, [seed])[0]
        t = e.terms
        name = "heuristic (to the goal)" if passed is None else f"stop after {passed} bifurcations"
        rows.append(
            f"| {name} | {e.end} | {e.steps} | {t['reward_progress']:.2f} / {t['reward_step']:.2f} / "
            f"{t['reward_goal']:.1f} / {t['reward_wall_force']:.2f} | {sum(t.values()):.2f} | "
            + " | ".join(f"{discounted_return(e.rewards, g):.2f}" for g in gammas) + " |"
        )
    return "\n".join(rows)


def observation_coverage(train_trees: int, test_trees: int) -> str:
    """Per entry: its range over the heuristic's episodes in ``train_trees`` depth-4 trees of ``Tree-v0`` (seeded
    draws, as training sees) against the held-out depth-8 trees', the share of depth-8 steps outside the depth-4
    range, and the share of depth-8 steps at a clamp bound."""
    def observations(env, options, seeds):
        obs = []
        for k, seed in enumerate(seeds):
            observation, _ = env.reset(seed=seed, options=None if options is None else options[k])
            policy = Heuristic(env)
            while True:
                obs.append(observation)
                observation, _, terminated, truncated, _ = env.step(policy(observation))
                if terminated or truncated:
                    obs.append(observation)
                    break
        return np.array(obs)

    env4 = gym.make(RANDOM_TREES)
    a = observations(env4, None, list(range(train_trees)))
    env8 = gym.make(RANDOM_TREES, depth=8)
    task = env8.unwrapped.task
    trees = heldout_trees(test_trees, task.depth, task.start_generation, task.robot)
    b = observations(env8, [{"tree": t} for t in trees], [EVAL_SEED + k for k in range(len(trees))])
    low, high = np.array(task.observation_low), np.array(task.observation_high)
    rows = ["| entry | unit | depth 4 (training) min … max | held-out depth 8 min … max | depth-8 steps outside the "
            "depth-4 range | depth-8 steps at a clamp bound |", "|---|---|---|---|---:|---:|"]
    for j, entry in enumerate(TREE_OBSERVATION):
        if entry.name in ("on_path", "on_target", "off_path", "next_turn"):
            continue  # one-hot or ±1 by definition
        lo, hi = a[:, j].min(), a[:, j].max()
        outside = np.mean((b[:, j] < lo - 1e-6) | (b[:, j] > hi + 1e-6))
        clamped = np.mean((b[:, j] <= low[j]) | (b[:, j] >= high[j]))
        rows.append(
            f"| {entry.name} | {entry.unit} | {lo:.2f} … {hi:.2f} | {b[:, j].min():.2f} … {b[:, j].max():.2f} | "
            f"{100 * outside:.0f}% | {100 * clamped:.0f}% |"
        )
    return "\n".join(rows) + f"\n\n({len(a)} depth-4 steps, {len(b)} depth-8 steps.)"


# -- part 2: the levers ------------------------------------------------------------------------------------
class ClipObservation(gym.ObservationWrapper):
    """Observation levers for depth transfer: ``bifurcations_left`` clipped to at most ``max_left`` (what depth-4
    training shows near the target stays as it is; 5-6 left reads as ``max_left``), and ``clearance`` clipped to at
    least ``min_clearance`` (None: unclipped)."""

    def __init__(self, env: gym.Env, max_left: float | None = None, min_clearance: float | None = None) -> None:
        super().__init__(env)
        self.max_left, self.min_clearance = max_left, min_clearance

    def observation(self, observation: np.ndarray) -> np.ndarray:
        observation = observation.copy()
        if self.max_left is not None:
            j = TREE_INDEX["bifurcations_left"]
            observation[j] = min(observation[j], self.max_left)
        if self.min_clearance is not None:
            j = TREE_INDEX["clearance"]
            observation[j] = max(observation[j], self.min_clearance)
        return observation


@dataclass(frozen=True)
class Lever:
    """One training setup: the env it trains on, env keywords (training and evaluation), hyperparameter
    overrides, the number of ``learn`` calls, and an observation wrapper's arguments."""

    name: str
    env_id: str
    meaning: str
    env_kwargs: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)
    chunks: int = 8
    clip: dict = field(default_factory=dict)
    algo: str = "dqn"


LEVERS = {
    lever.name: lever
    for lever in (
        Lever("baseline", DEPTH8, "the benchmark's cell: dqn.yml, 8 learn calls"),
        Lever("wall1", DEPTH8, "wall_force_weight 10 → 1 /N", env_kwargs={"wall_force_weight": 1.0}),
        Lever("ppo_wall1", DEPTH8, "PPO, wall_force_weight 10 → 1 /N", {"wall_force_weight": 1.0}, algo="ppo"),
        Lever(
            "ppo_wall1_g99",
            DEPTH8,
            "PPO, wall_force_weight 1 and gamma 0.95 → 0.99",
            {"wall_force_weight": 1.0},
            {"gamma": 0.99},
            algo="ppo",
        ),
        Lever("t_baseline", RANDOM_TREES, "transfer: the benchmark's tree_generalisation cell"),
        Lever("t_clip", RANDOM_TREES, "transfer: bifurcations_left clipped to ≤ 2", clip={"max_left": 2}),
        Lever(
            "t8_wall1",
            RANDOM_TREES,
            "not transfer: random depth-8 trees, wall_force_weight 1",
            {"depth": 8, "wall_force_weight": 1.0},
        ),
    )
}
"""The levers by name (``t_`` ones train on random depth-4 trees, ``t8_`` on random depth-8 trees; both are scored
on held-out depth-4 and depth-8 trees)."""


def make_env(lever: Lever, **kwargs: Any) -> gym.Env:
    """The lever's env (``kwargs`` override its env keywords), wrapped if the lever clips the observation."""
    env = gym.make(lever.env_id, **{**lever.env_kwargs, **kwargs})
    return ClipObservation(env, **lever.clip) if lever.clip else env


def train(lever: Lever, seed: int, steps: int, runs: Path):
    """The lever's model (DQN or PPO) for ``seed`` and ``steps`` (loaded from ``runs`` if trained before)."""
    import torch
    from stable_baselines3 import DQN, PPO

    from mjlumen.experiments.deep import load_hyperparams, make_model

    torch.set_num_threads(1)
    path = runs / f"{lever.name}_s{seed}_{steps}.zip"
    if path.exists():
        return {"dqn": DQN, "ppo": PPO}[lever.algo].load(path, device="cpu")
    params = {**load_hyperparams(lever.algo, lever.env_id), **lever.overrides, "device": "cpu"}
    model = make_model(lever.algo, lambda: make_env(lever), seed, params, None)
    chunk, done = max(1, steps // lever.chunks), 0
    while done < steps:  # as the benchmark's runner trained before the one-learn fix (merge ad77646)
        step = min(chunk, steps - done)
        model.learn(total_timesteps=step, reset_num_timesteps=done == 0)
        done += step
    runs.mkdir(parents=True, exist_ok=True)
    model.save(path)
    return model


def score(lever: Lever, model, episodes: int, heldout: int) -> dict[str, float]:
    """Success of ``model``: on the fixed tree (``episodes`` evaluation seeds) or, for a transfer lever, on the
    first ``heldout`` held-out trees of depth 4 and 8."""
    from mjlumen.experiments.benchmark.config import heldout_trees as held

    def rate(env, options):
        seeds = [EVAL_SEED + k for k in range(len(options) if options else episodes)]
        records = rollout(env, model, seeds, options=options)
        return float(np.mean([r.success for r in records]))

    if lever.env_id == DEPTH8:
        return {"depth8": rate(make_env(lever), None)}
    out = {}
    for depth in (4, 8):
        env = make_env(lever, depth=depth)
        task = env.unwrapped.task
        trees = held(heldout, task.depth, task.start_generation, task.robot)
        out[f"heldout{depth}"] = rate(env, [{"tree": t} for t in trees])
    return out


WHERE = {"depth8": "fixed depth-8 tree", "heldout4": "held-out depth-4", "heldout8": "held-out depth-8"}
"""What a score key measures."""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--levers", default=",".join(LEVERS), help=f"comma-separated, of {', '.join(LEVERS)}")
    parser.add_argument("--seeds", type=int, default=2, help="training seeds 0 … N-1 per lever (default 2)")
    parser.add_argument("--steps", type=int, default=100_000, help="env steps per training run (default 100,000)")
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes on the fixed tree (default 50)")
    parser.add_argument("--heldout", type=int, default=100, help="held-out trees per depth for transfer (default 100)")
    parser.add_argument("--diagnose-episodes", type=int, default=10, help="episodes per policy in part 1 (default 10)")
    parser.add_argument("--coverage-trees", type=int, default=30, help="trees per depth of the coverage table")
    parser.add_argument("--runs", type=Path, default=Path("runs/study_deep_trees"), help="trained models kept here")
    parser.add_argument("--benchmark", type=Path, default=Path("results/trees/benchmark.csv"),
                        help="the benchmark's CSV whose dqn/ppo rows head the lever table")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--out", type=Path, default=None, help="also write the report here (markdown)")
    args = parser.parse_args(argv)
    names = [n for n in args.levers.split(",") if n]
    unknown = [n for n in names if n not in LEVERS]
    if unknown:
        parser.error(f"--levers: unknown {unknown}; allowed: {', '.join(LEVERS)}")
    for name in ("seeds", "steps", "episodes", "heldout", "diagnose_episodes", "coverage_trees"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}={getattr(args, name)}: must be at least 1")
    run_with_report(lambda: report(args, names), args.out, "train.study_deep_trees", argv)


def benchmark_rows(csv: Path) -> str:
    """The benchmark's own cells for the tasks the levers move (``csv``: results/trees/benchmark.csv), as lever rows."""
    import csv as csv_module

    if not csv.is_file():
        return f"(no {csv}: the benchmark's rows left out)"
    tasks = {"tree_depth8": "fixed depth-8 tree", "tree_generalisation": "held-out depth-4",
             "tree_heldout8": "held-out depth-8"}
    rows = []
    with csv.open() as file:
        table = list(csv_module.DictReader(file))
    for agent in ("dqn", "ppo"):
        for task, where in tasks.items():
            cells = sorted((int(r["seed"]), float(r["success_rate"])) for r in table
                           if r["agent"] == agent and r["task"] == task)
            if cells:
                values = [v for _, v in cells]
                rows.append(
                    f"| benchmark {agent} | {csv} (`python -m train.benchmark`) | {where} | {len(values)} | "
                    f"{' / '.join(f'{100 * v:.0f}%' for v in values)} | {100 * statistics.fmean(values):.0f}% |"
                )
    return "\n".join(rows)


def report(args: argparse.Namespace, names: list[str]) -> None:
    from tqdm import tqdm

    diagnosed = [n for n in ("baseline", "wall1", "ppo_wall1", "ppo_wall1_g99") if n in names]
    transferred = [n for n in ("t_baseline", "t_clip", "t8_wall1") if n in names]
    bar = tqdm(total=len(names) * args.seeds + 3, desc="study_deep_trees", unit="job", disable=args.no_progress)
    seeds = [EVAL_SEED + k for k in range(args.diagnose_episodes)]
    print("# Why the learners stop on the deep trees (issue 12 §4)\n")
    print(f"Budget {args.steps} env steps per training run, seeds 0 … {args.seeds - 1} per lever; the machine was "
          "loaded (2 cores shared with a benchmark), which changes wall-clock only.\n")
    print(f"## 1. Diagnosis on `{DEPTH8}` ({args.diagnose_episodes} evaluation episodes each)\n")
    env = gym.make(DEPTH8)
    rows = [summary_row("heuristic", diagnose(env, Heuristic(env), seeds))]
    for name in diagnosed:
        lever = LEVERS[name]
        model = train(lever, 0, args.steps, args.runs)
        label = f"{lever.algo.upper()} `{name}` seed 0 ({lever.meaning})"
        rows.append(summary_row(label, diagnose(make_env(lever), model, seeds)))
    bar.update()
    print(SUMMARY_HEAD)
    print("\n".join(rows))
    print(f"\n### Reward terms per path airway, the heuristic's episode (seed {EVAL_SEED})\n")
    print(reward_per_airway(gym.make(DEPTH8), EVAL_SEED))
    for kwargs in ({}, LEVERS["wall1"].env_kwargs):
        what = ", ".join(f"{k}={v:g}" for k, v in kwargs.items()) or "the registered reward"
        print(f"\n### What stopping short is worth ({what}; seed {EVAL_SEED})\n")
        print(stop_short_table(gym.make(DEPTH8, **kwargs), EVAL_SEED))
    print(f"\n### Observation coverage: depth-4 training trees vs held-out depth-8 trees (heuristic's episodes, "
          f"{args.coverage_trees} trees each)\n")
    print(observation_coverage(args.coverage_trees, args.coverage_trees))
    bar.update()
    if transferred:
        env8 = gym.make(RANDOM_TREES, depth=8)
        task = env8.unwrapped.task
        trees = heldout_trees(args.diagnose_episodes * 3, task.depth, task.start_generation, task.robot)
        opts = [{"tree": t} for t in trees]
        tseeds = [EVAL_SEED + k for k in range(len(trees))]
        print(f"\n### Random-tree policies on held-out depth-8 trees (the first {len(trees)})\n")
        print(SUMMARY_HEAD)
        print(summary_row("heuristic", diagnose(env8, Heuristic(env8), tseeds, opts)))
        for name in transferred:
            lever = LEVERS[name]
            model = train(lever, 0, args.steps, args.runs)
            label = f"{lever.algo.upper()} `{name}` seed 0 ({lever.meaning})"
            print(summary_row(label, diagnose(make_env(lever, depth=8), model, tseeds, opts)))
    bar.update()
    print(f"\n## 2. Levers ({args.episodes} evaluation episodes on the fixed tree, {args.heldout} held-out trees "
          "per depth)\n")
    print("| lever | what | scored on | seeds | success per seed | mean |")
    print("|---|---|---|---:|---|---:|")
    print(benchmark_rows(args.benchmark))
    for name in names:
        lever = LEVERS[name]
        scores = []
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            model = train(lever, seed, args.steps, args.runs)
            scores.append(score(lever, model, args.episodes, args.heldout))
            bar.set_postfix_str(f"{name} s{seed} {time.perf_counter() - t0:.0f}s")
            bar.update()
        for key in scores[0]:
            values = [s[key] for s in scores]
            print(f"| `{name}` ({lever.algo}) | {lever.meaning} | {WHERE[key]} | {len(values)} | "
                  f"{' / '.join(f'{100 * v:.0f}%' for v in values)} | {100 * statistics.fmean(values):.0f}% |")
    bar.close()


if __name__ == "__main__":
    main()
