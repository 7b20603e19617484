"""Planar lumen (bronchial tube) with one bifurcation: parameters, walls and fast geometric queries.

Pure geometry (stdlib + numpy). Everything is in SI units (m, rad) in the *entry frame*: the lumen entrance
is at the origin, the entry axis is +x, the lumen lies in the xy plane, angles are CCW-positive (positive =
turning left).

Construction (five parameters define the bifurcation, after "Navigation Through Endoluminal Channels Using
Q-Learning"):

* ``trunk``: centerline from (0, 0) heading +x, an arc of signed radius ``main_radius`` (> 0 curves left,
  ``inf`` straight) and arc length ``bifurcation_distance``; it ends at the bifurcation point P, heading h_P.
* ``main`` (parent after the carina): from P with heading h_P, same signed radius ``main_radius``, diameter
  ``diameter``. Trunk + main are one smooth arc.
* ``branch``: from P with heading h_P + ``bifurcation_angle`` (> 0 departs to the left), signed radius
  ``branch_radius``, diameter ``branch_diameter``.
* Both daughters have length :attr:`Lumen.daughter_length` (see there).

The lumen is the union of the three segment tubes (points closer to a clamped centerline than that segment's
half-width), cut by the entrance plane x = 0 (open) and by the daughters' flat end caps. Its boundary is
``Lumen.walls``, a dict of named polylines ((k, 2) arrays; straight pieces have 2 points, arcs are sampled so
that each chord's sagitta is <= ``max_sagitta``):

* ``wall_trunk_left`` / ``wall_trunk_right``: the trunk walls from the entrance. On the side the branch
  departs to, the parent wall runs on (possibly slightly past P) up to the *outer corner* K where it meets the
  branch's outer wall; on the other side it ends abreast of P and continues smoothly as ``wall_main_outer``.
* ``wall_main_outer`` / ``wall_branch_outer``: the daughters' walls away from the carina
  (``wall_branch_outer`` starts at K).
* ``wall_main_inner`` / ``wall_branch_inner``: the daughters' walls facing each other, both starting at the
  carina C where they intersect.
* ``wall_main_cap`` / ``wall_branch_cap``: straight end caps (outer wall end -> inner wall end).

Polylines run away from the entrance / from the junction. :meth:`Lumen.outward_normals` gives each edge's
outward unit normal from the construction (probing with ``contains`` at a finite distance is unreliable at
the narrow carina wedge, where a probe can land in the other daughter).

Note on the junction: on the branch side the walls of the parent and of the branch *overlap* (the lumen turns
towards that side, so its offset walls on that side intersect, like the inside of any bend), hence they are
trimmed at their intersection K; no fill-in arc is needed anywhere because on the other side the main
continuation's tube covers the gap. This is exactly the boundary of the union of tubes, which requires
``branch_diameter <= diameter`` (enforced by validation).
"""

import functools
import json
import math
import numbers
import sys
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

SEGMENTS: tuple[str, ...] = ("trunk", "main", "branch")
"""Segment names; integer segment indices returned by the vectorised queries index this tuple."""

MIN_DIAMETER = 1e-3
"""Smallest plausible lumen diameter [m]."""
MAX_DIAMETER = 50e-3
"""Largest plausible lumen diameter [m]."""
MAX_BIFURCATION_DISTANCE = 0.2
"""Longest trunk [m]."""
RADIUS_MARGIN_FACTOR = 1.5
"""|radius| must exceed half-width * (1 + this), so every wall's radius of curvature is >= 1.5 half-widths."""
MAX_TRUNK_TURN = 0.5 * math.pi
"""Largest turning angle of the trunk arc [rad] (more and the walls start curling back)."""
ROBOT_CLEARANCE_FACTOR = 2.0
"""Every lumen diameter must exceed this times the robot diameter."""
DAUGHTER_EXTRA_DIAMETERS = 3.0
"""Daughter length = max over daughters of (carina arc length + this * daughter diameter)."""
MAX_GOAL_PAST_CARINA = DAUGHTER_EXTRA_DIAMETERS - 0.5
"""Farthest goal past the carina [daughter diameters]: at least half a diameter before the end cap."""
CARINA_SEARCH_DIAMETERS = 20.0
"""The inner walls must meet within this many diameters of P (else the bifurcation angle is too shallow)."""

STRAIGHT_RADIUS = 1e8
"""|radius| [m] from which a segment is built straight, as with ``inf``. Over the longest possible path (a
0.2 m trunk and daughters of at most 1.15 m) such an arc departs from its tangent by under L²/2R = 10 nm,
which is the round-off of a circle centre that far away: large finite radii are as good as straight,
continuously, instead of computing walls from a centre 1e12 m away."""

_TWO_PI = 2.0 * math.pi
_FEW_POINTS = 4  # straight walls and grids have 2 points: _Arc.points computes up to this many in Python floats
_SEG_INDEX = {name: i for i, name in enumerate(SEGMENTS)}
_SEARCH_SAGITTA = 1e-5  # [m] polyline resolution used to bracket wall crossings before Newton refinement


