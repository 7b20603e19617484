"""A circular arc (or straight) centerline parametrised by arc length, with its offset walls, and the search for
where two walls cross: the one arc code of every lumen (the paper's :class:`mjlumen.lumen.Lumen` and the trees).

Pure geometry (numpy), SI units [m, rad]; angles CCW-positive, + lateral = left of the tangent. A wall at signed
lateral ``offset`` is the centerline moved by ``offset`` along the left normal (for an arc: the concentric circle
of signed radius ``radius - offset``). Parameters outside [0, length] extend the same circle or line, which the
junctions use to trim a parent's wall past its end.

The arithmetic is the Lumen's, operation for operation (the ``Bifurcation-*`` assets and rollouts are pinned on
it, ``tests/test_geometry_digest.py``): one point in Python floats (``math``), many in numpy; numpy's
``linspace`` and ``interp`` without their dispatch (:func:`linspace`, :func:`interp_index`, the same bits); the
crossing of two walls bracketed on fine polylines, then Newton-refined to 1e-14 m or the arcs' round-off.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np

STRAIGHT_RADIUS = 1e8
"""|radius| [m] from which a segment is built straight, as with ``inf``. Over the longest possible path (a
0.2 m trunk and daughters of at most 1.15 m) such an arc departs from its tangent by under L²/2R = 10 nm,
which is the round-off of a circle centre that far away: large finite radii are as good as straight,
continuously, instead of computing walls from a centre 1e12 m away."""

SEARCH_SAGITTA = 1e-5
"""Polyline resolution [m] on which :func:`wall_crossing` brackets a crossing before Newton refines it."""

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_ROUNDOFF = 8.0 * sys.float_info.epsilon  # times a centre's coordinate: the round-off of points from it [m]
_FEW_POINTS = 4  # straight walls and grids have 2 points: Arc.points computes up to this many in Python floats


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to [-pi, pi)."""
    return (angle + math.pi) % _TWO_PI - math.pi


_KEPT_ARANGE = 512  # grids up to this many points (the walls' and the crossing searches'): their aranges kept


@functools.lru_cache(maxsize=_KEPT_ARANGE)
def _kept_arange(num: int) -> np.ndarray:
    y = np.arange(num, dtype=float)
    y.setflags(write=False)
    return y


def _arange(num: int) -> np.ndarray:
    """``np.arange(num, dtype=float)``, read-only where kept (the grid sizes that recur at every reset)."""
    return _kept_arange(num) if num <= _KEPT_ARANGE else np.arange(num, dtype=float)


def linspace(start: float, stop: float, num: int) -> np.ndarray:
    """``np.linspace(start, stop, num)`` for num >= 2, without its dispatch: numpy's arithmetic, the same bits."""
    step = (stop - start) / (num - 1)
    if step == 0.0:
        y = _arange(num) / (num - 1)
        y *= stop - start
    else:
        y = _arange(num) * step
    y += start
    y[-1] = stop
    return y


def _circle_points(out: np.ndarray, s: np.ndarray, curv, h0, r, cx, cy) -> None:
    """Points (..., 2) [m] of circles into ``out`` at parameters ``s``: cx + r·sin(h), cy − r·cos(h) with
    h = h0 + s·curv, where the circle's numbers are scalars or arrays like ``s`` (several walls at once)."""
    h = s * curv
    h += h0  # h0 + s·curv
    x, y = out[..., 0], out[..., 1]
    np.sin(h, out=x)
    x *= r
    x += cx  # cx + r·sin(h)
    np.cos(h, out=y)
    y *= r
    np.subtract(cy, y, out=y)  # cy − r·cos(h)


def _line_points(out: np.ndarray, s: np.ndarray, x0, c0, y0, s0, ox, oy) -> None:
    """Points (..., 2) [m] of straight walls into ``out`` at parameters ``s``: x0 + s·c0 − ox, y0 + s·s0 + oy
    (ox, oy: the offset times s0, c0), the numbers scalars or arrays like ``s``; :meth:`Arc._line_rows` does
    the same operations in Python floats."""
    out[..., 0] = x0 + s * c0 - ox
    out[..., 1] = y0 + s * s0 + oy


