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
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from mjlumen.tree.arc import STRAIGHT_RADIUS as STRAIGHT_RADIUS
from mjlumen.tree.arc import wrap_angle as wrap_angle
from mjlumen.tree.geometry import CARINA_SEARCH_DIAMETERS as CARINA_SEARCH_DIAMETERS
from mjlumen.tree.geometry import Tree, TreeGeometryError, check_walls, wall_edges
from mjlumen.tree.queries import Centerline as Centerline
from mjlumen.tree.records import SegmentSpec

SEGMENTS: tuple[str, ...] = ("trunk", "main", "branch")
"""Segment names; integer segment indices returned by the vectorised queries index this tuple (the indices of
the segments in :attr:`Lumen.tree`)."""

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

_SEG_INDEX = {name: i for i, name in enumerate(SEGMENTS)}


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
# Lumen: the depth-1 tree
# ----------------------------------------------------------------------------------------------------------


def segment_specs(p: LumenParams) -> tuple[SegmentSpec, SegmentSpec, SegmentSpec]:
    """The three :class:`~mjlumen.tree.SegmentSpec` rows of the lumen ``p``: the trunk, "main" continuing it
    (angle 0, same radius and diameter) and the branch; both daughters end ``DAUGHTER_EXTRA_DIAMETERS`` past
    the farther carina (``Tree(..., equal_sister_leaves=True)``)."""
    return (
        SegmentSpec(-1, 0.0, p.main_radius, p.bifurcation_distance, p.diameter),
        SegmentSpec(0, 0.0, p.main_radius, None, p.diameter),
        SegmentSpec(0, p.bifurcation_angle, p.branch_radius, None, p.branch_diameter),
    )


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


