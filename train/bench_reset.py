"""Reset cost of a new lumen: its parts, against recompiling the model, and against an older checkout.

For ``--lumens`` seeded lumens (``LumenParams.sample``, the env's sampler) this times each step of a reset
with a new lumen and prints the medians [ms]:

- the lumen geometry: drawing the parameters (``LumenParams.sample``, which builds a ``Lumen`` to validate
  them), ``Lumen(params)`` (or ``built_lumen(params)``, which reuses the Lumen the draw built) and the wall
  capsules (``wall_runs``);
- write (one model per env, from ``compile_model``): ``write_lumen`` of the capsules into it, then
  ``mj_resetData`` + ``mj_forward``;
- recompile (the env before issue 10): ``build_model`` (the MjSpec: robot, wall capsules, sheath; it runs
  ``wall_capsules``), ``spec.compile()``, a new ``MjData`` and ``LumenPhysics``, then ``mj_resetData`` +
  ``mj_forward``;
- the whole of it as an env does it: ``LumenEnv(lumen=None).reset(seed=s)`` (Bifurcation-v0: a new lumen
  drawn, its walls written, the episode started), for seeds 1,000,000 + i (lumens the loop above did not
  draw, so that no Lumen is cached), and a bare ``mj_resetData`` + ``mj_forward`` of the env's model timed
  right after each reset: the ratio of the two is what a loaded machine changes less; and the same resets
  ``BEST_OF`` times more (the Lumen cache cleared before each), the least time per lumen, of which the
  median over the lumens: a reset that other processes did not interrupt.

With ``--baseline DIR`` (a checkout of an older commit, e.g. ``git archive 601d752 | tar -x -C DIR``) the
same measurement runs on that code too, in a subprocess with ``PYTHONPATH=DIR``, alternating with this
code's subprocess in ``--rounds`` rounds over the same seeds (so both see the same machine load), and the
report puts the two side by side.

With ``--clock cpu`` every time is the process's CPU time (``time.process_time``) instead of wall time: on a
machine that other processes load, what they take from this one counts less.

    python -m train.bench_reset [--lumens 300] [--baseline DIR] [--rounds 4] [--clock wall|cpu]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

BEST_OF = 5
"""Resets of each lumen for the row of least times (the Lumen cache cleared, the lumen changing each time)."""

STEPS = {  # name: what it times, in report order
    "sample": "draw the parameters (`LumenParams.sample`, builds one Lumen to validate)",
    "lumen": "`Lumen(params)`",
    "built": "`built_lumen(params)` right after the draw (kept)",
    "wall_runs": "wall capsules (`wall_runs`)",
    "write": "`write_lumen` into the compiled model",
    "reset_pool": "`mj_resetData` + `mj_forward`",
    "env_reset": "**env reset with a new lumen** (`LumenEnv(lumen=None).reset(seed=s)`)",
    "env_best": f"env reset with a new lumen, the least of {BEST_OF} per lumen (what load changes less)",
    "bare": "bare `mj_resetData` + `mj_forward` of the env's model",
}
RECOMPILE = ("build", "compile", "data", "reset")


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
"""``--clock``: wall time, or this process's CPU time (what other processes on a loaded machine change less)."""
_clock = time.perf_counter


def _timed(times: dict[str, list[float]], name: str, call, *args, **kwargs):
    start = _clock()
    result = call(*args, **kwargs)
    times.setdefault(name, []).append(1e3 * (_clock() - start))
    return result


def _measure(seeds: range, recompile: bool, clock: str = "wall") -> dict[str, list[float]]:
    """Times [ms] of every step for the lumens of ``seeds`` (the mjlumen on the path: this one or a baseline),
    on the ``clock`` of :data:`CLOCKS`."""
    global _clock
    _clock = CLOCKS[clock]
    import mujoco
    import numpy as np

    from mjlumen.env import LumenEnv
    from mjlumen.lumen import Lumen, LumenParams, built_lumen
    from mjlumen.model import build_model, compile_model, write_lumen
    from mjlumen.physics import LumenPhysics
    from mjlumen.robot import RobotParams
    from mjlumen.walls import wall_runs

    robot = RobotParams()
    pool = compile_model(robot)
    pool_data = mujoco.MjData(pool)
    times: dict[str, list[float]] = {}
    for seed in seeds:
        params = _timed(times, "sample", LumenParams.sample, np.random.default_rng(seed))
        lumen = _timed(times, "lumen", Lumen, params)
        _timed(times, "built", built_lumen, params)  # drawn right before: its Lumen is kept
        _, goal_point = lumen.goal("branch")
        goal = (float(goal_point[0]), float(goal_point[1]))
        runs = _timed(times, "wall_runs", wall_runs, lumen)
        _timed(times, "write", write_lumen, pool, lumen, goal, runs)
        _timed(times, "reset_pool", lambda: (mujoco.mj_resetData(pool, pool_data), mujoco.mj_forward(pool, pool_data)))
        if recompile:
            spec = _timed(times, "build", build_model, lumen, robot, 1000.0, goal)
            model = _timed(times, "compile", spec.compile)
            start = _clock()
            data = mujoco.MjData(model)
            LumenPhysics(model, data, robot.n_links, 1000.0)
            times.setdefault("data", []).append(1e3 * (_clock() - start))
            _timed(times, "reset", lambda m=model, d=data: (mujoco.mj_resetData(m, d), mujoco.mj_forward(m, d)))

    env = LumenEnv(lumen=None)
    env.reset(seed=0)  # the model compiled, the layout cached
    model, data = env.unwrapped.physics.model, env.unwrapped.physics.data
    for seed in seeds:
        _timed(times, "env_reset", env.reset, seed=1_000_000 + seed)
        _timed(times, "bare", lambda: (mujoco.mj_resetData(model, data), mujoco.mj_forward(model, data)))
    best: dict[int, float] = {}
    for _ in range(BEST_OF):  # every lumen again, each reset a new lumen built from scratch
        for seed in seeds:
            built_lumen.cache_clear()
            start = _clock()
            env.reset(seed=1_000_000 + seed)
            best[seed] = min(best.get(seed, math.inf), 1e3 * (_clock() - start))
    times["env_best"] = list(best.values())
    env.reset(seed=0)  # the env's state as after a reset, not as after the bare reset
    return times