class Arc:
    """Circular arc or straight segment from ``start`` with ``heading`` [rad], signed ``radius`` [m] (> 0 curves
    left, ``inf`` or |radius| >= :data:`STRAIGHT_RADIUS` straight) and ``length`` [m], parametrised by arc
    length s in [0, length]."""

    __slots__ = (
        "c0",
        "curv",
        "cx",
        "cy",
        "h0",
        "length",
        "mid",
        "quarter",
        "radius",
        "roundoff",
        "s0",
        "straight",
        "x0",
        "y0",
    )

    def __init__(self, start: tuple[float, float], heading: float, radius: float, length: float) -> None:
        # Locals first, the slots set once: an Arc is built several times per lumen (each reset's).
        x0, y0, h0, radius = float(start[0]), float(start[1]), float(heading), float(radius)
        c0, s0 = math.cos(h0), math.sin(h0)
        self.x0, self.y0, self.h0, self.c0, self.s0, self.radius = x0, y0, h0, c0, s0, radius
        self.straight = straight = abs(radius) >= STRAIGHT_RADIUS
        self.quarter = math.copysign(_HALF_PI, radius)
        if straight:
            self.curv, self.cx, self.cy, self.roundoff = 0.0, math.nan, math.nan, 0.0
        else:
            self.curv = 1.0 / radius
            self.cx, self.cy = cx, cy = x0 - radius * s0, y0 + radius * c0
            # Points are computed from the centre: their round-off [m] grows with its distance from the origin.
            self.roundoff = _ROUNDOFF * max(abs(cx), abs(cy))
        self.set_length(length)

    def set_length(self, length: float) -> None:
        """Make this the same circle (or line) from the same start, ``length`` [m] long (what depends on the
        length: the length and the mid-arc heading change)."""
        self.length = length = float(length)
        self.mid = 0.5 * length * self.curv  # heading change at mid-arc, for angle unwrapping

    def heading(self, s: float | np.ndarray) -> float | np.ndarray:
        return self.h0 + s * self.curv

    def point(self, s: float, offset: float = 0.0) -> tuple[float, float]:
        """The wall point at parameter ``s`` [m] and ``offset`` [m], in Python floats."""
        if self.straight:
            return self.x0 + s * self.c0 - offset * self.s0, self.y0 + s * self.s0 + offset * self.c0
        h = self.h0 + s * self.curv
        r = self.radius - offset
        return self.cx + r * math.sin(h), self.cy - r * math.cos(h)

    def velocity(self, s: float, offset: float = 0.0) -> tuple[float, float]:
        """d(wall point)/ds at parameter ``s`` of the wall at ``offset``."""
        h = self.h0 + s * self.curv
        f = 1.0 - offset * self.curv
        return f * math.cos(h), f * math.sin(h)

    def points(self, s: np.ndarray, offset: float = 0.0) -> np.ndarray:
        """The wall points (..., 2) [m] at parameters ``s``."""
        if type(s) is not np.ndarray or s.dtype != float:  # the walls' and searches' grids already are
            s = np.asarray(s, dtype=float)
        if self.straight and s.ndim == 1 and len(s) <= _FEW_POINTS:  # Python floats: the same operations
            rows = self._line_rows(s.tolist(), offset)
            return np.array(rows) if rows else np.empty((0, 2))
        out = np.empty((*s.shape, 2))
        if self.straight:
            _line_points(out, s, self.x0, self.c0, self.y0, self.s0, offset * self.s0, offset * self.c0)
            return out
        _circle_points(out, s, self.curv, self.h0, self.radius - offset, self.cx, self.cy)
        return out

    def _line_rows(self, s: list[float], offset: float) -> list[tuple[float, float]]:
        """Points of a straight wall at a few parameters, in Python floats (numpy's operations, one by one)."""
        x0, c0, y0, s0, ox, oy = self.x0, self.c0, self.y0, self.s0, offset * self.s0, offset * self.c0
        return [(x0 + si * c0 - ox, y0 + si * s0 + oy) for si in s]

    def wall_count(self, offset: float, s_from: float, s_to: float, max_sagitta: float) -> int:
        """Vertices of :meth:`wall_params`' grid: 0 for its two ends alone (a straight wall, or s_to <= s_from),
        else a linspace of that many (chord sagitta <= max_sagitta)."""
        if self.straight or s_to <= s_from:
            return 0
        r = abs(self.radius - offset)
        step = 2.0 * math.acos(1.0 - max_sagitta / r) if max_sagitta < r else math.pi
        return max(1, math.ceil((s_to - s_from) * abs(self.curv) / min(step, 0.25 * math.pi) - 1e-9)) + 1

    def wall_params(self, offset: float, s_from: float, s_to: float, max_sagitta: float) -> np.ndarray:
        """Centerline parameters of a wall polyline's vertices on [s_from, s_to] (chord sagitta <= max_sagitta)."""
        num = self.wall_count(offset, s_from, s_to, max_sagitta)
        return np.array([s_from, s_to]) if num == 0 else linspace(s_from, s_to, num)

    def project_one(self, px: float, py: float) -> tuple[float, float, float, float, float]:
        """Nearest point on the clamped arc to one point, in Python floats (the env's per-step query: numpy's
        per-call cost on (1,) arrays is most of it): (s, s_unclamped, lateral, distance², heading)."""
        if self.straight:
            dx, dy = px - self.x0, py - self.y0
            raw = dx * self.c0 + dy * self.s0
            lat = dy * self.c0 - dx * self.s0
            s = 0.0 if raw < 0.0 else min(raw, self.length)
            ds = raw - s
            return s, raw, lat, ds * ds + lat * lat, self.h0
        vx, vy = px - self.cx, py - self.cy
        a = math.atan2(vy, vx) + self.quarter - self.h0 - self.mid
        raw = self.radius * ((a + math.pi) % _TWO_PI - math.pi + self.mid)
        s = 0.0 if raw < 0.0 else min(raw, self.length)
        h = self.h0 + s * self.curv
        sh, ch = math.sin(h), math.cos(h)
        ex, ey = vx - self.radius * sh, vy + self.radius * ch
        return s, raw, ey * ch - ex * sh, ex * ex + ey * ey, h

    def project_many(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, ...]:
        """Nearest points on the clamped arc: (s, s_unclamped, lateral, distance², heading), each (k,)."""
        if self.straight:
            dx, dy = px - self.x0, py - self.y0
            raw = dx * self.c0 + dy * self.s0
            lat = dy * self.c0 - dx * self.s0
            s = np.clip(raw, 0.0, self.length)
            return s, raw, lat, (raw - s) ** 2 + lat**2, np.full_like(s, self.h0)
        vx, vy = px - self.cx, py - self.cy
        a = np.arctan2(vy, vx) + (self.quarter - self.h0 - self.mid)
        raw = self.radius * ((a + math.pi) % _TWO_PI - math.pi + self.mid)
        s = np.clip(raw, 0.0, self.length)
        h = self.h0 + s * self.curv
        sh, ch = np.sin(h), np.cos(h)
        ex, ey = vx - self.radius * sh, vy + self.radius * ch
        return s, raw, ey * ch - ex * sh, ex**2 + ey**2, h


