"""Environment throughput: env steps/s, substeps per step, bare ``mj_step``/s, and their ratio.

For every setup this runs seeded rollouts (the geometric heuristic with 20% random actions, so that the
chain meets the walls, and a uniformly random policy), timing each ``env.step``. Right before each step
the MuJoCo state is copied into a scratch ``MjData``; right after it, the same controls and the same
number of substeps are replayed on the scratch copy by one bare ``mujoco.mj_step(model, data, n)`` call —
the physics the env needed, from the same state, interleaved so that the shared machine's drifts cancel.
``env/bare`` is the ratio of the two times: what the env adds on top of the physics (observation,
rangefinders, reward, checks). Each row is the median over ``--repeats`` runs.

    python -m train.bench_env [--steps 2000] [--repeats 5] [--setups ABCD] [--clock wall|cpu]

``--trees`` measures the airway-tree envs instead (issue 12), side by side with ``Bifurcation-v0`` in the same
run (rounds interleaved, medians): ``Tree-v0`` at depths 2, 4 and 8 in the default sheath design (a bronchoscope
parked in generation ``sheath_park(2, depth)``, the catheter ``sheathed_catheter``: 20-25 links), at depth 8 also
at a 5 ms timestep, and the full-length design (``sheath_generation=2``, ``TreeRobotParams``: 60 links) at depths
4 and 8 and, at depth 8, with the graded chain (31 links: 16 × 5 mm, then 15 × 2 mm), each with the heuristic (20%
random actions) and uniformly random actions, and the cost of a new tree at reset (draw + walls + write into the
compiled pool) against compiling a model.

    python -m train.bench_env --trees --steps 300 --repeats 3 --out results/bench_env_trees.md
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

import mjlumen
from mjlumen.env import LumenEnv
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import TreeRobotParams
from mjlumen.tree import generate
from mjlumen.tree.capsules import wall_runs
from mjlumen.tree_env import TreeEnv, sheath_tree
from mjlumen.tree_model import tree_pool_spec, write_tree
from train._report import run_with_report

CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}
"""``--clock``: wall-clock time, or this thread's CPU time (MuJoCo steps in the calling thread here), which a
loaded machine inflates far less: other processes' time slices are not counted, their cache pressure is."""


