"""Wall capsules: the lumen's wall polylines as MuJoCo capsules that never reach into the lumen.

Pure geometry (numpy): :mod:`mjlumen.model` turns the capsules into geoms. Every wall edge becomes a capsule
whose axis is offset outward by its radius, so its inner surface lies on the wall line. Two places need
care, because a capsule offset from one wall could otherwise reach past the other wall into the lumen:

- the carina, a thin tissue wedge between the two inner walls: there the capsules taper (each edge's
  radius is at most 95% of the local half-thickness of the wedge), and the tip is a sphere of radius
  ``CARINA_TIP_RADIUS`` tangent to both walls. The carina is thus rounded: its tip lies
  ``CARINA_TIP_RADIUS·(1/sin α − 1)`` behind the geometric one (α: half the wedge angle), 0.4–0.9 mm;
- thin tissue elsewhere (daughters curving toward each other): a capsule is never thicker than 95% of
  half the tissue behind its wall, the distance to the nearest wall that does not meet it;
- the outer corner K, where the parent wall turns into the branch's outer wall: both capsules stop where
  a circle of ``WALL_RADIUS`` tangent to both walls touches them, so the corner is filleted (recessed by
  under 0.4 mm) instead of bulging into the lumen.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np

from mjlumen.lumen import Lumen

WALL_RADIUS = 0.002
"""Radius of a wall capsule [m]. The wall is twice this thick, far more than any wall deformation F/k2
of the default robot, so the chain cannot tunnel through it."""

CARINA_TIP_RADIUS = 0.0003
"""Radius [m] of the sphere that rounds the carina's tip."""

MIN_RADIUS = 0.0001
"""Thinnest tapered capsule [m]; the wedge's tip closer to the carina is inside the tip sphere."""

CARINA_STEP = 0.001
"""Edge length [m] of the inner walls where they taper near the carina."""


class WallCapsule(NamedTuple):
    """One wall capsule: axis from ``start`` to ``end`` (2,) [m] (equal for a sphere), radius [m], geom name,
    and the wall it belongs to (``wall_main_outer`` for ``wall_main_outer_3``; the tip sphere is its own)."""

    name: str
    start: np.ndarray
    end: np.ndarray
    radius: float
    wall: str


def _segment_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance [m] from each of (k, 2) points to a polyline (n, 2)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.einsum("knd,nd->kn", points[:, None, :] - a[None], ab) / np.maximum(np.einsum("nd,nd->n", ab, ab), 1e-24)
    nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


MIN_EDGE = 1e-5
"""Shortest wall capsule axis [m] that subdivision leaves (10 µm; the setups' shortest is 0.19 mm)."""


def _subdivide(polyline: np.ndarray, length: float, step: float) -> np.ndarray:
    """Insert points so that edges within arc length ``length`` of the start are at most ``step`` long.

    Where the subdivided stretch ends within ``MIN_EDGE`` of a vertex, it ends at the vertex: MuJoCo
    refuses a capsule whose ends are that close.
    """
    points, travelled = [polyline[0]], 0.0
    for a, b in itertools.pairwise(polyline):
        edge = float(np.linalg.norm(b - a))
        if travelled < length - MIN_EDGE:
            pieces = max(1, math.ceil(min(edge, length - travelled) / step))
            covered = min(edge, length - travelled)
            points.extend(a + (b - a) * (covered * i / pieces / edge) for i in range(1, pieces + 1))
            if edge - covered >= MIN_EDGE:
                points.append(b)
            elif covered < edge:
                points[-1] = b
        else:
            points.append(b)
        travelled += edge
    return np.array(points)


