"""The demo (``make demo``): train tabular Q-learning on setup A, evaluate it, and show it.

    python -m train.demo [--setup A] [--episodes 400] [--out runs/demo] [--docs docs]

1. the mechanics: the geometric heuristic on the setup, a per-step table of the tip position [mm], the
   substeps MuJoCo needed to settle, the joint and wall energies [µJ] and the peak wall force [mN];
2. tabular Q-learning trained for ``--episodes`` episodes (a progress bar), then evaluated greedy and
   epsilon-greedy over 50 episodes with start-state noise;
3. its greedy rollout rendered headless to ``rollout.mp4`` and ``snapshots.png``;
4. the heuristic through the fixed depth-4 airway tree (``--tree``), rendered headless with the overview
   of the whole tree and the view that follows the tip side by side (``camera_name="top+tip"``) to
   ``tree_rollout.mp4`` and ``tree_snapshots.png``.

Writes to ``--out``: ``steps.csv`` (the table), ``qtable.npz``, ``metrics.csv``, ``learning_curve.png``,
``eval.json``, ``config.json``, ``rollout.mp4``, ``snapshots.png``, ``tree_rollout.mp4``,
``tree_snapshots.png``. With ``--docs``, also copies the learning curve and both snapshot strips there (the
figures of the README and docs/rendering.md).
"""

from __future__ import annotations

import argparse
import csv
import shlex
import shutil
import sys
import time
from pathlib import Path

import gymnasium as gym

import mjlumen  # sets MUJOCO_GL=egl when unset, before MuJoCo loads
from mjlumen.agents.tabular import QLearningAgent
from mjlumen.experiments import tabular
from mjlumen.policies import Heuristic
from mjlumen.render import record_rollout, snapshot_strip

ACTION_NAMES = {0: "bend CW", 1: "bend CCW", 2: "advance", 3: "retract"}


