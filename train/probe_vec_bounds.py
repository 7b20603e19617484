"""Where the batched env's speed-up on 2 cores stops: the same copies split in two halves, on two threads or
two processes.

Under uniformly random actions (autoresets included, the actions of ``train.bench_vec``) at ``--copies`` N,
each configuration beside one single env (``gymnasium.make``) doing the same copies' work copy after copy,
measured just before it (ratio = its env steps/s over the single env's of the same repeat, median of
``--repeats``):

1. ``batched, 2 threads``: the batched vector env on 2 threads (one ``mujoco.batch.Batch``), as ``bench_vec``.
2. ``2 halves, 2 threads``: two batched envs of N/2 copies on 1 thread each (copies 0..N/2-1 and N/2..N-1:
   the same seeds, so the same trajectories), stepped side by side, one from a worker thread; their Python
   shares the GIL. At Python's switch interval (5 ms) and at 0.2 ms (``sys.setswitchinterval``).
3. ``2 halves, 2 processes``: the second half in a worker process, actions sent and step results (observations,
   rewards, infos) returned over a pipe each step: no shared GIL, the pickling and the wait for the slower
   half paid.

    python -m train.probe_vec_bounds [--copies 32] [--steps 2048] [--repeats 3] [--out results/probe_vec_bounds.md]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np

from mjlumen.experiments.arguments import int_in
from mjlumen.vector import LumenVectorEnv
from train._report import check_out, run_with_report
from train.bench_vec import RAW_ENV_IDS, _actions, _batched_rate, _single_rate


def _make(env_id: str, num_envs: int, seed: int) -> LumenVectorEnv:
    import gymnasium as gym

    import mjlumen  # noqa: F401 (registers the ids)

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", nthread=1)
    venv.reset(seed=seed)
    assert isinstance(venv, LumenVectorEnv), type(venv)
    return venv


def _threads_rate(env_id: str, actions: np.ndarray, seed: int, switch_interval: float) -> float:
    """Env steps/s of the two halves stepped side by side from two threads of this process."""
    half = actions.shape[1] // 2
    first, second = _make(env_id, half, seed), _make(env_id, actions.shape[1] - half, seed + half)
    before = sys.getswitchinterval()
    sys.setswitchinterval(switch_interval)
    try:
        with ThreadPoolExecutor(1) as worker:
            start = time.perf_counter()
            for row in actions:
                other = worker.submit(second.step, row[half:])
                first.step(row[:half])
                other.result()
            rate = actions.size / (time.perf_counter() - start)
    finally:
        sys.setswitchinterval(before)
    first.close()
    second.close()
    return rate


def _serve(conn: Connection, env_id: str, num_envs: int, seed: int) -> None:
    """The worker process: one batched env of ``num_envs`` copies, stepped with the actions it receives."""
    venv = _make(env_id, num_envs, seed)
    conn.send("ready")
    while (row := conn.recv()) is not None:
        conn.send(venv.step(row))
    venv.close()


def _processes_rate(env_id: str, actions: np.ndarray, seed: int) -> float:
    """Env steps/s of the two halves, the second in a worker process."""
    half = actions.shape[1] // 2
    first = _make(env_id, half, seed)
    context = multiprocessing.get_context("spawn")
    here, there = context.Pipe()
    worker = context.Process(target=_serve, args=(there, env_id, actions.shape[1] - half, seed + half))
    worker.start()
    try:
        if here.recv() != "ready":
            raise RuntimeError("the worker process did not start")
        start = time.perf_counter()
        for row in actions:
            here.send(row[half:])
            first.step(row[:half])
            here.recv()
        rate = actions.size / (time.perf_counter() - start)
        here.send(None)
    finally:
        worker.join(timeout=60)
        if worker.is_alive():
            worker.terminate()
    first.close()
    return rate


def _run(args: argparse.Namespace) -> None:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{os.cpu_count()} CPUs, 1-minute load average at the start: {load:.1f}\n")
    print(
        f"Env steps/s under uniformly random actions at {args.copies} copies, {args.steps} env steps per "
        f"measurement (autoresets included), median of {args.repeats} repeats; ratio = rate / the single env's "
        "rate on the same actions, measured just before it.\n"
    )
    print("| env | configuration | single env steps/s | steps/s | ratio |")
    print("|---|---|---:|---:|---:|")
    configurations = (
        ("batched, 2 threads", lambda env_id, actions, seed: _batched_rate(env_id, actions, 2, seed)),
        ("2 halves, 2 threads", lambda env_id, actions, seed: _threads_rate(env_id, actions, seed, 0.005)),
        ("2 halves, 2 threads, switch interval 0.2 ms", lambda e, a, s: _threads_rate(e, a, s, 0.0002)),
        ("2 halves, 2 processes", _processes_rate),
    )
    for env_id in RAW_ENV_IDS:
        for name, rate_of in configurations:
            singles, rates, ratios = [], [], []
            for repeat in range(args.repeats):
                actions = _actions(args.copies, args.steps, 3, repeat)
                single = _single_rate(env_id, actions, repeat)
                rate = rate_of(env_id, actions, repeat)
                singles.append(single)
                rates.append(rate)
                ratios.append(rate / single)
            print(
                f"| {env_id.split('/')[1]} | {name} | {statistics.median(singles):.0f} | "
                f"{statistics.median(rates):.0f} | {statistics.median(ratios):.2f} |"
            )
    print()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int_in(2, 4096), default=32, help="copies, split in two halves")
    parser.add_argument("--steps", type=int_in(1, 10**7), default=2048, help="env steps per measurement")
    parser.add_argument("--repeats", type=int_in(1, 100), default=3)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    check_out(parser, args.out)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
