"""Frame cost of headless rendering: each view of a Bifurcation env and the tree envs, with the tree model's
primitive meshes (:data:`mjlumen.tree_model.RENDER_SLICES` / ``RENDER_STACKS``) and with MuJoCo's defaults.

For each env and view it resets with seed 0, steps the heuristic ``--steps`` steps (the chain in the
airways), then times ``--frames`` calls of ``env.render()`` after one untimed call (the context and its
meshes are made at the first) and prints the median [ms]. The "MuJoCo default meshes" column sets the
model's ``vis.quality.numslices`` / ``numstacks`` to 28 / 16 before the renderer is made. Headless OpenGL
here is software (EGL without a GPU): the cost is set by the triangles drawn, so a tree's overview, which
draws every wall capsule, costs more than the tip view. Times are wall-clock on a shared machine: compare
the columns of one run.

    python -m train.bench_render [--size 320] [--frames 15] [--steps 30] [--out results/bench_render.md]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym

import mjlumen  # noqa: F401  (sets MUJOCO_GL=egl when unset)
from mjlumen.policies import Heuristic
from train._report import run_with_report

ENVS = ("mjlumen/Bifurcation-A-v0", "mjlumen/Tree-Depth4-v0", "mjlumen/Tree-Depth8-v0")
VIEWS = ("top", "tip", "top+tip")
MUJOCO_DEFAULT_MESHES = (28, 16)
"""MuJoCo's default ``visual/quality`` numslices and numstacks."""


def frame_ms(env_id: str, view: str, size: int, frames: int, steps: int, meshes: tuple[int, int] | None) -> float:
    """Median time [ms] of ``env.render()`` for one view, after ``steps`` heuristic steps from seed 0."""
    env = gym.make(env_id, render_mode="rgb_array", width=size, height=size, camera_name=view)
    obs, _ = env.reset(seed=0)
    if meshes is not None:
        quality = env.unwrapped.physics.model.vis.quality
        quality.numslices, quality.numstacks = meshes
    policy = Heuristic(env)
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        if terminated or truncated:
            break
    env.render()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        env.render()
        times.append(time.perf_counter() - start)
    env.close()
    return 1e3 * statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=320, help="frame width and height [px] (top+tip: 2x wide)")
    parser.add_argument("--frames", type=int, default=15, help="timed frames per row")
    parser.add_argument("--steps", type=int, default=30, help="heuristic steps before timing")
    parser.add_argument("--out", type=Path, help="also write the report here (markdown)")
    args = parser.parse_args(argv)

    def run() -> None:
        print(f"median ms per `env.render()`, {args.size} px, {args.frames} frames after {args.steps} steps\n")
        print("| env | view | model's meshes | MuJoCo default meshes (28 slices, 16 stacks) |")
        print("|---|---|---:|---:|")
        for env_id in ENVS:
            for view in VIEWS:
                own = frame_ms(env_id, view, args.size, args.frames, args.steps, None)
                default = frame_ms(env_id, view, args.size, args.frames, args.steps, MUJOCO_DEFAULT_MESHES)
                print(f"| {env_id} | {view} | {own:.0f} | {default:.0f} |", flush=True)

    run_with_report(run, args.out, "train.bench_render", argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
