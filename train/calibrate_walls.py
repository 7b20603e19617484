"""Print the measured wall stiffness link by link, and the spring-chain tip deflection.

For each wall stiffness k2 and link, :func:`mjlumen.calibration.probe_wall` presses the link into a short
wall with 0.02 N at the contact point and reports the contact's penetration Δ and force; force/Δ is the
stiffness the soft-contact settings of :mod:`mjlumen.contact` actually give, and Δ is compared with the
applied force over k2 (near the clamped base, at link 2, the joint springs change the contact force).

The first table gives the per-link contact settings behind it (:func:`mjlumen.contact.link_contact_settings`) at
the verified timesteps' ends: the links' inverse inertia A (``body_invweight0``), impedance d and time constant τ,
and how many links fall back to d = ``MIN_IMPEDANCE`` (a longer τ instead). The second gives the effective
stiffness of one indentation at three sites (:func:`mjlumen.calibration.probe_indentation`).

    python -m train.calibrate_walls [--stiffness 300 1000 2000] [--links 2 6 10 14 17]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mjlumen.calibration import INDENTATION_SITES, probe_indentation, probe_wall, tip_deflection
from mjlumen.contact import MIN_IMPEDANCE
from mjlumen.model import TIMESTEP_RANGE, compile_model
from mjlumen.robot import RobotParams
from train._report import run_with_report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stiffness", type=float, nargs="+", default=[300.0, 1000.0, 2000.0])
    parser.add_argument("--links", type=int, nargs="+", default=[2, 6, 10, 14, 17])
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


def _settings_table(stiffnesses: list[float]) -> None:
    robot = RobotParams()
    print("Per-link contact settings of the default robot (links 0 to n-1):\n")
    print("| k2 [N/m] | timestep [ms] | A [1/kg] min–max | impedance d min–max | τ [ms] min–max | links at d = 0.05 |")
    print("|---:|---:|---|---|---|---:|")
    for stiffness in stiffnesses:
        for timestep in TIMESTEP_RANGE.bounds():
            model = compile_model(robot, stiffness, timestep)
            geoms = [model.geom(f"link_{i}_geom").id for i in range(robot.n_links)]
            a = model.body_invweight0[model.geom_bodyid[geoms], 0]
            d = model.geom_solimp[geoms, 0]
            tau = model.geom_solref[geoms, 0]
            fallback = int(np.sum(np.isclose(d, 1.0 - MIN_IMPEDANCE)))
            print(
                f"| {stiffness:.0f} | {timestep * 1e3:g} | {a.min():.0f}–{a.max():.0f} | {d.min():.4f}–{d.max():.4f} "
                f"| {tau.min() * 1e3:.2f}–{tau.max() * 1e3:.2f} | {fallback} |"
            )
    print()


def _indentation_table(stiffnesses: list[float]) -> None:
    print("One indentation, its springs: 20 mN pushed into the wall at link 10 (straight wall, hinge, vertex)\n")
    print("| site | k2 [N/m] | contacts (links) | deepest Δ [µm] | contact force [mN] | effective stiffness / k2 |")
    print("|---|---:|---|---:|---:|---:|")
    for site in INDENTATION_SITES:
        for stiffness in stiffnesses:
            p = probe_indentation(site, stiffness)
            effective = p.applied_force / p.penetration / stiffness
            print(
                f"| {site} | {stiffness:.0f} | {len(p.contact_links)} ({', '.join(map(str, p.contact_links))}) "
                f"| {p.penetration * 1e6:.2f} | {p.contact_force * 1e3:.2f} | {effective:.3f} |"
            )
    print()


def _run(args: argparse.Namespace) -> None:
    _settings_table(args.stiffness)
    _indentation_table(args.stiffness)
    tip = tip_deflection()
    print(
        f"tip deflection under {tip.force * 1e3:.2f} mN: measured {tip.measured * 1e3:.4f} mm, "
        f"spring chain {tip.expected * 1e3:.4f} mm ({100 * (tip.measured / tip.expected - 1):+.2f}%)\n"
    )
    print(
        "| k2 [N/m] | link | applied F [mN] | contact force [mN] | penetration Δ [mm] | contact force/Δ [N/m] "
        "| error | Δ vs applied F/k2 |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for stiffness in args.stiffness:
        for link in args.links:
            p = probe_wall(link, wall_stiffness=stiffness)
            print(
                f"| {stiffness:.0f} | {link} | {p.applied_force * 1e3:.1f} | {p.contact_force * 1e3:.2f} | "
                f"{p.penetration * 1e3:.4f} | {p.measured_stiffness:.0f} | "
                f"{100 * (p.measured_stiffness / stiffness - 1):+.1f}% | "
                f"{100 * (p.penetration * stiffness / p.applied_force - 1):+.1f}% |"
            )


if __name__ == "__main__":
    main()
