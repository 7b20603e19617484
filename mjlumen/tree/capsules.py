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
an edge and the wall edges whose bounding boxes come near it (within ``TISSUE_CUTOFF``, beyond the tissue that
can thin a capsule and the capsule's reach): pairs farther apart cannot change a radius, so the result is that of
measuring every pair, bit for bit (``tests/test_capsules.py`` holds it against the straightforward all-pairs
code). A reset builds one Lumen's capsules, arrays of a few dozen elements, so the code is written for few numpy
calls: x and y on a leading axis, the tissue and clearance pairs picked and gathered once, what depends only on
how the walls meet cached, the junctions' few points in Python floats.
"""

from __future__ import annotations

import functools
import itertools
import math
from typing import NamedTuple

import numpy as np

from mjlumen.tree.geometry import Tree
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


def _unit(dx: float, dy: float) -> tuple[float, float]:
    length = math.hypot(dx, dy)
    return dx / length, dy / length


def _heading(a: list[float], b: list[float]) -> tuple[float, float]:
    """The unit vector from point ``a`` to point ``b`` (Python floats: numpy's arithmetic on each element)."""
    return _unit(b[0] - a[0], b[1] - a[1])


def _subdivide(polyline: np.ndarray, length: float, step: float) -> np.ndarray:
    """Insert points so that edges within arc length ``length`` of the start are at most ``step`` long.

    Where the subdivided stretch ends within ``MIN_EDGE`` of a vertex, it ends at the vertex.
    """
    # The new vertices in Python floats (an edge gets a few): the same operations as numpy's on each element; the
    # points as one flat list (x0, y0, x1, y1, ...), which numpy reads faster than pairs.
    xy = polyline.ravel().tolist()
    rows, travelled = xy[:2], 0.0
    for k in range(0, len(xy) - 2, 2):
        if travelled >= length - MIN_EDGE:  # past the stretch: the remaining vertices as they are
            rows += xy[k + 2 :]
            break
        ax, ay, bx, by = xy[k : k + 4]
        dx, dy = bx - ax, by - ay
        edge = math.hypot(dx, dy)
        covered = min(edge, length - travelled)
        pieces = max(1, math.ceil(covered / step))
        # Point i of the edge at a + (b - a) · (covered · i / pieces / edge), i = 1 ... pieces.
        for f in [covered * i / pieces / edge for i in range(1, pieces + 1)]:
            rows += (ax + dx * f, ay + dy * f)
        if edge - covered >= MIN_EDGE:
            rows += (bx, by)
        elif covered < edge:
            rows[-2:] = (bx, by)
        travelled += edge
    return np.array(rows).reshape(-1, 2)


def _trim(polyline: np.ndarray, length: float) -> np.ndarray:
    """``polyline`` without its first ``length`` [m] (at most 90% of it), cut inside an edge if need be."""
    # The cut point in Python floats, numpy's arithmetic on each element (but numpy's hypot: math.hypot rounds
    # differently).
    (ax, ay), (bx, by) = polyline[:2].tolist()
    first = float(np.hypot(bx - ax, by - ay))
    if length <= 0.9 * first:  # the cut within the first edge (the common case): the same arithmetic below
        k, fraction = 0, length / first
    else:
        edges = np.hypot(*np.diff(polyline, axis=0).T)
        cut = min(length, 0.9 * float(edges.sum()))
        k = int(np.searchsorted(np.cumsum(edges), cut, side="right"))
        fraction = (cut - float(edges[:k].sum())) / float(edges[k])
        (ax, ay), (bx, by) = polyline[k : k + 2].tolist()
    start = (ax + (bx - ax) * fraction, ay + (by - ay) * fraction)
    rest = polyline[k + 1 :]
    if len(rest) > 1 and math.hypot(bx - start[0], by - start[1]) < MIN_EDGE:  # rest[0] is b
        rest = rest[1:]
    return np.concatenate(([start], rest))


_QUAD_FROM, _QUAD_TO = np.array([2, 2, 0, 0]), np.array([3, 3, 1, 1])
"""The segments of :func:`_clear_of_other_walls`' four point-to-segment distances: the capsule's two ends to
the wall edge (its ends 2 → 3), the wall edge's two ends to the capsule's axis (0 → 1)."""


def _tissue(
    edge_cols: np.ndarray, seg_cols: np.ndarray, code: np.ndarray, edge: np.ndarray, thickness: np.ndarray
) -> None:
    """Tissue [m] behind each edge into ``thickness`` (inf where nothing is measured): the least distance from
    the edge's 5 samples to the wall edges paired with it, counting only points behind it (along its outward
    normal) unless the whole pair counts (across a carina) and only pairs that count for tissue at all.
    ``edge_cols``, ``seg_cols``, ``code``, ``edge``: the pairs as :func:`capsule_table` gathers them."""
    points = edge_cols[:10].reshape(2, 5, -1)  # [x or y][sample][pair]
    start, along = seg_cols[:4].reshape(2, 2, -1)[:, :1], seg_cols[4:6, None]  # the wall edge's start, direction
    product, square = (points - start) * along, along * along
    t = (product[0] + product[1]) / np.maximum(square[0] + square[1], 1e-30)  # (5, p)
    t.clip(0.0, 1.0, out=t)  # the method: np.clip's dispatch costs more than the clip
    v = start + t * along - points  # from each sample to its nearest point on the wall edge
    facing = v * edge_cols[10:12, None]
    counted = facing[0] + facing[1] > _BEHIND.take(code)  # behind the edge, or anywhere across a carina
    np.minimum.at(thickness, edge, np.minimum.reduce(np.where(counted, np.hypot(v[0], v[1]), np.inf), axis=0))


def _clear_of_other_walls(
    edge_cols: np.ndarray, seg_cols: np.ndarray, radii: np.ndarray, edge: np.ndarray
) -> np.ndarray:
    """Radii no larger than keeps each capsule off every other wall: where a capsule (its axis offset outward by
    its radius) comes closer than its radius (less ``CLEARANCE_TOLERANCE``) to another wall's edge that does
    not cross it, its radius is bisected down until it clears. ``edge_cols``, ``seg_cols``, ``edge``: the pairs
    of capsule and other walls' edges to measure (every pair that can come that close, and maybe more), as
    :func:`capsule_table` gathers them."""
    axis_ends, normal, wall_ends = edge_cols[12:16].reshape(2, 2, -1), edge_cols[10:12], seg_cols[:4].reshape(2, 2, -1)

    def reaching(r: np.ndarray, pairs: slice | np.ndarray) -> np.ndarray:
        """Per pair, whether its capsule with radius r comes within r - tolerance of its wall edge: the least
        of the four end-to-segment distances of the two segments, in one set of (2, 4, q) arrays [x or y]."""
        offset = (r * normal[:, pairs])[:, None]
        quad = np.concatenate((axis_ends[..., pairs] + offset, wall_ends[..., pairs]), axis=1)
        start, stop = quad.take(_QUAD_FROM, 1), quad.take(_QUAD_TO, 1)
        along = stop - start
        product, square = (quad - start) * along, along * along
        t = (product[0] + product[1]) / np.maximum(square[0] + square[1], 1e-30)
        t.clip(0.0, 1.0, out=t)
        d = quad - (start + t * along)
        return np.minimum.reduce(np.hypot(d[0], d[1]), axis=0) < r - CLEARANCE_TOLERANCE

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


def _edge_ends(points: np.ndarray, edges: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The edges of polylines whose points are side by side in ``points`` (2, k) [x or y][point] (the polylines
    in order, ``edges`` edges each): their ends, (2, 2, m) [x or y][start or end][edge], and each edge's
    polyline, (m,)."""
    polyline = np.arange(len(edges)).repeat(edges)
    first = np.arange(len(polyline)) + polyline  # edge i of polyline w starts at point i + w
    return points.take(first + _START_END, 1), polyline


_START_END = np.array([[0], [1]])
"""Offsets of an edge's start and end point from its start."""


_SAME, _MEETING, _COUNTED, _ACROSS = 0, 1, 2, 3
"""How two walls (i, k) pair: the same wall; walls that meet (share an end: one wall continues the other, or
both bound the same tissue at a corner), which do not count for each other's tissue; walls that count; the
carina's inner walls, which meet at the carina but whose wedge is all tissue."""
_BEHIND = np.array([np.inf, np.inf, 0.0, -np.inf])
"""By pair code, what a point's offset along the edge's outward normal [m] must exceed to count as tissue behind
it: nothing counts (the same wall, walls that meet), points behind the edge, every point (across a carina; an
edge of zero length, whose normal is NaN, would count nothing, but subdivision and trimming leave none)."""


@functools.lru_cache(maxsize=16)
def _wall_structure(
    same_point: bytes, inner: tuple[tuple[int, int], ...], signs: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """What depends only on how the walls meet, cached (a Lumen's walls meet in one of two ways, one per side of
    its branch, so a new lumen at reset finds them here):
    the code of every pair of walls, (n, n) int8 of ``_SAME`` … ``_ACROSS``, from ``same_point`` (the bytes of
    a (2n, 2n) bool matrix: which of the walls' first points, then last points, are equal) and ``inner`` (the
    carinas' pairs of inner walls); and the walls' outward signs ``signs`` as rows (−sign, sign), (2, n)."""
    n = len(signs)
    meeting = np.frombuffer(same_point, dtype=bool).reshape(2, n, 2, n).any(axis=(0, 2))  # an end shared
    codes = np.where(meeting, _MEETING, _COUNTED).astype(np.int8)
    for a, b in inner:
        codes[a, b] = codes[b, a] = _ACROSS
    np.fill_diagonal(codes, _SAME)
    rows = np.array([[-sign for sign in signs], signs])
    codes.setflags(write=False)  # shared by every call with this structure
    rows.setflags(write=False)
    return codes, rows


def capsule_table(tree: Tree) -> CapsuleTable:
    """The capsules of every wall of ``tree`` (walls in ``tree.walls`` order) and its carina tips, as one table."""
    original = tree.walls
    walls = dict(original)
    names = list(walls)
    position = {name: w for w, name in enumerate(names)}
    tips = []
    inner = []
    # The junctions' unit vectors, tips and cut points in Python floats (numpy's arithmetic on each element;
    # numpy's dot product, which rounds differently from the plain sum).
    for j in tree.junctions:
        a, b = f"wall_{j.left}_right", f"wall_{j.right}_left"
        inner.append((position[a], position[b]))
        wa, wb = _heading(*walls[a][:2].tolist()), _heading(*walls[b][:2].tolist())
        half = 0.5 * math.acos(min(1.0, max(-1.0, float(np.dot(wa, wb)))))
        taper = 2.5 * WALL_RADIUS / math.sin(2.0 * half)
        walls[a], walls[b] = _subdivide(walls[a], taper, CARINA_STEP), _subdivide(walls[b], taper, CARINA_STEP)
        tip_x, tip_y = _unit(wa[0] + wb[0], wa[1] + wb[1])
        behind = CARINA_TIP_RADIUS / math.sin(half)
        tips.append((j.carina[0] + tip_x * behind, j.carina[1] + tip_y * behind))
        for side, daughter in (("left", j.left), ("right", j.right)):
            if continues(tree.specs[j.parent], tree.specs[daughter]):  # no corner
                continue
            parent_wall, outer = f"wall_{j.parent}_{side}", f"wall_{daughter}_{side}"
            pw, ow = walls[parent_wall], walls[outer]
            w_in, w_out = _heading(*pw[-2:].tolist()), _heading(*ow[:2].tolist())
            turn = math.acos(min(1.0, max(-1.0, float(np.dot(w_in, w_out)))))
            fillet = WALL_RADIUS * math.tan(0.5 * turn)  # tangent length of the fillet circle at the corner
            walls[parent_wall] = _trim(pw[::-1], fillet)[::-1]
            walls[outer] = _trim(ow, fillet)

    # Every capsule's edge (the walls tapered and trimmed), then every wall edge as drawn, in one set of arrays with
    # x and y on a leading axis (numpy runs a length-2 trailing axis slowly): (2, 2, e + s) [x or y][start or
    # end][edge].
    n = len(names)
    polylines = [walls[name] for name in names] + list(original.values())
    lengths = [len(polyline) for polyline in polylines]
    points = np.concatenate(polylines).T  # (2, k): one copy of contiguous rows, then a view
    both, polyline = _edge_ends(points, [k - 1 for k in lengths])
    e = sum(lengths[:n]) - n
    ends, seg_ends, edge_wall, seg_wall = both[..., :e], both[..., e:], polyline[:e], polyline[e:] - n
    s = len(seg_wall)
    # Which walls meet, from the walls' end points as drawn (equal floats, the same point): the pair codes, cached.
    last = list(itertools.accumulate(lengths))[n:]
    x, y = points.take([k - m for k, m in zip(last, lengths[n:], strict=True)] + [k - 1 for k in last], 1)
    same_point = ((x[:, None] == x) & (y[:, None] == y)).tobytes()
    codes, sign_rows = _wall_structure(same_point, tuple(inner), tuple(map(tree.outward_sign, names)))
    directions = both[:, 1] - both[:, 0]  # (2, e + s)
    delta = directions[:, :e]
    length = np.hypot(delta[0], delta[1])
    normal = delta[::-1] * sign_rows.take(edge_wall, 1) / length  # outward: sign · (−dy, dx) / length

    # One gap of bounding boxes per (edge, wall edge) pair, a lower bound of their distance, picks the pairs to
    # measure: those of other walls within TISSUE_CUTOFF (farther tissue leaves a capsule at WALL_RADIUS, and a
    # capsule reaches at most 2 WALL_RADIUS from its edge). Measuring more pairs than can matter leaves every
    # radius the same (a least distance over more pairs that are farther), so a box need not hold the
    # samples' rounding.
    low, high = np.minimum.reduce(both, axis=1), np.maximum.reduce(both, axis=1)  # (2, e + s)
    seg_low, seg_high, low, high = low[:, e:], high[:, e:], low[:, :e], high[:, :e]
    axis_gap = np.maximum(seg_low[:, None, :] - high[:, :, None], low[:, :, None] - seg_high[:, None, :])
    other = edge_wall[:, None] != seg_wall  # (e, s): a pair of two walls
    near = ((np.maximum(axis_gap[0], axis_gap[1]) < TISSUE_CUTOFF) & other).ravel().nonzero()[0]
    thickness = np.empty(e)
    thickness.fill(np.inf)
    if near.size:
        edge, seg = np.divmod(near, s)
        # Each pair's edge and wall edge in one gather each: edge rows samples x (5), samples y (5), normal (2),
        # ends (4); wall edge rows ends (4), direction (2).
        samples = ends[:, :1] + _SAMPLES_ALONG[:, None] * delta[:, None, :]  # (2, 5, e)
        edge_cols = np.concatenate((samples.reshape(10, e), normal, ends.reshape(4, e))).take(edge, 1)
        seg_cols = np.concatenate((seg_ends.reshape(4, s), directions[:, e:])).take(seg, 1)
        code = codes.ravel().take(edge_wall.take(edge) * len(names) + seg_wall.take(seg))
        _tissue(edge_cols, seg_cols, code, edge, thickness)
    radii = np.minimum(WALL_RADIUS, 0.95 * 0.5 * thickness)
    if near.size:
        radii = _clear_of_other_walls(edge_cols, seg_cols, radii, edge)

    kept = (radii >= MIN_RADIUS).nonzero()[0]  # the wedge's thin tip is left out: the tip sphere covers it
    offsets = [0, *itertools.accumulate(k - 1 for k in lengths[:n])]
    radius = radii.take(kept)
    placed = np.empty((2, len(kept), 2))  # the capsules' axes, [start or end][capsule][x or y]
    np.add(ends.take(kept, 2), radius * normal.take(kept, 1)[:, None], out=placed.transpose(2, 0, 1))
    return CapsuleTable(
        names,
        kept.searchsorted(offsets).tolist(),
        kept - np.array(offsets).take(edge_wall.take(kept)),  # each capsule's edge in its wall
        placed[0],
        placed[1],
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
