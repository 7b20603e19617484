"""Print the measured wall stiffness link by link, and the spring-chain tip deflection.

For each wall stiffness k2 and link, :func:`mjlumen.calibration.probe_wall` presses the link into a short
wall with 0.02 N at the contact point and reports the contact's penetration Δ and force; force/Δ is the
stiffness the soft-contact settings of :mod:`mjlumen.contact` actually give, and Δ is compared with the
applied force over k2 (near the clamped base, at link 2, the joint springs change the contact force).

    python -m train.calibrate_walls [--stiffness 300 1000 2000] [--links 2 6 10 14 17]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mjlumen.calibration import probe_wall, tip_deflection
from train._report import run_with_report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stiffness", type=float, nargs="+", default=[300.0, 1000.0, 2000.0])
    parser.add_argument("--links", type=int, nargs="+", default=[2, 6, 10, 14, 17])
    parser.add_argument("--out", type=Path, help="also write the printed report to this file (markdown)")
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, __spec__.name, argv)


def _run(args: argparse.Namespace) -> None:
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
