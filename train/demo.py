"""The demo: setup A, the geometric heuristic, a per-step table of the mechanics, one rendered frame.

    python -m train.demo [--setup A] [--out runs/demo] [--steps 60]

Prints, for every step, the action, the tip position [mm], the substeps MuJoCo needed to settle, the
joint and wall energies [µJ] and the peak wall force [mN]; writes ``frame.png`` (the last state, top
camera) and ``steps.csv`` (the same table) to the output folder.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import mediapy

import mjlumen
from mjlumen.policies import Heuristic

ACTION_NAMES = {0: "bend CW", 1: "bend CCW", 2: "advance", 3: "retract"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setup", default="A", choices=sorted(mjlumen.SETUPS))
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--steps", type=int, default=60, help="largest number of steps")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frame", type=Path, help="also write the final frame here (e.g. docs/demo_frame.png)")
    args = parser.parse_args(argv)

    env = gym.make(f"mjlumen/Bifurcation-{args.setup}-v0", render_mode="rgb_array")
    policy = Heuristic(env)
    obs, info = env.reset(seed=args.seed)
    header = [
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
    rows = []
    print(f"mjlumen {mjlumen.__version__}: setup {args.setup} {env.unwrapped.lumen.params}")
    print(
        f"{'step':>4} {'action':>8} {'tip x mm':>8} {'tip y mm':>8} {'segment':>7} {'subst':>5} "
        f"{'E_joint µJ':>10} {'E_wall µJ':>9} {'F_peak mN':>9} {'reward':>7}"
    )
    start = time.perf_counter()
    for step in range(1, args.steps + 1):
        action = policy(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        x, y = 1e3 * info["tip_position"]
        row = [
            step,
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
            f"{step:>4} {row[1]:>8} {row[2]:>8} {row[3]:>8} {row[4]:>7} {row[5]:>5} {row[7]:>10} "
            f"{row[8]:>9} {row[9]:>9} {row[10]:>7}"
        )
        if terminated or truncated:
            break
    elapsed = time.perf_counter() - start

    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "steps.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(header)
        writer.writerows(rows)
    frame = env.render()
    mediapy.write_image(args.out / "frame.png", frame)
    if args.frame:
        args.frame.parent.mkdir(parents=True, exist_ok=True)
        mediapy.write_image(args.frame, frame)
    outcome = "reached the goal" if info["is_success"] else "did not reach the goal"
    print(
        f"\nthe heuristic {outcome} in {len(rows)} steps ({elapsed:.2f} s); "
        f"wrote {args.out / 'frame.png'} and {args.out / 'steps.csv'}"
    )
    env.close()
    return 0 if info["is_success"] else 1


if __name__ == "__main__":
    sys.exit(main())