def _linspace(start: float, stop: float, num: int) -> np.ndarray:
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


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to [-pi, pi)."""
    return (angle + math.pi) % _TWO_PI - math.pi


# ----------------------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SamplerRanges:
    """Ranges of :meth:`LumenParams.sample` (lobar/segmental bronchi scale, suitable for a ~2 mm robot).

    Grounding: diameters and lengths of generations 1-2 (main and lobar bronchi: 12.2 and 8.3 mm wide,
    47.6 and 19 mm long) after Weibel, "Morphometry of the Human Lung"
    (1963); branching angles after Horsfield & Cumming (1967), J Appl Physiol 24:373; daughter/parent
    diameter ratio around 2^(-1/3) ~= 0.79 (Murray's law, Weibel's homothety ratio) up to 1 for the larger
    daughter of an asymmetric bifurcation. The in-plane radii of curvature have no morphometric source
    here: they are chosen at five or more lumen diameters, so that walls curve gently and never fold.

    Attributes:
        diameter: uniform range of the main lumen diameter [m].
        branch_diameter_ratio: uniform range of branch_diameter / diameter [-].
        bifurcation_distance: uniform range of the trunk arc length [m].
        main_straight_probability: probability that the trunk/main is straight.
        main_radius: uniform range of |main_radius| [m] when curved (sign is +/- with equal probability).
        branch_straight_probability: probability that the branch is straight.
        branch_radius: uniform range of |branch_radius| [m] when curved (random sign).
        bifurcation_angle: uniform range of |bifurcation_angle| [rad] (random sign).
        max_branch_turn: largest heading change [rad] from the entry axis to the branch's start,
            |bifurcation_distance/main_radius + bifurcation_angle|. The sharper the turn, the more the
            default robot (a 90-degree bending tip on a passive chain) rides the outer wall of the wide
            parent and sweeps its tip past the branch opening: the heuristic solves 98% of lumens below
            0.6 rad, 90% at 0.6-0.8, 74% at 0.8-1.0, 67% at 1.0-1.2 and 29% beyond (200 lumens drawn
            without this bound, ``python -m train.study_branch_turn``, results/branch_turn.md). The
            sampler therefore only draws turns up to this bound; such lumens remain valid parameters.
    """

    diameter: tuple[float, float] = (8e-3, 12e-3)
    branch_diameter_ratio: tuple[float, float] = (0.8, 1.0)
    bifurcation_distance: tuple[float, float] = (20e-3, 40e-3)
    main_straight_probability: float = 0.25
    main_radius: tuple[float, float] = (60e-3, 200e-3)
    branch_straight_probability: float = 0.25
    branch_radius: tuple[float, float] = (40e-3, 150e-3)
    bifurcation_angle: tuple[float, float] = (math.radians(25.0), math.radians(60.0))
    max_branch_turn: float = 0.8


DEFAULT_RANGES = SamplerRanges()


def _lerp(bounds: tuple[float, float], u: float) -> float:
    return bounds[0] + (bounds[1] - bounds[0]) * u


def _encode(value: float) -> float | str:
    return ("inf" if value > 0 else "-inf") if math.isinf(value) else value


def _decode(name: str, value: Any) -> float | None:
    if type(value) is float:  # the common case (every draw of the sampler): as float(value) below
        return value
    if value is None and name == "branch_diameter":
        return None
    if isinstance(value, str):
        if value.strip().lower() in ("inf", "+inf", "infinity"):
            return math.inf
        if value.strip().lower() in ("-inf", "-infinity"):
            return -math.inf
        raise ValueError(f"{name}={value!r}: strings are only allowed for infinite radii ('inf'/'-inf')")
    # Python and numpy numbers (np.float32, np.int64 …), normalised to float; not bools.
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}={value!r}: must be a number, not {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range: a radius that large is straight
        if name.endswith("_radius"):
            return math.inf if value > 0 else -math.inf
        raise ValueError(f"{name}={value!r}: must be a finite number") from None


@dataclass(frozen=True)
class LumenParams:
    """The five bifurcation parameters (plus an optional branch diameter), SI units.

    Attributes:
        diameter: main lumen diameter [m] (trunk and main continuation).
        main_radius: signed radius of curvature of trunk and main continuation [m]; > 0 curves left,
            ``math.inf`` (either sign) is straight, and so is any |radius| >= ``STRAIGHT_RADIUS`` (1e8 m).
        bifurcation_distance: arc length along the trunk from the entrance to the bifurcation point P [m].
        branch_radius: signed radius of curvature of the branch [m]; > 0 curves left, ``inf`` (or
            >= ``STRAIGHT_RADIUS``) straight.
        bifurcation_angle: signed angle between branch and main continuation at P [rad]; > 0 = the branch
            departs to the left. Allowed: 0 < |angle| <= pi/2.
        branch_diameter: branch diameter [m]; ``None`` means equal to ``diameter`` (normalised on creation).

    Fields accept Python and numpy numbers (stored as float); bools and other types raise TypeError.

    Raises:
        TypeError: on creation, a field that is not a number.
        ValueError: on creation, if :meth:`validate` (without robot diameter) fails.
    """

    diameter: float
    main_radius: float
    bifurcation_distance: float
    branch_radius: float
    bifurcation_angle: float
    branch_diameter: float | None = None

    def __post_init__(self) -> None:
        for name in _PARAM_FIELDS:
            value = getattr(self, name)
            if value is None and name == "branch_diameter":
                value = self.diameter
            object.__setattr__(self, name, _decode(name, value))
        self.validate()
        built_lumen(self)  # the geometric checks: a carina exists, walls do not cross or curl back

    @property
    def branch_turn(self) -> float:
        """Signed heading change [rad] from the entry axis to the branch's start (+ = CCW)."""
        return self.bifurcation_distance / self.main_radius + self.bifurcation_angle

    def validate(self, robot_diameter: float | None = None) -> None:
        """Check parameter ranges (the geometric self-intersection check is done by :class:`Lumen`).

        Args:
            robot_diameter: if given, robot diameter [m]; every lumen diameter must exceed
                ``ROBOT_CLEARANCE_FACTOR`` times it.

        Raises:
            ValueError: naming the offending parameter, its value and the allowed range.
        """
        d, db = self.diameter, self.branch_diameter
        for name in ("diameter", "branch_diameter", "bifurcation_distance", "bifurcation_angle"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"{name}={value}: must be finite")
        for name in ("main_radius", "branch_radius"):
            if math.isnan(getattr(self, name)):
                raise ValueError(f"{name}=nan: must be a number (use inf for a straight segment)")
        for name, value in (("diameter", d), ("branch_diameter", db)):
            if not MIN_DIAMETER <= value <= MAX_DIAMETER:
                raise ValueError(f"{name}={value:.6g} m: must be in [{MIN_DIAMETER:g}, {MAX_DIAMETER:g}] m")
        if db > d:
            raise ValueError(
                f"branch_diameter={db:.6g} m: must not exceed diameter={d:.6g} m "
                "(a daughter is not wider than its parent; the junction geometry relies on it)"
            )
        angle = self.bifurcation_angle
        if not 0.0 < abs(angle) <= 0.5 * math.pi:
            raise ValueError(f"bifurcation_angle={angle:.6g} rad: |bifurcation_angle| must be in (0, pi/2] rad")
        dist = self.bifurcation_distance
        if not d <= dist <= MAX_BIFURCATION_DISTANCE:
            raise ValueError(
                f"bifurcation_distance={dist:.6g} m: must be in [diameter, {MAX_BIFURCATION_DISTANCE:g}] = "
                f"[{d:.6g}, {MAX_BIFURCATION_DISTANCE:g}] m"
            )
        for name, dname, value, dia in (
            ("main_radius", "diameter", self.main_radius, d),
            ("branch_radius", "branch_diameter", self.branch_radius, db),
        ):
            limit = 0.5 * dia * (1.0 + RADIUS_MARGIN_FACTOR)
            if not math.isinf(value) and abs(value) <= limit:
                raise ValueError(
                    f"{name}={value:.6g} m: |{name}| must exceed {dname}/2 + margin = {limit:.6g} m "
                    f"(margin = {RADIUS_MARGIN_FACTOR:g} x {dname}/2), or be inf"
                )
        turn = dist / abs(self.main_radius)
        if turn > MAX_TRUNK_TURN:
            raise ValueError(
                f"bifurcation_distance={dist:.6g} m with main_radius={self.main_radius:.6g} m: the trunk turns "
                f"{turn:.4g} rad; bifurcation_distance/|main_radius| must be <= pi/2 (walls curl back)"
            )
        if robot_diameter is not None:
            if not (math.isfinite(robot_diameter) and robot_diameter > 0.0):
                raise ValueError(f"robot_diameter={robot_diameter}: must be a positive finite number [m]")
            need = ROBOT_CLEARANCE_FACTOR * robot_diameter
            for name, value in (("diameter", d), ("branch_diameter", db)):
                if value <= need:
                    raise ValueError(
                        f"{name}={value:.6g} m: must exceed {ROBOT_CLEARANCE_FACTOR:g} x robot_diameter = "
                        f"{need:.6g} m (lumen too narrow for robot_diameter={robot_diameter:.6g} m)"
                    )

    def to_dict(self) -> dict[str, float]:
        """Plain dict of the fields (floats, radii may be +/-inf)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "LumenParams":
        """Inverse of :meth:`to_dict`; radii may also be the strings "inf"/"-inf".

        Raises:
            ValueError: on unknown or missing keys (``branch_diameter`` is optional) or invalid values.
        """
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(names))
        if unknown:
            raise ValueError(f"unknown LumenParams key(s) {unknown}; allowed keys: {names}")
        missing = [n for n in names if n not in d and n != "branch_diameter"]
        if missing:
            raise ValueError(f"missing LumenParams key(s) {missing}")
        return cls(**{k: _decode(k, v) for k, v in d.items()})

    def to_json(self) -> str:
        """Standard JSON (infinite radii encoded as the strings "inf"/"-inf")."""
        return json.dumps({k: _encode(v) for k, v in self.to_dict().items()}, allow_nan=False)

    @classmethod
    def from_json(cls, s: str) -> "LumenParams":
        """Inverse of :meth:`to_json`."""
        d = json.loads(s)
        if not isinstance(d, dict):
            raise TypeError("LumenParams JSON must be an object")
        return cls.from_dict(d)

    @classmethod
    def sample(
        cls, rng: np.random.Generator, ranges: SamplerRanges = DEFAULT_RANGES, max_tries: int = 200
    ) -> "LumenParams":
        """Draw random valid parameters (see :class:`SamplerRanges` for ranges and their sources).

        Each attempt makes exactly one ``rng.random(11)`` call, so the result is a deterministic function of
        the generator state. Attempts whose parameters or built :class:`Lumen` are invalid (e.g. a branch
        curving back into the main continuation) are redrawn.

        Args:
            rng: random generator.
            ranges: sampling ranges.
            max_tries: bound on redraws.

        Raises:
            RuntimeError: if no valid lumen was drawn in ``max_tries`` attempts.
        """
        r = ranges
        for _ in range(max_tries):
            u = rng.random(11).tolist()  # Python floats: the same values, without numpy's scalar arithmetic
            diameter = _lerp(r.diameter, u[0])
            main_radius = math.inf
            if u[3] >= r.main_straight_probability:
                main_radius = (1.0 if u[4] < 0.5 else -1.0) * _lerp(r.main_radius, u[5])
            branch_radius = math.inf
            if u[6] >= r.branch_straight_probability:
                branch_radius = (1.0 if u[7] < 0.5 else -1.0) * _lerp(r.branch_radius, u[8])
            distance = float(_lerp(r.bifurcation_distance, u[2]))
            angle = float((1.0 if u[9] < 0.5 else -1.0) * _lerp(r.bifurcation_angle, u[10]))
            # The branch turn (LumenParams.branch_turn) rejects about 40% of the draws: checked before the
            # Lumen is built, as the same draw is rejected whether or not its geometry is valid.
            if abs(distance / float(main_radius) + angle) > r.max_branch_turn:
                continue
            try:
                params = cls(
                    diameter=diameter,
                    main_radius=main_radius,
                    bifurcation_distance=distance,
                    branch_radius=branch_radius,
                    bifurcation_angle=angle,
                    branch_diameter=diameter * _lerp(r.branch_diameter_ratio, u[1]),
                )  # creation builds the Lumen: invalid geometry raises here
            except ValueError:
                continue
            return params
        raise RuntimeError(f"LumenParams.sample: no valid lumen in {max_tries} attempts; ranges={ranges}")


_PARAM_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(LumenParams))


# ----------------------------------------------------------------------------------------------------------
# Arcs
# ----------------------------------------------------------------------------------------------------------


class _Arc:
    """Circular arc or straight segment parametrised by arc length s in [0, length].

    A wall at signed lateral ``offset`` (+ = left) is the point at centerline parameter s moved by ``offset``
    along the left normal; for a curved arc it is the concentric circle of signed radius ``radius - offset``.
    """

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
        self.x0, self.y0 = float(start[0]), float(start[1])
        self.h0 = float(heading)
        self.c0, self.s0 = math.cos(self.h0), math.sin(self.h0)
        self.radius = float(radius)
        self.length = float(length)
        self.straight = abs(self.radius) >= STRAIGHT_RADIUS
        self.curv = 0.0 if self.straight else 1.0 / self.radius
        self.cx = self.x0 - self.radius * self.s0 if not self.straight else math.nan
        self.cy = self.y0 + self.radius * self.c0 if not self.straight else math.nan
        self.mid = 0.5 * self.length * self.curv  # heading change at mid-arc, for angle unwrapping
        # Points are computed from the centre: their round-off [m] grows with its distance from the origin.
        self.roundoff = 0.0 if self.straight else 8.0 * sys.float_info.epsilon * max(abs(self.cx), abs(self.cy))
        self.quarter = math.copysign(0.5 * math.pi, self.radius)

    def heading(self, s: float) -> float:
        return self.h0 + s * self.curv

    def point(self, s: float, offset: float = 0.0) -> tuple[float, float]:
        if self.straight:
            return self.x0 + s * self.c0 - offset * self.s0, self.y0 + s * self.s0 + offset * self.c0
        h = self.h0 + s * self.curv
        r = self.radius - offset
        return self.cx + r * math.sin(h), self.cy - r * math.cos(h)

    def velocity(self, s: float, offset: float = 0.0) -> tuple[float, float]:
        """d(wall point)/ds."""
        h = self.h0 + s * self.curv
        f = 1.0 - offset * self.curv
        return f * math.cos(h), f * math.sin(h)

    def points(self, s: np.ndarray, offset: float = 0.0) -> np.ndarray:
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
        """Centerline parameters of the wall polyline vertices on [s_from, s_to] (chord sagitta bound)."""
        if self.straight or s_to <= s_from:
            return np.array([s_from, s_to])
        r = abs(self.radius - offset)
        step = 2.0 * math.acos(1.0 - max_sagitta / r) if max_sagitta < r else math.pi
        n = max(1, math.ceil((s_to - s_from) * abs(self.curv) / min(step, 0.25 * math.pi) - 1e-9))
        return _linspace(s_from, s_to, n + 1)

    def project(self, px: float, py: float) -> tuple[float, float, float, float, float]:
        """Nearest point on the clamped arc: (s, s_unclamped, lateral, distance^2, heading)."""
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
        """Vectorised :meth:`project`."""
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


def _in_unit_square(t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(den != 0) & (0 <= t <= 1) & (0 <= u <= 1)`` for t, u = numerators / den, in fewer passes: where
    den is ±0, t and u are ±inf or nan and fail a bound; nan fails min/max as it fails each comparison."""
    return (np.minimum(t, u) >= 0.0) & (np.maximum(t, u) <= 1.0)