def wall_polylines(
    walls: list[tuple[Arc, float, float, float]],
    max_sagitta: float,
    joints: list[tuple[int, int, np.ndarray | int]] = (),
) -> list[np.ndarray]:
    """``arc.points(arc.wall_params(offset, s_from, s_to, max_sagitta), offset)`` of every wall (arc, offset,
    s_from, s_to) [m], read-only, the curved walls' all at once: every number element by element as for one
    wall, in a dozen numpy calls for all of them (a new lumen builds its walls at every reset).

    ``joints`` (wall, vertex, point) are written over vertices first, in order (the corners walls share exactly):
    a point (2,) [m], or an earlier wall's index for its last vertex as it is then."""
    out: list[np.ndarray | None] = [None] * len(walls)
    curved: list[int] = []
    sizes: list[int] = []
    numbers: list[tuple[float, ...]] = []  # per curved wall: linspace's step and start, then its circle's numbers
    for w, (arc, offset, s_from, s_to) in enumerate(walls):
        num = arc.wall_count(offset, s_from, s_to, max_sagitta)
        step = (s_to - s_from) / (num - 1) if num else 0.0
        if arc.straight:  # its two ends, in Python floats (Arc.points of wall_params' [s_from, s_to])
            out[w] = np.array(arc._line_rows([s_from, s_to], offset))
            continue
        if not num or step == 0.0:  # two ends (s_to <= s_from), or linspace's step-0 branch: on its own
            out[w] = arc.points(arc.wall_params(offset, s_from, s_to, max_sagitta), offset)
            continue
        curved.append(w)
        sizes.append(num)
        numbers.append((step, s_from, arc.curv, arc.h0, arc.radius - offset, arc.cx, arc.cy))
    points = None
    if curved:
        per = np.array(numbers).T.repeat(sizes, axis=1)  # each wall's numbers at each of its vertices
        grid = np.concatenate([_arange(size) for size in sizes]) if len(sizes) > 1 else _arange(sizes[0]) * 1.0
        grid *= per[0]
        grid += per[1]  # linspace: arange · step + start
        ends: list[int] = []
        for size in sizes:
            ends.append((ends[-1] if ends else 0) + size)
        grid[[end - 1 for end in ends]] = [walls[w][3] for w in curved]  # linspace's last: exactly s_to
        points = np.empty((ends[-1], 2))
        _circle_points(points, grid, *per[2:])
        for w, lo, hi in zip(curved, [0, *ends[:-1]], ends, strict=True):
            out[w] = points[lo:hi]
    for w, vertex, point in joints:
        out[w][vertex] = out[point][-1] if type(point) is int else point
    if points is not None:
        points.setflags(write=False)
    for pl in out:
        pl.setflags(write=False)
    return out  # type: ignore[return-value]  # every entry set