def _tissue_thickness(polyline: np.ndarray, others: list[np.ndarray]) -> np.ndarray:
    """Per edge of ``polyline``: the least distance [m] from five points along it to any of ``others``."""
    along = np.linspace(0.0, 1.0, 5)[None, :, None]
    samples = (polyline[:-1, None, :] + along * (polyline[1:] - polyline[:-1])[:, None, :]).reshape(-1, 2)
    distance = np.min([_segment_distance(samples, other) for other in others], axis=0)
    return distance.reshape(len(polyline) - 1, -1).min(axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _normals(polyline: np.ndarray, outward_sign: float) -> np.ndarray:
    d = np.diff(polyline, axis=0)
    return outward_sign * np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1, keepdims=True)


def wall_capsules(lumen: Lumen) -> list[WallCapsule]:
    """Capsules for every wall of ``lumen``, named ``<wall name>_<k>``, plus ``wall_carina_tip``."""
    walls = lumen.walls
    near = "left" if lumen.params.bifurcation_angle > 0 else "right"
    capsules: list[WallCapsule] = []

    # Carina: both inner walls start at C; the wedge between them is thin near C.
    inner = ("wall_main_inner", "wall_branch_inner")
    w_main = _unit(walls[inner[0]][1] - walls[inner[0]][0])
    w_branch = _unit(walls[inner[1]][1] - walls[inner[1]][0])
    half_angle = 0.5 * math.acos(float(np.clip(np.dot(w_main, w_branch), -1.0, 1.0)))
    taper_length = 2.5 * WALL_RADIUS / math.sin(2 * half_angle)

    # Outer corner K: the near parent wall ends there and the branch's outer wall starts there.
    trunk_near, branch_outer = f"wall_trunk_{near}", "wall_branch_outer"
    w_in = _unit(walls[trunk_near][-1] - walls[trunk_near][-2])
    w_out = _unit(walls[branch_outer][1] - walls[branch_outer][0])
    turn = math.acos(float(np.clip(np.dot(w_in, w_out), -1.0, 1.0)))
    fillet = WALL_RADIUS * math.tan(0.5 * turn)  # tangent length of the fillet circle at K

    for name, polyline in walls.items():
        sign = float(np.sign(np.dot(lumen.outward_normals(name)[0], _normals(polyline, 1.0)[0])))
        if name in inner:
            polyline = _subdivide(polyline, taper_length, CARINA_STEP)
        polyline = polyline.copy()
        if name == trunk_near:
            last = float(np.linalg.norm(polyline[-1] - polyline[-2]))
            polyline[-1] = polyline[-1] - w_in * min(fillet, 0.9 * last)
        elif name == branch_outer:
            first = float(np.linalg.norm(polyline[1] - polyline[0]))
            polyline[0] = polyline[0] + w_out * min(fillet, 0.9 * first)
        normals = _normals(polyline, sign)
        # Where the tissue behind a wall is thin (the carina, daughters curving toward each other), the
        # capsule gets thinner, so that it never reaches through the tissue into the lumen beyond. The
        # tissue is measured to every wall that does not meet this one (walls meeting at a corner bound
        # the same tissue), and across the carina from one inner wall to the other.
        ends = {tuple(walls[name][0]), tuple(walls[name][-1])}
        others = [p for other, p in walls.items() if other != name and not ends & {tuple(p[0]), tuple(p[-1])}]
        if name in inner:
            others.append(walls[inner[1] if name == inner[0] else inner[0]])
        thickness = _tissue_thickness(polyline, others)
        radii = np.minimum(WALL_RADIUS, 0.95 * 0.5 * thickness)
        for k, (a, b, n, r) in enumerate(zip(polyline[:-1], polyline[1:], normals, radii, strict=True)):
            if r < MIN_RADIUS:
                continue  # the wedge's thin tip: covered by the tip sphere
            capsules.append(WallCapsule(f"{name}_{k}", a + r * n, b + r * n, float(r), name))

    bisector = _unit(w_main + w_branch)
    center = lumen.carina + bisector * (CARINA_TIP_RADIUS / math.sin(half_angle))
    capsules.append(WallCapsule("wall_carina_tip", center, center.copy(), CARINA_TIP_RADIUS, "wall_carina_tip"))
    return capsules
