"""The paper's five lumen parameters (:class:`LumenParams`), their validation, JSON round trip and seeded draw
(:class:`SamplerRanges`), and the lumen's constants. SI units [m, rad]."""

import json
import math
import numbers
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

SEGMENTS: tuple[str, ...] = ("trunk", "main", "branch")
"""Segment names; integer segment indices returned by the vectorised queries index this tuple (the indices of
the segments in :attr:`Lumen.tree`)."""

PARENTS: tuple[int, ...] = (-1, 0, 0)
"""The lumen as a tree: the parent index of each of ``SEGMENTS`` (-1: the root), the rows'
:attr:`~mjlumen.tree.SegmentSpec.parent` (``segment_specs``). Everything else (which segments are daughters,
sisters, paths) is read from it or from the built tree."""

DAUGHTERS: tuple[str, ...] = tuple(name for name, parent in zip(SEGMENTS, PARENTS, strict=True) if parent >= 0)
"""The segments past the bifurcation: the targets an episode may have."""


def sister(segment: str) -> str:
    """The other daughter of ``segment``'s parent (``segment`` one of :data:`DAUGHTERS`)."""
    i = SEGMENTS.index(segment)
    return next(name for k, name in enumerate(SEGMENTS) if k != i and PARENTS[k] == PARENTS[i])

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


def _built_lumen(params: "LumenParams") -> Any:
    """:func:`mjlumen.lumen.geometry.built_lumen` (that module builds on this one): imported on the first call,
    which rebinds this name to it, so that a new LumenParams does not run an import statement."""
    global _built_lumen
    from mjlumen.lumen.geometry import built_lumen

    _built_lumen = built_lumen
    return built_lumen(params)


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
        _built_lumen(self)  # the geometric checks: a carina exists, walls do not cross or curl back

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
