"""Collision layout: bare ``mj_step`` cost with the walls in the world body or in one static body per wall.

``build_model`` puts each wall polyline's capsules in a static body of their own and turns the midphase
off. This script compares that layout against all capsules in the world body (the same geoms, unwrapped
from their bodies), with the midphase on and off. It replays the same seeded random controls on each
variant, interleaved over ``--repeats`` rounds, and prints the median µs per substep, each variant's
ratio to the shipped one, and how far the final states are apart (contact order changes round-off only).

    python -m train.bench_collision [--steps 300] [--repeats 7] [--setups ABCD]
"""

from __future__ import annotations

import argparse
import re
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from mjlumen.lumen import SETUPS, Lumen
from mjlumen.model import build_model
from train._report import run_with_report

SUBSTEPS = 20
"""Substeps per control change (a contact-heavy env step takes about this many)."""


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


def _variants(setup: str) -> dict[str, mujoco.MjModel]:
    xml = build_model(Lumen(SETUPS[setup])).to_xml()
    flat = _world_body_xml(xml)
    variants = {}
    for layout, text in (("per-wall bodies", xml), ("world body", flat)):
        for midphase in ("off", "on"):
            model = mujoco.MjModel.from_xml_string(text)
            if midphase == "on":
                model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
            else:
                model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
            variants[f"{layout}, midphase {midphase}"] = model
    return variants


def _report(args: argparse.Namespace) -> None:
    print(f"mujoco {mujoco.__version__}: {args.steps} control changes x {SUBSTEPS} substeps, {args.repeats} rounds")
    print("| setup | layout | bodies | µs per substep (median) | / shipped | max final qpos difference |")
    print("|---|---|---:|---:|---:|---:|")
    for setup in args.setups:
        variants = _variants(setup)
        controls = _controls(next(iter(variants.values())), args.steps)
        times: dict[str, list[float]] = {name: [] for name in variants}
        finals = {}
        for _ in range(args.repeats):
            for name, model in variants.items():  # interleaved: the shared machine's drifts cancel
                elapsed, finals[name] = _run(model, controls)
                times[name].append(elapsed)
        shipped = "per-wall bodies, midphase off"
        base = statistics.median(times[shipped])
        for name, model in variants.items():
            median = statistics.median(times[name])
            gap = float(np.abs(finals[name] - finals[shipped]).max())
            print(f"| {setup} | {name} | {model.nbody} | {median:.1f} | {median / base:.2f} | {gap:.1e} |")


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