_FIRST_ROWS = 8
"""Edges of the first polyline that :func:`_first_crossing` tries first: the crossings it looks for (carina,
outer corner) lie within its first 8 edges in 99% of 1,000 sampled lumens (all within 11)."""


def _first_crossing(pa: np.ndarray, pb: np.ndarray) -> tuple[float, float] | None:
    """First crossing (along ``pa``) of two polylines, as fractional vertex indices (ia, ib), or None.

    The edges of ``pa`` are tried in two blocks, its first ``_FIRST_ROWS`` and then the rest: a crossing in
    the first block comes before any in the second, and every edge pair is computed as in one block."""
    bx, by = pb[:-1, 0], pb[:-1, 1]
    qx, qy = pb[1:, 0] - bx, pb[1:, 1] - by
    edges = len(pa) - 1
    for lo, hi in ((0, min(edges, _FIRST_ROWS)), (_FIRST_ROWS, edges)):
        if lo >= hi:
            break
        ax, ay = pa[lo:hi, 0, None], pa[lo:hi, 1, None]
        rx, ry = pa[lo + 1 : hi + 1, 0, None] - ax, pa[lo + 1 : hi + 1, 1, None] - ay
        dx, dy = bx - ax, by - ay  # b0 - a0
        den = rx * qy - ry * qx
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (dx * qy - dy * qx) / den
            u = (dx * ry - dy * rx) / den
        ok = _in_unit_square(t, u)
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


