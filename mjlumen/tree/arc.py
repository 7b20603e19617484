"""A circular arc (or straight) centerline parametrised by arc length, with its offset walls.

Pure geometry (numpy), SI units [m, rad]; angles CCW-positive, + lateral = left of the tangent. A wall at signed
lateral ``offset`` is the centerline moved by ``offset`` along the left normal (for an arc: the concentric circle
of signed radius ``radius - offset``). Parameters outside [0, length] extend the same circle or line, which the
junctions use to trim a parent's wall past its end.
"""

from __future__ import annotations

import math

import numpy as np

STRAIGHT_RADIUS = 1e8
"""|radius| [m] from which an arc is built straight (as :data:`mjlumen.lumen.STRAIGHT_RADIUS`)."""

_TWO_PI = 2.0 * math.pi


class Arc:
    """Circular arc or straight segment from ``start`` with ``heading`` [rad], signed ``radius`` [m] (> 0 curves
    left, ``inf`` straight) and ``length`` [m]."""

    __slots__ = ("c0", "curv", "cx", "cy", "h0", "length", "mid", "quarter", "radius", "s0", "straight", "x0", "y0")

    def __init__(self, start: tuple[float, float], heading: float, radius: float, length: float) -> None:
        self.x0, self.y0 = float(start[0]), float(start[1])
        self.h0 = float(heading)
        self.c0, self.s0 = math.cos(self.h0), math.sin(self.h0)
        self.radius = float(radius)
        self.length = float(length)
        self.straight = abs(self.radius) >= STRAIGHT_RADIUS
        self.curv = 0.0 if self.straight else 1.0 / self.radius
        self.cx = math.nan if self.straight else self.x0 - self.radius * self.s0
        self.cy = math.nan if self.straight else self.y0 + self.radius * self.c0
        self.mid = 0.5 * self.length * self.curv  # heading change at mid-arc, for angle unwrapping
        self.quarter = math.copysign(0.5 * math.pi, self.radius)

    def with_length(self, length: float) -> Arc:
        """The same circle (or line) from the same start, ``length`` [m] long."""
        return Arc((self.x0, self.y0), self.h0, self.radius, length)

    def heading(self, s: float | np.ndarray) -> float | np.ndarray:
        return self.h0 + s * self.curv

    def point(self, s: float, offset: float = 0.0) -> np.ndarray:
        return self.points(np.array([s]), offset)[0]

    def velocity(self, s: float, offset: float = 0.0) -> tuple[float, float]:
        """d(wall point)/ds at parameter ``s`` of the wall at ``offset``."""
        h = self.h0 + s * self.curv
        f = 1.0 - offset * self.curv
        return f * math.cos(h), f * math.sin(h)

    def points(self, s: np.ndarray, offset: float = 0.0) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        out = np.empty((*s.shape, 2))
        if self.straight:
            out[..., 0] = self.x0 + s * self.c0 - offset * self.s0
            out[..., 1] = self.y0 + s * self.s0 + offset * self.c0
            return out
        h = self.h0 + s * self.curv
        r = self.radius - offset
        out[..., 0] = self.cx + r * np.sin(h)
        out[..., 1] = self.cy - r * np.cos(h)
        return out

    def wall_params(self, offset: float, s_from: float, s_to: float, max_sagitta: float) -> np.ndarray:
        """Centerline parameters of a wall polyline's vertices on [s_from, s_to] (chord sagitta <= max_sagitta)."""
        if self.straight or s_to <= s_from:
            return np.array([s_from, s_to])
        r = abs(self.radius - offset)
        step = 2.0 * math.acos(1.0 - max_sagitta / r) if max_sagitta < r else math.pi
        n = max(1, math.ceil((s_to - s_from) * abs(self.curv) / min(step, 0.25 * math.pi) - 1e-9))
        return np.linspace(s_from, s_to, n + 1)

    def project_one(self, px: float, py: float) -> tuple[float, float, float, float, float]:
        """:meth:`project_many` of one point with Python floats (the env's per-step query: numpy's per-call cost
        on (1,) arrays is most of it); the same formulas, equal to it within a few ulp (libm against numpy's
        transcendental functions)."""
        if self.straight:
            dx, dy = px - self.x0, py - self.y0
            raw = dx * self.c0 + dy * self.s0
            lat = dy * self.c0 - dx * self.s0
            s = min(max(raw, 0.0), self.length)
            return s, raw, lat, (raw - s) ** 2 + lat**2, self.h0
        vx, vy = px - self.cx, py - self.cy
        a = math.atan2(vy, vx) + (self.quarter - self.h0 - self.mid)
        raw = self.radius * ((a + math.pi) % _TWO_PI - math.pi + self.mid)
        s = min(max(raw, 0.0), self.length)
        h = self.h0 + s * self.curv
        sh, ch = math.sin(h), math.cos(h)
        ex, ey = vx - self.radius * sh, vy + self.radius * ch
        return s, raw, ey * ch - ex * sh, ex**2 + ey**2, h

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


def wall_crossing(
    arc_a: Arc, off_a: float, range_a: tuple[float, float], arc_b: Arc, off_b: float, range_b: tuple[float, float]
) -> tuple[float, float, np.ndarray] | None:
    """First crossing along wall a of the walls (arc_a, off_a) and (arc_b, off_b) with parameters in the given
    ranges [m]: (s_a, s_b, point (2,) [m]), bracketed on fine polylines then Newton-refined; None if they do not
    cross there."""
    sa_grid = arc_a.wall_params(off_a, *range_a, 1e-5)
    sb_grid = arc_b.wall_params(off_b, *range_b, 1e-5)
    hit = first_crossing(arc_a.points(sa_grid, off_a), arc_b.points(sb_grid, off_b))
    if hit is None:
        return None
    sa = float(np.interp(hit[0], np.arange(len(sa_grid)), sa_grid))
    sb = float(np.interp(hit[1], np.arange(len(sb_grid)), sb_grid))
    for _ in range(50):
        ax, ay = arc_a.point(sa, off_a)
        bx, by = arc_b.point(sb, off_b)
        fx, fy = ax - bx, ay - by
        if fx * fx + fy * fy < 1e-28:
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
    return sa, sb, arc_a.point(sa, off_a)


def first_crossing(pa: np.ndarray, pb: np.ndarray) -> tuple[float, float] | None:
    """First crossing (along ``pa``) of two polylines, as fractional vertex indices (ia, ib), or None."""
    ax, ay = pa[:-1, 0, None], pa[:-1, 1, None]
    rx, ry = pa[1:, 0, None] - ax, pa[1:, 1, None] - ay
    bx, by = pb[:-1, 0], pb[:-1, 1]
    qx, qy = pb[1:, 0] - bx, pb[1:, 1] - by
    dx, dy = bx - ax, by - ay
    den = rx * qy - ry * qx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (dx * qy - dy * qx) / den
        u = (dx * ry - dy * rx) / den
    ok = (den != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    if not ok.any():
        return None
    ii, jj = np.nonzero(ok)
    k = int(np.argmin(ii + t[ii, jj]))
    return float(ii[k] + t[ii[k], jj[k]]), float(jj[k] + u[ii[k], jj[k]])
