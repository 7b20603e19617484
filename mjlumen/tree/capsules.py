"""Wall capsules: the walls of a tree as MuJoCo capsules that never reach into the lumen.

The one rule for every lumen (a :class:`~mjlumen.lumen.Lumen` is its depth-1 tree; :mod:`mjlumen.walls` gives
its capsules under the Lumen's names). Pure geometry (numpy): :mod:`mjlumen.model` and :mod:`mjlumen.tree_model`
write the capsules into a model's slots. Every wall edge becomes a capsule whose axis is offset outward by its
radius, so its inner surface lies on the wall line. Where a capsule offset from one wall could reach past
another wall into the lumen, it is cut:

- at each carina, a thin tissue wedge between the daughters' inner walls, the inner walls taper (edges of
  ``CARINA_STEP`` near the carina, each capsule's radius at most 95% of the local half-thickness of the wedge),
  and the tip is a sphere of ``CARINA_TIP_RADIUS`` tangent to both walls (run ``wall_carina_tip_<junction>``).
  The carina is thus rounded: its tip lies ``CARINA_TIP_RADIUS·(1/sin α − 1)`` behind the geometric one (α: half
  the wedge angle), 0.4–0.9 mm for the paper's setups;
- at each outer corner, where a parent's wall turns into a daughter's outer wall, both capsules stop where a
  circle of ``WALL_RADIUS`` tangent to both walls touches them (measured along the wall, which may take several
  short edges of a curved wall), so the corner is filleted (recessed by under 0.4 mm) instead of bulging into
  the lumen;
- thin tissue elsewhere (daughters curving toward each other, a stub beside a neighbouring airway): a capsule
  is never thicker than 95% of half the tissue behind its wall, the distance to the nearest wall that does not
  meet it. The tissue is measured only *behind* the wall (along its outward normal): in a tree the lumen across,
  between the left and right wall of a 2 mm airway, is not tissue. Across a carina the whole wedge counts;
- a capsule that would still reach another wall (next to an outer corner, where a curved wall's short chords
  turn within the fillet) has its radius bisected down until it clears it (to ``CLEARANCE_TOLERANCE``).

:func:`capsule_table` computes every wall's capsules in one set of arrays. Distances are measured only between
an edge and the wall edges whose bounding boxes come near it (within the tissue that can thin a capsule, or
within the capsule's reach): pairs farther apart cannot change a radius, so the result is that of measuring
every pair, bit for bit (``tests/test_capsules.py`` holds it against the straightforward all-pairs code).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mjlumen.tree.geometry import Tree, wall_edges
from mjlumen.tree.records import continues

WALL_RADIUS = 0.002
"""Radius of a wall capsule [m]. The wall is twice this thick, far more than any wall deformation F/k2
of the default robot, so the chain cannot tunnel through it."""

CARINA_TIP_RADIUS = 0.0003
"""Radius [m] of the sphere that rounds a carina's tip."""

MIN_RADIUS = 0.0001
"""Thinnest tapered capsule [m]; the wedge's tip closer to the carina is inside the tip sphere."""

CARINA_STEP = 0.001
"""Edge length [m] of the inner walls where they taper near a carina."""

MIN_EDGE = 1e-5
"""Shortest wall capsule axis [m] that subdivision and trimming leave (10 µm): MuJoCo refuses a capsule whose
ends are closer."""

CLEARANCE_TOLERANCE = 1e-5
"""How far [m] a capsule may reach past another wall's polyline before its radius is cut: walls joining smoothly
(a parent and its continuation) have chords that turn by a few mrad, so their capsules overlap the other's line
by about a micrometre; the cut is for the tenths of a millimetre next to a corner."""

TISSUE_CUTOFF = 2.2 * WALL_RADIUS
"""Tissue [m] beyond which no distance is measured: above 2 WALL_RADIUS / 0.95 = 4.21 mm (a capsule's radius is
min(WALL_RADIUS, 0.95 · tissue / 2)), with a margin far beyond rounding."""

_SAMPLES_ALONG = np.linspace(0.0, 1.0, 5)
"""Where along each edge the tissue behind it is measured (fractions of the edge)."""

_BISECTIONS = 16
"""Bisection steps of a radius cut: WALL_RADIUS / 2^16 = 31 nm."""


