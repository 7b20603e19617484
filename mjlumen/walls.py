"""Wall capsules: the lumen's wall polylines as MuJoCo capsules that never reach into the lumen.

Pure geometry (numpy): :mod:`mjlumen.model` turns the capsules into geoms. The carina and the outer corner are
those of the lumen's tree (its one junction, ``Lumen.tree``; ``Lumen.wall_names`` names its walls). Every
wall edge becomes a capsule whose axis is offset outward by its radius, so its inner surface lies on the wall
line. Two places need care, because a capsule offset from one wall could otherwise reach past the other wall
into the lumen:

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

import math
from typing import NamedTuple

import numpy as np

from mjlumen.lumen import Lumen
from mjlumen.tree.records import continues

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


class WallRun(NamedTuple):
    """The capsules of one wall as arrays, the form :mod:`mjlumen.model` writes into a compiled model.

    Capsule ``i`` has its axis from ``start[i]`` to ``end[i]`` (n, 2) [m] and radius ``radius[i]`` (n,) [m];
    it is the capsule of edge ``index[i]`` of the wall polyline (its geom is ``<wall>_<index>``; edges too
    thin to keep, at the carina's tip, are left out, so ``index`` may skip values). The carina tip is the
    run ``wall_carina_tip`` with one sphere (start = end, index 0, geom ``wall_carina_tip``).
    """

    wall: str
    index: np.ndarray
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray


CARINA_TIP = "wall_carina_tip"
"""Name of the carina's tip sphere: its geom, and the wall (run) it forms alone."""


class CapsuleTable(NamedTuple):
    """The capsules of every wall in one set of arrays (what :func:`wall_runs` slices into runs), and the
    carina tip sphere: wall ``walls[w]`` has the rows ``bounds[w]:bounds[w + 1]``, as its :class:`WallRun`
    has them (``index``, ``start``, ``end``, ``radius``); the tip sphere's centre (2,) and radius [m]."""

    walls: list[str]
    bounds: list[int]
    index: np.ndarray
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    tip: np.ndarray
    tip_radius: float


def _distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from each of (k, 2) points to each of the (n, 2) → (n, 2) segments a → b: (k, n)."""
    abx, aby = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    ax, ay = a[:, 0], a[:, 1]
    px, py = points[:, :1], points[:, 1:]
    t = ((px - ax) * abx + (py - ay) * aby) / np.maximum(abx * abx + aby * aby, 1e-24)
    np.clip(t, 0.0, 1.0, out=t)
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    return np.sqrt(dx * dx + dy * dy)


def _pair_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from each of (p, k, 2) points to its own segment a[i] → b[i] (p, 2): (p, k), by
    :func:`_distances`' arithmetic."""
    abx, aby = (b[:, 0] - a[:, 0])[:, None], (b[:, 1] - a[:, 1])[:, None]
    ax, ay = a[:, :1], a[:, 1:]
    px, py = points[:, :, 0], points[:, :, 1]
    t = ((px - ax) * abx + (py - ay) * aby) / np.maximum(abx * abx + aby * aby, 1e-24)
    np.clip(t, 0.0, 1.0, out=t)
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    return np.sqrt(dx * dx + dy * dy)


_TISSUE_CUTOFF = 2.2 * WALL_RADIUS
"""Tissue [m] beyond which wall_runs measures no further: above 2 WALL_RADIUS / 0.95 = 4.21 mm, with a margin
far beyond rounding (a capsule's radius is min(WALL_RADIUS, 0.95 · tissue / 2))."""


def _segment_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance [m] from each of (k, 2) points to a polyline (n, 2)."""
    return _distances(points, polyline[:-1], polyline[1:]).min(axis=1)


MIN_EDGE = 1e-5
"""Shortest wall capsule axis [m] that subdivision leaves (10 µm; the setups' shortest is 0.19 mm)."""


def _norm(v: np.ndarray) -> float:
    """``np.linalg.norm`` of a vector, without its dispatch (the same dot product, the same bits)."""
    return math.sqrt(v.dot(v))


def _subdivide(polyline: np.ndarray, length: float, step: float) -> np.ndarray:
    """Insert points so that edges within arc length ``length`` of the start are at most ``step`` long.

    Where the subdivided stretch ends within ``MIN_EDGE`` of a vertex, it ends at the vertex: MuJoCo
    refuses a capsule whose ends are that close.
    """
    # The new vertices in Python floats (an edge gets a few): the same operations as numpy's on each element.
    rows: list[tuple[float, float]] = []
    rest, travelled = polyline[len(polyline) :], 0.0
    for k in range(len(polyline) - 1):
        if travelled >= length - MIN_EDGE:  # past the stretch: the remaining vertices as they are
            rest = polyline[k + 1 :]
            break
        a, b = polyline[k], polyline[k + 1]
        d = b - a
        edge = _norm(d)
        covered = min(edge, length - travelled)
        pieces = max(1, math.ceil(covered / step))
        # Point i of the edge at a + (b - a) · (covered · i / pieces / edge), i = 1 ... pieces.
        (ax, ay), (dx, dy) = a.tolist(), d.tolist()
        points = [(ax + dx * f, ay + dy * f) for f in [covered * i / pieces / edge for i in range(1, pieces + 1)]]
        if edge - covered >= MIN_EDGE:
            points.append(tuple(b.tolist()))
        elif covered < edge:
            points[-1] = tuple(b.tolist())
        rows += points
        travelled += edge
    return np.concatenate((polyline[:1], np.array(rows).reshape(-1, 2), rest))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / _norm(v)


def _edge_norms(d: np.ndarray) -> np.ndarray:
    """Lengths of the edge vectors d (n, 2): ``np.linalg.norm(d, axis=1)``, the same sums and roots."""
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


_SAMPLES_ALONG = np.linspace(0.0, 1.0, 5)[None, :, None]
"""Where along each edge the tissue behind it is measured (fractions of the edge)."""


def wall_runs(lumen: Lumen) -> list[WallRun]:
    """The capsules of every wall of ``lumen`` (in ``lumen.walls`` order), then the carina tip sphere."""
    table = capsule_table(lumen)
    bounds = table.bounds
    runs = [
        WallRun(name, table.index[lo:hi], table.start[lo:hi], table.end[lo:hi], table.radius[lo:hi])
        for name, lo, hi in zip(table.walls, bounds[:-1], bounds[1:], strict=True)
    ]
    tip = table.tip[None, :]
    runs.append(WallRun(CARINA_TIP, np.zeros(1, dtype=int), tip, tip.copy(), np.array([table.tip_radius])))
    return runs


def capsule_table(lumen: Lumen) -> CapsuleTable:
    """The capsules of :func:`wall_runs`, as one table (walls in ``lumen.walls`` order)."""
    walls = lumen.walls
    names = list(walls)
    seg_a, seg_b = lumen.wall_edges  # every wall edge, in walls order
    # The one junction of the lumen's tree: its daughters' walls under the Lumen's names.
    tree, name_of = lumen.tree, lumen.wall_names
    junction = tree.junctions[0]

    # Carina: both inner walls start at C (the left daughter's right wall, the right daughter's left wall; in
    # the paper's words the main's and the branch's inner walls, in either order); the wedge between them is
    # thin near C.
    inner = (name_of[f"wall_{junction.left}_right"], name_of[f"wall_{junction.right}_left"])
    w_left_inner = _unit(walls[inner[0]][1] - walls[inner[0]][0])
    w_right_inner = _unit(walls[inner[1]][1] - walls[inner[1]][0])
    half_angle = 0.5 * math.acos(min(max(float(w_left_inner.dot(w_right_inner)), -1.0), 1.0))
    taper_length = 2.5 * WALL_RADIUS / math.sin(2 * half_angle)

    # Outer corner K, on the side of the daughter that does not continue the parent (the branch): the parent's
    # wall on that side ends there and the daughter's outer wall starts there.
    specs = tree.specs
    if continues(specs[junction.parent], specs[junction.left]):
        branch_side, branch = "right", junction.right
    else:
        branch_side, branch = "left", junction.left
    trunk_near = name_of[f"wall_{junction.parent}_{branch_side}"]  # the trunk's wall on the branch's side
    branch_outer = name_of[f"wall_{branch}_{branch_side}"]
    w_in = _unit(walls[trunk_near][-1] - walls[trunk_near][-2])
    w_out = _unit(walls[branch_outer][1] - walls[branch_outer][0])
    turn = math.acos(min(max(float(w_in.dot(w_out)), -1.0), 1.0))
    fillet = WALL_RADIUS * math.tan(0.5 * turn)  # tangent length of the fillet circle at K

    polylines = []
    for name in names:
        polyline = walls[name]
        if name in inner:
            polyline = _subdivide(polyline, taper_length, CARINA_STEP)
        if name == trunk_near:
            polyline = polyline.copy()
            last = _norm(polyline[-1] - polyline[-2])
            polyline[-1] = polyline[-1] - w_in * min(fillet, 0.9 * last)
        elif name == branch_outer:
            polyline = polyline.copy()
            first = _norm(polyline[1] - polyline[0])
            polyline[0] = polyline[0] + w_out * min(fillet, 0.9 * first)
        polylines.append(polyline)
    edges = [len(p) - 1 for p in polylines]
    starts = np.concatenate([p[:-1] for p in polylines])
    stops = np.concatenate([p[1:] for p in polylines])
    # Column by column from here (numpy runs an (n, 2) view a row at a time, a column in one loop).
    start_x, start_y = starts[:, 0], starts[:, 1]
    d = stops - starts
    dx, dy = d[:, 0], d[:, 1]
    signs = np.array([lumen.outward_sign(name) for name in names]).repeat(edges)
    length = _edge_norms(d)
    normal_x, normal_y = signs * -dy / length, signs * dx / length  # signs · (−dy, dx) / length

    # Where the tissue behind a wall is thin (the carina, daughters curving toward each other), the capsule
    # gets thinner, so that it never reaches through the tissue into the lumen beyond. The tissue is the
    # least distance from five points along each edge to every wall that does not meet this one (walls
    # meeting at a corner bound the same tissue), and across the carina from one inner wall to the other.
    # One distance matrix holds every wall's samples against every wall's edges; walls that do not count
    # for a row are masked out.
    n = len(names)
    seg_count = [len(walls[w]) - 1 for w in names]
    # Walls i and j count for each other unless they share an end (equal coordinates, -0.0 equal to 0.0, as
    # the floats and their hashes are): the walls at each end point, from a dict of the walls' ends.
    at_point: dict[tuple[float, float], list[int]] = {}
    for w, name in enumerate(names):
        polyline = walls[name]
        for end in (polyline[0], polyline[-1]):
            at_point.setdefault(tuple(end.tolist()), []).append(w)
    flat = [True] * (n * n)
    for sharing in at_point.values():  # a wall shares its own ends
        for i in sharing:
            for j in sharing:
                flat[i * n + j] = False
    left_inner, right_inner = names.index(inner[0]), names.index(inner[1])
    flat[left_inner * n + right_inner] = flat[right_inner * n + left_inner] = True
    counts = np.array(flat).reshape(n, n)
    # Samples by rows (5, edges): numpy's inner loops then run along the edges, not along five samples.
    along = _SAMPLES_ALONG[0, :, :]  # (5, 1)
    sample_x = start_x + along * dx  # starts + along · d
    sample_y = start_y + along * dy
    seg_wall = np.arange(n).repeat(seg_count)
    edge_wall = np.arange(n).repeat(edges)
    # Only a tissue thinner than 2 WALL_RADIUS / 0.95 (4.2 mm) thins a capsule: an edge's samples are measured
    # only against the wall edges whose bounding box their bounding box comes within _TISSUE_CUTOFF of, along
    # both axes. A pair left out is farther than that, so the least distance either is one measured or both
    # exceed 4.2 mm (the capsule keeps WALL_RADIUS): the radii are those of measuring every pair, bit for bit
    # (the same arithmetic). The samples' box is that of the edge's first and last (they lie in order).
    near = counts.take(edge_wall, 0).take(seg_wall, 1)  # take: indexing's gathers, without its overhead
    for sample, a, b in ((sample_x, seg_a[:, 0], seg_b[:, 0]), (sample_y, seg_a[:, 1], seg_b[:, 1])):
        low, high = np.minimum(sample[0], sample[-1]), np.maximum(sample[0], sample[-1])
        near &= np.maximum(np.minimum(a, b) - high[:, None], low[:, None] - np.maximum(a, b)) < _TISSUE_CUTOFF
    edge, seg = near.nonzero()
    thickness = np.empty(len(starts))
    thickness.fill(np.inf)
    if edge.size:
        # _pair_distances' arithmetic, on the columns: per wall edge a → b, then per (edge, sample).
        columns = np.empty((5, len(seg_a)))  # ax, ay, abx, aby, |ab|² (at least 1e-24)
        columns[:2] = seg_a.T
        np.subtract(seg_b.T, seg_a.T, out=columns[2:4])
        abx, aby = columns[2], columns[3]
        np.maximum(abx * abx + aby * aby, 1e-24, out=columns[4])
        ax, ay, abx, aby, square = columns.take(seg, 1)
        px, py = sample_x.take(edge, 1), sample_y.take(edge, 1)  # (5, pairs)
        t = ((px - ax) * abx + (py - ay) * aby) / square
        t.clip(0.0, 1.0, out=t)
        ex, ey = px - (ax + t * abx), py - (ay + t * aby)
        least = np.minimum.reduce(np.sqrt(ex * ex + ey * ey), axis=0)
        first = np.concatenate(([True], edge[1:] != edge[:-1])).nonzero()[0]  # edge is sorted
        thickness[edge.take(first)] = np.minimum.reduceat(least, first)
    radii = np.minimum(WALL_RADIUS, 0.95 * 0.5 * thickness)
    shift_x, shift_y = radii * normal_x, radii * normal_y
    capsule_starts, capsule_ends = np.empty_like(starts), np.empty_like(stops)
    capsule_starts[:, 0], capsule_starts[:, 1] = start_x + shift_x, start_y + shift_y
    capsule_ends[:, 0], capsule_ends[:, 1] = stops[:, 0] + shift_x, stops[:, 1] + shift_y

    # Each wall's run: its capsules thick enough to keep (the wedge's thin tip is left out, the tip sphere
    # covers it), as slices of one selection.
    kept = (radii >= MIN_RADIUS).nonzero()[0]
    kept_starts, kept_ends, kept_radii = capsule_starts.take(kept, 0), capsule_ends.take(kept, 0), radii.take(kept)
    offsets = [0]
    for count in edges:
        offsets.append(offsets[-1] + count)
    offsets = np.array(offsets)
    bounds = kept.searchsorted(offsets).tolist()
    local = kept - offsets.take(edge_wall.take(kept))  # each capsule's edge in its wall

    bisector = _unit(w_left_inner + w_right_inner)
    center = lumen.carina + bisector * (CARINA_TIP_RADIUS / math.sin(half_angle))
    return CapsuleTable(names, bounds, local, kept_starts, kept_ends, kept_radii, center, CARINA_TIP_RADIUS)


def wall_capsules(lumen: Lumen) -> list[WallCapsule]:
    """Capsules for every wall of ``lumen``, named ``<wall name>_<k>``, plus ``wall_carina_tip``."""
    capsules = []
    for run in wall_runs(lumen):
        for k, a, b, r in zip(run.index.tolist(), run.start, run.end, run.radius.tolist(), strict=True):
            name = run.wall if run.wall == CARINA_TIP else f"{run.wall}_{k}"
            capsules.append(WallCapsule(name, a, b, r, run.wall))
    return capsules
