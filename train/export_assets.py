"""Write the MJCF of setups A-D to ``assets/setup_<name>.xml`` (or check that the files are current).

The files are what :func:`mjlumen.model.build_model` generates for each fixed setup with the default robot,
wall stiffness and goal (branch target); open one in MuJoCo's viewer with
``python -m mujoco.viewer --mjcf assets/setup_A.xml``. ``tests/test_model.py`` fails when they differ from
the generator's output.

    python -m train.export_assets [--check] [--out assets]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjlumen.lumen import SETUPS, Lumen
from mjlumen.model import build_model

ASSETS = Path(__file__).resolve().parent.parent / "assets"


def setup_xml(name: str) -> str:
    """MJCF text of a fixed setup with the default robot, walls and branch goal."""
    lumen = Lumen(SETUPS[name])
    _, goal = lumen.goal("branch")
    return build_model(lumen, goal=(float(goal[0]), float(goal[1]))).to_xml()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a file differs from the generator")
    parser.add_argument("--out", type=Path, default=ASSETS)
    args = parser.parse_args(argv)
    stale = []
    for name in sorted(SETUPS):
        path = args.out / f"setup_{name}.xml"
        xml = setup_xml(name)
        if args.check:
            if not path.exists() or path.read_text() != xml:
                stale.append(str(path))
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(xml)
        print(f"wrote {path}")
    if stale:
        print("out of date (run `make assets`): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
