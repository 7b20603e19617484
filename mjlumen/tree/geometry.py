"""A planar binary tree of airway segments: its construction, junctions (carina, wedge, corners) and walls.

Pure geometry (numpy), SI units [m, rad], in the entry frame of :mod:`mjlumen.lumen`: the entrance is at the
origin, the entry axis +x, angles CCW-positive, + lateral = left.

A tree is given as :class:`SegmentSpec` rows in topological order (a parent before its children). Segment 0, the
root, starts at the origin heading +x; every other segment starts where its parent ends, turned by its ``angle``
from the parent's end heading. A segment has no child (a leaf, closed by a flat end cap) or two (a bifurcation at
its end node P): the child with the larger angle is the left daughter. At each bifurcation (:class:`Junction`):

* the carina C is where the daughters' facing (inner) walls meet; the tissue wedge between them starts there;
* on each side, the outer corner K is where the parent's wall on that side, extended along its own circle past
  P, meets that daughter's outer wall (the lumen turns towards that daughter, so the two walls overlap and are
  trimmed at their crossing, as on the branch side of :class:`mjlumen.lumen.Lumen`). A daughter that continues
  its parent (angle 0, same radius and diameter, the Lumen's "main") has no corner: the walls join abreast of P.

Walls (``Tree.walls``, an ordered dict of (k, 2) polylines whose chords' sagitta is at most ``max_sagitta``):
``wall_<i>_left`` and ``wall_<i>_right`` run forward along segment i, from the entrance (root) or from the
corner / carina where they start, to the corner at their end junction or to the end of a leaf;
``wall_<i>_cap`` closes leaf i from its right wall's end to its left wall's end. Joints are shared exactly, so the
walls form one simple open polygon (``Tree.outline``) whose only gap is the entrance.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mjlumen.tree.arc import Arc, wall_crossing, wall_polylines
from mjlumen.tree.queries import TreeQueries
from mjlumen.tree.records import Junction, Segment, SegmentSpec, continues

CARINA_SEARCH_DIAMETERS = 20.0
"""The daughters' inner walls must meet within this many parent diameters of P."""

LEAF_EXTRA_DIAMETERS = 3.0
"""A leaf given without a length ends this many of its diameters past its carina (as the Lumen's daughters)."""


class TreeGeometryError(ValueError):
    """The specs do not make a valid planar lumen (no carina, walls crossing, a segment too short …).

    Attributes:
        reason: what failed, for front ends that word it their way (:class:`mjlumen.lumen.Lumen`): "carina",
            "corner", "behind" (walls behind the entrance plane), "crossing" or "" (structure, lengths).
    """

    def __init__(self, message: str, reason: str = "") -> None:
        super().__init__(message)
        self.reason = reason


