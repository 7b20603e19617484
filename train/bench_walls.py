"""Are the walls relaxed when a step reports settled? Contact force against k2·Δ, wall energy against equilibrium.

For each setting (``new``: this version; ``old``: the settle test on hinge and carriage speeds alone, the wall
energy from the penetrations ½k2ΣΔ², the carriage mass 2.5e-4 kg and the contact damping ratio 1.5, as before
issue 11), in setups A-D, seeded
rollouts of the heuristic (20% random actions, so that the chain meets the walls) and of a uniformly random
policy. At every settled step:

- F/(k2·Δ) of every wall contact (F its normal force, Δ = −dist its penetration), over all contacts and over
  those with k2·Δ ≥ 1 mN (the rest only graze the wall);
- ``info["energy_wall"]`` against the equilibrium value: a copy of the state stepped on ``--relax`` substeps with
  the same controls, where every penetration has relaxed (F = k2·Δ there, so ½k2ΣΔ² = ½ΣF²/k2). States where
  both are below 1 nJ are left out (a grazing contact: any ratio).

``--cycles`` adds the limit-cycle scan: every two-action start after ``--cycle-seeds`` reset seeds per setup;
a step that hits the substep cap is unsettled, and its tip is compared with a copy settled far further. And the
same for 1000 uniformly random steps in random lumens per reset seed 0 … ``--cycle-seeds``/20 − 1.

    python -m train.bench_walls [--seeds 3] [--steps 60] [--setups ABCD] [--settings old new] [--cycles]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import itertools
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from mjlumen import contact, model
from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS
from mjlumen.physics import LumenPhysics
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import RobotParams
from train._report import run_with_report

OLD_CARRIAGE_MASS = 2.5e-4
"""insertion_armature [kg] before issue 11."""

OLD_DAMPRATIO = 1.5
"""Contact damping ratio ζ before issue 11."""


@contextlib.contextmanager
def old_contacts() -> Iterator[None]:
    """Models compiled inside use the contact damping ratio of before issue 11 (the compile cache is cleared
    on entry and exit, so that no model of either setting leaks into the other)."""
    saved = contact.CONTACT_DAMPRATIO
    model._compiled.cache_clear()
    contact.CONTACT_DAMPRATIO = OLD_DAMPRATIO
    try:
        yield
    finally:
        contact.CONTACT_DAMPRATIO = saved
        model._compiled.cache_clear()

SETTINGS = ("old", "new")
GRAZING_FORCE = 1e-3  # [N]
ENERGY_FLOOR = 1e-9  # [J]


def use_old_settle(physics: LumenPhysics) -> None:
    """Make ``physics.settle`` test the hinge and carriage speeds alone, as before issue 11."""
    if not isinstance(physics.settle, functools.partial):
        physics.settle = functools.partial(type(physics).settle, physics, relax_walls=False)


def make_env(setup: str, setting: str) -> LumenEnv:
    """The setup's env with the setting's physics (``old``: as before issue 11)."""
    if setting == "new":
        return LumenEnv(lumen=setup)
    with old_contacts():
        env = LumenEnv(lumen=setup, robot=RobotParams(insertion_armature=OLD_CARRIAGE_MASS))
    use_old_settle(env.physics)
    return env


def wall_contacts(env: LumenEnv) -> tuple[np.ndarray, np.ndarray]:
    """(penetration Δ [m], normal force F [N]) of every wall contact of the current state."""
    load = env.physics.wall_load()
    return load.penetration, load.force


def reported_energy(env: LumenEnv, setting: str, info: dict) -> float:
    """``info["energy_wall"]`` of this version; before issue 11 it was ½k2ΣΔ² of the penetrations."""
    if setting == "new":
        return info["energy_wall"]
    penetration, _ = wall_contacts(env)
    return 0.5 * env.wall_stiffness * float(np.dot(penetration, penetration))


def equilibrium_energy(env: LumenEnv, substeps: int) -> float:
    """½k2ΣΔ² after ``substeps`` more substeps with the same controls (the state is restored)."""
    model, data = env.model, env.data
    saved = mujoco.MjData(model)
    mujoco.mj_copyData(saved, model, data)
    mujoco.mj_step(model, data, substeps)
    penetration, _ = wall_contacts(env)
    energy = 0.5 * env.wall_stiffness * float(np.dot(penetration, penetration))
    mujoco.mj_copyData(data, model, saved)
    return energy


def rollouts(setting: str, setups: str, seeds: int, steps: int, relax: int) -> dict[str, list]:
    """Ratios F/(k2·Δ) (all, loaded) and energy_wall/equilibrium at settled steps; step and substep counts."""
    out: dict[str, list] = {"ratio": [], "loaded": [], "energy": [], "settled": [], "substeps": [], "per_link": []}
    for setup in setups:
        env = make_env(setup, setting)
        for policy_name, seed in itertools.product(("heuristic", "random"), range(seeds)):
            rng = np.random.default_rng(seed)
            obs, _ = env.reset(seed=seed)
            heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=seed)
            for _ in range(steps):
                explore = policy_name == "random" or rng.random() < 0.2
                obs, _, terminated, truncated, info = env.step(random_policy(obs) if explore else heuristic(obs))
                out["settled"].append(info["settled"])
                out["substeps"].append(info["substeps"])
                if info["settled"]:
                    penetration, force = wall_contacts(env)
                    links = env.physics.wall_load().link
                    out["per_link"].extend(np.bincount(links)[np.unique(links)].tolist())
                    spring = env.wall_stiffness * penetration
                    touching = spring > 0.0
                    out["ratio"].extend(force[touching] / spring[touching])
                    out["loaded"].extend(force[spring >= GRAZING_FORCE] / spring[spring >= GRAZING_FORCE])
                    reported = reported_energy(env, setting, info)
                    equilibrium = equilibrium_energy(env, relax)
                    if max(reported, equilibrium) >= ENERGY_FLOOR:
                        out["energy"].append(reported / equilibrium if equilibrium > 0 else np.inf)
                if terminated or truncated:
                    break
    return out


def _ratio_row(name: str, setting: str, values: list) -> str:
    v = np.asarray(values)
    if not v.size:
        return f"| {setting} | {name} | 0 | – | – | – | – | – |"
    p10, median, p90 = np.percentile(v, [10, 50, 90])
    within2, within5 = (np.abs(v - 1) <= 0.02).mean(), (np.abs(v - 1) <= 0.05).mean()
    return (
        f"| {setting} | {name} | {v.size} | {median:.3f} | {p10:.3f} | {p90:.3f} | {100 * within2:.0f}% "
        f"| {100 * within5:.0f}% |"
    )


def cycle_scan(setting: str, setups: str, seeds: int) -> tuple[int, list[tuple[str, int, tuple[int, int], float]]]:
    """Every two-action start after each reset seed: (steps run, unsettled steps with their distance from a
    copy settled to 1e-6 rad/s, in % of the lumen diameter)."""
    steps, unsettled = 0, []
    for setup in setups:
        env = make_env(setup, setting)
        diameter = SETUPS[setup].diameter
        for seed, pair in itertools.product(range(seeds), itertools.product(range(3), repeat=2)):
            env.reset(seed=seed)
            for action in pair:
                _, _, terminated, _, info = env.step(action)
                steps += 1
                if not info["settled"]:
                    unsettled.append((setup, seed, pair, 100 * _far_distance(env) / diameter))
                if terminated:
                    break
    return steps, unsettled


def _far_distance(env: LumenEnv) -> float:
    """Distance [m] of the tip from where a copy of the state settles to 1e-6 rad/s (the state is restored)."""
    tip = env.physics.tip_position()
    saved = mujoco.MjData(env.model)
    mujoco.mj_copyData(saved, env.model, env.data)
    env.physics.settle(max_substeps=2000, tolerance=1e-6)
    far = env.physics.tip_position()
    mujoco.mj_copyData(env.data, env.model, saved)
    mujoco.mj_kinematics(env.model, env.data)
    return float(np.linalg.norm(tip - far))


def random_lumens(setting: str, seeds: int, steps: int) -> tuple[int, list[float]]:
    """Uniformly random actions in random lumens (a new one every episode): (steps, the unsettled steps'
    distances from equilibrium in % of the target daughter's diameter)."""
    if setting == "old":
        with old_contacts():
            env = LumenEnv(lumen=None, robot=RobotParams(insertion_armature=OLD_CARRIAGE_MASS))
    else:
        env = LumenEnv(lumen=None)
    distances = []
    for seed in range(seeds):
        obs, _ = env.reset(seed=seed)
        policy = RandomPolicy(env, seed=seed)
        for _ in range(steps):
            if setting == "old":
                use_old_settle(env.physics)
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if not info["settled"]:
                distances.append(100 * _far_distance(env) / env.task.target_diameter)
            if terminated or truncated or env.task.insertion >= env.robot.length:
                obs, _ = env.reset()
    return seeds * steps, distances


def _run(args: argparse.Namespace) -> None:
    results = {s: rollouts(s, args.setups, args.seeds, args.steps, args.relax) for s in args.settings}
    print(
        f"Setups {args.setups}, {args.seeds} seeds × (heuristic with 20% random actions, uniformly random), "
        f"{args.steps} steps; equilibrium = {args.relax} more substeps with the same controls.\n"
    )
    print("| setting | steps | settled | mean substeps |")
    print("|---|---:|---:|---:|")
    for setting, out in results.items():
        settled = np.mean(out["settled"])
        print(f"| {setting} | {len(out['settled'])} | {100 * settled:.1f}% | {np.mean(out['substeps']):.1f} |")
    print("\nF/(k2·Δ) of every wall contact at settled steps (loaded: k2·Δ ≥ 1 mN)\n")
    print("| setting | contacts | n | median | p10 | p90 | within 2% | within 5% |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for setting, out in results.items():
        print(_ratio_row("all", setting, out["ratio"]))
        print(_ratio_row("loaded", setting, out["loaded"]))
    print('\ninfo["energy_wall"] / equilibrium value at settled steps with wall energy ≥ 1 nJ\n')
    print("| setting | states | median | p90 | max | min | within 5% |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for setting, out in results.items():
        e = np.asarray(out["energy"])
        if e.size:
            p90 = np.percentile(e, 90)
            within = (np.abs(e - 1) <= 0.05).mean()
            print(
                f"| {setting} | {e.size} | {np.median(e):.3f} | {p90:.3f} | {e.max():.4g} | {e.min():.3f} "
                f"| {100 * within:.0f}% |"
            )
    print("\nWall contacts per link in contact at settled steps (one indentation, several springs: item 3)\n")
    print("| setting | links in contact | 1 | 2 | 3 | 4+ |")
    print("|---|---:|---:|---:|---:|---:|")
    for setting, out in results.items():
        counts = np.asarray(out["per_link"])
        shares = [np.mean(counts == 1), np.mean(counts == 2), np.mean(counts == 3), np.mean(counts >= 4)]
        print(f"| {setting} | {counts.size} | " + " | ".join(f"{100 * x:.0f}%" for x in shares) + " |")
    if args.cycles:
        seeds = f"reset seeds 0-{args.cycle_seeds - 1}"
        print(f"\nLimit-cycle scan: {seeds} × all 9 two-action starts, setups {args.setups}\n")
        print("| setting | steps | unsettled | worst distance from equilibrium [% D] | examples |")
        print("|---|---:|---:|---:|---|")
        for setting in args.settings:
            steps, unsettled = cycle_scan(setting, args.setups, args.cycle_seeds)
            worst = max((u[3] for u in unsettled), default=0.0)
            examples = ", ".join(f"{s} seed {seed} {list(pair)}" for s, seed, pair, _ in unsettled[:3])
            print(f"| {setting} | {steps} | {len(unsettled)} | {worst:.2f} | {examples or '–'} |")
        lumen_seeds = args.cycle_seeds // 20
        print(f"\nUniformly random actions in random lumens (Bifurcation-v0), reset seeds 0-{lumen_seeds - 1}\n")
        print("| setting | steps | unsettled | distance from equilibrium [% D] median / max |")
        print("|---|---:|---:|---|")
        for setting in args.settings:
            steps, distances = random_lumens(setting, lumen_seeds, 1000)
            spread = f"{np.median(distances):.2f} / {max(distances):.2f}" if distances else "–"
            print(f"| {setting} | {steps} | {len(distances)} | {spread} |")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--setups", default="ABCD")
    parser.add_argument("--settings", nargs="+", choices=SETTINGS, default=list(SETTINGS))
    parser.add_argument("--relax", type=int, default=400, help="substeps to the equilibrium state")
    parser.add_argument("--cycles", action="store_true", help="also scan two-action starts for limit cycles")
    parser.add_argument("--cycle-seeds", type=int, default=60)
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