class WallRun(NamedTuple):
    """The capsules of one wall as arrays, the form :mod:`mjlumen.model` writes into a compiled model.

    Capsule ``i`` has its axis from ``start[i]`` to ``end[i]`` (n, 2) [m] and radius ``radius[i]`` (n,) [m];
    it is the capsule of edge ``index[i]`` of the wall polyline (its geom is ``<wall>_<index>``; edges too
    thin to keep, at a carina's tip, are left out, so ``index`` may skip values). A carina tip is a run of its
    own with one sphere (start = end, index 0, geom named as the run).
    """

    wall: str
    index: np.ndarray
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray


class CapsuleTable(NamedTuple):
    """The capsules of every wall in one set of arrays, and the carina tip spheres: wall ``walls[w]`` has the
    rows ``bounds[w]:bounds[w + 1]``, as its :class:`WallRun` has them (``index``, ``start``, ``end``,
    ``radius``); ``tips`` (T, 2) are the tip spheres' centres [m] (one per junction, in junction order), each of
    radius ``tip_radius`` [m]."""

    walls: list[str]
    bounds: list[int]
    index: np.ndarray
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    tips: np.ndarray
    tip_radius: float


def carina_tip_name(junction: int) -> str:
    """Name of junction ``junction``'s carina tip sphere in a tree (its geom and its run)."""
    return f"wall_carina_tip_{junction}"


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


def _subdivide(polyline: np.ndarray, length: float, step: float) -> np.ndarray:
    """Insert points so that edges within arc length ``length`` of the start are at most ``step`` long.

    Where the subdivided stretch ends within ``MIN_EDGE`` of a vertex, it ends at the vertex.
    """
    # The new vertices in Python floats (an edge gets a few): the same operations as numpy's on each element.
    rows: list[tuple[float, float]] = []
    rest, travelled = polyline[len(polyline) :], 0.0
    for k in range(len(polyline) - 1):
        if travelled >= length - MIN_EDGE:  # past the stretch: the remaining vertices as they are
            rest = polyline[k + 1 :]
            break
        (ax, ay), (bx, by) = polyline[k].tolist(), polyline[k + 1].tolist()
        dx, dy = bx - ax, by - ay
        edge = math.hypot(dx, dy)
        covered = min(edge, length - travelled)
        pieces = max(1, math.ceil(covered / step))
        # Point i of the edge at a + (b - a) · (covered · i / pieces / edge), i = 1 ... pieces.
        points = [(ax + dx * f, ay + dy * f) for f in [covered * i / pieces / edge for i in range(1, pieces + 1)]]
        if edge - covered >= MIN_EDGE:
            points.append((bx, by))
        elif covered < edge:
            points[-1] = (bx, by)
        rows += points
        travelled += edge
    return np.concatenate((polyline[:1], np.array(rows).reshape(-1, 2), rest))


def _trim(polyline: np.ndarray, length: float) -> np.ndarray:
    """``polyline`` without its first ``length`` [m] (at most 90% of it), cut inside an edge if need be."""
    a, b = polyline[0], polyline[1]
    first = np.hypot(*(b - a))
    if length <= 0.9 * first:  # the cut within the first edge (the common case): the same arithmetic below
        start = a + (b - a) * (length / first)
        rest = polyline[1:]
    else:
        edges = np.hypot(*np.diff(polyline, axis=0).T)
        cut = min(length, 0.9 * float(edges.sum()))
        k = int(np.searchsorted(np.cumsum(edges), cut, side="right"))
        before = float(edges[:k].sum())
        a, b = polyline[k], polyline[k + 1]
        start = a + (b - a) * ((cut - before) / edges[k])
        rest = polyline[k + 1 :]
    if len(rest) > 1 and math.hypot(*(rest[0] - start)) < MIN_EDGE:
        rest = rest[1:]
    return np.concatenate([start[None], rest])


def _point_segment(
    px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray
) -> np.ndarray:
    """Distances from points (px, py) to segments a -> b, element by element (arrays of one shape)."""
    abx, aby = bx - ax, by - ay
    t = np.clip(((px - ax) * abx + (py - ay) * aby) / np.maximum(abx * abx + aby * aby, 1e-30), 0.0, 1.0)
    return np.hypot(px - (ax + t * abx), py - (ay + t * aby))


