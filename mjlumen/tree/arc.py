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


def linspace(start: float, stop: float, num: int) -> np.ndarray:
    """``np.linspace(start, stop, num)`` for num >= 2, without its dispatch: numpy's arithmetic, the same bits."""
    y = np.arange(num, dtype=float)
    step = (stop - start) / (num - 1)
    if step == 0.0:
        y /= num - 1
        y *= stop - start
    else:
        y *= step
    y += start
    y[-1] = stop
    return y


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

    def with_length(self, length: float) -> Arc:
        """The same circle (or line) from the same start, ``length`` [m] long."""
        return Arc((self.x0, self.y0), self.h0, self.radius, length)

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
        s = np.asarray(s, dtype=float)
        if self.straight and s.ndim == 1 and len(s) <= _FEW_POINTS:  # Python floats: the same operations
            x0, c0, y0, s0, ox, oy = self.x0, self.c0, self.y0, self.s0, offset * self.s0, offset * self.c0
            return np.array([(x0 + si * c0 - ox, y0 + si * s0 + oy) for si in s.tolist()]).reshape(-1, 2)
        out = np.empty((*s.shape, 2))
        if self.straight:
            out[..., 0] = self.x0 + s * self.c0 - offset * self.s0
            out[..., 1] = self.y0 + s * self.s0 + offset * self.c0
            return out
        h = s * self.curv
        h += self.h0  # h0 + s·curv
        r = self.radius - offset
        x, y = out[..., 0], out[..., 1]
        np.sin(h, out=x)
        x *= r
        x += self.cx  # cx + r·sin(h)
        np.cos(h, out=y)
        y *= r
        np.subtract(self.cy, y, out=y)  # cy − r·cos(h)
        return out

    def wall_params(self, offset: float, s_from: float, s_to: float, max_sagitta: float) -> np.ndarray:
        """Centerline parameters of a wall polyline's vertices on [s_from, s_to] (chord sagitta <= max_sagitta)."""
        if self.straight or s_to <= s_from:
            return np.array([s_from, s_to])
        r = abs(self.radius - offset)
        step = 2.0 * math.acos(1.0 - max_sagitta / r) if max_sagitta < r else math.pi
        n = max(1, math.ceil((s_to - s_from) * abs(self.curv) / min(step, 0.25 * math.pi) - 1e-9))
        return linspace(s_from, s_to, n + 1)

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
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (dx * qy - dy * qx) / den
            u = (dx * ry - dy * rx) / den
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
