"""Does vectorising help? The batched env's raw steps/s beside the single env's, and SB3 training throughput.

1. Raw env steps per second under uniformly random actions (autoresets included): the batched vector env
   (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, one ``mujoco.batch.Batch``) at
   ``--sizes`` copies and 1 and 2 threads, each beside one single env (``gymnasium.make``) doing the same
   copies' work copy after copy (same seeds, same actions: the same trajectories and substeps), measured
   just before it; the ratio (median of the repeats) is comparable on a loaded machine, the rates are not.
2. SB3 PPO and DQN training throughput (env steps per second of ``model.learn``, median of ``--repeats``)
   on setup A: DummyVecEnv (one process) with 1, 4 and 8 envs, SubprocVecEnv with 2 (this machine has 2
   cores) and the batched env (``--vec batched`` of ``train.dqn`` / ``train.ppo``) with 4, 8 and 32 copies
   on 2 threads.
3. Where a step's time goes (``--phase-steps``, 0 skips): the CPU time per 1,000 env steps of each phase of
   the single env and of the batched env at 32 copies on one thread (all its work then runs in this thread,
   so process CPU time is the work done, and it is comparable on a loaded machine), the same actions as in 1.
   Each phase is timed by wrapping its function (``time.process_time``, about 1 µs per call); "the rest"
   is the step's remaining Python (loops, argument checks, infos of the single env, resets). Then the wall
   time per env step of each phase on the calling thread of the batched env on 2 threads (what runs in
   parallel and what does not: the Amdahl split), beside the single env's.
4. With ``--baseline DIR`` (a checkout of older code, e.g. ``git archive main | tar -x -C DIR``): the batched
   env's CPU steps/s at 32 copies on one thread, and the single env's, for this code and that code, each in
   a subprocess with ``PYTHONPATH`` on its code, alternating ``--repeats`` times over the same actions.

    python -m train.bench_vec [--timesteps 8192] [--repeats 3] [--raw-steps 4096] [--phase-steps 4096]
        [--baseline DIR] [--out results/bench_vec.md]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from mjlumen.experiments.arguments import int_in
from mjlumen.experiments.deep import _policy_kwargs, load_hyperparams, make_vec
from train._report import check_out, run_with_report

ENV_ID = "mjlumen/Bifurcation-A-v0"
RAW_ENV_IDS = ("mjlumen/Bifurcation-A-v0", "mjlumen/Bifurcation-v0")
SIZES = (8, 16, 32, 64)
THREADS = (1, 2)


def _actions(num_envs: int, steps: int, n_actions: int, seed: int) -> np.ndarray:
    """(steps // num_envs, num_envs) uniformly random actions: the same for the batched env and its baseline."""
    return np.random.default_rng(seed).integers(0, n_actions, (max(1, steps // num_envs), num_envs))


def _single_rate(env_id: str, actions: np.ndarray, seed: int) -> float:
    """Env steps/s of one single env (``gymnasium.make``) doing the batched copies' work, copy after copy.

    Copy i is the single env reset with ``seed + i`` and stepped with column i of ``actions``, resetting
    at the step after an episode's end (Gymnasium's NEXT_STEP autoreset, a step too): the same trajectories,
    substeps and resets as the batched env's copies, so the ratio measures the implementation only.
    """
    import gymnasium as gym

    env = gym.make(env_id)
    elapsed = 0.0
    for i, column in enumerate(actions.T.tolist()):
        env.reset(seed=seed + i)  # untimed, as the batched env's reset(seed=...)
        ended = False
        start = time.perf_counter()
        for action in column:
            if ended:
                env.reset()
                ended = False
            else:
                _, _, terminated, truncated, _ = env.step(action)
                ended = terminated or truncated
        elapsed += time.perf_counter() - start
    return actions.size / elapsed


def _batched_rate(env_id: str, actions: np.ndarray, nthread: int, seed: int, pipeline: bool = False) -> float:
    import gymnasium as gym

    num_envs = actions.shape[1]
    venv = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", nthread=nthread, pipeline=pipeline
    )
    venv.reset(seed=seed)
    start = time.perf_counter()
    for row in actions:
        venv.step(row)
    rate = actions.size / (time.perf_counter() - start)
    venv.close()
    return rate


def _raw(args: argparse.Namespace) -> None:
    configs = [(n, t, False) for n in args.sizes for t in THREADS]
    configs += [(n, t, True) for n in args.sizes if n == 32 for t in THREADS]
    print(
        f"Raw env steps/s under uniformly random actions, {args.raw_steps} env steps per measurement (autoresets "
        f"included), median of {args.repeats} repeats. Each batched configuration is compared with one single env "
        "(`gymnasium.make`) doing the same copies' work (the same seeds and actions, copy after copy), measured "
        "just before it; ratio = batched / single of the same repeat (median). threads: the batch's; "
        "`pipelined`: pipeline=True (the default is False).\n"
    )
    print("| env | copies | threads | single env steps/s | batched steps/s | ratio |")
    print("|---|---:|---|---:|---:|---:|")
    for env_id in RAW_ENV_IDS:
        for n, t, pipeline in configs:
            singles, rates, ratios = [], [], []
            for repeat in range(args.repeats):
                actions = _actions(n, args.raw_steps, 3, repeat)
                single = _single_rate(env_id, actions, repeat)
                rate = _batched_rate(env_id, actions, t, repeat, pipeline)
                singles.append(single)
                rates.append(rate)
                ratios.append(rate / single)
            threads = f"{t}" + (", pipelined" if pipeline else "")
            print(
                f"| {env_id.split('/')[1]} | {n} | {threads} | {statistics.median(singles):.0f} | "
                f"{statistics.median(rates):.0f} | {statistics.median(ratios):.2f} |"
            )
    print()


def _train_rate(algo: str, kind: str, n_envs: int, timesteps: int, seed: int) -> float:
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    params = load_hyperparams(algo, ENV_ID)
    for key in ("total_timesteps", "n_envs", "policy"):
        params.pop(key)
    params["policy_kwargs"] = _policy_kwargs(params.get("policy_kwargs"))
    if algo == "ppo":
        params["n_steps"] = max(32, params["n_steps"] * 4 // n_envs)  # the same rollout size in env steps
    if kind == "SubprocVecEnv":
        venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, vec_env_cls=SubprocVecEnv)
    else:
        venv = make_vec(ENV_ID, n_envs, seed, "batched" if kind == "batched" else "dummy", nthread=2)
    model = {"dqn": DQN, "ppo": PPO}[algo]("MlpPolicy", venv, seed=seed, verbose=0, **params)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    elapsed = time.perf_counter() - start
    venv.close()
    return timesteps / elapsed


def _sb3(args: argparse.Namespace) -> None:
    configs = [
        ("DummyVecEnv", 1),
        ("DummyVecEnv", 4),
        ("DummyVecEnv", 8),
        ("SubprocVecEnv", 2),
        ("batched", 4),
        ("batched", 8),
        ("batched", 32),
    ]
    print(f"SB3 training throughput on {ENV_ID}, {args.timesteps} env steps, median of {args.repeats}\n")
    print("| algorithm | VecEnv | envs | env steps/s |")
    print("|---|---|---:|---:|")
    for algo in ("ppo", "dqn"):
        for kind, n_envs in configs:
            rates = [_train_rate(algo, kind, n_envs, args.timesteps, seed) for seed in range(args.repeats)]
            name = "batched (`--vec batched`, 2 threads)" if kind == "batched" else kind
            print(f"| {algo.upper()} | {name} | {n_envs} | {statistics.median(rates):.0f} |")


PHASE_COPIES = 32

SINGLE_PHASES = (
    ("physics", "mj_step"),
    ("settle checks", "is_quasi_static"),
    ("measurement", "finish_step + task.after_step"),
)
BATCHED_PHASES = (
    ("physics", "batch.step"),
    ("physics, walls relaxing", "mj_step"),
    ("copy back", "batch.get_data"),
    ("settle checks, speeds", "speeds_at_rest_rows"),
    ("settle checks, walls", "walls_at_rest"),
    ("settle checks, walls relaxing", "is_quasi_static"),
    ("measurement", "finish_step + task.after_step"),
    ("infos", "_batch_infos"),
)


@contextlib.contextmanager
def _patched(
    patches: list[tuple[Any, str, str]], clock: Callable[[], float] = time.process_time
) -> Iterator[Counter[str]]:
    """Wrap each ``(owner, attribute, phase)`` with a timer (``clock``: CPU time by default) for the duration;
    yields the seconds per phase."""
    seconds: Counter[str] = Counter()
    originals = [(owner, name, getattr(owner, name)) for owner, name, _ in patches]

    def wrap(function: Callable[..., Any], phase: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                seconds[phase] += clock() - start

        return timed

    try:
        for (owner, name, phase), (_, _, original) in zip(patches, originals, strict=True):
            setattr(owner, name, wrap(original, phase))
        yield seconds
    finally:
        for owner, name, original in originals:
            setattr(owner, name, original)


def _single_phases(env_id: str, actions: np.ndarray, seed: int) -> tuple[float, Counter[str]]:
    """CPU seconds of the single env doing the batched copies' work (as ``_single_rate``), and per phase."""
    import gymnasium as gym
    import mujoco

    import mjlumen.physics
    from mjlumen.physics import LumenPhysics
    from mjlumen.task import LumenTask

    env = gym.make(env_id)
    patches = [
        (mujoco, "mj_step", "physics"),
        (mjlumen.physics, "is_quasi_static", "settle checks"),
        (LumenPhysics, "finish_step", "measurement"),
        (LumenTask, "after_step", "measurement"),
    ]
    total = 0.0
    with _patched(patches) as seconds:
        for i, column in enumerate(actions.T.tolist()):
            env.reset(seed=seed + i)
            ended = False
            start = time.process_time()
            for action in column:
                if ended:
                    env.reset()
                    ended = False
                else:
                    _, _, terminated, truncated, _ = env.step(action)
                    ended = terminated or truncated
            total += time.process_time() - start
    env.close()
    return total, seconds


def _batched_phases(env_id: str, actions: np.ndarray, seed: int) -> tuple[float, Counter[str]]:
    """CPU seconds of the batched env on one thread over ``actions``, and per phase."""
    import gymnasium as gym
    import mujoco

    import mjlumen.physics
    import mjlumen.vector
    from mjlumen.vector import LumenVectorEnv

    venv = gym.make_vec(env_id, num_envs=actions.shape[1], vectorization_mode="vector_entry_point", nthread=1)
    venv.reset(seed=seed)
    patches = [
        (venv.batch, "step", "physics"),
        (mujoco, "mj_step", "physics, walls relaxing"),  # a copy settling on its own data (settle_from)
        (mjlumen.physics, "is_quasi_static", "settle checks, walls relaxing"),
        (venv.batch, "get_data", "copy back"),
        (mjlumen.vector, "speeds_at_rest_rows", "settle checks, speeds"),
        (mjlumen.vector, "walls_at_rest", "settle checks, walls"),
        (LumenVectorEnv, "_measure", "measurement"),
        (LumenVectorEnv, "_batch_infos", "infos"),
    ]
    with _patched(patches) as seconds:
        start = time.process_time()
        for row in actions:
            venv.step(row)
        total = time.process_time() - start
    venv.close()
    return total, seconds


WALL_PHASES = (
    ("physics in the batch", "batch.step"),
    ("waiting for the relax threads", "wait"),
    ("copy back", "batch.get_data"),
    ("settle checks", "speeds_at_rest_rows + walls_at_rest"),
    ("measurement", "finish_step + task.after_step"),
    ("infos", "_batch_infos"),
)


def _batched_wall_phases(
    env_id: str, actions: np.ndarray, seed: int, nthread: int
) -> tuple[float, float, Counter[str]]:
    """(wall seconds, process CPU seconds, wall seconds per phase on the calling thread) of the batched env on
    ``nthread`` threads over ``actions``. On several threads the batch's own threads and the relax threads (the
    copies whose walls still relax, ``LumenPhysics.settle_from`` after the batch) work while this thread waits in
    ``batch.step`` and in ``wait``; everything else on this thread is serial."""
    import gymnasium as gym

    import mjlumen.vector
    from mjlumen.vector import LumenVectorEnv

    venv = gym.make_vec(env_id, num_envs=actions.shape[1], vectorization_mode="vector_entry_point", nthread=nthread)
    venv.reset(seed=seed)
    patches = [
        (venv.batch, "step", "physics in the batch"),
        (mjlumen.vector, "wait", "waiting for the relax threads"),
        (venv.batch, "get_data", "copy back"),
        (mjlumen.vector, "speeds_at_rest_rows", "settle checks"),
        (mjlumen.vector, "walls_at_rest", "settle checks"),
        (LumenVectorEnv, "_measure", "measurement"),
        (LumenVectorEnv, "_batch_infos", "infos"),
    ]
    with _patched(patches, time.perf_counter) as seconds:
        wall, cpu = time.perf_counter(), time.process_time()
        for row in actions:
            venv.step(row)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    venv.close()
    return wall, cpu, seconds


def _wall_phases(args: argparse.Namespace) -> None:
    print(
        f"Wall µs per env step by phase on the calling thread, batched on {THREADS[-1]} threads, {PHASE_COPIES} "
        f"copies, the actions of the table above, median of {args.repeats} repeats, beside the single env's wall "
        "µs per env step on the same actions (measured just before). The batch's threads work while this thread "
        "waits in `batch.step`, the relax threads (the copies whose walls still relax, settled after the batch) "
        "while it waits in `wait`; the rest runs on this thread alone (Python: one thread at a time). CPU / wall: "
        "the process's CPU time over the wall time (2 = both cores busy).\n"
    )
    print("| env | phase | function | wall µs / step | share |")
    print("|---|---|---|---:|---:|")
    for env_id in RAW_ENV_IDS:
        runs, singles = [], []
        for repeat in range(args.repeats):
            actions = _actions(PHASE_COPIES, args.phase_steps, 3, repeat)
            singles.append(_single_rate(env_id, actions, repeat))
            runs.append(_batched_wall_phases(env_id, actions, repeat, THREADS[-1]))
        steps = max(1, args.phase_steps // PHASE_COPIES) * PHASE_COPIES
        name = env_id.split("/")[1]
        total = statistics.median(wall for wall, _, _ in runs) * 1e6 / steps
        rows = [(phase, function, [seconds[phase] for _, _, seconds in runs]) for phase, function in WALL_PHASES]
        rows.append(("the rest", "", [wall - sum(seconds.values()) for wall, _, seconds in runs]))
        for phase, function, values in rows:
            us = statistics.median(values) * 1e6 / steps
            fn = f"`{function}`" if function else ""
            print(f"| {name} | {phase} | {fn} | {us:.0f} | {us / total:.0%} |")
        utilisation = statistics.median(cpu / wall for wall, cpu, _ in runs)
        single = 1e6 / statistics.median(singles)
        print(f"| {name} | **total** (CPU / wall {utilisation:.2f}) | | **{total:.0f}** | |")
        print(f"| {name} | single env | | {single:.0f} | |")
    print()


def _phases(args: argparse.Namespace) -> None:
    print(
        f"CPU ms per 1,000 env steps by phase, uniformly random actions, {args.phase_steps} env steps, "
        f"{PHASE_COPIES} copies, median of {args.repeats} repeats; batched on 1 thread (process CPU time, "
        "comparable under load; the timers add about 1 µs per timed call). single: one env doing the copies' "
        "work copy after copy, as in the table above.\n"
    )
    print("| env | front end | phase | function | CPU ms / 1000 steps | share |")
    print("|---|---|---|---|---:|---:|")
    for env_id in RAW_ENV_IDS:
        runs: dict[str, list[tuple[float, Counter[str]]]] = {"single": [], "batched": []}
        for repeat in range(args.repeats):
            actions = _actions(PHASE_COPIES, args.phase_steps, 3, repeat)
            runs["single"].append(_single_phases(env_id, actions, repeat))
            runs["batched"].append(_batched_phases(env_id, actions, repeat))
        per_step = 1000.0 / (max(1, args.phase_steps // PHASE_COPIES) * PHASE_COPIES)
        for front, phases in (("single", SINGLE_PHASES), ("batched", BATCHED_PHASES)):
            totals = [total for total, _ in runs[front]]
            rows = [(phase, function, [seconds[phase] for _, seconds in runs[front]]) for phase, function in phases]
            rest = [total - sum(seconds.values()) for total, seconds in runs[front]]
            rows.append(("the rest", "", rest))
            total_ms = statistics.median(totals) * 1e3 * per_step
            name = env_id.split("/")[1]
            for phase, function, values in rows:
                ms = statistics.median(values) * 1e3 * per_step
                fn = f"`{function}`" if function else ""
                print(f"| {name} | {front} | {phase} | {fn} | {ms:.0f} | {ms / total_ms:.0%} |")
            print(f"| {name} | {front} | **total** | | **{total_ms:.0f}** | |")
    print()


def _cpu_rates(env_id: str, steps: int, repeat: int) -> tuple[float, float]:
    """(single, batched on one thread) env steps per CPU second at ``PHASE_COPIES`` copies, untimed phases."""
    import gymnasium as gym

    actions = _actions(PHASE_COPIES, steps, 3, repeat)
    env = gym.make(env_id)
    single = 0.0
    for i, column in enumerate(actions.T.tolist()):
        env.reset(seed=repeat + i)
        ended = False
        start = time.process_time()
        for action in column:
            if ended:
                env.reset()
                ended = False
            else:
                _, _, terminated, truncated, _ = env.step(action)
                ended = terminated or truncated
        single += time.process_time() - start
    venv = gym.make_vec(env_id, num_envs=PHASE_COPIES, vectorization_mode="vector_entry_point", nthread=1)
    venv.reset(seed=repeat)
    start = time.process_time()
    for row in actions:
        venv.step(row)
    batched = time.process_time() - start
    venv.close()
    return actions.size / single, actions.size / batched


def _cpu_rates_of(code: Path, env_id: str, steps: int, repeat: int) -> tuple[float, float]:
    """:func:`_cpu_rates` in a fresh interpreter whose ``mjlumen`` is the one under ``code``."""
    here = Path(__file__).resolve().parent
    script = (
        f"import json, sys; sys.path.insert(0, {str(code.resolve())!r}); sys.path.insert(1, {str(here)!r}); "
        "import bench_vec, mjlumen; assert mjlumen.__file__.startswith(sys.path[0]), mjlumen.__file__; "
        f"print(json.dumps(bench_vec._cpu_rates({env_id!r}, {steps}, {repeat})))"
    )
    env = dict(os.environ, PYTHONPATH=str(code.resolve()))
    out = subprocess.run([sys.executable, "-c", script], env=env, check=True, capture_output=True, text=True)
    return tuple(json.loads(out.stdout.strip().splitlines()[-1]))


def _baseline(args: argparse.Namespace) -> None:
    here = Path(__file__).resolve().parent.parent
    print(
        f"Before / after: env steps per CPU second at {PHASE_COPIES} copies, batched on 1 thread, "
        f"{args.phase_steps} env steps, median of {args.repeats} alternations (before: the code in "
        f"`{args.baseline}`, each run in a subprocess on its own code).\n"
    )
    print("| env | code | single env steps/CPU s | batched steps/CPU s | ratio |")
    print("|---|---|---:|---:|---:|")
    for env_id in RAW_ENV_IDS:
        runs: dict[str, list[tuple[float, float]]] = {"before": [], "after": []}
        for repeat in range(args.repeats):
            runs["before"].append(_cpu_rates_of(args.baseline, env_id, args.phase_steps, repeat))
            runs["after"].append(_cpu_rates_of(here, env_id, args.phase_steps, repeat))
        for code, rates in runs.items():
            single = statistics.median(s for s, _ in rates)
            batched = statistics.median(b for _, b in rates)
            ratio = statistics.median(b / s for s, b in rates)
            print(f"| {env_id.split('/')[1]} | {code} | {single:.0f} | {batched:.0f} | {ratio:.2f} |")
    print()


def _run(args: argparse.Namespace) -> None:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{os.cpu_count()} CPUs, 1-minute load average at the start: {load:.1f}\n")
    if args.raw_steps:
        _raw(args)
    if args.phase_steps:
        _phases(args)
        _wall_phases(args)
    if args.baseline is not None:
        _baseline(args)
    if args.timesteps:
        _sb3(args)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int_in(0, 10**7), default=8192, help="SB3 env steps per run (0: skip)")
    parser.add_argument("--repeats", type=int_in(1, 100), default=3)
    parser.add_argument(
        "--raw-steps", type=int_in(0, 10**7), default=4096, help="env steps per raw measurement (0: skip)"
    )
    parser.add_argument(
        "--phase-steps", type=int_in(0, 10**7), default=4096, help="env steps per phase breakdown (0: skip)"
    )
    parser.add_argument("--sizes", type=int_in(1, 4096), nargs="+", default=list(SIZES), help="batched copies")
    parser.add_argument("--baseline", type=Path, help="a checkout of older code, measured beside this one")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if args.baseline is not None and not (args.baseline / "mjlumen" / "__init__.py").is_file():
        parser.error(f"--baseline={args.baseline}: no mjlumen package there")
    if args.baseline is not None and not args.phase_steps:
        parser.error("--baseline: needs --phase-steps > 0 (the env steps of each measurement)")
    check_out(parser, args.out)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
