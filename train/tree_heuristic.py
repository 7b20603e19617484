"""The heuristic through airway trees: its success per depth, on seeded random trees.

For every depth, the heuristic (:class:`mjlumen.policies.Heuristic`, pure pursuit along the planned path) runs one
episode in each tree the ``mjlumen/Tree-v0`` env simulates for depth d and seed s (:func:`mjlumen.tree_env.sheath_tree`:
the sheath design, the default robot and arguments; ``--full-chain``: the full-length design, ``TreeParams(depth=d,
seed=s)`` from generation 2 with the 60-link ``TreeRobotParams()``; ``--graded``: that with the graded 31-link
chain) for the first ``trees`` seeds s whose tree the envs would draw (:func:`mjlumen.tree_task.reachable`;
``--all``: every seed), and the table gives how the episodes ended, their length and cost, and the failed seeds.

    python -m train.tree_heuristic --out results/tree_heuristic.md            # depths 1-8, 100 trees each
    python -m train.tree_heuristic --all --out results/tree_heuristic_all.md   # without the reach rule
    python -m train.tree_heuristic --depths 2 4 --trees 10                      # a quick look
    python -m train.tree_heuristic --trees 0 --figure docs/tree_envs.png        # the fixed trees, reached
    python -m train.tree_heuristic --graded --depths 8 --out results/tree_heuristic_graded.md
    python -m train.tree_heuristic --depths 4 8 --trees 30 --out results/tree_heuristic_sheath.md
    python -m train.tree_heuristic --full-chain --depths 4 8 --trees 30 --out results/tree_heuristic_full.md
    python -m train.tree_heuristic --depths 8 --recovery cap --stall 0.02     # another stall rule (Heuristic)
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium as gym

import mjlumen
from mjlumen.policies import Heuristic
from mjlumen.robot import TreeRobotParams
from mjlumen.tree import TreeParams, generate
from mjlumen.tree_env import sheath_tree
from mjlumen.tree_task import reachable

GRADED = TreeRobotParams(n_links=31, link_length=0.005, tip_links=15)
"""``--graded``: 16 proximal links of 5 mm, then 15 of 2 mm (110 mm), as in ``python -m train.bench_env --trees``."""


def tree_of(depth: int, seed: int, full_chain: bool) -> TreeParams:
    """The tree of a run: the sheath design's (:func:`~mjlumen.tree_env.sheath_tree`) or, with ``full_chain``,
    ``TreeParams(depth=depth, seed=seed)`` from generation 2."""
    return TreeParams(depth=depth, seed=seed) if full_chain else sheath_tree(depth, seed)


def run(
    depth: int,
    seed: int,
    robot: TreeRobotParams | None,
    timestep: float,
    goal_past_carina: float = 1.0,
    full_chain: bool = False,
    **policy: float | str,
) -> dict:
    """One heuristic episode in the tree :func:`tree_of` (``robot`` None: the env's default)."""
    kwargs = {"sheath_generation": 2} if full_chain else {}
    env = gym.make(
        "mjlumen/Tree-v0", depth=depth, robot=robot, timestep=timestep, goal_past_carina=goal_past_carina, **kwargs
    )
    policy = Heuristic(env, **policy)
    obs, info = env.reset(seed=seed, options={"tree": tree_of(depth, seed, full_chain)})
    steps = substeps = 0
    peak = 0.0
    start = time.perf_counter()
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        steps += 1
        substeps += info["substeps"]
        peak = max(peak, info["peak_wall_force"])
        if terminated or truncated:
            break
    seconds = time.perf_counter() - start
    end = "success" if info["is_success"] else "wrong branch" if info["wrong_branch"] else "escaped"
    if truncated:
        end = "truncated"
    return {
        "end": end,
        "steps": steps,
        "substeps": substeps,
        "seconds": seconds,
        "peak": peak,
        "path_length": info["path_length"],
    }


def figure(path: Path) -> None:
    """The last frame of the heuristic's episode in each fixed tree (``mjlumen/Tree-Depth<d>-v0``), side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(mjlumen.TREE_DEPTHS), figsize=(4 * len(mjlumen.TREE_DEPTHS), 4.2))
    for ax, depth in zip(axes, mjlumen.TREE_DEPTHS, strict=True):
        env = gym.make(f"mjlumen/Tree-Depth{depth}-v0", render_mode="rgb_array")
        policy = Heuristic(env)
        obs, _ = env.reset(seed=0)
        steps = 0
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            steps += 1
            if terminated or truncated:
                break
        ax.imshow(env.render())
        ax.set_title(f"Tree-Depth{depth}-v0: {'reached' if info['is_success'] else 'failed'} in {steps} steps")
        ax.axis("off")
        env.close()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)


def command_line(parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """The command that ran with ``args``: every option in the parser's order, a flag when set, any other unless
    None, the defaults written out (so a report names every setting it ran with, a new option included)."""
    words = ["python -m train.tree_heuristic"]
    for action in parser._actions:
        value = getattr(args, action.dest, None)  # --help is not in args
        if not action.option_strings or value is None or value is False:
            continue
        words.append(action.option_strings[0])
        if value is not True:
            values = value if isinstance(value, list) else [value]
            words.extend(f"{v:g}" if isinstance(v, float) else str(v) for v in values)
    return " ".join(words)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trees", type=int, default=100, help="trees per depth (seeds 0 … trees − 1)")
    parser.add_argument("--depths", type=int, nargs="+", default=list(range(1, 9)))
    parser.add_argument("--all", action="store_true", help="every seed, also trees the envs would draw again")
    parser.add_argument("--graded", action="store_true", help="the full-length design with the graded 31-link chain")
    parser.add_argument(
        "--full-chain", action="store_true", help="the full-length design (60 links from generation 2 at every depth)"
    )
    parser.add_argument("--timestep", type=float, default=0.0025, help="integration timestep [s]")
    parser.add_argument("--goal-past-carina", type=float, default=1.0, help="the goal, in target diameters")
    parser.add_argument("--stall", type=float, help="the heuristic's tree_stall (default: the Heuristic's)")
    parser.add_argument("--recovery", help="the heuristic's tree_recovery")
    parser.add_argument("--seeds", type=int, nargs="+", help="only these seeds (a quick look at chosen trees)")
    parser.add_argument("--out", type=Path, help="write the markdown table here")
    parser.add_argument("--figure", type=Path, help="draw the heuristic's last frame in every fixed tree here")
    args = parser.parse_args(argv)
    rows = [
        "| depth | seeds | redrawn | success | wrong branch | escaped | truncated | steps (median) "
        "| path [mm] (median) | substeps/step | env steps/s | peak wall force [N] (median) | failed seeds |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    if args.figure:
        figure(args.figure)
    for depth in args.depths if args.trees else ():
        full = args.full_chain or args.graded
        robot = GRADED if args.graded else TreeRobotParams() if full else None
        env_robot = gym.make("mjlumen/Tree-v0", depth=depth, robot=robot).unwrapped.robot
        seeds, skipped, seed, unreachable = [], 0, 0, set()
        while len(seeds) < args.trees:
            if not reachable(generate(tree_of(depth, seed, full)), env_robot):
                unreachable.add(seed)
            if args.all or seed not in unreachable:
                seeds.append(seed)
            else:
                skipped += 1
            seed += 1
        if args.seeds:
            seeds = [s for s in seeds if s in set(args.seeds)]
        policy = {} if args.stall is None else {"tree_stall": args.stall}
        if args.recovery:
            policy["tree_recovery"] = args.recovery
        results = [run(depth, seed, robot, args.timestep, args.goal_past_carina, full, **policy) for seed in seeds]
        ends = [r["end"] for r in results]
        n = len(results)
        failed = [
            f"{seed}{'*' if seed in unreachable else ''}"
            for seed, r in zip(seeds, results, strict=True)
            if r["end"] != "success"
        ]
        steps = sum(r["steps"] for r in results)
        row = (
            f"| {depth} | {seeds[0]}-{seeds[-1]} | {skipped} | {ends.count('success') / n:.0%} "
            f"| {ends.count('wrong branch')} | {ends.count('escaped')} "
            f"| {ends.count('truncated')} | {statistics.median(r['steps'] for r in results):.0f} "
            f"| {1e3 * statistics.median(r['path_length'] for r in results):.1f} "
            f"| {sum(r['substeps'] for r in results) / steps:.1f} | {steps / sum(r['seconds'] for r in results):.0f} "
            f"| {statistics.median(r['peak'] for r in results):.3f} | {', '.join(failed) or '–'} |"
        )
        rows.append(row)
        print(row, flush=True)
    header = [
        f"<!-- written by `{command_line(parser, args)}` -->",
        "",
        f"## The heuristic in airway trees, {args.trees} trees per depth ("
        + ("TreeParams(depth, seed)" if args.full_chain or args.graded else "sheath_tree(depth, seed)")
        + ")",
        "",
        "Every seed from 0 on"
        + (
            " (--all: also the trees the envs draw again, marked * among the failed seeds)."
            if args.all
            else ", skipping ('redrawn') the trees whose first carina lies beyond the robot's reach, which the "
            "envs draw again (`mjlumen.tree_task.reachable`)."
        ),
        "",
        (
            "Full-length design, graded chain (16 × 5 mm, then 15 × 2 mm links, 1.0 mm wide, from generation 2)"
            if args.graded
            else "Full-length design (`TreeRobotParams`: 60 links, 1.0 mm wide, from generation 2)"
            if args.full_chain
            else "Sheath design, the default (a bronchoscope parked in generation `sheath_park(2, depth)`, 4 at "
            "depth 8; the catheter `sheathed_catheter(path_bound(...))`: 15 × 2 mm distal links, then 5 mm ones, "
            "25 links at depths 4 and 8)"
        )
        + f", {1e3 * args.timestep:g} ms timestep, 1 mm advances, 15° bends, the goal {args.goal_past_carina:g} "
        "target diameters past the target's carina. "
        "Env steps/s: the episodes' steps over their wall-clock time (machine shared, loaded: compare only "
        "within a run).",
        "",
    ]
    if args.out:
        args.out.write_text("\n".join(header + rows) + "\n")


if __name__ == "__main__":
    main()
