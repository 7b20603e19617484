"""Where a substep goes: MuJoCo's own timers (``data.timer``) per stage, contacts per substep, substeps per step.

MuJoCo fills ``data.timer`` only when a timer callback is installed (``mjcb_time``); this installs OpenMP's
``omp_get_wtime`` (a C function, called without Python) through ctypes, and removes it at the end. For each
setting (``new``: this version; ``old``: as before issue 11, see :mod:`train.bench_walls`) it runs
``Bifurcation-v0`` (a new lumen every episode) under uniformly random actions and under the heuristic (20%
random actions), and prints µs per substep for every stage: collision (broad- and narrowphase), constraint
(Jacobians, solver), the rest of the forward pass, and the integration (``mj_Euler``'s implicit damping:
"advance"). The stages are nested as MuJoCo times them: step = forward + advance; forward = position +
velocity + actuation + constraint (+ the acceleration, untimed); position = kinematics + inertia + collision +
make + project. The machine's load inflates every number alike; compare the settings in the same run.

    python -m train.bench_substep [--steps 3000] [--settings old new]
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import ctypes.util
import time
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import mjlumen  # noqa: F401  (registers the envs)
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import RobotParams
from train._report import run_with_report
from train.bench_walls import OLD_CARRIAGE_MASS, SETTINGS, old_contacts, use_old_settle

STAGES = (
    "STEP",
    "FORWARD",
    "POSITION",
    "POS_KINEMATICS",
    "POS_INERTIA",
    "POS_COLLISION",
    "COL_BROAD",
    "COL_NARROW",
    "POS_MAKE",
    "POS_PROJECT",
    "VELOCITY",
    "ACTUATION",
    "CONSTRAINT",
    "ADVANCE",
)


@contextlib.contextmanager
def mujoco_timers() -> Iterator[None]:
    """Install a C timer callback (``omp_get_wtime``, seconds) so that MuJoCo fills ``data.timer``."""
    library = ctypes.CDLL(ctypes.util.find_library("gomp") or "libgomp.so.1")
    wtime = library.omp_get_wtime
    wtime.restype = ctypes.c_double
    previous = mujoco.get_mjcb_time()
    mujoco.set_mjcb_time(ctypes.cast(wtime, ctypes.CFUNCTYPE(ctypes.c_double)))
    try:
        yield
    finally:
        mujoco.set_mjcb_time(previous)


def run(setting: str, policy_name: str, steps: int, seed: int = 0) -> dict[str, float]:
    """One run; µs per substep of every stage, contacts per substep, substeps per step, env steps/s."""
    if setting == "old":
        with old_contacts():  # a lumen beyond the pool compiles a model of its own at reset: with ζ = 1.2
            env = gym.make("mjlumen/Bifurcation-v0", robot=RobotParams(insertion_armature=OLD_CARRIAGE_MASS)).unwrapped
    else:
        env = gym.make("mjlumen/Bifurcation-v0").unwrapped
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=seed)
    totals = dict.fromkeys(STAGES, 0.0)
    substeps = contacts = 0
    elapsed = 0.0
    for _ in range(steps):
        if setting == "old":
            use_old_settle(env.physics)  # a reset may bring a physics of its own (a lumen beyond the pool)
        explore = policy_name == "random" or rng.random() < 0.2
        action = random_policy(obs) if explore else heuristic(obs)
        data = env.data
        for stage in STAGES:
            data.timer[getattr(mujoco.mjtTimer, f"mjTIMER_{stage}")].duration = 0.0
        t0 = time.perf_counter()
        obs, _, terminated, truncated, info = env.step(action)
        elapsed += time.perf_counter() - t0
        for stage in STAGES:
            totals[stage] += data.timer[getattr(mujoco.mjtTimer, f"mjTIMER_{stage}")].duration
        substeps += info["substeps"]
        contacts += data.ncon * info["substeps"]
        if terminated or truncated or env.task.insertion >= env.robot.length:
            t0 = time.perf_counter()
            obs, _ = env.reset()
            elapsed += time.perf_counter() - t0
            heuristic.reset()
    row = {stage: 1e6 * total / substeps for stage, total in totals.items()}
    row.update(contacts=contacts / substeps, substeps=substeps / steps, rate=steps / elapsed)
    return row


def _run(args: argparse.Namespace) -> None:
    rows = {}
    with mujoco_timers():
        for policy_name in ("random", "heuristic"):
            for setting in args.settings:  # interleaved, so that the machine's drifts hit both alike
                rows[setting, policy_name] = run(setting, policy_name, args.steps)
    keys = list(rows)
    print(f"Bifurcation-v0, {args.steps} env steps per run (with resets); µs per substep by MuJoCo's timers\n")
    print("| stage | " + " | ".join(f"{s} {p}" for s, p in keys) + " |")
    print("|---|" + "---:|" * len(keys))
    for stage in STAGES:
        print(f"| {stage.lower()} | " + " | ".join(f"{rows[k][stage]:.2f}" for k in keys) + " |")
    print("| contacts per substep | " + " | ".join(f"{rows[k]['contacts']:.1f}" for k in keys) + " |")
    print("| substeps per env step | " + " | ".join(f"{rows[k]['substeps']:.1f}" for k in keys) + " |")
    print("| env steps/s (timers on) | " + " | ".join(f"{rows[k]['rate']:.0f}" for k in keys) + " |")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--settings", nargs="+", choices=SETTINGS, default=list(SETTINGS))
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
