"""The Lumen's wall capsules: its depth-1 tree's (:mod:`mjlumen.tree.capsules`, the one rule for every lumen)
under the Lumen's wall names.

Pure geometry (numpy): :mod:`mjlumen.model` turns the capsules into geoms. The rules (tapered inner walls and a
tip sphere at the carina, a fillet at the outer corner K, capsules never thicker than the tissue behind them)
are those of :mod:`mjlumen.tree.capsules`. Here the tree's walls get the Lumen's names and order
(``mjlumen.lumen.geometry.WALL_TABLES``) and the one end cap that runs the other way
round in the tree is reversed, its capsules renumbered along the Lumen's polyline.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mjlumen.lumen import Lumen
from mjlumen.lumen.geometry import WALL_TABLES
from mjlumen.tree.capsules import (
    CARINA_TIP_RADIUS,
    MIN_EDGE,
    MIN_RADIUS,
    WALL_RADIUS,
    CapsuleTable,
    WallRun,
    runs_of,
)
from mjlumen.tree.capsules import capsule_table as tree_capsule_table

__all__ = [
    "CARINA_TIP",
    "CARINA_TIP_RADIUS",
    "MIN_EDGE",
    "MIN_RADIUS",
    "WALL_RADIUS",
    "CapsuleTable",
    "WallCapsule",
    "WallRun",
    "capsule_table",
    "wall_capsules",
    "wall_runs",
]

CARINA_TIP = "wall_carina_tip"
"""Name of the Lumen's carina tip sphere: its geom, and the wall (run) it forms alone."""


class WallCapsule(NamedTuple):
    """One wall capsule: axis from ``start`` to ``end`` (2,) [m] (equal for a sphere), radius [m], geom name,
    and the wall it belongs to (``wall_main_outer`` for ``wall_main_outer_3``; the tip sphere is its own)."""

    name: str
    start: np.ndarray
    end: np.ndarray
    radius: float
    wall: str


def capsule_table(lumen: Lumen) -> CapsuleTable:
    """The capsules of :func:`wall_runs`, as one table (walls in ``lumen.walls`` order, one tip)."""
    tree = lumen.tree
    table = tree_capsule_table(tree)
    wall_table = WALL_TABLES[lumen.params.bifurcation_angle > 0]
    position = {wall: w for w, wall in enumerate(table.walls)}
    tree_bounds, index, rows = table.bounds, table.index.tolist(), len(table.radius)
    # Each capsule's tree row (``order``), and the rows of its axis' ends in the tree's starts then ends (a
    # reversed wall's axes swapped), gathered in one take.
    bounds, order, starts, stops, local = [0], [], [], [], []
    for tree_wall, _, flip in wall_table:
        w = position[tree_wall]
        lo, hi = tree_bounds[w], tree_bounds[w + 1]
        if flip:  # the polyline reversed: its edges numbered from the other end, the axes swapped
            last = len(tree.walls[tree_wall]) - 2
            reversed_rows = range(hi - 1, lo - 1, -1)
            order += reversed_rows
            starts += [row + rows for row in reversed_rows]
            stops += reversed_rows
            local += [last - k for k in reversed(index[lo:hi])]
        else:
            order += range(lo, hi)
            starts += range(lo, hi)
            stops += range(lo + rows, hi + rows)
            local += index[lo:hi]
        bounds.append(bounds[-1] + hi - lo)
    axes = np.concatenate((table.start, table.end)).take([starts, stops], 0)  # (2, k, 2): starts, ends
    names = [name for _, name, _ in wall_table]
    return CapsuleTable(
        names, bounds, np.array(local, dtype=table.index.dtype), axes[0], axes[1], table.radius.take(order),
        table.tips, table.tip_radius,
    )


def wall_runs(lumen: Lumen) -> list[WallRun]:
    """The capsules of every wall of ``lumen`` (in ``lumen.walls`` order), then the carina tip sphere."""
    return runs_of(capsule_table(lumen), [CARINA_TIP])


def wall_capsules(lumen: Lumen) -> list[WallCapsule]:
    """Capsules for every wall of ``lumen``, named ``<wall name>_<k>``, plus ``wall_carina_tip``."""
    capsules = []
    for run in wall_runs(lumen):
        for k, a, b, r in zip(run.index.tolist(), run.start, run.end, run.radius.tolist(), strict=True):
            name = run.wall if run.wall == CARINA_TIP else f"{run.wall}_{k}"
            capsules.append(WallCapsule(name, a, b, r, run.wall))
    return capsules