class Tree(TreeQueries):
    """A built planar airway tree with walls and point queries (:class:`~mjlumen.tree.queries.TreeQueries`).

    Args:
        specs: the segments, a parent before its children; each segment has no child or two.
        max_sagitta: largest chord sagitta of the wall polylines [m].
        leaf_extra_diameters: a leaf given without a length ends this many of its diameters past its carina.
        equal_sister_leaves: two sister leaves given without a length both take the longer of those lengths
            (the paper's lumen: both daughters equally long, :attr:`mjlumen.lumen.Lumen.daughter_length`).
        check: check that no wall crosses another and none lies behind the entrance plane x = 0.

    Raises:
        TreeGeometryError: bad structure, no carina or corner at a junction, a segment too short for the walls
            its junctions trim, walls behind the entrance or crossing (naming the walls and the point).
    """

    def __init__(
        self,
        specs: list[SegmentSpec] | tuple[SegmentSpec, ...],
        *,
        max_sagitta: float = 5e-5,
        leaf_extra_diameters: float = LEAF_EXTRA_DIAMETERS,
        equal_sister_leaves: bool = False,
        check: bool = True,
    ) -> None:
        specs = tuple(specs)
        self.specs = specs
        self.max_sagitta = float(max_sagitta)
        n = len(specs)
        if n == 0 or specs[0].parent != -1:
            raise TreeGeometryError("specs[0] must be the root (parent=-1)")
        kids: list[list[int]] = [[] for _ in range(n)]
        for i in range(1, n):
            parent = specs[i].parent
            if not 0 <= parent < i:
                raise TreeGeometryError(f"specs[{i}].parent={parent}: must be in [0, {i - 1}] (topological order)")
            kids[parent].append(i)
        children: list[tuple[int, ...]] = []  # (left, right): the larger angle first (as sorted by -angle)
        for i, k in enumerate(kids):
            if not k:
                children.append(())
                continue
            if len(k) != 2:
                raise TreeGeometryError(f"segment {i} has {len(k)} children: must have 0 or 2")
            first, second = k
            if specs[first].angle == specs[second].angle:
                raise TreeGeometryError(f"the daughters {k} of segment {i} leave at the same angle")
            if specs[i].length is None:
                raise TreeGeometryError(f"specs[{i}].length=None: only a leaf may leave its length to the carina")
            children.append((second, first) if -specs[second].angle < -specs[first].angle else (first, second))
        if specs[0].length is None and not kids[0]:
            raise TreeGeometryError("specs[0].length=None: a root without daughters needs a length")
        # Whether each segment continues its parent (no outer corner on that side).
        cont = [False] + [continues(specs[sp.parent], sp) for sp in specs[1:]]

        # One pass, a parent before its daughters: a segment's start (set at its parent), its length (a leaf's from
        # its parent's junction), its centerline, then the junction at its end (which needs only where the
        # daughters start). A daughter's centerline is the arc its parent's junction searched along for the
        # carina (the same circle from the same start), given its own length.
        starts: list[tuple[tuple[float, float], float, int, int]] = [((0.0, 0.0), 0.0, 0, 0)] * n
        arcs: list[Arc | None] = [None] * n
        junctions: list[Junction] = []
        junction_of = [-1] * n
        points: list[tuple[np.ndarray, tuple[np.ndarray | None, np.ndarray | None]]] = []
        segments: list[Segment] = []
        # The query tables a reset reads (TreeQueries), filled on the way: lengths, half-widths, parents, ancestry.
        lengths: list[float] = []
        half_widths: list[float] = []
        parents: list[int] = []
        ancestors = [[False] * n for _ in range(n)]  # ancestors[a][i]: a is a strict ancestor of i
        for i, sp in enumerate(specs):
            start, heading, generation, side = starts[i]
            parent, length = sp.parent, sp.length
            if parent >= 0:
                for row in ancestors:
                    row[i] = row[parent]
                ancestors[parent][i] = True
            if length is None:
                j = junctions[junction_of[parent]]
                own_l = j.carina_arclength[0] + leaf_extra_diameters * specs[j.left].diameter
                own_r = j.carina_arclength[1] + leaf_extra_diameters * specs[j.right].diameter
                sister = j.right if j.left == i else j.left
                if equal_sister_leaves and specs[sister].length is None:
                    length = max(own_l, own_r)
                else:
                    length = own_l if j.left == i else own_r
            length, diameter = float(length), float(sp.diameter)
            arc = arcs[i]
            if arc is None:  # the root
                arc = arcs[i] = Arc(start, heading, sp.radius, length)
            else:
                arc.set_length(length)
            pair = children[i]
            radius = float(sp.radius)
            segments.append(Segment(i, parent, pair, side, generation, start, heading, radius, length, diameter))
            lengths.append(length)
            half_widths.append(0.5 * diameter)
            parents.append(parent)
            if pair:
                x, y = arc.point(arc.length)
                end, h = (float(x), float(y)), float(arc.heading(arc.length))
                starts[pair[0]] = (end, float(h + specs[pair[0]].angle), generation + 1, 1)
                starts[pair[1]] = (end, float(h + specs[pair[1]].angle), generation + 1, -1)
                junction_of[i] = len(junctions)
                junction, arrays, reach = self._junction(len(junctions), i, pair, specs, starts, arc, cont)
                arcs[pair[0]], arcs[pair[1]] = reach
                junctions.append(junction)
                points.append(arrays)
        self.segments: tuple[Segment, ...] = tuple(segments)
        self.junctions: tuple[Junction, ...] = tuple(junctions)
        self._junction_of = tuple(junction_of)
        self._arcs: tuple[Arc, ...] = tuple(arcs)  # type: ignore[arg-type]  # every entry set above
        self._continues = cont
        self._points = points  # per junction: the carina and the outer corners as arrays (None abreast of P)
        self._length_list, self._hw_list, self._parents, self._ancestor_rows = lengths, half_widths, parents, ancestors
        self._with_children = tuple(junction.parent for junction in junctions)
        self.walls, self._outward_sign = self._build_walls()
        if check:
            check_walls(self.walls)
        # The other query tables are built on first use (TreeQueries' cached properties).

    @property
    def _continuing(self) -> tuple[bool, ...]:
        """Per junction, whether a daughter continues the parent: no junction polygon, its tube covers it."""
        return tuple(self._continues[j.left] or self._continues[j.right] for j in self.junctions)

    @staticmethod
    def _junction(
        index: int, i: int, kids: tuple[int, ...], specs, starts, parent: Arc, cont: list[bool]
    ) -> tuple[Junction, tuple[np.ndarray, tuple[np.ndarray | None, np.ndarray | None]], tuple[Arc, Arc]]:
        """The junction at the end of segment ``i`` (centerline ``parent``), its carina and corners as arrays, and
        the daughters' arcs it searched along (the daughters' centerlines once their lengths are set)."""
        p = specs[i]
        w = 0.5 * p.diameter
        for c in kids:
            if specs[c].diameter > p.diameter:
                raise TreeGeometryError(
                    f"segment {c}: diameter={specs[c].diameter:.6g} m must not exceed its parent {i}'s "
                    f"{p.diameter:.6g} m (the junction walls rely on it)"
                )
        # The daughters as far as their carina is searched (20 parent diameters, at most half a turn).
        search = CARINA_SEARCH_DIAMETERS * p.diameter
        reach = [
            Arc(starts[c][0], starts[c][1], specs[c].radius, min(search, math.pi * abs(specs[c].radius))) for c in kids
        ]
        half = (0.5 * specs[kids[0]].diameter, 0.5 * specs[kids[1]].diameter)
        # The carina, searched along a daughter that continues the parent, else along the left one: the inner
        # walls are the left daughter's right wall and the right daughter's left wall.
        a = 1 if cont[kids[1]] else 0
        b = 1 - a
        off = (-half[0], half[1])
        carina = wall_crossing(reach[a], off[a], (0.0, reach[a].length), reach[b], off[b], (0.0, reach[b].length))
        if carina is None:
            raise TreeGeometryError(
                f"junction at the end of segment {i}: the inner walls of daughters {kids} do not meet within "
                f"{CARINA_SEARCH_DIAMETERS:g} diameters (no carina)",
                "carina",
            )
        s_c = [0.0, 0.0]
        s_c[a], s_c[b] = float(carina[0]), float(carina[1])
        c_point = carina[2]
        c_point.setflags(write=False)
        corners, corner_s, corner_arrays = [], [], []
        for k, side in ((0, 1.0), (1, -1.0)):
            c = kids[k]
            if cont[c]:  # the walls join abreast of P
                corners.append(parent.point(parent.length, side * w))
                corner_s.append((parent.length, 0.0))
                corner_arrays.append(None)
                continue
            # The outer corner: the first crossing along the daughter's outer wall with the parent's wall on that
            # side, extended along its own circle. Where the sister continues the parent (the paper's lumen), that
            # wall runs on as the sister's inner wall: it is searched from the parent's start to the carina, and
            # the daughter's wall as far as the carina was searched; else around P, from 2 parent diameters
            # before it to 2 past the daughter's carina, and the daughter's wall up to its carina.
            if cont[kids[1 - k]]:
                window, own = (0.0, parent.length + s_c[1 - k]), (0.0, reach[k].length)
            else:
                lo = max(0.0, parent.length - 2.0 * p.diameter)
                window, own = (lo, parent.length + s_c[k] + 2.0 * p.diameter), (0.0, s_c[k])
            hit = wall_crossing(reach[k], side * half[k], own, parent, side * w, window)
            if hit is None:
                raise TreeGeometryError(
                    f"junction at the end of segment {i}: the outer wall of daughter {c} does not meet the parent's "
                    f"wall before the carina (angle={specs[c].angle:.6g} rad turns it towards its sibling)",
                    "corner",
                )
            s_k, s_kp, point_k = float(hit[0]), float(hit[1]), hit[2]
            point_k.setflags(write=False)
            corners.append(tuple(point_k.tolist()))
            corner_s.append((s_kp, s_k))
            corner_arrays.append(point_k)
        dl = reach[0].velocity(s_c[0], off[0])
        dr = reach[1].velocity(s_c[1], off[1])
        cos = (dl[0] * dr[0] + dl[1] * dr[1]) / math.hypot(*dl) / math.hypot(*dr)
        junction = Junction(
            index, i, kids[0], kids[1], starts[kids[0]][0], float(parent.heading(parent.length)),
            tuple(c_point.tolist()), (s_c[0], s_c[1]), math.acos(min(1.0, max(-1.0, cos))),
            (corners[0], corners[1]), (corner_s[0], corner_s[1]),
        )
        return junction, (c_point, (corner_arrays[0], corner_arrays[1])), (reach[0], reach[1])

    def _build_walls(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """The walls (read-only polylines) and their outward signs, segment by segment (a parent before its
        daughters, whose continuing walls start where the parent's end): every wall's (arc, offset, range) and
        shared joints first, then all their polylines at once (:func:`wall_polylines`). Segment i's left and
        right walls are walls 2i and 2i + 1 of the batch."""
        junctions, junction_of, cont, points = self.junctions, self._junction_of, self._continues, self._points
        specs: list[tuple[Arc, float, float, float]] = []  # per wall: its arc, offset [m] and range [m]
        joints: list[tuple[int, int, np.ndarray | int]] = []  # (wall, first 0 or last -1, point or wall's last)
        for seg, arc in zip(self.segments, self._arcs, strict=True):
            i, hw, parent = seg.index, 0.5 * seg.diameter, seg.parent
            end = junction_of[i]
            if parent >= 0:
                k_own = 0 if seg.side > 0 else 1
                start_j, start_points = junctions[junction_of[parent]], points[junction_of[parent]]
            for side, k in ((1, 0), (-1, 1)):
                w = 2 * i + k
                if parent < 0:
                    s_from = 0.0
                elif side != seg.side:  # inner wall: from the carina
                    s_from = start_j.carina_arclength[k_own]
                    joints.append((w, 0, start_points[0]))
                elif cont[i]:  # on from the parent's wall: its last point (after its own joints)
                    s_from = 0.0
                    joints.append((w, 0, 2 * parent + k))
                else:  # outer wall: from the corner
                    s_from = start_j.corner_arclength[k_own][1]
                    joints.append((w, 0, start_points[1][k_own]))
                if end >= 0:
                    s_to, last = junctions[end].corner_arclength[k][0], points[end][1][k]  # None: continuing
                    if last is not None:
                        joints.append((w, -1, last))
                else:
                    s_to = seg.length
                if s_to <= s_from + 1e-9:
                    raise TreeGeometryError(
                        f"segment {i} (length={seg.length:.6g} m) is too short: its {('left', 'right')[k]} wall "
                        f"would start at arc length {s_from:.6g} m and end at {s_to:.6g} m"
                    )
                specs.append((arc, side * hw, s_from, s_to))  # past its end: the same circle
        polylines = wall_polylines(specs, self.max_sagitta, joints)
        walls: dict[str, np.ndarray] = {}
        signs: dict[str, float] = {}
        for seg in self.segments:
            i = seg.index
            left, right = polylines[2 * i], polylines[2 * i + 1]
            names = _wall_names(i)
            walls[names[0]], walls[names[1]] = left, right
            signs[names[0]], signs[names[1]] = 1.0, -1.0
            if not seg.children:
                cap = np.array((right[-1], left[-1]))  # right → left
                cap.setflags(write=False)
                walls[names[2]], signs[names[2]] = cap, -1.0
        return walls, signs

    # ---- structure ------------------------------------------------------------------------------------

    def junction_at(self, segment: int) -> Junction | None:
        """The junction at the end of ``segment``, or None for a leaf."""
        j = self._junction_of[self._check(segment)]
        return None if j < 0 else self.junctions[j]

    @property
    def leaves(self) -> tuple[int, ...]:
        return tuple(s.index for s in self.segments if not s.children)

    def outward_sign(self, name: str) -> float:
        """+1.0 where the left normals of wall ``name``'s edges point out of the lumen, -1.0 where they point in."""
        return self._outward_sign[name]

    def outward_normals(self, name: str) -> np.ndarray:
        """Unit normals (k-1, 2) of wall ``name``'s edges, pointing out of the lumen (from the construction)."""
        d = np.diff(self.walls[name], axis=0)
        n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1, keepdims=True)
        return self._outward_sign[name] * n

    def wall_segments(self) -> np.ndarray:
        """All wall edges, (m, 2, 2) [m]."""
        return np.concatenate([np.stack([pl[:-1], pl[1:]], axis=1) for pl in self.walls.values()])

    def outline(self) -> np.ndarray:
        """Closed boundary polygon (n, 2) [m]: right walls outwards, caps, left walls back; the last edge (back to
        the first point) is the open entrance."""
        parts: list[np.ndarray] = []

        def walk(i: int) -> None:
            seg = self.segments[i]
            parts.append(self.walls[f"wall_{i}_right"])
            if seg.children:
                walk(seg.children[1])
                walk(seg.children[0])
            else:
                parts.append(self.walls[f"wall_{i}_cap"])
            parts.append(self.walls[f"wall_{i}_left"][::-1])

        walk(0)
        out = [parts[0]] + [p[1:] for p in parts[1:]]
        return np.concatenate(out)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of all walls."""
        pts = np.concatenate(list(self.walls.values()))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


@functools.lru_cache(maxsize=256)
def _wall_names(segment: int) -> tuple[str, str, str]:
    """The names of segment ``segment``'s left wall, right wall and (a leaf's) end cap."""
    return f"wall_{segment}_left", f"wall_{segment}_right", f"wall_{segment}_cap"


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (i, j) of n edges with i < j, in row-major order."""
    return np.triu_indices(n, 1)


