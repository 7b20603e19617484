"""Settle levers of the depth-8 tree env: substeps per env step, the heuristic's success and the settled shapes.

Issue 12 item 6 asks for depth-8 env steps/s of at least 0.3x ``Bifurcation-v0``'s and what would reach 0.5x.
An env step costs its substeps times a substep's cost (about links^1.6). This counts the substeps (which do
not depend on the machine's load) of the depth-8 ``Tree-v0`` env under catheter variants, each against the
default in a fresh process (compiled models are cached per robot and settings):

- substeps per env step of the heuristic with 20% random actions and of a uniformly random policy
  (``--seeds`` x ``--steps`` steps each, with resets): mean, median, the means of steps with and without wall
  contact, and steps that ended unsettled; the CPU time of those env steps per substep (of this process:
  comparable under load, roughly);
- the heuristic's success (no random actions) in the first ``--trees`` depth-8 trees (seeds 0, 1, ...);
- how far each settled state (every ``--every``-th step of the random rollouts) is from the rest its own physics
  steps it on to (:func:`mjlumen.equilibrium.equilibrium`), and, for a variant with the default's links (only
  damping or armature changed, which move the dynamics, not the statics), from the rest the default physics
  steps the same state on to (set into the default env's physics of the same tree with zero speeds): issue 11
  item 6 allows changes of the settled shapes within 1% of the diameter. Gaps in the target airway's diameters.

Variants (``VARIANTS``): ``hinges-x0.5`` is the earlier default's hinges, relaxing half as fast per substep
(armature x 4, damping x 2: the lumen chain's 63 rad/s at the tree envs' 2.5 ms timestep, half the lumen chain's
0.32 rad per substep at 5 ms; the default since the faster-hinge change matches it per substep); ``hinges-x2``
relaxes twice as fast again (armature / 4, damping / 2, still 1.6x critical); ``17-links`` is the graded 17-link
catheter of ``results/tree_designs.md`` (12 x 5 mm + 5 x 2 mm, the default's hinges). None but ``default`` is
the envs' default: each moves every tree result, so adopting one means re-running the tree benchmark.

    python -m train.tree_settle_levers [--seeds 4] [--steps 150] [--trees 20] [--out results/tree_settle_levers.md]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import multiprocessing
import time
from pathlib import Path

import numpy as np

DEPTH = 8

FASTER_HINGES = {"joint_armature": 0.25, "joint_damping": 0.5}
"""Factors on the default's hinge armature and damping that make every hinge relax twice as fast per substep
(√(k1/armature) doubled, the damping still the same multiple of critical)."""

SLOWER_HINGES = {"joint_armature": 4.0, "joint_damping": 2.0}
"""The inverse factors: the hinges of the default before the faster-hinge change (armature 7e-7 kg·m², damping
1.4e-4 N·m·s/rad)."""

SEVENTEEN_LINKS = {"n_links": 17, "tip_links": 5}

VARIANTS: dict[str, tuple[dict[str, int], dict[str, float]]] = {
    "default": ({}, {}),
    "hinges-x0.5": ({}, SLOWER_HINGES),
    "hinges-x2": ({}, FASTER_HINGES),
    "17-links": (SEVENTEEN_LINKS, {}),
}
"""Variant name → (fields of the default catheter, ``sheathed_catheter`` with 25 links at depth 8, set to these
values; fields multiplied by these factors)."""


def _robot(name: str):
    import gymnasium as gym

    import mjlumen  # noqa: F401  (registers the envs)

    default = gym.make("mjlumen/Tree-v0", depth=DEPTH).unwrapped.robot
    values, factors = VARIANTS[name]
    scaled = {field: getattr(default, field) * factor for field, factor in factors.items()}
    return default, dataclasses.replace(default, **values, **scaled)


def _run(name: str, seeds: int, steps: int, trees: int, every: int) -> str:
    import gymnasium as gym

    from mjlumen.equilibrium import equilibrium
    from mjlumen.policies import Heuristic, RandomPolicy

    default, robot = _robot(name)
    env = gym.make("mjlumen/Tree-v0", depth=DEPTH, robot=robot)
    same_links = robot.n_links == default.n_links and robot.tip_links == default.tip_links
    reference = gym.make("mjlumen/Tree-v0", depth=DEPTH, robot=default) if same_links and robot != default else None
    cells, own, shape, skipped, cpu, total = [], [], [], [0], 0.0, 0
    for policy in ("heuristic", "random"):
        substeps, touching, unsettled = [], [], 0
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            obs = _reset(env, skipped, seed)
            if reference is not None:
                reference.reset(seed=seed)
            heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=seed)
            for step in range(steps):
                explore = policy == "random" or rng.random() < 0.2
                action = random_policy(obs) if explore else heuristic(obs)
                start = time.process_time()
                obs, _, terminated, truncated, info = env.step(action)
                cpu += time.process_time() - start
                substeps.append(info["substeps"])
                touching.append(info["peak_wall_force"] > 0.0)
                unsettled += not info["settled"]
                if policy == "random" and step % every == 0 and info["settled"]:
                    diameter = env.unwrapped.tree.segments[env.unwrapped.task.path[-1]].diameter
                    own.append(equilibrium(env.unwrapped.physics, diameter=diameter).tip_fraction)
                    if reference is not None:
                        shape.append(_shape_gap(env.unwrapped, reference.unwrapped, equilibrium, diameter))
                if terminated or truncated:
                    obs = _reset(env, skipped)
                    if reference is not None:
                        reference.reset()  # the same next tree: both envs' np_random drew the same numbers
                    heuristic.reset()
        n, contact = np.array(substeps), np.array(touching)
        total += int(n.sum())
        means = " / ".join(f"{n[part].mean():.1f}" if part.any() else "–" for part in (contact, ~contact))
        cells.append(f"{n.mean():.1f} | {np.median(n):.0f} | {means} | {unsettled}")
    successes = sum(_heuristic_episode(env, seed, skipped) for seed in range(trees))
    per_substep = 1e6 * cpu / total  # over both policies' substeps
    gaps = [f"{np.median(g):.2%} / {max(g):.2%} ({len(g)})" if g else "–" for g in (own, shape)]
    return (
        f"| {name} | {robot.n_links} | " + " | ".join(cells) + f" | {per_substep:.1f} | {successes} of {trees} | "
        + " | ".join(gaps)
        + f" | {skipped[0]} |"
    )


def _shape_gap(env, reference, equilibrium, diameter: float) -> float:
    """The variant's settled tip from the default physics' rest of the same state, in ``diameter`` [m]s."""
    if env.task.generated.params != reference.task.generated.params:
        raise RuntimeError("the reference env drew another tree: the comparison would be meaningless")
    physics = reference.physics
    data = physics.data
    data.qpos[:] = env.physics.data.qpos
    data.qvel[:] = 0.0
    data.ctrl[:] = env.physics.data.ctrl
    return equilibrium(physics, diameter=diameter).tip_fraction


def _reset(env, skipped: list[int], seed: int | None = None):
    """``env.reset``, drawing the next tree while the catheter is too short for the drawn one (``skipped``
    counts them: only a shorter catheter than the default, whose length the env sizes to the longest path)."""
    for _ in range(100):
        try:
            return env.reset(seed=seed)[0]
        except ValueError as error:
            if "must exceed the path" not in str(error):
                raise
            skipped[0] += 1
            seed = None if seed is None else seed + 10_000
    raise RuntimeError("100 trees in a row too long for the catheter")


def _heuristic_episode(env, seed: int, skipped: list[int]) -> bool:
    from mjlumen.policies import Heuristic

    obs = _reset(env, skipped, seed)
    heuristic = Heuristic(env)
    while True:
        obs, _, terminated, truncated, info = env.step(heuristic(obs))
        if terminated or truncated:
            return bool(info["is_success"])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--steps", type=int, default=150, help="env steps per seed and policy")
    parser.add_argument("--trees", type=int, default=20, help="depth-8 trees of the heuristic's success")
    parser.add_argument("--every", type=int, default=10, help="shape check of every n-th random step")
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    for name in ("seeds", "steps", "trees", "every"):
        if getattr(args, name) < 1:
            parser.error(f"--{name}={getattr(args, name)}: must be >= 1")
    from train._report import run_with_report

    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


def _report(args: argparse.Namespace) -> None:
    print(
        f"Tree-v0 depth {DEPTH}: {args.seeds} seeds x {args.steps} steps per policy with resets (substeps per env "
        f"step); the heuristic alone in {args.trees} trees. Gaps (every {args.every}th random step, settled ones; in "
        "target diameters, median / max (states)): the settled tip from its own physics' rest (own), and from the "
        "default physics' rest of the same state (default; variants with the default's links)\n"
    )
    print(
        "| variant | links | heuristic mean | median | contact / free mean | unsettled | random mean | median "
        "| contact / free mean | unsettled | env step CPU µs per substep | heuristic success | own rest gap "
        "| default rest gap | trees too long |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    context = multiprocessing.get_context("spawn")  # a fresh interpreter per variant: no cached model leaks
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context, max_tasks_per_child=1) as pool:
        n = len(args.variants)
        for row in pool.map(
            _run, args.variants, [args.seeds] * n, [args.steps] * n, [args.trees] * n, [args.every] * n
        ):
            print(row)


if __name__ == "__main__":
    main()