def in_unit_square(t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(den != 0) & (0 <= t <= 1) & (0 <= u <= 1)`` for t, u = numerators / den, in fewer passes: where
    den is ±0, t and u are ±inf or nan and fail a bound; nan fails min/max as it fails each comparison."""
    return (np.minimum(t, u) >= 0.0) & (np.maximum(t, u) <= 1.0)


FIRST_ROWS = 8
"""Edges of the first polyline that :func:`first_crossing` tries first: the crossings it looks for (carina,
outer corner) lie within its first 8 edges in 99% of 1,000 sampled lumens (all within 11)."""


def first_crossing(pa: np.ndarray, pb: np.ndarray) -> tuple[float, float] | None:
    """First crossing (along ``pa``) of two polylines, as fractional vertex indices (ia, ib), or None.

    The edges of ``pa`` are tried in two blocks, its first ``FIRST_ROWS`` and then the rest: a crossing in
    the first block comes before any in the second, and every edge pair is computed as in one block."""
    bx, by = pb[:-1, 0], pb[:-1, 1]
    qx, qy = pb[1:, 0] - bx, pb[1:, 1] - by
    edges = len(pa) - 1
    for lo, hi in ((0, min(edges, FIRST_ROWS)), (FIRST_ROWS, edges)):
        if lo >= hi:
            break
        ax, ay = pa[lo:hi, 0, None], pa[lo:hi, 1, None]
        rx, ry = pa[lo + 1 : hi + 1, 0, None] - ax, pa[lo + 1 : hi + 1, 1, None] - ay
        dx, dy = bx - ax, by - ay  # b0 - a0
        den = rx * qy - ry * qx
        tn, un = dx * qy - dy * qx, dx * ry - dy * rx
        if den.all():  # no parallel edges: nothing for errstate to silence (it costs more than this test)
            t, u = tn / den, un / den
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                t, u = tn / den, un / den
        ok = in_unit_square(t, u)
        hits = ok.ravel().nonzero()[0]
        if not hits.size:
            continue
        # The least ia = i + t is in the first row i with a hit (t in [0, 1]); among equal values the first
        # in row-major order wins, as an argmin over every hit would pick it.
        i = int(hits[0]) // ok.shape[1]
        row = ok[i].nonzero()[0]  # the hits of row i, in order
        along = (lo + i) + t[i].take(row)
        k = int(along.argmin())
        j = int(row[k])
        return float(along[k]), float(j + u[i, j])
    return None


def interp_index(x: float, grid: np.ndarray) -> float:
    """``np.interp(x, np.arange(len(grid)), grid)`` for 0 <= x <= len(grid) - 1: numpy's arithmetic (the
    slope over a unit step, times x - j, plus grid[j]), without its dispatch."""
    j = int(x)
    if j >= len(grid) - 1:
        return float(grid[-1])
    if x == j:
        return float(grid[j])
    return float((grid[j + 1] - grid[j]) / 1.0 * (x - j) + grid[j])


def wall_crossing(
    arc_a: Arc, off_a: float, range_a: tuple[float, float], arc_b: Arc, off_b: float, range_b: tuple[float, float]
) -> tuple[float, float, np.ndarray] | None:
    """First crossing along wall a of the walls (arc_a, off_a) and (arc_b, off_b) with parameters in the given
    ranges [m]: (s_a, s_b, point (2,) [m] on wall a), bracketed on polylines of :data:`SEARCH_SAGITTA` then
    Newton-refined; None if they do not cross there."""
    sa_grid = arc_a.wall_params(off_a, *range_a, SEARCH_SAGITTA)
    sb_grid = arc_b.wall_params(off_b, *range_b, SEARCH_SAGITTA)
    hit = first_crossing(arc_a.points(sa_grid, off_a), arc_b.points(sb_grid, off_b))
    if hit is None:
        return None
    sa = interp_index(hit[0], sa_grid)
    sb = interp_index(hit[1], sb_grid)
    # Converged at 1e-14 m, or at the arcs' round-off if larger (radii of kilometres): no closer is reachable.
    tolerance = max(1e-14, arc_a.roundoff, arc_b.roundoff)
    for _ in range(50):
        ax, ay = arc_a.point(sa, off_a)
        bx, by = arc_b.point(sb, off_b)
        fx, fy = ax - bx, ay - by
        if fx * fx + fy * fy < tolerance * tolerance:
            break
        tax, tay = arc_a.velocity(sa, off_a)
        tbx, tby = arc_b.velocity(sb, off_b)
        det = tbx * tay - tax * tby
        if det == 0.0:
            return None
        sa += (fx * tby - tbx * fy) / det
        sb += (tay * fx - tax * fy) / det
    else:
        return None
    return sa, sb, np.array(arc_a.point(sa, off_a))
