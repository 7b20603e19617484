"""Limit-cycle scan: does any step end unsettled, and how far is every step's state from its equilibrium?

Over ``--seeds`` reset seeds × every two-action start (each pair of the discrete actions, from reset) and
``--episodes`` uniformly random episodes per env, in every registered env (setups A-D and
``Bifurcation-v0``), it runs each step and then :func:`mjlumen.equilibrium.equilibrium` on a copy: the rest
state the step's controls lead to, and the distance of the returned state's tip and link ends from it, in %
of the lumen diameter. Every step is measured (settled or not). Issue 11 item 2 asks that no step ends
unsettled more than 1% of the diameter from its equilibrium.

    python -m train.scan_limit_cycles --out results/limit_cycles.md [--seeds 200] [--episodes 50] [--workers 2]
"""

from __future__ import annotations

import argparse
import itertools
import time
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

import gymnasium
import numpy as np
from tqdm import tqdm

import mjlumen
from mjlumen.env import LumenEnv
from mjlumen.equilibrium import equilibrium
from mjlumen.experiments.backend import BACKENDS, as_finished, make_executor
from mjlumen.physics import HALF_TIMESTEP_SUBSTEPS
from mjlumen.policies import RandomPolicy
from train._report import run_with_report

LIMIT = 0.01
"""Largest distance of an unsettled step's state from its equilibrium [diameters] (issue 11 item 2)."""

RANDOM_SEED_OFFSET = 10_000
"""Reset seeds of the random episodes start here (apart from the two-action starts' seeds)."""

EPISODE_STEPS = mjlumen.MAX_EPISODE_STEPS


class Step(NamedTuple):
    """One measured step: where it came from and how far its state is from its equilibrium."""

    env_id: str
    kind: str  # "pair" or "random"
    seed: int
    actions: tuple[int, ...]  # the actions from reset up to and including this step
    settled: bool
    substeps: int
    converged: bool  # the equilibrium copy came to rest
    half_timestep: bool  # ... only at half the timestep (a limit cycle at the model's)
    tip_fraction: float  # [diameters]
    max_fraction: float  # [diameters], the largest over the link ends
    half_substeps: int = 0  # substeps the step ran at half the timestep (it had stopped making progress)


_ENVS: dict[str, LumenEnv] = {}


def _env(env_id: str) -> LumenEnv:
    """One env per id and process (its model is compiled once)."""
    if env_id not in _ENVS:
        spec = gymnasium.spec(env_id)
        _ENVS[env_id] = LumenEnv(**spec.kwargs)
    return _ENVS[env_id]


def measure_step(env: LumenEnv, env_id: str, kind: str, seed: int, actions: tuple[int, ...], info: dict) -> Step:
    """The equilibrium of the step ``env`` has just run (``info`` its info), as a :class:`Step`."""
    eq = equilibrium(env.physics, env.lumen.params.diameter)
    return Step(
        env_id,
        kind,
        seed,
        actions,
        bool(info["settled"]),
        int(info["substeps"]),
        eq.converged,
        eq.timestep < env.model.opt.timestep,
        eq.tip_fraction,
        eq.max_fraction,
        env.physics.half_timestep_substeps,
    )


def pair_starts(env_id: str, seed: int, actions: tuple[int, ...] | None = None) -> list[Step]:
    """Both steps of every two-action start from ``reset(seed=seed)`` (or of the one start ``actions``)."""
    env = _env(env_id)
    starts = [actions] if actions is not None else itertools.product(range(env.action_space.n), repeat=2)
    steps = []
    for start in starts:
        env.reset(seed=seed)
        for i, action in enumerate(start):
            *_, info = env.step(action)
            steps.append(measure_step(env, env_id, "pair", seed, tuple(start[: i + 1]), info))
    return steps


def random_episode(env_id: str, episode: int) -> list[Step]:
    """Every step of a uniformly random episode (reset seed ``RANDOM_SEED_OFFSET + episode``)."""
    env = _env(env_id)
    policy = RandomPolicy(env, seed=episode)
    obs, _ = env.reset(seed=RANDOM_SEED_OFFSET + episode)
    actions: list[int] = []
    steps = []
    for _ in range(EPISODE_STEPS):
        actions.append(policy(obs))
        obs, _, terminated, _, info = env.step(actions[-1])
        steps.append(measure_step(env, env_id, "random", RANDOM_SEED_OFFSET + episode, tuple(actions), info))
        if terminated:
            break
    return steps


def _job(job: tuple[str, str, int, int]) -> list[Step]:
    kind, env_id, first, count = job
    steps = []
    for i in range(first, first + count):
        steps.extend(pair_starts(env_id, i) if kind == "pair" else random_episode(env_id, i))
    return steps


def scan(
    env_ids: tuple[str, ...], seeds: int, episodes: int, backend: str = "process", workers: int = 2, chunk: int = 10
) -> list[Step]:
    """Every step of the scan (see the module doc), with a progress bar over the jobs."""
    jobs = [("pair", e, first, min(chunk, seeds - first)) for e in env_ids for first in range(0, seeds, chunk)]
    jobs += [("random", e, first, min(chunk, episodes - first)) for e in env_ids for first in range(0, episodes, chunk)]
    steps: list[Step] = []
    with make_executor(backend, workers) as executor, tqdm(total=len(jobs), desc="scan", unit="job") as bar:
        for _, future in as_finished(executor, _job, jobs):
            steps.extend(future.result())
            bar.update()
    return steps


def _case(step: Step) -> str:
    actions = list(step.actions) if len(step.actions) <= 4 else f"{len(step.actions)} random, last {step.actions[-1]}"
    return f"seed {step.seed}, {actions}"


