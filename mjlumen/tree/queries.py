"""Point and path queries on any :class:`~mjlumen.tree.geometry.Tree`: projection, containment, geodesic distance
along the centerlines, the planned path to a target and the next bifurcation on it.

Pure geometry (numpy), SI units [m, rad]. Segments are referred to by their integer index in ``Tree.segments``.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from mjlumen.tree.arc import Arc, linspace
from mjlumen.tree.records import Junction, Segment

_TWO_PI = 2.0 * math.pi
_INDEX_TYPES = (int, np.integer)  # a segment index (not a bool)


class Projection(NamedTuple):
    """A point projected onto the tree's centerlines.

    Attributes:
        segment: segment index.
        arclength: arc length [m] from that segment's start.
        lateral: signed distance [m] from the centerline, + = left of the tangent.
        tangent_angle: centerline heading [rad] at the projection, in [-pi, pi).
    """

    segment: int
    arclength: float
    lateral: float
    tangent_angle: float


class Centerline(NamedTuple):
    """Dense centerline samples of one segment (spacing <= the step asked for).

    Attributes:
        points: (n, 2) positions [m].
        arclength: (n,) arc length from the segment start [m].
        tangents: (n, 2) unit tangents.
    """

    points: np.ndarray
    arclength: np.ndarray
    tangents: np.ndarray


class NextBifurcation(NamedTuple):
    """The next bifurcation on a planned path, seen from a point on it.

    Attributes:
        junction: index into ``Tree.junctions``.
        distance: centerline distance [m] from the point's projection to the bifurcation node P.
        turn: +1 if the path takes the left daughter there, -1 the right.
        daughter: the path's daughter segment.
        daughter_diameter: its diameter [m].
        remaining: bifurcations left on the path, this one included.
    """

    junction: int
    distance: float
    turn: int
    daughter: int
    daughter_diameter: float
    remaining: int


def _point_in_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule for (k,) points against a closed polygon (n, 2)."""
    inside = np.zeros(px.shape, dtype=bool)
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    for a, b, c, d in zip(x0, y0, x1, y1, strict=True):
        crosses = (b > py) != (d > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = a + (py - b) * (c - a) / (d - b)
        inside ^= crosses & (px < xs)
    return inside


class TreeQueries:
    """Queries mixed into :class:`~mjlumen.tree.geometry.Tree` (which sets the attributes below)."""

    segments: tuple[Segment, ...]
    junctions: tuple[Junction, ...]
    _arcs: tuple[Arc, ...]
    _junction_of: tuple[int, ...]
    _continuing: tuple[bool, ...]

    # The tables a reset reads (the scalar projection's and centerline_distance's), which Tree fills as it builds
    # the segments: lengths [m], half-widths [m], parents, ``_ancestor_rows[a][i]`` (segment a is a strict
    # ancestor of segment i), the segments with children.
    _length_list: list[float]
    _hw_list: list[float]
    _parents: list[int]
    _ancestor_rows: list[list[bool]]
    _with_children: tuple[int, ...]

    # The other tables, each built on first use.

    @functools.cached_property
    def _start_s(self) -> np.ndarray:
        """Arc length [m] from the entrance to each segment's start."""
        start = [0.0] * len(self.segments)
        for s in self.segments[1:]:
            start[s.index] = start[s.parent] + self._length_list[s.parent]
        return np.array(start)

    @functools.cached_property
    def _ancestor(self) -> np.ndarray:
        return np.array(self._ancestor_rows, dtype=bool)

    @functools.cached_property
    def _lengths(self) -> np.ndarray:
        return np.array(self._length_list)

    @functools.cached_property
    def _hw(self) -> np.ndarray:
        return np.array(self._hw_list)

    @functools.cached_property
    def _leaf_ends(self) -> dict[int, tuple[tuple[float, float], tuple[float, float]]]:
        """Each leaf's end point [m] and unit tangent there (its end cap's plane)."""
        ends = {}
        for s, arc in zip(self.segments, self._arcs, strict=True):
            if not s.children:
                e, h = arc.point(arc.length), arc.heading(arc.length)
                ends[s.index] = (e, (math.cos(h), math.sin(h)))
        return ends

    @functools.cached_property
    def _junction_polygons(self) -> list[np.ndarray]:
        """Junction polygons A_L, K_L, C, K_R, A_R: the lumen between the parent's end cross-section and the
        daughters' mouths, which the tubes leave uncovered next to a corner K past P (a continuing daughter's
        tube covers it: no polygon there)."""
        polygons = []
        for j, continuing in zip(self.junctions, self._continuing, strict=True):
            if continuing:
                continue
            arc, w = self._arcs[j.parent], self._hw_list[j.parent]
            a_l, a_r = arc.point(arc.length, w), arc.point(arc.length, -w)
            polygons.append(np.array([a_l, j.corners[0], j.carina, j.corners[1], a_r]))
        return polygons

    def _check(self, segment: int) -> int:
        if type(segment) is int and 0 <= segment < len(self.segments):  # the common case, without isinstance
            return segment
        if isinstance(segment, bool) or not isinstance(segment, _INDEX_TYPES) or not (
            0 <= segment < len(self.segments)
        ):
            raise ValueError(f"segment={segment!r}: must be an index in [0, {len(self.segments) - 1}]")
        return int(segment)

    # ---- structure ------------------------------------------------------------------------------------

    def path(self, target: int) -> tuple[int, ...]:
        """Segments from the root to ``target`` (both included)."""
        i = self._check(target)
        out = [i]
        while self.segments[i].parent >= 0:
            i = self.segments[i].parent
            out.append(i)
        return tuple(reversed(out))

    def path_length(self, segment: int) -> float:
        """Centerline length [m] from the entrance to the end of ``segment``."""
        i = self._check(segment)
        return float(self._start_s[i] + self._lengths[i])

    def carina_arclength(self, segment: int) -> float:
        """Arc length [m] along a daughter from its start P to the foot of its junction's carina."""
        s = self.segments[self._check(segment)]
        if s.parent < 0:
            raise ValueError(f"segment={segment}: the root has no carina")
        j = self.junctions[self._junction_of[s.parent]]
        return j.carina_arclength[0 if j.left == s.index else 1]

    def point_at(self, segment: int, arclength: float) -> tuple[np.ndarray, float]:
        """Centerline point (2,) [m] and heading [rad, in [-pi, pi)] at ``arclength`` [m] along ``segment``."""
        arc = self._arcs[self._check(segment)]
        if not -1e-12 <= arclength <= arc.length + 1e-12:
            raise ValueError(f"arclength={arclength!r}: must be in [0, {arc.length:.6g}] m for segment {segment}")
        return np.array(arc.point(arclength)), (float(arc.heading(arclength)) + math.pi) % _TWO_PI - math.pi

    def centerline(self, segment: int, step: float = 2.5e-4) -> Centerline:
        """Centerline samples of ``segment`` at most ``step`` [m] apart, from its start to its end."""
        arc = self._arcs[self._check(segment)]
        n = max(2, math.ceil(arc.length / step) + 1)
        s = linspace(0.0, arc.length, n)
        h = arc.heading(s)
        return Centerline(arc.points(s), s, np.stack([np.cos(h), np.sin(h)], -1))

    def goal(self, target: int, past_carina: float = 1.0) -> tuple[float, np.ndarray]:
        """Goal on ``target``'s centerline ``past_carina`` × its diameter past its carina.

        Returns:
            (arc length [m] along ``target``, point (2,) [m]).
        """
        s = self.segments[self._check(target)]
        carina = self.carina_arclength(target)
        arclength = carina + past_carina * s.diameter
        # 1e-12 m: the end is reached exactly at the largest goal (a daughter ends 3 diameters past its carina)
        if not past_carina >= 0.0 or arclength > s.length - 0.5 * s.diameter + 1e-12:
            raise ValueError(
                f"past_carina={past_carina!r}: must be >= 0 and leave half a diameter before the end of segment "
                f"{target} (at most {(s.length - 0.5 * s.diameter - carina) / s.diameter:.4g})"
            )
        arc = self._arcs[s.index]
        if not arclength >= -1e-12:  # point_at's check (the end is checked above)
            raise ValueError(f"arclength={arclength!r}: must be in [0, {arc.length:.6g}] m for segment {target}")
        return arclength, np.array(arc.point(arclength))  # point_at's point

    # ---- point queries --------------------------------------------------------------------------------

    def _project_all(self, points: np.ndarray) -> tuple[np.ndarray, ...]:
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        res = [arc.project_many(pts[:, 0], pts[:, 1]) for arc in self._arcs]
        return tuple(np.stack([r[j] for r in res]) for j in range(5))  # each (segments, k)

    def project_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`project` of (k, 2) points: (segment (int), arclength [m], lateral [m], tangent [rad])."""
        s, raw, lat, d2, h = self._project_all(points)
        n, k = d2.shape
        # Nearest clamped centerline, ties (to a relative 1e-9) to the lower index.
        best = np.zeros(k, dtype=int)
        for i in range(1, n):
            best = np.where(d2[i] < d2[best, np.arange(k)] * (1.0 - 1e-9) - 1e-24, i, best)
        # A segment keeps the points of its tube up to its end from its descendants (the most senior wins), so
        # the parent owns the junction until its end node, as the Lumen's trunk does.
        claimed = np.zeros(k, dtype=bool)
        for a in range(n):
            if not self.segments[a].children:
                continue
            mine = ~claimed & self._ancestor[a, best] & (raw[a] <= self._lengths[a] + 1e-12)
            mine &= np.abs(lat[a]) <= self._hw[a]
            best[mine] = a
            claimed |= mine
        col = np.arange(k)
        return best, s[best, col], lat[best, col], (h[best, col] + math.pi) % _TWO_PI - math.pi

    def project(self, point: np.ndarray) -> Projection:
        """Project a point (2,) [m] onto the nearest centerline (a parent keeps its tube up to its end).

        :meth:`project_many`'s rule for one point in Python floats (:meth:`Arc.project_one`), several times
        faster for the env's one query per step; a test holds the two equal on sampled trees."""
        px, py = float(point[0]), float(point[1])
        root = self._arcs[0].project_one(px, py)
        if self._with_children and root[1] <= self._length_list[0] + 1e-12 and abs(root[2]) <= self._hw_list[0]:
            return Projection(0, float(root[0]), float(root[2]), (float(root[4]) + math.pi) % _TWO_PI - math.pi)
        res = [root, *(arc.project_one(px, py) for arc in self._arcs[1:])]
        best = 0
        for i in range(1, len(res)):  # nearest clamped centerline, ties (to a relative 1e-9) to the lower index
            if res[i][3] < res[best][3] * (1.0 - 1e-9) - 1e-24:
                best = i
        for a in self._with_children:  # the most senior ancestor whose tube holds the point up to its end
            r = res[a]
            if self._ancestor_rows[a][best] and r[1] <= self._length_list[a] + 1e-12 and abs(r[2]) <= self._hw_list[a]:
                best = a
                break
        s, _, lat, _, h = res[best]
        return Projection(best, float(s), float(lat), (float(h) + math.pi) % _TWO_PI - math.pi)

    def contains_many(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Vectorised :meth:`contains` of (k, 2) points: (k,) bool."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        px, py = pts[:, 0], pts[:, 1]
        _, _, _, d2, _ = self._project_all(pts)
        r = np.maximum(self._hw + margin, 0.0)[:, None]
        hit = d2 < r * r
        for i, (e, t) in self._leaf_ends.items():
            hit[i] &= (px - e[0]) * t[0] + (py - e[1]) * t[1] <= margin
        inside = hit.any(axis=0)
        if margin >= 0.0:
            for poly in self._junction_polygons:
                inside |= _point_in_polygon(px, py, poly)
        return inside & (px >= 0.0)

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """Whether a point (2,) [m] is in the lumen: x >= 0 (open entrance) and within some segment's tube (its
        half-width + ``margin`` of its clamped centerline, not past a leaf's end cap + ``margin``) or in a junction
        polygon (only for ``margin`` >= 0). A negative margin requires clearance from the walls.

        :meth:`contains_many`'s rule for one point, the tubes in Python floats (:meth:`Arc.project_one`)."""
        px, py = float(point[0]), float(point[1])
        if px < 0.0:
            return False
        for i, arc in enumerate(self._arcs):
            r = self._hw_list[i] + margin
            if r <= 0.0 or not arc.project_one(px, py)[3] < r * r:
                continue
            end = self._leaf_ends.get(i)
            if end is None:
                return True
            (ex, ey), (tx, ty) = end
            if (px - ex) * tx + (py - ey) * ty <= margin:
                return True
        if margin >= 0.0:
            for poly in self._junction_polygons:
                if _point_in_polygon(np.array([px]), np.array([py]), poly)[0]:
                    return True
        return False

    # ---- distances along the tree ---------------------------------------------------------------------

    def centerline_distance(self, segment_a: int, arclength_a: float, segment_b: int, arclength_b: float) -> float:
        """Distance [m] along the centerlines between (segment, arc length) positions (through the junctions)."""
        a, b = self._check(segment_a), self._check(segment_b)
        if a == b:
            return float(abs(arclength_a - arclength_b))
        # Summed in Python floats from the positions outwards: what is left of the upper segment, the segments
        # between, then the arc length into the lower (the Lumen's s_P − s_a + s_b, a + b between daughters).
        if self._ancestor_rows[a][b]:
            return self._down(a, float(arclength_a), b, float(arclength_b))
        if self._ancestor_rows[b][a]:
            return self._down(b, float(arclength_b), a, float(arclength_a))
        # Through the node where their branches part: up from each to their lowest common ancestor.
        return self._up(a, float(arclength_a), b) + self._up(b, float(arclength_b), a)

    def _down(self, upper: int, s_upper: float, lower: int, s_lower: float) -> float:
        between = []
        i = self._parents[lower]
        while i != upper:
            between.append(i)
            i = self._parents[i]
        d = self._length_list[upper] - s_upper
        for i in reversed(between):
            d += self._length_list[i]
        return d + s_lower

    def _up(self, segment: int, s: float, other: int) -> float:
        """Arc length [m] from (segment, s) up to the end of its lowest common ancestor with ``other``."""
        d = s
        i = self._parents[segment]
        while not self._ancestor_rows[i][other]:
            d += self._length_list[i]
            i = self._parents[i]
        return d

    def geodesic_distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Distance [m] along the centerlines between the projections of two points (2,) [m]."""
        pa, pb = self.project(a), self.project(b)
        return self.centerline_distance(pa.segment, pa.arclength, pb.segment, pb.arclength)

    def next_bifurcation(self, point: np.ndarray, target: int) -> NextBifurcation | None:
        """The next bifurcation on the path to ``target`` ahead of a point (2,) [m], or None when the point
        projects off the path or onto the target itself (no bifurcation left)."""
        path = self.path(target)
        pr = self.project(point)
        if pr.segment not in path or pr.segment == path[-1]:
            return None
        k = path.index(pr.segment)
        j = self.junctions[self._junction_of[pr.segment]]
        daughter = path[k + 1]
        return NextBifurcation(
            j.index,
            float(self._lengths[pr.segment] - pr.arclength),
            1 if daughter == j.left else -1,
            daughter,
            self.segments[daughter].diameter,
            len(path) - 1 - k,
        )
