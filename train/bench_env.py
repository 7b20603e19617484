"""Environment throughput: env steps/s, substeps per step, bare ``mj_step``/s, and their ratio.

For every setup this runs seeded rollouts (the geometric heuristic with 20% random actions, so that the
chain meets the walls, and a uniformly random policy), timing each ``env.step``. Right before each step
the MuJoCo state is copied into a scratch ``MjData``; right after it, the same controls and the same
number of substeps are replayed on the scratch copy by one bare ``mujoco.mj_step(model, data, n)`` call —
the physics the env needed, from the same state, interleaved so that the shared machine's drifts cancel.
``env/bare`` is the ratio of the two times: what the env adds on top of the physics (observation,
rangefinders, reward, checks). Each row is the median over ``--repeats`` runs.

    python -m train.bench_env [--steps 2000] [--repeats 5] [--setups ABCD] [--clock wall|cpu]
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
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall", help="wall-clock or this thread's CPU time")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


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