def measure(
    env: LumenEnv, steps: int, seed: int, policy_name: str, clock: Callable[[], float] = time.perf_counter
) -> dict[str, float]:
    """One run; returns env steps/s, bare mj_step/s, their time ratio and the substep statistics."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=seed)
    scratch = mujoco.MjData(env.model)
    env_time = bare_time = 0.0
    substeps, settled, contact = [], 0, []
    for _ in range(steps):
        explore = policy_name == "random" or rng.random() < 0.2
        action = random_policy(obs) if explore else heuristic(obs)
        mujoco.mj_copyData(scratch, env.model, env.data)
        t0 = clock()
        obs, _, terminated, truncated, info = env.step(action)
        env_time += clock() - t0
        n = info["substeps"]
        scratch.ctrl[:] = env.data.ctrl
        t0 = clock()
        mujoco.mj_step(env.model, scratch, n)  # the least the physics costs: all n substeps in one C call
        bare_time += clock() - t0
        substeps.append(n)
        settled += info["settled"]
        contact.append(info["peak_wall_force"] > 0.0)
        if terminated or truncated or env.unwrapped.task.insertion >= env.robot.length:
            obs, _ = env.reset()
            scratch = mujoco.MjData(env.model)  # Bifurcation-v0 writes a new lumen into the model at every reset
            heuristic.reset()
    return {
        "env_rate": steps / env_time,
        "bare_rate": sum(substeps) / bare_time,
        "ratio": env_time / bare_time,
        "substeps_median": float(np.median(substeps)),
        "substeps_p95": float(np.percentile(substeps, 95)),
        "settled": settled / steps,
        "substeps_contact": float(np.median(np.array(substeps)[contact])) if any(contact) else float("nan"),
        "substeps_free": float(np.median(np.array(substeps)[~np.array(contact)])) if not all(contact) else float("nan"),
        "contact": float(np.mean(contact)),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs per row; the median is reported")
    parser.add_argument("--setups", default="ABCD", help="fixed setups to measure (then Bifurcation-v0)")
    parser.add_argument("--trees", action="store_true", help="the tree envs beside Bifurcation-v0 instead")
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall", help="wall-clock or this thread's CPU time")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run_trees(args) if args.trees else _run(args), args.out, __spec__.name, argv)


GRADED = TreeRobotParams(n_links=31, link_length=0.005, tip_links=15)
"""The graded chain of the tree comparison: 16 proximal links of 5 mm, 15 distal ones of 2 mm (110 mm)."""


def _run_trees(args: argparse.Namespace) -> None:
    print(
        f"mjlumen {mjlumen.__version__}, mujoco {mujoco.__version__}: {args.steps} steps x {args.repeats} rounds "
        "(every env once per round, interleaved), medians; ratio = env steps/s / Bifurcation-v0's of the same policy"
    )
    configs = {
        "Bifurcation-v0": lambda: LumenEnv(lumen=None),
        "Tree-v0 depth 2": lambda: TreeEnv(depth=2),
        "Tree-v0 depth 4": lambda: TreeEnv(depth=4),
        "Tree-v0 depth 8": lambda: TreeEnv(depth=8),
        "Tree-v0 depth 8, 5 ms timestep": lambda: TreeEnv(depth=8, timestep=0.005),
        "Tree-v0 depth 4, full-length design": lambda: TreeEnv(depth=4, sheath_generation=2, robot=TreeRobotParams()),
        "Tree-v0 depth 8, full-length design": lambda: TreeEnv(depth=8, sheath_generation=2, robot=TreeRobotParams()),
        "Tree-v0 depth 8, full-length graded chain": lambda: TreeEnv(depth=8, sheath_generation=2, robot=GRADED),
    }
    envs = {name: make() for name, make in configs.items()}
    runs = {(name, policy): [] for name in envs for policy in ("heuristic", "random")}
    for round_ in range(args.repeats):
        for (name, policy), results in runs.items():
            results.append(measure(envs[name], args.steps, round_, policy, CLOCKS[args.clock]))
    print(
        "| env | links | policy | env steps/s | ratio | substeps median | substeps p95 | bare mj_step/s | env/bare "
        "| settled % |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    med = {key: {k: statistics.median(r[k] for r in results) for k in results[0]} for key, results in runs.items()}
    for (name, policy), m in med.items():
        base = med[("Bifurcation-v0", policy)]["env_rate"]
        print(
            f"| {name} | {envs[name].robot.n_links} | {policy} | {m['env_rate']:.0f} | {m['env_rate'] / base:.2f} "
            f"| {m['substeps_median']:.0f} | {m['substeps_p95']:.0f} | {m['bare_rate']:.0f} | {m['ratio']:.2f} "
            f"| {100 * m['settled']:.1f} |"
        )

    # A new tree at reset: draw, walls, write into the compiled pool; against one compile of the model.
    print("\n| cost of a new tree at reset | median [ms] |\n|---|---:|")
    for depth in (2, 4, 8):
        env = envs[f"Tree-v0 depth {depth}"]
        env.reset(seed=0)
        resets, draws, capsules, writes = [], [], [], []
        for seed in range(1, 41):
            t0 = time.perf_counter()
            env.reset(seed=seed)
            resets.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            g = generate(sheath_tree(depth, seed))
            t1 = time.perf_counter()
            runs_ = wall_runs(g.tree)
            t2 = time.perf_counter()
            write_tree(env.model, g.tree, g.path, None, runs_)
            t3 = time.perf_counter()
            draws.append(t1 - t0)
            capsules.append(t2 - t1)
            writes.append(t3 - t2)
        for label, times in (
            ("env.reset (all of it)", resets),
            ("draw the tree", draws),
            ("its wall capsules", capsules),
            ("write them into the pool", writes),
        ):
            print(f"| depth {depth}: {label} | {1e3 * float(np.median(times)):.2f} |")
    t0 = time.perf_counter()
    tree_pool_spec(envs["Tree-v0 depth 8"].robot, 1000.0, 0.0025).compile()
    compile_ms = 1e3 * (time.perf_counter() - t0)
    print(f"| compiling the depth-8 model (robot and pool: once per robot and settings, cached) | {compile_ms:.0f} |")


def _run(args: argparse.Namespace) -> None:
    print(
        f"mjlumen {mjlumen.__version__}, mujoco {mujoco.__version__}: {args.steps} steps x {args.repeats} runs, "
        f"medians, {args.clock} clock; load average {os.getloadavg()[0]:.1f} at the start"
    )
    print(
        "| setup | policy | env steps/s | substeps median | substeps p95 | bare mj_step/s | env/bare | settled % "
        "| steps with wall contact % | substeps median, contact / free |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in [*args.setups, "random"]:
        env = LumenEnv(lumen=None if name == "random" else name)
        for policy in ("heuristic", "random"):
            runs = [measure(env, args.steps, seed, policy, CLOCKS[args.clock]) for seed in range(args.repeats)]
            med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            print(
                f"| {name} | {policy} | {med['env_rate']:.0f} | {med['substeps_median']:.0f} | "
                f"{med['substeps_p95']:.0f} | {med['bare_rate']:.0f} | {med['ratio']:.2f} | "
                f"{100 * med['settled']:.1f} | {100 * med['contact']:.0f} | "
                f"{med['substeps_contact']:.0f} / {med['substeps_free']:.0f} |"
            )
        env.close()

    # A new lumen every reset: drawn and built (Python geometry), then written into the compiled model.
    env = LumenEnv(lumen=None)
    env.reset(seed=0)
    times = []
    for seed in range(1, 201):
        t0 = CLOCKS[args.clock]()
        env.reset(seed=seed)
        times.append(CLOCKS[args.clock]() - t0)
    print(
        f"\nBifurcation-v0 reset with a new lumen (draw + geometry + write into the compiled model, no recompile): "
        f"median {1e3 * float(np.median(times)):.2f} ms over {len(times)} resets"
    )


if __name__ == "__main__":
    main()