def _tissue(
    sample_x: np.ndarray,
    sample_y: np.ndarray,
    normal_x: np.ndarray,
    normal_y: np.ndarray,
    edge: np.ndarray,
    seg: np.ndarray,
    seg_x: np.ndarray,
    seg_y: np.ndarray,
    ab_x: np.ndarray,
    ab_y: np.ndarray,
    whole_pair: np.ndarray,
    thickness: np.ndarray,
) -> None:
    """Tissue [m] behind each edge into ``thickness`` (inf where nothing is measured): the least distance from
    the edge's 5 samples (``sample_x``, ``sample_y``: (5, e)) to the wall edges ``seg`` paired with it
    (``edge``, sorted; wall edges from (``seg_x``, ``seg_y``) along (``ab_x``, ``ab_y``)), counting only points
    behind it (along its outward normal) unless the whole pair counts (``whole_pair``: across a carina)."""
    ax, ay, abx, aby = seg_x.take(seg), seg_y.take(seg), ab_x.take(seg), ab_y.take(seg)  # (p,)
    px, py = sample_x.take(edge, 1), sample_y.take(edge, 1)  # (5, p)
    t = ((px - ax) * abx + (py - ay) * aby) / np.maximum(abx * abx + aby * aby, 1e-30)
    np.clip(t, 0.0, 1.0, out=t)
    vx, vy = ax + t * abx - px, ay + t * aby - py
    behind = vx * normal_x.take(edge) + vy * normal_y.take(edge) > 0.0
    least = np.where(behind | whole_pair, np.hypot(vx, vy), np.inf).min(axis=0)
    first = np.flatnonzero(np.concatenate(([True], edge[1:] != edge[:-1])))
    thickness[edge.take(first)] = np.minimum.reduceat(least, first)


def _clear_of_other_walls(
    start_x: np.ndarray,
    start_y: np.ndarray,
    stop_x: np.ndarray,
    stop_y: np.ndarray,
    normal_x: np.ndarray,
    normal_y: np.ndarray,
    radii: np.ndarray,
    edge: np.ndarray,
    seg: np.ndarray,
    seg_a: np.ndarray,
    seg_b: np.ndarray,
) -> np.ndarray:
    """Radii no larger than keeps each capsule off every other wall: where a capsule (its axis offset outward by
    its radius) comes closer than its radius (less ``CLEARANCE_TOLERANCE``) to another wall's edge that does
    not cross it, its radius is bisected down until it clears. ``edge``, ``seg``: the pairs of capsule and other
    walls' edges to measure (every pair that can come that close)."""
    sax, say, sbx, sby = seg_a[:, 0].take(seg), seg_a[:, 1].take(seg), seg_b[:, 0].take(seg), seg_b[:, 1].take(seg)
    ends = (start_x.take(edge), start_y.take(edge), stop_x.take(edge), stop_y.take(edge))
    normal = (normal_x.take(edge), normal_y.take(edge))

    def reaching(r: np.ndarray, pairs: slice | np.ndarray) -> np.ndarray:
        """Per pair, whether its capsule with radius r comes within r - tolerance of its wall edge: the least
        of the four end-to-segment distances of the two segments (one call over the four sets of points)."""
        nx, ny = r * normal[0][pairs], r * normal[1][pairs]
        ax, ay, bx, by = ends[0][pairs] + nx, ends[1][pairs] + ny, ends[2][pairs] + nx, ends[3][pairs] + ny
        a_x, a_y, b_x, b_y = sax[pairs], say[pairs], sbx[pairs], sby[pairs]
        px, py = np.concatenate((ax, bx, a_x, b_x)), np.concatenate((ay, by, a_y, b_y))
        from_x, from_y = np.concatenate((a_x, a_x, ax, ax)), np.concatenate((a_y, a_y, ay, ay))
        to_x, to_y = np.concatenate((b_x, b_x, bx, bx)), np.concatenate((b_y, b_y, by, by))
        gap = _point_segment(px, py, from_x, from_y, to_x, to_y).reshape(4, -1).min(axis=0)
        return gap < r - CLEARANCE_TOLERANCE

    hits = reaching(radii.take(edge), slice(None))
    if not hits.any():
        return radii
    rows = np.unique(edge[hits])
    pairs = np.flatnonzero(np.isin(edge, rows))  # every pair of the rows to cut
    row_of = np.searchsorted(rows, edge[pairs])  # each pair's row among them
    low, high = np.zeros(rows.size), radii[rows].copy()
    for _ in range(_BISECTIONS):
        mid = 0.5 * (low + high)
        hit = np.zeros(rows.size, dtype=bool)
        hit[row_of[reaching(mid[row_of], pairs)]] = True
        high = np.where(hit, mid, high)
        low = np.where(hit, low, mid)
    radii = radii.copy()
    radii[rows] = low
    return radii