def _interp_index(x: float, grid: np.ndarray) -> float:
    """``np.interp(x, np.arange(len(grid)), grid)`` for 0 <= x <= len(grid) - 1: numpy's arithmetic (the
    slope over a unit step, times x - j, plus grid[j]), without its dispatch."""
    j = int(x)
    if j >= len(grid) - 1:
        return float(grid[-1])
    if x == j:
        return float(grid[j])
    return float((grid[j + 1] - grid[j]) / 1.0 * (x - j) + grid[j])


def _wall_crossing(
    arc_a: _Arc, off_a: float, range_a: float, arc_b: _Arc, off_b: float, range_b: float
) -> tuple[float, float, np.ndarray] | None:
    """First crossing along wall a of walls a and b on s in [0, range]: (s_a, s_b, point), Newton-refined."""
    sa_grid = arc_a.wall_params(off_a, 0.0, range_a, _SEARCH_SAGITTA)
    sb_grid = arc_b.wall_params(off_b, 0.0, range_b, _SEARCH_SAGITTA)
    hit = _first_crossing(arc_a.points(sa_grid, off_a), arc_b.points(sb_grid, off_b))
    if hit is None:
        return None
    sa = _interp_index(hit[0], sa_grid)
    sb = _interp_index(hit[1], sb_grid)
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


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (i, j) of n edges with i < j, in row-major order."""
    return np.triu_indices(n, 1)


@functools.lru_cache(maxsize=64)
def _pair_sides(n: int) -> np.ndarray:
    """The i of every pair of :func:`_pairs`, then the j."""
    return np.concatenate(_pairs(n))


def _wall_edges(walls: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Every wall edge's start and end (m, 2) [m], the walls' edges in ``walls`` order."""
    return np.concatenate([pl[:-1] for pl in walls.values()]), np.concatenate([pl[1:] for pl in walls.values()])


