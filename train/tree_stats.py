"""Statistics of the airway-tree generator per depth, and a figure of sampled trees.

For each depth 1-8 draws ``--draws`` trees (seeds 0, 1, …; default :class:`~mjlumen.tree.TreeParams`, start
generation 2) and prints: the share overlap-free after the generator's repair (checked again here: no wall
crossing, tissue gap, walls in front of the entrance) and at the first draw; the redraws; the path length; the
narrowest diameter on the path; and the share of stubs that would still fit two daughters of their own (Murray
symmetric, ±37.5°, each 3 diameters past its carina). A second table draws the turns uniformly at random
instead of alternating, where the repair has work to do. Writes a figure of sampled trees (``--figure``).

    python -m train.tree_stats [--draws 200] [--out results/tree_stats.md] [--figure results/trees.png]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjlumen.tree import SegmentSpec, Tree, TreeGeometryError, TreeParams
from mjlumen.tree.generator import GeneratedTree, least_gap
from mjlumen.tree.geometry import find_crossing
from mjlumen.tree.morphometry import murray_angles, murray_daughters
from train._report import run_with_report


def _overlap_free(g: GeneratedTree) -> bool:
    tree = g.tree
    xmin = tree.bounds()[0]
    return find_crossing(tree.walls) is None and least_gap(tree)[0] >= g.params.min_gap_diameters and xmin > -1e-9


def _stub_fits(g: GeneratedTree, stub: int) -> bool:
    """Whether two symmetric daughters at the end of ``stub`` leave the tree overlap-free."""
    tree = g.tree
    seg = tree.segments[stub]
    specs = list(tree.specs)
    specs[stub] = dataclasses.replace(specs[stub], length=seg.length)
    major, minor = murray_daughters(seg.diameter, 1.0, g.params.murray_exponent)
    angle = murray_angles(seg.diameter, major, minor)[0]
    specs += [SegmentSpec(stub, angle, math.inf, None, major), SegmentSpec(stub, -angle, math.inf, None, minor)]
    try:
        grown = Tree(specs, leaf_extra_diameters=g.params.stub_diameters)
    except TreeGeometryError:
        return False
    return least_gap(grown)[0] >= g.params.min_gap_diameters


def _table(draws: int, random_turns: bool) -> None:
    print("| depth | overlap-free | first draw | redraws (total / max) | shortened | no valid draw | path length [mm] "
          "| narrowest path diameter [mm] | target diameter [mm] | stubs fitting daughters |")
    print("|---:|---:|---:|---:|---:|---:|---|---|---|---:|")
    for depth in range(1, 9):
        free, first, failed, redraws, lengths, narrow, target, fits, stubs = 0, 0, 0, [], [], [], [], 0, 0
        for seed in tqdm(range(draws), desc=f"depth {depth}", leave=False):
            turns = None
            if random_turns:
                turns = "".join(np.random.default_rng([seed, 999]).choice(["L", "R"], depth))
            try:
                g = TreeParams(depth=depth, seed=seed, turns=turns).build()
            except RuntimeError:  # every redraw failed (e.g. six turns to one side curl behind the entrance)
                failed += 1
                continue
            free += _overlap_free(g)
            first += g.redraws == 0
            redraws.append(g.redraws)
            lengths.append(1e3 * g.tree.path_length(g.target))
            diameters = [g.tree.segments[i].diameter for i in g.path]
            narrow.append(1e3 * min(diameters))
            target.append(1e3 * diameters[-1])
            for s in g.tree.leaves:
                if s != g.target:
                    stubs += 1
                    fits += _stub_fits(g, s)
        print(
            f"| {depth} | {100 * free / draws:.1f}% | {100 * first / draws:.1f}% | {sum(redraws)} / {max(redraws)} "
            f"| 0 | {failed} | {np.mean(lengths):.1f} ({min(lengths):.1f}-{max(lengths):.1f}) "
            f"| {np.mean(narrow):.2f} ({min(narrow):.2f}-{max(narrow):.2f}) "
            f"| {np.mean(target):.2f} | {100 * fits / stubs:.1f}% |"
        )


def _figure(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    cases = [(1, 0), (2, 1), (3, 2), (4, 3), (5, 4), (6, 5), (7, 6), (8, 7)]
    fig, axes = plt.subplots(2, 4, figsize=(16, 8))
    for ax, (depth, seed) in zip(axes.flat, cases, strict=True):
        g = TreeParams(depth=depth, seed=seed).build()
        tree = g.tree
        ax.add_patch(Polygon(1e3 * tree.outline(), closed=True, facecolor="#f3d9d2", edgecolor="none"))
        for pl in tree.walls.values():
            ax.plot(1e3 * pl[:, 0], 1e3 * pl[:, 1], color="#7a2e1f", lw=0.9)
        for i, seg in enumerate(tree.segments):
            arc = tree._arcs[i]
            pts = 1e3 * arc.points(np.linspace(0.0, seg.length, 40))
            on = i in g.path
            ax.plot(pts[:, 0], pts[:, 1], color="#1f5fa8" if on else "#999999", lw=1.4 if on else 0.6,
                    ls="-" if on else ":")
        _, goal = tree.goal(g.target)
        ax.plot(1e3 * goal[0], 1e3 * goal[1], "*", color="#1f5fa8", ms=10)
        ax.set_aspect("equal")
        ax.set_title(f"depth {depth}, seed {seed}: turns {g.turns}", fontsize=10)
        ax.set_xlabel("x [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("mjlumen airway trees (TreeParams defaults: start generation 2): planned path (blue) to the "
                 "target (star), off-path daughters as closed stubs", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"\nfigure: {path}")


def _run(args: argparse.Namespace) -> None:
    print(f"## Airway-tree generator, {args.draws} draws per depth (seeds 0-{args.draws - 1}, TreeParams defaults)\n")
    print("Turns alternating (the default; the seed picks the first side):\n")
    _table(args.draws, random_turns=False)
    print("\nTurns drawn uniformly at random per bifurcation (given as `turns`):\n")
    _table(args.draws, random_turns=True)
    print("\nRepair: a rejected draw is redrawn whole from a derived seed, up to max_redraws=50 times (shortened: "
          "never; see mjlumen/tree/generator.py); 'no valid draw': the generator raised. Overlap-free (of all "
          "draws) is re-checked here independently of the generator's verdict.")
    if args.figure:
        _figure(args.figure)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--draws", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--figure", type=Path, default=Path("results/trees.png"))
    args = parser.parse_args(argv)
    run_with_report(lambda: _run(args), args.out, "train.tree_stats", argv)


if __name__ == "__main__":
    main()