def report(steps: list[Step], seconds: float, args: argparse.Namespace) -> None:
    print("# Limit-cycle scan\n")
    print(
        f"{args.seeds} reset seeds × every two-action start, and {args.episodes} random episodes (≤ "
        f"{EPISODE_STEPS} steps, reset seeds from {RANDOM_SEED_OFFSET}) per env; every step's returned state "
        "against its equilibrium (`mjlumen.equilibrium.equilibrium`: a copy stepped on with the same controls "
        "to hinge speeds < 1e-6 rad/s or link ends still within 10 µm over 200 substeps; after a limit cycle at "
        "half the timestep). A step that stopped making progress unsettled ends with up to "
        f"{HALF_TIMESTEP_SUBSTEPS} substeps at half the timestep (`LumenPhysics.settle_at_half_timestep`): "
        "'ended at dt/2' counts them, 'of them settled' those that settled there. Distances are of the link "
        f"ends (hinges and tip), largest, in % of the lumen diameter. {len(steps)} steps in {seconds:.0f} s "
        f"({args.workers} workers, {args.backend}).\n"
    )
    groups: dict[tuple[str, str], list[Step]] = defaultdict(list)
    for step in steps:
        groups[(step.env_id, step.kind)].append(step)
    print(
        "| env | starts | steps | ended at dt/2 | of them settled | unsettled | unsettled > 1% | no rest found | "
        "rest only at dt/2 | settled > 1% | settled > 5% | settled: max % (case) | settled p99 % | "
        "unsettled: max % (case) |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|")
    for (env_id, kind), group in sorted(groups.items()):
        settled = [s for s in group if s.settled]
        unsettled = [s for s in group if not s.settled]
        worst_settled = max(settled, key=lambda s: s.max_fraction, default=None)
        worst_unsettled = max(unsettled, key=lambda s: s.max_fraction, default=None)
        p99 = np.percentile([s.max_fraction for s in settled], 99) if settled else float("nan")

        def cell(s: Step | None) -> str:
            return "–" if s is None else f"{100 * s.max_fraction:.2f} ({_case(s)})"

        print(
            f"| {env_id.removeprefix('mjlumen/')} | {kind} | {len(group)} | {sum(s.half_substeps > 0 for s in group)} "
            f"| {sum(s.half_substeps > 0 and s.settled for s in group)} | {len(unsettled)} | "
            f"{sum(s.max_fraction > LIMIT for s in unsettled)} | {sum(not s.converged for s in group)} | "
            f"{sum(s.half_timestep for s in group)} | {sum(s.max_fraction > LIMIT for s in settled)} | "
            f"{sum(s.max_fraction > 0.05 for s in settled)} | {cell(worst_settled)} | {100 * p99:.2f} | "
            f"{cell(worst_unsettled)} |"
        )
    unsettled = sorted((s for s in steps if not s.settled), key=lambda s: -s.max_fraction)
    print(f"\n## Every unsettled step ({len(unsettled)})\n")
    if unsettled:
        print("| env | case | substeps | equilibrium | tip % | max % |")
        print("|---|---|---:|---|---:|---:|")
        for s in unsettled:
            rest = "none found" if not s.converged else ("at dt/2" if s.half_timestep else "at dt")
            print(
                f"| {s.env_id.removeprefix('mjlumen/')} | {s.kind}: {_case(s)} | {s.substeps} | {rest} | "
                f"{100 * s.tip_fraction:.2f} | {100 * s.max_fraction:.2f} |"
            )
    touched = sorted((s for s in steps if s.half_substeps), key=lambda s: -s.max_fraction)
    print(f"\n## Every step that ended at half the timestep ({len(touched)})\n")
    if touched:
        print("| env | case | substeps | of them at dt/2 | settled | equilibrium | tip % | max % |")
        print("|---|---|---:|---:|---|---|---:|---:|")
        for s in touched:
            rest = "none found" if not s.converged else ("at dt/2" if s.half_timestep else "at dt")
            print(
                f"| {s.env_id.removeprefix('mjlumen/')} | {s.kind}: {_case(s)} | {s.substeps} | {s.half_substeps} | "
                f"{s.settled} | {rest} | {100 * s.tip_fraction:.2f} | {100 * s.max_fraction:.2f} |"
            )
    failing = [s for s in unsettled if s.max_fraction > LIMIT]
    print(f"\nUnsettled steps more than {100 * LIMIT:.0f}% of the diameter from equilibrium: {len(failing)}.")
    print(f"Unsettled steps whose equilibrium copy found no rest: {sum(not s.converged for s in unsettled)}.")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=200, help="reset seeds of the two-action starts per env")
    parser.add_argument("--episodes", type=int, default=50, help="random episodes per env")
    parser.add_argument(
        "--envs",
        nargs="+",
        default=list(mjlumen.env_ids("v0")),
        help="registered env ids (default: the v0 ids; v1 differs only in the observation's units)",
    )
    parser.add_argument("--backend", choices=BACKENDS, default="process")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    for name in ("seeds", "episodes"):
        if getattr(args, name) < 0:
            parser.error(f"--{name}={getattr(args, name)}: must be >= 0")
    unknown = sorted(set(args.envs) - set(mjlumen.ENV_IDS))
    if unknown:
        parser.error(f"--envs: unknown {unknown}; registered: {list(mjlumen.ENV_IDS)}")

    def run() -> None:
        start = time.perf_counter()
        steps = scan(tuple(args.envs), args.seeds, args.episodes, args.backend, args.workers)
        report(steps, time.perf_counter() - start, args)

    run_with_report(run, args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