def _find_crossing_walls(
    walls: dict[str, np.ndarray], edges: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[str, str, np.ndarray] | None:
    """Any two wall edges that intersect without sharing an endpoint: (name_a, name_b, point), or None.

    The first such pair (i < j) in row-major order of the edges (in ``walls`` order); ``edges`` is
    ``_wall_edges(walls)`` if already computed."""
    a0, a1 = _wall_edges(walls) if edges is None else edges
    r = a1 - a0
    i, j = _pairs(len(a0))
    columns = np.concatenate([r.T, a0.T])  # rx, ry, x0, y0: one gather for both ends of the pairs
    (rix, rjx), (riy, rjy), (xi, xj), (yi, yj) = columns.take(_pair_sides(len(a0)), 1).reshape(4, 2, -1)
    qx, qy = xj - xi, yj - yi  # start_j - start_i
    den = rix * rjy - riy * rjx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qx * rjy - qy * rjx) / den
        u = (qx * riy - qy * rix) / den
    hit = _in_unit_square(t, u).nonzero()[0]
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


# ----------------------------------------------------------------------------------------------------------
# Lumen
# ----------------------------------------------------------------------------------------------------------


class Projection(NamedTuple):
    """Projection of a point onto the lumen centerlines.

    Attributes:
        segment: "trunk", "main" or "branch".
        arclength: arc length [m] from that segment's start (entrance for the trunk, P for daughters).
        lateral: signed distance [m] from the centerline, + = left of the tangent (exact inside the tube;
            beyond a clamped end it is the component along the end normal).
        tangent_angle: centerline heading [rad] at the projection, in [-pi, pi).
    """

    segment: str
    arclength: float
    lateral: float
    tangent_angle: float


class Centerline(NamedTuple):
    """Dense centerline samples of one segment (spacing <= ``centerline_step``).

    Attributes:
        points: (n, 2) positions [m].
        arclength: (n,) arc length from the segment start [m].
        tangents: (n, 2) unit tangents.
    """

    points: np.ndarray
    arclength: np.ndarray
    tangents: np.ndarray