def mechanics_table(env_id: str, out: Path, seed: int) -> None:
    """The heuristic on the setup, one printed row per step; also written to steps.csv."""
    env = gym.make(env_id)
    policy = Heuristic(env)
    obs, info = env.reset(seed=seed)
    rows = []
    print(
        f"{'step':>4} {'action':>8} {'tip x mm':>8} {'tip y mm':>8} {'segment':>7} {'subst':>5} "
        f"{'E_joint µJ':>10} {'E_wall µJ':>9} {'F_peak mN':>9} {'reward':>7}"
    )
    while True:
        action = policy(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        x, y = 1e3 * info["tip_position"]
        row = [
            len(rows) + 1,
            ACTION_NAMES[action],
            f"{x:.2f}",
            f"{y:.2f}",
            info["segment"],
            info["substeps"],
            info["settled"],
            f"{1e6 * info['energy_joint']:.2f}",
            f"{1e6 * info['energy_wall']:.3f}",
            f"{1e3 * info['peak_wall_force']:.2f}",
            f"{reward:.3f}",
        ]
        rows.append(row)
        print(
            f"{row[0]:>4} {row[1]:>8} {row[2]:>8} {row[3]:>8} {row[4]:>7} {row[5]:>5} {row[7]:>10} "
            f"{row[8]:>9} {row[9]:>9} {row[10]:>7}"
        )
        if terminated or truncated:
            break
    with open(out / "steps.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(
            [
                "step",
                "action",
                "tip_x_mm",
                "tip_y_mm",
                "segment",
                "substeps",
                "settled",
                "energy_joint_uJ",
                "energy_wall_uJ",
                "peak_force_mN",
                "reward",
            ]
        )
        writer.writerows(rows)
    outcome = "reached the goal" if info["is_success"] else "did not reach the goal"
    print(f"the heuristic {outcome} in {len(rows)} steps\n")


TREE_VIEW_SIZE = 320
"""Height [px] of the tree rollout's frames (each of its two views is this square: the MP4 is 640 x 320)."""


def tree_rollout(env_id: str, out: Path, seed: int) -> dict:
    """The heuristic through a tree, overview and tip view side by side: tree_rollout.mp4, tree_snapshots.png."""
    env = gym.make(
        env_id, render_mode="rgb_array", width=TREE_VIEW_SIZE, height=TREE_VIEW_SIZE, camera_name="top+tip"
    )
    video = record_rollout(env, Heuristic(env), out / "tree_rollout.mp4", seed=seed)
    snapshot_strip(
        video["first_episode_frames"],
        out / "tree_snapshots.png",
        k=4,
        title=f"the heuristic, {env_id}: the whole tree and the view that follows the tip",
    )
    env.close()
    return video


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setup", default="A", choices=sorted(mjlumen.SETUPS))
    parser.add_argument("--episodes", type=int, default=400, help="tabular training episodes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--docs", type=Path, help="also copy learning_curve.png and the snapshot strips here")
    parser.add_argument(
        "--tree",
        default="mjlumen/Tree-Depth4-v0",
        choices=(*mjlumen.TREE_ENV_IDS, *mjlumen.TREE_V1_ENV_IDS),
        help="the tree env rendered last",
    )
    args = parser.parse_args(argv)
    env_id = f"mjlumen/Bifurcation-{args.setup}-v0"
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    print(f"mjlumen {mjlumen.__version__}: {env_id}, {mjlumen.SETUPS[args.setup]}\n")
    mechanics_table(env_id, args.out, args.seed)

    config = tabular.TabularConfig(env_id=env_id, episodes=args.episodes, seed=args.seed)
    command = shlex.join(["python", "-m", "train.demo", *(sys.argv[1:] if argv is None else argv)])
    summary = tabular.train(config, args.out, progress=True, command=command)

    # The video starts from an evaluation start, never seen in training.
    env = gym.make(env_id, render_mode="rgb_array")
    agent = QLearningAgent.load(args.out / "qtable.npz", env=env, seed=args.seed)
    seed = tabular.BASELINE_SEED_OFFSET
    video = record_rollout(env, agent, args.out / "rollout.mp4", seed=seed)
    snapshot_strip(
        video["first_episode_frames"],
        args.out / "snapshots.png",
        k=5,
        title=f"tabular Q-learning, {env_id}, greedy, an evaluation start",
    )
    tree_start = time.perf_counter()
    tree = tree_rollout(args.tree, args.out, args.seed)
    tree_seconds = time.perf_counter() - tree_start
    if args.docs:
        args.docs.mkdir(parents=True, exist_ok=True)
        shutil.copy(args.out / "snapshots.png", args.docs / "snapshots.png")
        shutil.copy(args.out / "learning_curve.png", args.docs / "learning_curve.png")
        shutil.copy(args.out / "tree_snapshots.png", args.docs / "tree_snapshots.png")

    greedy, explore = summary["greedy"], summary["epsilon_greedy"]
    print(
        f"\ntabular Q-learning on {env_id}: {config.episodes} episodes in {summary['train_seconds']:.0f} s, "
        f"first success after {summary['episodes_to_first_success']} episodes\n"
        f"  success after learning over {config.eval_episodes} noisy starts: greedy {greedy['success_rate']:.0%}, "
        f"epsilon-greedy (ε={config.eval_epsilon}) {explore['success_rate']:.0%}\n"
        f"  mean steps to goal {greedy['mean_steps_to_goal']:.1f}; peak wall force per step, mean "
        f"{1e3 * greedy['mean_peak_wall_force']:.1f} mN, largest {1e3 * greedy['peak_wall_force']:.0f} mN\n"
        f"  rollout: {'success' if video['success'][0] else 'failure'} in {video['steps'][0]} steps\n"
        f"the heuristic on {args.tree}: {'success' if tree['success'][0] else 'failure'} in {tree['steps'][0]} "
        f"steps (rendered in {tree_seconds:.1f} s)\n"
        f"  files in {args.out}/: qtable.npz, metrics.csv, learning_curve.png, eval.json, config.json, "
        f"steps.csv, rollout.mp4, snapshots.png, tree_rollout.mp4, tree_snapshots.png  "
        f"({time.perf_counter() - start:.0f} s in all)"
    )
    return 0 if greedy["success_rate"] > 0.5 and tree["success"][0] else 1


if __name__ == "__main__":
    sys.exit(main())