def _wall_contacts(
    names: list[str], walls: dict[str, np.ndarray], inner_pairs: list[tuple[str, str]]
) -> tuple[np.ndarray, np.ndarray]:
    """Which walls count for each other's tissue, (n, n) bool: all but walls that meet (share an end: one wall
    continues the other, or both bound the same tissue at a corner; a wall meets itself); and the carina's inner
    walls, (n, n) bool: they meet at the carina, but the wedge between them is all tissue."""
    n = len(names)
    at_point: dict[tuple[float, float], list[int]] = {}
    for w, name in enumerate(names):
        polyline = walls[name]
        at_point.setdefault(tuple(polyline[0].tolist()), []).append(w)
        at_point.setdefault(tuple(polyline[-1].tolist()), []).append(w)
    flat = [True] * (n * n)
    for sharing in at_point.values():
        for i in sharing:
            for k in sharing:
                flat[i * n + k] = False
    counts = np.array(flat).reshape(n, n)
    flat = [False] * (n * n)
    index_of = {name: w for w, name in enumerate(names)}
    for a, b in inner_pairs:
        flat[index_of[a] * n + index_of[b]] = flat[index_of[b] * n + index_of[a]] = True
    return counts, np.array(flat).reshape(n, n)


def capsule_table(tree: Tree) -> CapsuleTable:
    """The capsules of every wall of ``tree`` (walls in ``tree.walls`` order) and its carina tips, as one table."""
    original = tree.walls
    walls = dict(original)
    names = list(walls)
    tips = []
    inner_pairs = []
    for j in tree.junctions:
        a, b = f"wall_{j.left}_right", f"wall_{j.right}_left"
        inner_pairs.append((a, b))
        wa, wb = _unit(walls[a][1] - walls[a][0]), _unit(walls[b][1] - walls[b][0])
        half = 0.5 * math.acos(min(1.0, max(-1.0, float(wa @ wb))))
        taper = 2.5 * WALL_RADIUS / math.sin(2.0 * half)
        walls[a], walls[b] = _subdivide(walls[a], taper, CARINA_STEP), _subdivide(walls[b], taper, CARINA_STEP)
        tips.append(np.asarray(j.carina) + _unit(wa + wb) * (CARINA_TIP_RADIUS / math.sin(half)))
        for side, daughter in (("left", j.left), ("right", j.right)):
            if continues(tree.specs[j.parent], tree.specs[daughter]):  # no corner
                continue
            parent_wall, outer = f"wall_{j.parent}_{side}", f"wall_{daughter}_{side}"
            pw, ow = walls[parent_wall], walls[outer]
            w_in, w_out = _unit(pw[-1] - pw[-2]), _unit(ow[1] - ow[0])
            turn = math.acos(min(1.0, max(-1.0, float(w_in @ w_out))))
            fillet = WALL_RADIUS * math.tan(0.5 * turn)  # tangent length of the fillet circle at the corner
            walls[parent_wall] = _trim(pw[::-1], fillet)[::-1]
            walls[outer] = _trim(ow, fillet)

    # Every capsule's edge, column by column (numpy runs a length-2 axis slowly): start, end, outward normal.
    edges = [len(walls[n]) - 1 for n in names]
    starts, stops = wall_edges(walls)
    start_x, start_y, stop_x, stop_y = starts[:, 0], starts[:, 1], stops[:, 0], stops[:, 1]
    dx, dy = stop_x - start_x, stop_y - start_y
    signs = np.repeat([tree.outward_sign(n) for n in names], edges)
    length = np.hypot(dx, dy)
    normal_x, normal_y = signs * -dy / length, signs * dx / length  # signs · (−dy, dx) / length
    n = len(names)
    counts, across = _wall_contacts(names, original, inner_pairs)
    seg_a, seg_b = wall_edges(original)  # the walls as drawn (not tapered nor trimmed)
    seg_wall = np.repeat(np.arange(n), [len(original[w]) - 1 for w in names])
    edge_wall = np.repeat(np.arange(n), edges)

    # One gap of bounding boxes per (edge, wall edge) pair, a lower bound of their distance, picks the pairs to
    # measure: for the tissue those within TISSUE_CUTOFF (farther tissue leaves a capsule at WALL_RADIUS), for
    # the clearance those within 2 WALL_RADIUS (a capsule reaches at most that far from its edge).
    along = _SAMPLES_ALONG[:, None]
    sample_x, sample_y = start_x + along * dx, start_y + along * dy  # (5, e)
    seg_x, seg_y = seg_a[:, 0], seg_a[:, 1]
    gap = None
    for sample, a, b in ((sample_x, seg_x, seg_b[:, 0]), (sample_y, seg_y, seg_b[:, 1])):
        low, high = np.minimum(sample[0], sample[-1])[:, None], np.maximum(sample[0], sample[-1])[:, None]
        axis_gap = np.maximum(np.minimum(a, b) - high, low - np.maximum(a, b))  # (e, s)
        gap = axis_gap if gap is None else np.maximum(gap, axis_gap)
    counted, crossing = counts.take(edge_wall, 0).take(seg_wall, 1), across.take(edge_wall, 0).take(seg_wall, 1)
    edge, seg = ((counted | crossing) & (gap < TISSUE_CUTOFF)).nonzero()
    thickness = np.full(len(starts), np.inf)
    if edge.size:
        ab_x, ab_y = seg_b[:, 0] - seg_x, seg_b[:, 1] - seg_y
        _tissue(sample_x, sample_y, normal_x, normal_y, edge, seg, seg_x, seg_y, ab_x, ab_y, crossing[edge, seg],
                thickness)
    radii = np.minimum(WALL_RADIUS, 0.95 * 0.5 * thickness)
    edge, seg = ((edge_wall[:, None] != seg_wall[None, :]) & (gap < 2.0 * WALL_RADIUS + MIN_EDGE)).nonzero()
    if edge.size:
        radii = _clear_of_other_walls(start_x, start_y, stop_x, stop_y, normal_x, normal_y, radii, edge, seg,
                                      seg_a, seg_b)

    kept = np.flatnonzero(radii >= MIN_RADIUS)  # the wedge's thin tip is left out: the tip sphere covers it
    offsets = np.concatenate(([0], np.cumsum(edges)))
    radius = radii.take(kept)
    shift_x, shift_y = radius * normal_x.take(kept), radius * normal_y.take(kept)
    capsule_starts, capsule_ends = np.empty((len(kept), 2)), np.empty((len(kept), 2))
    capsule_starts[:, 0], capsule_starts[:, 1] = start_x.take(kept) + shift_x, start_y.take(kept) + shift_y
    capsule_ends[:, 0], capsule_ends[:, 1] = stop_x.take(kept) + shift_x, stop_y.take(kept) + shift_y
    return CapsuleTable(
        names,
        np.searchsorted(kept, offsets).tolist(),
        kept - offsets.take(edge_wall.take(kept)),  # each capsule's edge in its wall
        capsule_starts,
        capsule_ends,
        radius,
        np.array(tips).reshape(-1, 2),
        CARINA_TIP_RADIUS,
    )


def runs_of(table: CapsuleTable, tip_names: list[str]) -> list[WallRun]:
    """The runs of ``table``: one per wall (in table order), then one per tip sphere, named ``tip_names``."""
    runs = [
        WallRun(wall, table.index[lo:hi], table.start[lo:hi], table.end[lo:hi], table.radius[lo:hi])
        for wall, lo, hi in zip(table.walls, table.bounds[:-1], table.bounds[1:], strict=True)
    ]
    for name, tip in zip(tip_names, table.tips, strict=True):
        centre = tip[None, :]
        runs.append(WallRun(name, np.zeros(1, dtype=int), centre, centre.copy(), np.array([table.tip_radius])))
    return runs


def wall_runs(tree: Tree) -> list[WallRun]:
    """The capsules of every wall of ``tree`` (in ``tree.walls`` order), then one carina tip per junction."""
    return runs_of(capsule_table(tree), [carina_tip_name(j) for j in range(len(tree.junctions))])