class Lumen:
    """Built lumen geometry with fast point queries.

    Args:
        params: the lumen parameters.
        max_sagitta: largest chord sagitta of the wall polylines [m].
        centerline_step: largest spacing of the dense centerline samples [m].

    Attributes:
        params: the lumen parameters.
        max_sagitta: wall polyline tolerance [m].
        bifurcation_point: P, (2,) [m], end of the trunk centerline.
        bifurcation_heading: trunk heading at P [rad].
        carina: C, (2,) [m], where ``wall_main_inner`` and ``wall_branch_inner`` meet.
        outer_corner: K, (2,) [m], where the parent wall on the branch side meets ``wall_branch_outer``.

    Raises:
        ValueError: if the walls cannot be built (no carina), extend behind the entrance plane, or intersect
            themselves or each other (e.g. a branch curving back into the main continuation).
    """

    def __init__(self, params: LumenParams, *, max_sagitta: float = 5e-5, centerline_step: float = 2.5e-4) -> None:
        self.params = params
        self.max_sagitta = float(max_sagitta)
        p = params
        w, wb = 0.5 * p.diameter, 0.5 * p.branch_diameter
        side = 1.0 if p.bifurcation_angle > 0 else -1.0  # the side the branch departs to
        s_p = p.bifurcation_distance
        trunk = _Arc((0.0, 0.0), 0.0, p.main_radius, s_p)
        point_p = trunk.point(s_p)
        h_p = trunk.heading(s_p)

        def search_range(radius: float) -> float:
            return min(CARINA_SEARCH_DIAMETERS * p.diameter, math.pi * abs(radius))

        main_tmp = _Arc(point_p, h_p, p.main_radius, search_range(p.main_radius))
        branch_tmp = _Arc(point_p, h_p + p.bifurcation_angle, p.branch_radius, search_range(p.branch_radius))
        carina = _wall_crossing(main_tmp, side * w, main_tmp.length, branch_tmp, -side * wb, branch_tmp.length)
        if carina is None:
            raise ValueError(
                f"inner walls do not meet within {CARINA_SEARCH_DIAMETERS:g} diameters of P (no carina: the "
                "daughters merge, e.g. the branch curves back into the main or the angle is too shallow): "
                f"bifurcation_angle={p.bifurcation_angle:.6g} rad, main_radius={p.main_radius:.6g} m, "
                f"branch_radius={p.branch_radius:.6g} m"
            )
        s_cm, s_cb, point_c = carina
        length = max(s_cm + DAUGHTER_EXTRA_DIAMETERS * p.diameter, s_cb + DAUGHTER_EXTRA_DIAMETERS * p.branch_diameter)

        parent = _Arc((0.0, 0.0), 0.0, p.main_radius, s_p + length)
        corner = _wall_crossing(branch_tmp, side * wb, branch_tmp.length, parent, side * w, s_p + s_cm)
        if corner is None:
            raise ValueError(
                "outer branch wall does not meet the parent wall before the carina: "
                f"bifurcation_angle={p.bifurcation_angle:.6g} rad with diameter={p.diameter:.6g} m and "
                f"branch_diameter={p.branch_diameter:.6g} m (a wider angle, or a narrower branch, is needed)"
            )
        s_kb, s_kp, point_k = corner

        self._s_p = s_p
        self._length = length
        self._carina_s = {"main": s_cm, "branch": s_cb}
        self._hw = (w, w, wb)
        self._arcs = (
            trunk,
            _Arc(point_p, h_p, p.main_radius, length),
            _Arc(point_p, h_p + p.bifurcation_angle, p.branch_radius, length),
        )
        self.bifurcation_point = np.array(point_p)
        self.bifurcation_heading = h_p
        self.carina = point_c
        self.outer_corner = point_k
        self._walls = self._build_walls(parent, side, s_kp, s_kb)
        # +1 where a polyline's left normal (direction rotated by +90 deg) points out of the lumen, else -1
        self._outward_sign = {
            "wall_trunk_left": 1.0,
            "wall_trunk_right": -1.0,
            "wall_main_outer": -side,
            "wall_main_inner": side,
            "wall_branch_outer": side,
            "wall_branch_inner": -side,
            "wall_main_cap": -side,
            "wall_branch_cap": side,
        }

        # Every wall edge (wall_runs reuses them): the walls' points are the edges' starts and last ends.
        self._edges = _wall_edges(self._walls)
        xmin = float(min(self._edges[0][:, 0].min(), self._edges[1][:, 0].min()))
        if xmin < -1e-9:
            raise ValueError(
                f"walls extend behind the entrance plane x=0 (min x = {xmin:.6g} m), the lumen curls back: "
                f"main_radius={p.main_radius:.6g} m, bifurcation_distance={p.bifurcation_distance:.6g} m, "
                f"branch_radius={p.branch_radius:.6g} m, bifurcation_angle={p.bifurcation_angle:.6g} rad"
            )
        crossing = _find_crossing_walls(self._walls, self._edges)
        if crossing is not None:
            a, b, at = crossing
            raise ValueError(f"walls intersect: {a} crosses {b} at ({at[0]:.6g}, {at[1]:.6g}) m; params={p.to_dict()}")

        self._ends = []  # daughters' end point and unit tangent, for the end caps
        for arc in self._arcs:
            ex, ey = arc.point(arc.length)
            h = arc.heading(arc.length)
            self._ends.append((ex, ey, math.cos(h), math.sin(h)))
        self._centerline_step = centerline_step
        self._centerlines: dict[str, Centerline] = {}  # sampled on first use
        for arr in (*self._walls.values(), *self._edges, self.bifurcation_point, self.carina, self.outer_corner):
            arr.flags.writeable = False

    def _build_walls(self, parent: _Arc, side: float, s_kp: float, s_kb: float) -> dict[str, np.ndarray]:
        trunk, main, branch = self._arcs
        w, _, wb = self._hw
        tol = self.max_sagitta
        length = self._length

        def poly(arc: _Arc, offset: float, s_from: float, s_to: float) -> np.ndarray:
            return arc.points(arc.wall_params(offset, s_from, s_to, tol), offset)

        near, far = ("left", "right") if side > 0 else ("right", "left")
        trunk_near = poly(parent, side * w, 0.0, s_kp)
        trunk_far = poly(trunk, -side * w, 0.0, self._s_p)
        main_outer = poly(main, -side * w, 0.0, length)
        main_inner = poly(main, side * w, self._carina_s["main"], length)
        branch_outer = poly(branch, side * wb, s_kb, length)
        branch_inner = poly(branch, -side * wb, self._carina_s["branch"], length)
        trunk_near[-1] = branch_outer[0] = self.outer_corner  # exact shared joints
        main_outer[0] = trunk_far[-1]
        main_inner[0] = branch_inner[0] = self.carina
        return {
            f"wall_trunk_{near}": trunk_near,
            f"wall_trunk_{far}": trunk_far,
            "wall_main_outer": main_outer,
            "wall_main_inner": main_inner,
            "wall_branch_outer": branch_outer,
            "wall_branch_inner": branch_inner,
            "wall_main_cap": np.concatenate((main_outer[-1:], main_inner[-1:])),
            "wall_branch_cap": np.concatenate((branch_outer[-1:], branch_inner[-1:])),
        }

    # ---- structure -------------------------------------------------------------------------------------

    @property
    def segments(self) -> tuple[str, ...]:
        """Segment names ("trunk", "main", "branch")."""
        return SEGMENTS

    @property
    def walls(self) -> dict[str, np.ndarray]:
        """Wall polylines by name (see module docstring); read-only (k, 2) arrays [m]."""
        return self._walls

    @property
    def daughter_length(self) -> float:
        """Length of both daughters [m]: max over daughters of (carina arc length + 3 x its diameter).

        A goal at carina arc length + 2.5 diameters thus lies >= 0.5 diameter before the end cap.
        """
        return self._length

    def centerline(self, segment: str) -> Centerline:
        """Dense centerline samples of a segment."""
        arc = self._arcs[self._check(segment)]
        if segment not in self._centerlines:
            n = max(2, math.ceil(arc.length / self._centerline_step) + 1)
            s = _linspace(0.0, arc.length, n)
            h = arc.heading(s)
            line = Centerline(arc.points(s), s, np.stack([np.cos(h), np.sin(h)], -1))
            for arr in line:
                arr.flags.writeable = False
            self._centerlines[segment] = line
        return self._centerlines[segment]

    def half_width(self, segment: str) -> float:
        """Half the diameter [m] of a segment."""
        return self._hw[self._check(segment)]

    def segment_length(self, segment: str) -> float:
        """Centerline length [m] of a segment (bifurcation_distance for the trunk, daughter_length else)."""
        return self._arcs[self._check(segment)].length

    def path_length(self, segment: str) -> float:
        """Centerline length [m] from the entrance to the end of a segment."""
        i = self._check(segment)
        return self._s_p + (self._length if i else 0.0)

    def carina_arclength(self, segment: str) -> float:
        """Arc length [m] along "main" or "branch" from P to the foot of the carina on that centerline."""
        if segment not in self._carina_s:
            raise ValueError(f"segment={segment!r}: must be 'main' or 'branch'")
        return self._carina_s[segment]

    def outward_sign(self, name: str) -> float:
        """+1.0 where the left normals (edge direction turned +90°) of wall polyline ``name`` point out of the
        lumen, −1.0 where they point in: :meth:`outward_normals` is this times the left normals."""
        return self._outward_sign[name]

    def outward_normals(self, name: str) -> np.ndarray:
        """Unit normals (k-1, 2) of the edges of wall polyline ``name``, pointing out of the lumen.

        Derived from the construction (no probing), so they are right even at the narrow carina wedge.
        """
        pl = self._walls[name]
        d = np.diff(pl, axis=0)
        n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1, keepdims=True)
        return self._outward_sign[name] * n

    @property
    def wall_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Every wall edge's start and end, (m, 2) [m] each (read-only), the walls' edges in :attr:`walls` order."""
        return self._edges

    def wall_segments(self) -> np.ndarray:
        """All wall edges, (m, 2, 2) [m]: edge k goes from ``[k, 0]`` to ``[k, 1]``."""
        return np.concatenate([np.stack([pl[:-1], pl[1:]], axis=1) for pl in self._walls.values()])

    def outline(self) -> np.ndarray:
        """Closed boundary polygon (n, 2) [m] of the lumen, the open entrance being its last edge."""
        wl = self._walls
        near = "left" if self.params.bifurcation_angle > 0 else "right"
        far = "right" if near == "left" else "left"
        parts = [
            wl[f"wall_trunk_{far}"],
            wl["wall_main_outer"][1:],
            wl["wall_main_inner"][::-1],
            wl["wall_branch_inner"][1:],
            wl["wall_branch_outer"][::-1],
            wl[f"wall_trunk_{near}"][::-1][1:],
        ]
        return np.concatenate(parts)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of all walls."""
        pts = np.concatenate(list(self._walls.values()))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def goal(self, segment: str, past_carina: float = 1.0) -> tuple[float, np.ndarray]:
        """Goal on a daughter's centerline ``past_carina`` × its diameter past the carina.

        Returns:
            (arc length along ``segment`` [m], point (2,) [m]).
        """
        if not 0.0 <= past_carina <= MAX_GOAL_PAST_CARINA:
            raise ValueError(
                f"past_carina={past_carina!r}: must be in [0, {MAX_GOAL_PAST_CARINA}] diameters "
                f"(the daughter ends {DAUGHTER_EXTRA_DIAMETERS:g} diameters past the carina)"
            )
        arclength = self.carina_arclength(segment) + past_carina * 2.0 * self.half_width(segment)
        return arclength, self.point_at(segment, arclength)[0]

    def point_at(self, segment: str, arclength: float) -> tuple[np.ndarray, float]:
        """Centerline point [m] and heading [rad, in [-pi, pi)] at an arc length [m] along a segment.

        Raises:
            ValueError: if ``arclength`` is outside [0, segment_length(segment)].
        """
        arc = self._arcs[self._check(segment)]
        if not -1e-12 <= arclength <= arc.length + 1e-12:
            raise ValueError(f"arclength={arclength:.6g} m: must be in [0, {arc.length:.6g}] m for {segment!r}")
        return np.array(arc.point(arclength)), wrap_angle(arc.heading(arclength))

    @staticmethod
    def _check(segment: str) -> int:
        try:
            return _SEG_INDEX[segment]
        except KeyError:
            raise ValueError(f"segment={segment!r}: must be one of {SEGMENTS}") from None

    # ---- queries ---------------------------------------------------------------------------------------

    def project(self, point: np.ndarray) -> Projection:
        """Project a point (2,) [m] onto the nearest segment centerline.

        A point inside the trunk tube and not past P (along the trunk) belongs to the trunk; otherwise the
        segment with the nearest clamped centerline wins, ties going to the trunk, then to "main".
        """
        px, py = float(point[0]), float(point[1])
        arcs = self._arcs
        best = arcs[0].project(px, py)
        if best[1] <= self._s_p + 1e-12 and abs(best[2]) <= self._hw[0]:
            return Projection("trunk", best[0], best[2], wrap_angle(best[4]))
        k = 0
        for i in (1, 2):
            r = arcs[i].project(px, py)
            if r[3] < best[3] * (1.0 - 1e-9) - 1e-24:
                best, k = r, i
        return Projection(SEGMENTS[k], best[0], best[2], wrap_angle(best[4]))

    def project_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`project` of (k, 2) points.

        Returns:
            (segment index into ``SEGMENTS`` (int), arclength [m], lateral [m], tangent_angle [rad]).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        res = [arc.project_many(pts[:, 0], pts[:, 1]) for arc in self._arcs]
        d2 = np.stack([r[3] for r in res])
        trunk_d2 = d2[0] * (1.0 - 1e-9) - 1e-24
        k = np.where(d2[2] < np.minimum(trunk_d2, d2[1]), 2, np.where(d2[1] < trunk_d2, 1, 0))
        k[(res[0][1] <= self._s_p + 1e-12) & (np.abs(res[0][2]) <= self._hw[0])] = 0
        pick = [np.choose(k, [r[j] for r in res]) for j in (0, 2, 4)]
        return k, pick[0], pick[1], (pick[2] + math.pi) % _TWO_PI - math.pi

    def centerline_distance(self, segment_a: str, arclength_a: float, segment_b: str, arclength_b: float) -> float:
        """Distance [m] along the centerlines between two (segment, arc length) positions (via P if needed)."""
        ia, ib = self._check(segment_a), self._check(segment_b)
        if ia == ib:
            return abs(arclength_a - arclength_b)
        if ia == 0:
            return self._s_p - arclength_a + arclength_b
        if ib == 0:
            return self._s_p - arclength_b + arclength_a
        return arclength_a + arclength_b

    def geodesic_distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Distance [m] along the centerlines between the projections of two points (2,) [m]."""
        pa, pb = self.project(a), self.project(b)
        return self.centerline_distance(pa.segment, pa.arclength, pb.segment, pb.arclength)

    def distance_to_goal(self, point: np.ndarray, segment: str, goal_arclength: float) -> float:
        """Centerline distance [m] from a point's projection to the goal at ``goal_arclength`` on ``segment``."""
        pr = self.project(point)
        return self.centerline_distance(pr.segment, pr.arclength, segment, goal_arclength)

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """Whether a point (2,) [m] lies inside the lumen.

        Inside = x >= 0 (open entrance) and, for some segment, distance to its clamped centerline < its
        half-width + ``margin`` and (for daughters) not beyond the end cap plane + ``margin``. A negative
        margin requires clearance from the walls.
        """
        px, py = float(point[0]), float(point[1])
        if px < 0.0:
            return False
        for i in range(3):
            r = self._hw[i] + margin
            if r <= 0.0:
                continue
            if self._arcs[i].project(px, py)[3] < r * r:
                if i == 0:
                    return True
                ex, ey, tx, ty = self._ends[i]
                if (px - ex) * tx + (py - ey) * ty <= margin:
                    return True
        return False

    def contains_many(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Vectorised :meth:`contains` of (k, 2) points; returns a (k,) bool array."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        px, py = pts[:, 0], pts[:, 1]
        inside = np.zeros(len(pts), dtype=bool)
        for i, arc in enumerate(self._arcs):
            r = self._hw[i] + margin
            if r <= 0.0:
                continue
            hit = arc.project_many(px, py)[3] < r * r
            if i:
                ex, ey, tx, ty = self._ends[i]
                hit &= (px - ex) * tx + (py - ey) * ty <= margin
            inside |= hit
        return inside & (px >= 0.0)


@functools.lru_cache(maxsize=8)
def built_lumen(params: LumenParams) -> Lumen:
    """``Lumen(params)``, kept for the last 8 parameters: creating a LumenParams builds its Lumen to validate
    the geometry, and a new episode's lumen is built right after it is drawn; this builds it once. The
    Lumen is shared, so it must not be modified (its arrays are read-only)."""
    return Lumen(params)


# ----------------------------------------------------------------------------------------------------------
# Fixed setups
# ----------------------------------------------------------------------------------------------------------

# Seeds found by scanning seeds 0, 1, 2, ... of LumenParams.sample(np.random.default_rng(seed)) with
# DEFAULT_RANGES and keeping the first seed that meets each criterion (see setup_criteria):
#   A (easy):   trunk straight or |main_radius| >= 150 mm; branch to the left, 30 deg <= angle <= 45 deg;
#               branch_diameter >= 0.9 diameter; branch straight or |branch_radius| >= 100 mm.
#   B:          as A but the branch departs to the right (angle < 0).
#   C:          curved trunk (|main_radius| <= 120 mm) curving away from the branch side; |angle| < 50 deg.
#   D (hard):   curved trunk (|main_radius| <= 120 mm) curving away from the branch side; |angle| >= 50 deg;
#               branch_diameter <= 0.85 diameter.
SETUP_SEEDS: dict[str, int] = {"A": 7, "B": 13, "C": 1, "D": 43}


def setup_criteria(name: str, p: LumenParams) -> bool:
    """Selection criterion of fixed setup ``name`` ("A".."D"), see the comment above ``SETUP_SEEDS``."""
    deg = math.degrees(abs(p.bifurcation_angle))
    ratio = p.branch_diameter / p.diameter
    straightish = math.isinf(p.main_radius) or abs(p.main_radius) >= 0.150
    branch_straightish = math.isinf(p.branch_radius) or abs(p.branch_radius) >= 0.100
    curved_away = abs(p.main_radius) <= 0.120 and p.main_radius * p.bifurcation_angle < 0
    if name in ("A", "B"):
        left = p.bifurcation_angle > 0
        return straightish and branch_straightish and 30 <= deg <= 45 and ratio >= 0.9 and left == (name == "A")
    if name == "C":
        return curved_away and deg < 50
    if name == "D":
        return curved_away and deg >= 50 and ratio <= 0.85
    raise ValueError(f"unknown setup {name!r}")


SETUPS: dict[str, LumenParams] = {k: LumenParams.sample(np.random.default_rng(s)) for k, s in SETUP_SEEDS.items()}
"""Four fixed setups from easy (A) to hard (D), reproducible from ``SETUP_SEEDS``."""
