"""Reset cost of a new lumen: recompiling the model (today's env) against writing it into a compiled pool.

For ``--lumens`` seeded lumens (``LumenParams.sample``, the env's sampler) this times, interleaved, each step
of a reset with a new lumen on both paths and prints the medians [ms] side by side:

- recompile (``LumenEnv._load`` today): ``build_model`` (the MjSpec: robot, wall capsules, sheath; it runs
  ``wall_capsules``), ``spec.compile()``, a new ``MjData`` and ``LumenPhysics``, then ``mj_resetData`` +
  ``mj_forward`` (``LumenPhysics.reset``);
- write (one model per env, from ``compile_model``): the wall capsules (``wall_runs``), ``write_lumen`` of
  them into it, then ``mj_resetData`` + ``mj_forward``.

Last, the whole of it as an env does it: the median of ``LumenEnv(lumen=None).reset(seed=s)`` (Bifurcation-v0: a
new lumen drawn, its walls written, the episode started), for the same seeds.

The lumen geometry both need is listed on its own: drawing the parameters (``LumenParams.sample``, which
builds a ``Lumen`` to validate them), ``Lumen(params)`` (or ``built_lumen(params)``, which reuses the Lumen
the draw built) and the wall capsules (``wall_runs``).

    python -m train.bench_reset [--lumens 200]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

import mjlumen
from mjlumen.env import LumenEnv
from mjlumen.lumen import Lumen, LumenParams, built_lumen
from mjlumen.model import build_model, compile_model, write_lumen
from mjlumen.physics import LumenPhysics
from mjlumen.robot import RobotParams
from mjlumen.walls import wall_runs
from train._report import run_with_report


def _timed(times: dict[str, list[float]], name: str, call, *args, **kwargs):
    start = time.perf_counter()
    result = call(*args, **kwargs)
    times.setdefault(name, []).append(1e3 * (time.perf_counter() - start))
    return result


def _report(args: argparse.Namespace) -> None:
    robot = RobotParams()
    pool = compile_model(robot)
    pool_data = mujoco.MjData(pool)
    times: dict[str, list[float]] = {}
    for seed in range(args.lumens):
        params = _timed(times, "sample", LumenParams.sample, np.random.default_rng(seed))
        lumen = _timed(times, "lumen", Lumen, params)
        _timed(times, "built", built_lumen, params)  # drawn right before: its Lumen is kept
        _, goal_point = lumen.goal("branch")
        goal = (float(goal_point[0]), float(goal_point[1]))
        runs = _timed(times, "wall_runs", wall_runs, lumen)

        spec = _timed(times, "build", build_model, lumen, robot, 1000.0, goal)
        model = _timed(times, "compile", spec.compile)
        start = time.perf_counter()
        data = mujoco.MjData(model)
        LumenPhysics(model, data, robot.n_links, 1000.0)
        times.setdefault("data", []).append(1e3 * (time.perf_counter() - start))
        _timed(times, "reset", lambda m=model, d=data: (mujoco.mj_resetData(m, d), mujoco.mj_forward(m, d)))

        _timed(times, "write", write_lumen, pool, lumen, goal, runs)
        _timed(times, "reset_pool", lambda: (mujoco.mj_resetData(pool, pool_data), mujoco.mj_forward(pool, pool_data)))

    env = LumenEnv(lumen=None)
    env.reset(seed=0)  # the model compiled, the layout cached
    for seed in range(args.lumens):
        _timed(times, "env_reset", env.reset, seed=seed)

    med = {name: statistics.median(values) for name, values in times.items()}
    recompile = med["build"] + med["compile"] + med["data"] + med["reset"]
    written = med["wall_runs"] + med["write"] + med["reset_pool"]
    print(f"mjlumen {mjlumen.__version__}, mujoco {mujoco.__version__}: {args.lumens} sampled lumens, medians [ms]")
    print("| step of a reset with a new lumen | recompile | write |")
    print("|---|---:|---:|")
    print(f"| wall capsules (`wall_runs`) | in build_model | {med['wall_runs']:.3f} |")
    print(f"| build the MjSpec (`build_model`) / write the fields | {med['build']:.3f} | {med['write']:.3f} |")
    print(f"| compile | {med['compile']:.3f} | - |")
    print(f"| new MjData + LumenPhysics | {med['data']:.3f} | - |")
    print(f"| `mj_resetData` + `mj_forward` | {med['reset']:.3f} | {med['reset_pool']:.3f} |")
    print(f"| **model for the new lumen, reset** | **{recompile:.3f}** | **{written:.3f}** |")
    print(
        f"| of it without the wall capsules | {recompile - med['wall_runs']:.3f} | {written - med['wall_runs']:.3f} |"
    )
    print("\nLumen geometry both paths need before (median ms):")
    print(f"- draw the parameters (`LumenParams.sample`, builds one Lumen to validate): {med['sample']:.3f}")
    print(f"- `Lumen(params)`: {med['lumen']:.3f}; `built_lumen(params)` right after the draw: {med['built']:.3f}")
    print(f"- the wall capsules (`wall_runs`, in both totals above): {med['wall_runs']:.3f}")
    print(f"\nThe env's reset with a new lumen (`LumenEnv(lumen=None).reset(seed=s)`): {med['env_reset']:.3f} ms")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lumens", type=int, default=200, help="sampled lumens (seeds 0, 1, ...)")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