def _subprocess(path: Path, seeds: range, recompile: bool, clock: str) -> dict[str, list[float]]:
    """:func:`_measure` in a fresh interpreter whose ``mjlumen`` is the one under ``path``."""
    env = dict(os.environ, PYTHONPATH=str(path.resolve()))
    code = (
        f"import json, sys; sys.path.insert(0, {str(path.resolve())!r}); "
        f"sys.path.insert(1, {str(Path(__file__).resolve().parent)!r}); "
        "import bench_reset; "
        f"print(json.dumps(bench_reset._measure(range({seeds.start}, {seeds.stop}), {recompile}, {clock!r})))"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _merge(into: dict[str, list[float]], times: dict[str, list[float]]) -> None:
    for name, values in times.items():
        into.setdefault(name, []).extend(values)


def _report(args: argparse.Namespace) -> None:
    import mujoco

    import mjlumen

    here = Path(__file__).resolve().parent.parent
    current: dict[str, list[float]] = {}
    base: dict[str, list[float]] = {}
    if args.baseline is None:
        current = _measure(range(args.lumens), recompile=True, clock=args.clock)
    else:
        bounds = [args.lumens * r // args.rounds for r in range(args.rounds + 1)]
        for r in range(args.rounds):  # alternate, so that both see the same load
            seeds = range(bounds[r], bounds[r + 1])
            _merge(base, _subprocess(args.baseline, seeds, recompile=False, clock=args.clock))
            _merge(current, _subprocess(here, seeds, recompile=r == 0, clock=args.clock))
    med = {name: statistics.median(values) for name, values in current.items()}
    before = {name: statistics.median(values) for name, values in base.items()}
    for table, times in ((med, current), (before, base)):
        if table:
            table["model"] = table["wall_runs"] + table["write"] + table["reset_pool"]
            pairs = zip(times["env_reset"], times["bare"], strict=True)
            table["ratio"] = statistics.median([reset / bare for reset, bare in pairs])

    clock = "CPU time of the process" if args.clock == "cpu" else "wall time"
    print(
        f"mjlumen {mjlumen.__version__}, mujoco {mujoco.__version__}: {args.lumens} sampled lumens, medians [ms] "
        f"({clock})"
    )
    if before:
        print(f"(before: the code in `{args.baseline}`, alternating with this code in {args.rounds} rounds)\n")
        print("| step of a reset with a new lumen | before | after | after / before |")
        print("|---|---:|---:|---:|")
    else:
        print("| step of a reset with a new lumen | ms |")
        print("|---|---:|")
    rows = [*STEPS.items()]
    rows.insert(6, ("model", "of it the model part (`wall_runs` + `write_lumen` + reset)"))
    for name, label in rows:
        if before:
            print(f"| {label} | {before[name]:.3f} | {med[name]:.3f} | {med[name] / before[name]:.2f} |")
        else:
            print(f"| {label} | {med[name]:.3f} |")
    label = "env reset / bare reset (median of the per-reset ratios)"
    if before:
        print(f"| {label} | {before['ratio']:.1f} | {med['ratio']:.1f} | {med['ratio'] / before['ratio']:.2f} |")
    else:
        print(f"| {label} | {med['ratio']:.1f} |")

    recompile = sum(med[name] for name in RECOMPILE)
    print("\nThe model for a new lumen by a recompile instead (this code, median ms):")
    print(
        f"- `build_model` {med['build']:.3f} (it runs the wall capsules), compile {med['compile']:.3f}, new MjData "
        f"+ LumenPhysics {med['data']:.3f}, `mj_resetData` + `mj_forward` {med['reset']:.3f}: **{recompile:.3f}**, "
        f"against {med['model']:.3f} written"
    )


def main(argv: list[str] | None = None) -> None:
    from train._report import run_with_report

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lumens", type=int, default=200, help="sampled lumens (seeds 0, 1, ...)")
    parser.add_argument("--baseline", type=Path, help="a checkout of older code to measure side by side")
    parser.add_argument("--rounds", type=int, default=4, help="alternations with --baseline")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    parser.add_argument(
        "--clock", choices=sorted(CLOCKS), default="wall", help="wall time, or the process's CPU time (loaded machine)"
    )
    args = parser.parse_args(argv)
    if args.lumens < 1 or args.rounds < 1 or (args.baseline is not None and args.lumens < args.rounds):
        parser.error(f"--lumens={args.lumens}, --rounds={args.rounds}: need lumens >= 1 and 1 <= rounds <= lumens")
    if args.baseline is not None and not (args.baseline / "mjlumen" / "__init__.py").is_file():
        parser.error(f"--baseline={args.baseline}: no mjlumen package there")
    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
