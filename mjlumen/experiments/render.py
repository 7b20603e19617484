"""Render a policy's rollout to MP4 (and a snapshot strip), headless.

    mjlumen render --env mjlumen/Bifurcation-B-v0 --policy heuristic --out rollout.mp4 --snapshots snaps.png
    mjlumen render --env mjlumen/Bifurcation-A-v0 --policy runs/tabular_A/qtable.npz --out a.mp4 --episodes 3
    mjlumen render --env mjlumen/Tree-Depth4-v0 --policy heuristic --camera top+tip --out tree.mp4

``--policy`` is ``heuristic``, ``random`` or the path of a saved Q-table (``qtable.npz``, which must fit the
env: it was trained on it, same actions). ``--env`` is a Bifurcation or a tree id. The video shows the
``--camera`` view (``top``, the whole lumen or tree; ``tip``, following the tip, zoomed to the local diameter;
``top+tip``, the two side by side; ``oblique``) at ``--size`` pixels (``top+tip``: twice as wide).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym

import mjlumen
from mjlumen.experiments.arguments import check_output_file, int_in
from mjlumen.experiments.policy_spec import check_policy, make_policy
from mjlumen.render import CAMERAS, record_rollout, snapshot_strip

MAX_FPS = 240


def _probe_rendering(env: gym.Env, seed: int) -> None:
    """Draw one frame before the rollout: no OpenGL context (e.g. MUJOCO_GL=glfw without a display) is then a
    one-line error up front, not a traceback (the rollout resets with the same seed, so nothing changes)."""
    env.reset(seed=seed)
    try:
        env.render()
    except RuntimeError as error:
        raise ValueError(str(error)) from None


def _parser(prog: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="mjlumen/Bifurcation-A-v0", help="registered env id")
    parser.add_argument("--policy", default="heuristic", help="heuristic | random | path to qtable.npz")
    parser.add_argument("--out", type=Path, required=True, help="the MP4 to write")
    parser.add_argument("--snapshots", type=Path, help="also write a snapshot strip (PNG) of the first episode")
    parser.add_argument("--seed", type=int_in(0), default=0, help="reset seed of the first episode (>= 0)")
    parser.add_argument("--episodes", type=int_in(1, 1000), default=1)
    parser.add_argument("--size", type=int_in(16, 1280), default=480, help="frame width and height [px]")
    parser.add_argument(
        "--camera", choices=CAMERAS, default="top", help="view: whole lumen/tree, oblique, tip-following, top+tip"
    )
    parser.add_argument("--fps", type=int_in(1, MAX_FPS), default=10, help="frames per second of the MP4")
    return parser


def main(argv: list[str] | None = None, prog: str = "mjlumen render") -> int:
    """``mjlumen render``: every argument is checked before the env is built."""
    parser = _parser(prog)
    args = parser.parse_args(argv)
    env_ids = mjlumen.ALL_ENV_IDS
    if args.env not in env_ids:
        parser.error(f"--env={args.env!r}: must be one of {', '.join(env_ids)}")
    try:
        check_policy(args.policy)
        check_output_file(args.out, "--out", suffixes=(".mp4",))
        if args.snapshots is not None:
            check_output_file(args.snapshots, "--snapshots", suffixes=(".png",))
    except ValueError as error:
        parser.error(str(error))
    try:
        env = gym.make(
            args.env, render_mode="rgb_array", width=args.size, height=args.size, camera_name=args.camera
        )
        _probe_rendering(env, args.seed)
        policy = make_policy(args.policy, env, args.seed)
        result = record_rollout(env, policy, args.out, fps=args.fps, seed=args.seed, episodes=args.episodes)
        if args.snapshots is not None:
            frames = result["first_episode_frames"]
            snapshot_strip(frames, args.snapshots, k=min(5, len(frames)), title=f"{args.env}, {args.policy}")
    except (FileNotFoundError, ValueError, PermissionError) as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        return 2
    outcome = ", ".join(
        f"{'success' if s else 'failure'} in {n} steps" for s, n in zip(result["success"], result["steps"], strict=True)
    )
    print(f"wrote {args.out} ({result['frames']} frames): {outcome}")
    return 0
