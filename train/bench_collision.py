"""Collision layout: bare ``mj_step`` cost of the wall layouts, recompiled per lumen and written into a pool.

Every lumen's model is either recompiled (``build_model``: exactly the lumen's capsules) or written into the
fixed pool of wall slots of ``compile_model`` (``write_lumen``: unused slots disabled, each wall body's geom
range cut at its last used slot). Both put each wall polyline's capsules in a static body of their own
("per-wall bodies") and turn the midphase off. This script compares them side by side (and the pool with every
slot in its body's geom range, which the collision loops then walk), and against every
capsule in the world body (the same geoms unwrapped from their bodies; in the pool the world body's range
then holds the unused slots too), with the midphase on and off. It replays the same seeded random controls
on each variant, interleaved over ``--repeats`` rounds, and prints the median µs per substep, each
variant's ratio to the shipped one (pool, per-wall bodies, midphase off), and how far the final states are
apart: 0 where the physics is the same bit for bit; the world-body variants are unwrapped from MJCF text,
whose 6 significant digits move the robot's geoms by up to 1e-7 m, hence their gap of about 1e-7.

    python -m train.bench_collision [--steps 300] [--repeats 7] [--setups ABCD]
"""

from __future__ import annotations

import argparse
import copy
import re
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from mjlumen.lumen import SETUPS, Lumen
from mjlumen.model import build_model, compile_model, pool_spec, write_lumen
from train._report import run_with_report

SUBSTEPS = 20
"""Substeps per control change (a contact-heavy env step takes about this many)."""

SHIPPED = "pool, per-wall bodies, midphase off"


def _world_body_xml(xml: str) -> str:
    """The same model with every static wall/sheath body unwrapped: its geoms straight in the world body."""
    names = "|".join(re.escape(n) for n in re.findall(r'<body name="((?:wall_|sheath)[^"]*)"', xml))
    xml = re.sub(rf'\n\s*<body name="(?:{names})">', "", xml)
    # The static bodies hold no child bodies, so each one's closing tag is the first after its geoms.
    return re.sub(r'(<geom name="(?:wall_|sheath_|entry_)[^>]*/>)\s*</body>', r"\1", xml)


def _controls(model: mujoco.MjModel, steps: int) -> list[np.ndarray]:
    """Seeded random insertion advances and bend changes, like the env's actions."""
    rng, ctrl, out = np.random.default_rng(0), np.zeros(model.nu), []
    low, high = model.actuator_ctrlrange[1]
    for _ in range(steps):
        action = rng.integers(3)
        if action == 0:
            ctrl[0] = min(ctrl[0] + 0.002, model.actuator_ctrlrange[0, 1])
        else:
            ctrl[1] = float(np.clip(ctrl[1] + (0.26 if action == 1 else -0.26), low, high))
        out.append(ctrl.copy())
    return out


def _run(model: mujoco.MjModel, controls: list[np.ndarray]) -> tuple[float, np.ndarray]:
    data = mujoco.MjData(model)
    start = time.perf_counter()
    for ctrl in controls:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data, SUBSTEPS)
    return 1e6 * (time.perf_counter() - start) / (SUBSTEPS * len(controls)), data.qpos.copy()


def _midphase(model: mujoco.MjModel, on: bool) -> mujoco.MjModel:
    if on:
        model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    else:
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    return model


def _variants(setup: str) -> dict[str, mujoco.MjModel]:
    lumen = Lumen(SETUPS[setup])
    spec = build_model(lumen)
    recompiled = spec.to_xml()
    pool_world = mujoco.MjModel.from_xml_string(_world_body_xml(pool_spec().to_xml()))
    write_lumen(pool_world, lumen)
    layouts = {
        "recompiled, per-wall bodies": spec.compile,
        "recompiled, world body": lambda: mujoco.MjModel.from_xml_string(_world_body_xml(recompiled)),
        "pool, per-wall bodies": compile_model,
        "pool, world body": lambda: copy.copy(pool_world),
    }
    variants = {}
    for layout, make in layouts.items():
        for midphase in ("off", "on"):
            model = make()
            if layout == "pool, per-wall bodies":
                write_lumen(model, lumen)
            variants[f"{layout}, midphase {midphase}"] = _midphase(model, midphase == "on")
    # What cutting each wall body's geom range at its last used slot saves: the whole pool in range.
    full = compile_model()
    write_lumen(full, lumen)
    counts = pool_spec().compile().body_geomnum
    walls = [b for b in range(full.nbody) if full.body(b).name.startswith("wall_")]
    full.body_geomnum[walls] = counts[walls]
    variants["pool (all slots in range), per-wall bodies, midphase off"] = full
    return variants


def _report(args: argparse.Namespace) -> None:
    print(f"mujoco {mujoco.__version__}: {args.steps} control changes x {SUBSTEPS} substeps, {args.repeats} rounds")
    print("| setup | model | layout | midphase | bodies | geoms | µs/substep (median) | / shipped | final qpos gap |")
    print("|---|---|---|---|---:|---:|---:|---:|---:|")
    for setup in args.setups:
        variants = _variants(setup)
        controls = _controls(variants[SHIPPED], args.steps)
        times: dict[str, list[float]] = {name: [] for name in variants}
        finals = {}
        for _ in range(args.repeats):
            for name, model in variants.items():  # interleaved: the shared machine's drifts cancel
                elapsed, finals[name] = _run(model, controls)
                times[name].append(elapsed)
        base = statistics.median(times[SHIPPED])
        for name, model in variants.items():
            median = statistics.median(times[name])
            gap = float(np.abs(finals[name] - finals[SHIPPED]).max())
            kind, layout, midphase = name.split(", ")
            print(
                f"| {setup} | {kind} | {layout} | {midphase.split()[1]} | {model.nbody} | {model.ngeom} | "
                f"{median:.1f} | {median / base:.2f} | {gap:.1e} |"
            )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="control changes per run")
    parser.add_argument("--repeats", type=int, default=7, help="interleaved rounds; the median is reported")
    parser.add_argument("--setups", default="ABCD")
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _report(args), args.out, __spec__.name, argv)


if __name__ == "__main__":
    main()
