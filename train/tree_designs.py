"""Candidate robot designs for depth-8 trees (a generation-10 target): the heuristic's success per design.

Each candidate is a bronchoscope parking generation (the simulated tree's root), a catheter and a timestep; the
heuristic (:class:`mjlumen.policies.Heuristic`) runs one episode in each of the first ``--trees`` reachable trees
``TreeParams(start_generation=park, depth=10 - park, seed)``, so candidates with the same parking generation
see the same trees. The throughput of the chosen design is measured by ``python -m train.bench_env --trees``.

    python -m train.tree_designs --trees 20 --out results/tree_designs.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mjlumen.policies import Heuristic
from mjlumen.robot import TreeRobotParams
from mjlumen.tree import TreeParams, generate
from mjlumen.tree_env import TreeEnv
from mjlumen.tree_task import reachable

TARGET_GENERATION = 10
"""The depth-8 envs' target generation (8 bifurcations past generation 2)."""

CANDIDATES: dict[str, tuple[int, TreeRobotParams, float]] = {
    "scope in gen 4, uniform 32 links (29 x 2.2 + 3 x 2 mm)": (4, TreeRobotParams(n_links=32), 0.0025),
    "scope in gen 4, graded 25 links (10 x 5 + 15 x 2 mm), the default": (
        4,
        TreeRobotParams(n_links=25, link_length=0.005, tip_links=15),
        0.0025,
    ),
    "scope in gen 4, graded 23 links (8 x 5 + 15 x 2 mm)": (
        4,
        TreeRobotParams(n_links=23, link_length=0.005, tip_links=15),
        0.0025,
    ),
    "scope in gen 4, graded 20 links (10 x 5 + 10 x 2 mm)": (
        4,
        TreeRobotParams(n_links=20, link_length=0.005, tip_links=10),
        0.0025,
    ),
    "scope in gen 4, graded 17 links (12 x 5 + 5 x 2 mm)": (
        4,
        TreeRobotParams(n_links=17, link_length=0.005, tip_links=5),
        0.0025,
    ),
    "scope in gen 4, graded 25 links, 5 ms": (4, TreeRobotParams(n_links=25, link_length=0.005, tip_links=15), 0.005),
    "scope in gen 5, uniform 25 links (22 x 2.2 + 3 x 2 mm)": (5, TreeRobotParams(n_links=25), 0.0025),
    "scope in gen 5, graded 20 links (5 x 5 + 15 x 2 mm)": (
        5,
        TreeRobotParams(n_links=20, link_length=0.005, tip_links=15),
        0.0025,
    ),
}
"""Name: (parking generation, catheter, timestep [s])."""


def run(park: int, robot: TreeRobotParams, timestep: float, trees: int) -> str:
    """The episode ends ("S" success, "W" wrong branch, "E" escaped, "T" truncated) over the first reachable seeds."""
    depth = TARGET_GENERATION - park
    env = TreeEnv(start_generation=park, depth=depth, robot=robot, timestep=timestep)
    ends, seed = [], 0
    while len(ends) < trees:
        params = TreeParams(start_generation=park, depth=depth, seed=seed)
        seed += 1
        if not reachable(generate(params), robot):
            continue
        policy = Heuristic(env)
        obs, info = env.reset(seed=params.seed, options={"tree": params})
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        ends.append(
            "S" if info["is_success"] else "W" if info["wrong_branch"] else "E" if info["escaped"] else "T"
        )
    return "".join(ends)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trees", type=int, default=20, help="trees per candidate")
    parser.add_argument("--out", type=Path, help="write the markdown table here")
    args = parser.parse_args()
    rows = [
        f"<!-- written by `python -m train.tree_designs --trees {args.trees} --out {args.out}` -->",
        "",
        f"## Depth-8 designs: the heuristic in {args.trees} trees to a generation-{TARGET_GENERATION} target",
        "",
        "| design | links | length [mm] | success | wrong branch | escaped | truncated | ends by seed |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for name, (park, robot, timestep) in CANDIDATES.items():
        ends = run(park, robot, timestep, args.trees)
        row = (
            f"| {name} | {robot.n_links} | {1e3 * robot.length:.1f} | {ends.count('S')} of {len(ends)} "
            f"| {ends.count('W')} | {ends.count('E')} | {ends.count('T')} | {ends} |"
        )
        rows.append(row)
        print(row, flush=True)
    if args.out:
        args.out.write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