class Lumen:
    """Built lumen geometry with fast point queries: the depth-1 :class:`~mjlumen.tree.Tree` of
    :func:`segment_specs` (segments 0, 1, 2 = ``SEGMENTS``), its walls under the names of the module docstring.

    Args:
        params: the lumen parameters.
        max_sagitta: largest chord sagitta of the wall polylines [m].
        centerline_step: largest spacing of the dense centerline samples [m].

    Attributes:
        params: the lumen parameters.
        tree: the depth-1 tree it is.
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
        side = 1.0 if p.bifurcation_angle > 0 else -1.0  # the side the branch departs to
        try:
            tree = Tree(
                segment_specs(p),
                max_sagitta=self.max_sagitta,
                leaf_extra_diameters=DAUGHTER_EXTRA_DIAMETERS,
                equal_sister_leaves=True,
                check=False,
            )
        except TreeGeometryError as error:
            raise ValueError(_refusal(error, p)) from None
        self.tree = tree
        junction = tree.junctions[0]
        self._branch_k = 0 if side > 0 else 1  # the branch's entry in the junction's (left, right) pairs
        self.bifurcation_point = np.array(junction.point)
        self.bifurcation_heading = tree.segments[1].heading
        self.carina = np.array(junction.carina)
        self.outer_corner = np.array(junction.corners[self._branch_k])

        near, far = ("left", "right") if side > 0 else ("right", "left")
        tw = tree.walls
        self._walls = {
            f"wall_trunk_{near}": tw[f"wall_0_{near}"],
            f"wall_trunk_{far}": tw[f"wall_0_{far}"],
            "wall_main_outer": tw[f"wall_1_{far}"],
            "wall_main_inner": tw[f"wall_1_{near}"],
            "wall_branch_outer": tw[f"wall_2_{near}"],
            "wall_branch_inner": tw[f"wall_2_{far}"],
            # The tree's caps run right → left, the Lumen's outer → inner.
            "wall_main_cap": tw["wall_1_cap"] if side > 0 else np.ascontiguousarray(tw["wall_1_cap"][::-1]),
            "wall_branch_cap": np.ascontiguousarray(tw["wall_2_cap"][::-1]) if side > 0 else tw["wall_2_cap"],
        }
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
        self._edges = wall_edges(self._walls)
        try:
            check_walls(self._walls, self._edges)
        except TreeGeometryError as error:
            raise ValueError(_refusal(error, p)) from None
        self._centerline_step = centerline_step
        self._centerlines: dict[str, Centerline] = {}  # sampled on first use
        for arr in (*self._walls.values(), *self._edges, self.bifurcation_point, self.carina, self.outer_corner):
            arr.flags.writeable = False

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
        return self.tree.segments[1].length

    def centerline(self, segment: str) -> Centerline:
        """Dense centerline samples of a segment."""
        i = self._check(segment)
        if segment not in self._centerlines:
            line = self.tree.centerline(i, self._centerline_step)
            for arr in line:
                arr.flags.writeable = False
            self._centerlines[segment] = line
        return self._centerlines[segment]

    def half_width(self, segment: str) -> float:
        """Half the diameter [m] of a segment."""
        return self.tree.segments[self._check(segment)].half_width

    def segment_length(self, segment: str) -> float:
        """Centerline length [m] of a segment (bifurcation_distance for the trunk, daughter_length else)."""
        return self.tree.segments[self._check(segment)].length

    def path_length(self, segment: str) -> float:
        """Centerline length [m] from the entrance to the end of a segment."""
        return self.tree.path_length(self._check(segment))

    def carina_arclength(self, segment: str) -> float:
        """Arc length [m] along "main" or "branch" from P to the foot of the carina on that centerline."""
        if segment not in ("main", "branch"):
            raise ValueError(f"segment={segment!r}: must be 'main' or 'branch'")
        return self.tree.carina_arclength(_SEG_INDEX[segment])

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
        return self.tree.bounds()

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
        self.carina_arclength(segment)  # a daughter, or the error naming it
        return self.tree.goal(_SEG_INDEX[segment], past_carina)

    def point_at(self, segment: str, arclength: float) -> tuple[np.ndarray, float]:
        """Centerline point [m] and heading [rad, in [-pi, pi)] at an arc length [m] along a segment.

        Raises:
            ValueError: if ``arclength`` is outside [0, segment_length(segment)].
        """
        i = self._check(segment)
        length = self.tree.segments[i].length
        if not -1e-12 <= arclength <= length + 1e-12:
            raise ValueError(f"arclength={arclength:.6g} m: must be in [0, {length:.6g}] m for {segment!r}")
        return self.tree.point_at(i, arclength)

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
        segment, arclength, lateral, tangent = self.tree.project(point)
        return Projection(SEGMENTS[segment], arclength, lateral, tangent)

    def project_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`project` of (k, 2) points.

        Returns:
            (segment index into ``SEGMENTS`` (int), arclength [m], lateral [m], tangent_angle [rad]).
        """
        return self.tree.project_many(points)

    def centerline_distance(self, segment_a: str, arclength_a: float, segment_b: str, arclength_b: float) -> float:
        """Distance [m] along the centerlines between two (segment, arc length) positions (via P if needed)."""
        return self.tree.centerline_distance(self._check(segment_a), arclength_a, self._check(segment_b), arclength_b)

    def geodesic_distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Distance [m] along the centerlines between the projections of two points (2,) [m]."""
        return self.tree.geodesic_distance(a, b)

    def distance_to_goal(self, point: np.ndarray, segment: str, goal_arclength: float) -> float:
        """Centerline distance [m] from a point's projection to the goal at ``goal_arclength`` on ``segment``."""
        pr = self.tree.project(point)
        return self.tree.centerline_distance(pr.segment, pr.arclength, self._check(segment), goal_arclength)

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """Whether a point (2,) [m] lies inside the lumen.

        Inside = x >= 0 (open entrance) and, for some segment, distance to its clamped centerline < its
        half-width + ``margin`` and (for daughters) not beyond the end cap plane + ``margin``. A negative
        margin requires clearance from the walls.
        """
        return self.tree.contains(point, margin)

    def contains_many(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Vectorised :meth:`contains` of (k, 2) points; returns a (k,) bool array."""
        return self.tree.contains_many(points, margin)


def _refusal(error: TreeGeometryError, p: LumenParams) -> str:
    """The message of a lumen the tree refused, in the Lumen's words and with its parameters."""
    if error.reason == "carina":
        return (
            f"inner walls do not meet within {CARINA_SEARCH_DIAMETERS:g} diameters of P (no carina: the "
            "daughters merge, e.g. the branch curves back into the main or the angle is too shallow): "
            f"bifurcation_angle={p.bifurcation_angle:.6g} rad, main_radius={p.main_radius:.6g} m, "
            f"branch_radius={p.branch_radius:.6g} m"
        )
    if error.reason == "corner":
        return (
            "outer branch wall does not meet the parent wall before the carina: "
            f"bifurcation_angle={p.bifurcation_angle:.6g} rad with diameter={p.diameter:.6g} m and "
            f"branch_diameter={p.branch_diameter:.6g} m (a wider angle, or a narrower branch, is needed)"
        )
    if error.reason == "behind":
        return (
            f"{error}, the lumen curls back: "
            f"main_radius={p.main_radius:.6g} m, bifurcation_distance={p.bifurcation_distance:.6g} m, "
            f"branch_radius={p.branch_radius:.6g} m, bifurcation_angle={p.bifurcation_angle:.6g} rad"
        )
    return f"{error}; params={p.to_dict()}"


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