@functools.lru_cache(maxsize=64)
def _pair_sides(n: int) -> np.ndarray:
    """The i of every pair of :func:`_pairs`, then the j."""
    return np.concatenate(_pairs(n))


def wall_edges(walls: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Every wall edge's start and end (m, 2) [m], the walls' edges in ``walls`` order."""
    return np.concatenate([pl[:-1] for pl in walls.values()]), np.concatenate([pl[1:] for pl in walls.values()])


def find_crossing(
    walls: dict[str, np.ndarray], edges: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[str, str, np.ndarray] | None:
    """Any two wall edges that intersect without sharing an endpoint: (name_a, name_b, point), or None.

    The first such pair (i < j) in row-major order of the edges (in ``walls`` order); ``edges`` is
    ``wall_edges(walls)`` if already computed."""
    a0, a1 = wall_edges(walls) if edges is None else edges
    r = a1 - a0
    i, j = _pairs(len(a0))
    columns = np.concatenate([r.T, a0.T])  # rx, ry, x0, y0: one gather for both ends of the pairs
    c = columns.take(_pair_sides(len(a0)), 1).reshape(4, 2, -1)  # [column][i or j][pair]
    rx, ry = c[0], c[1]  # (ri, rj) of each coordinate
    q = c[2:, 1] - c[2:, 0]  # (qx, qy): start_j - start_i
    # Both coordinates in one operation each, element by element the arithmetic of
    # den = rix·rjy − riy·rjx, t = (qx·rjy − qy·rjx) / den, u = (qx·riy − qy·rix) / den.
    cross = rx * ry[::-1]  # (rix·rjy, rjx·riy)
    den = cross[0] - cross[1]
    num = q[0] * ry[::-1] - q[1] * rx[::-1]
    if den.all():  # no parallel pair: nothing for errstate to silence (it costs more than this test)
        tu = num / den  # (t, u)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            tu = num / den
    t = tu[0]
    ok = (tu >= 0.0) & (tu <= 1.0)  # nan (den = 0) fails both, as in in_unit_square
    hit = (ok[0] & ok[1]).nonzero()[0]
    if not hit.size:
        return None
    # Edges sharing an endpoint (to 1e-12 m) do not cross: the four end-to-end distances of each pair.
    ends = np.concatenate((a0, a1), axis=1).reshape(-1, 2, 2)  # (edges, 2 ends, 2)
    sides = ends.take(_pair_sides(len(a0)).reshape(2, -1).take(hit, 1).ravel(), 0).reshape(2, -1, 2, 2)
    gap = sides[0][:, :, None, :] - sides[1][:, None, :, :]  # (hits, end of i, end of j, 2)
    dx, dy = gap[..., 0], gap[..., 1]
    first = hit[np.logical_and.reduce((np.sqrt(dx * dx + dy * dy) >= 1e-12).reshape(-1, 4), axis=1)]
    if not first.size:
        return None
    k = int(first[0])
    names: list[str] = []
    for name, pl in walls.items():
        names.extend([name] * (len(pl) - 1))
    return names[i[k]], names[j[k]], a0[i[k]] + t[k] * r[i[k]]


def check_walls(walls: dict[str, np.ndarray], edges: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Raise :class:`TreeGeometryError` if a wall lies behind the entrance plane x = 0 (by more than 1 nm) or
    two walls cross (:func:`find_crossing`); ``edges`` is ``wall_edges(walls)`` if already computed."""
    a0, a1 = wall_edges(walls) if edges is None else edges
    xmin = float(min(np.minimum.reduce(a0[:, 0]), np.minimum.reduce(a1[:, 0])))  # ndarray.min's reduction
    if xmin < -1e-9:
        raise TreeGeometryError(f"walls extend behind the entrance plane x=0 (min x = {xmin:.6g} m)", "behind")
    crossing = find_crossing(walls, (a0, a1))
    if crossing is not None:
        a, b, at = crossing
        raise TreeGeometryError(f"walls intersect: {a} crosses {b} at ({at[0]:.6g}, {at[1]:.6g}) m", "crossing")
