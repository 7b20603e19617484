"""The observation of the lumen task, declared once: every entry's name, bounds, unit, meaning and value.

:data:`OBSERVATION` is the one table. The task (:class:`mjlumen.task.LumenTask`) computes the flat float32
vector from it, the front ends take their spaces' bounds from it, :func:`named` reads a vector by name and
:func:`markdown_table` writes the table of the ``LumenEnv`` docstring (a test holds that they agree).
No MuJoCo and no Gymnasium here, so that agents can read observations by name.

Units (:data:`UNITS`, the env argument ``observation_units``): ``"si"`` (the ``-v0`` ids) observes every
entry in its SI unit, so lengths in metres: over random rollouts their std is 0.0012–0.019 m beside angles and
one-hots of 0.24–0.99, an 840× difference that a network without input normalisation sees raw.
``"diameters"`` (the ``-v1`` ids) observes every length in **target diameters D** (the diameter of the
episode's target daughter, ``StepState.target_diameter``), and the target diameter itself in robot diameters
(the lumen's scale against the chain's), so that every entry is dimensionless with a spread of order 1
(``python -m train.obs_scale``). Each entry declares how it is made dimensionless (:attr:`Entry.scale`); the
value is clamped to its SI bounds first and then divided, so a ``"diameters"`` observation is the ``"si"``
one divided entry by entry (and ``info`` stays SI in both).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import groupby

import numpy as np

from mjlumen.lumen import MAX_DIAMETER, MIN_DIAMETER, wrap_angle
from mjlumen.robot import RobotParams

RAY_ANGLES = (-math.pi / 2, -math.pi / 4, 0.0, math.pi / 4, math.pi / 2)
"""Rangefinder directions relative to the tip heading [rad] (right, front-right, front, front-left, left)."""

RAY_RANGE = 0.03
"""Rangefinder cut-off [m]; farther walls read as this value."""

POSITION_BOUND = 0.25
"""Bound of positions in the observation [m]."""

UNITS = ("si", "diameters")
"""The observation's unit systems (``observation_units``): SI (``-v0``), or lengths in target diameters (``-v1``)."""

VERSION_UNITS = {"v0": "si", "v1": "diameters"}
"""The ``observation_units`` of each version of the registered Bifurcation ids."""

SCALES = ("none", "diameter", "robot")
"""How an entry is made dimensionless in ``"diameters"`` units: ``none`` (it already is: rad or –),
``diameter`` (a length: divided by the target diameter D), ``robot`` (divided by the robot's diameter)."""

UNIT_TEXT = {"diameter": "D", "robot": "d"}
"""The unit column of an entry of each scale in ``"diameters"`` units (``none`` keeps its SI unit): D the target
diameter, d the robot's diameter."""


@dataclass(slots=True)
class ChainState:
    """What every chain task measured after a step (or a reset): the chain, the goal and the tip's projection.

    Positions in the entry frame [m], angles [rad]; the lumen quantities are those of the tip's projection
    onto the centerlines. The lumen task's :class:`StepState` and the tree task's
    :class:`mjlumen.tree_observation.TreeStepState` add their own; the entries both observe read only these.
    """

    tip_x: float
    tip_y: float
    cos_h: float
    sin_h: float
    heading: float
    bend: float
    """Commanded tip bend [rad]."""
    insertion: float
    """Commanded insertion depth [m]."""
    bend_measured: float
    insertion_measured: float
    goal_x: float
    goal_y: float
    rays: list[float]
    """Wall distances [m] along :data:`RAY_ANGLES`."""
    arclength: float
    lateral: float
    """Signed offset from the centerline [m] (+ = left)."""
    half_width: float
    """Half the width of the tip's segment [m]."""
    tangent_angle: float
    goal_distance: float
    """Centerline distance [m] from the tip's projection to the goal."""
    carina_distance: float
    on_path: bool
    """The tip's segment is a segment of the path before the target (the trunk)."""
    on_target: bool
    """The tip's segment is the target."""
    off_path: bool
    """The tip's segment is off the path (the other daughter, a stub)."""
    peak_wall_force: float
    energy_wall: float

    @property
    def tip(self) -> np.ndarray:
        """Tip position (x, y) [m]."""
        return np.array((self.tip_x, self.tip_y))


@dataclass(slots=True)
class StepState(ChainState):
    """What the lumen task measured after a step (or a reset), from which every observation entry is computed:
    the :class:`ChainState`, the tip's segment by name and the target daughter's side and diameter."""

    segment: str
    target: str
    other: str
    target_side: float
    target_diameter: float


Bound = float | Callable[[RobotParams], float]
"""A bound of an entry: a number, or a function of the robot (e.g. its chain length)."""


@dataclass(frozen=True)
class Entry:
    """One observation entry.

    Attributes:
        name: its name (``INDEX[name]`` is its position).
        doc: what it means (the docstring table's "meaning").
        unit: its unit (``–`` for none).
        bounds: its range as the docstring shows it.
        low, high: its bounds [SI]; the value is clamped to them.
        value: how it is computed from a :class:`ChainState` (a task's :class:`StepState`) [SI].
        scale: how it is made dimensionless in ``"diameters"`` units (one of :data:`SCALES`); its bounds
            there are the SI ones divided by the smallest lumen diameter (``diameter``) or the robot's
            diameter (``robot``).
    """

    name: str
    doc: str
    unit: str
    bounds: str
    low: Bound
    high: Bound
    value: Callable[[ChainState], float]
    scale: str = "none"

    def __post_init__(self) -> None:
        if self.scale not in SCALES:
            raise ValueError(f"Entry {self.name}: scale={self.scale!r}, must be one of {SCALES}")
        if (self.scale == "none") != (self.unit != "m"):
            raise ValueError(f"Entry {self.name}: unit {self.unit!r} with scale {self.scale!r} (lengths need one)")

    def unit_in(self, units: str) -> str:
        """The entry's unit in ``units`` (one of :data:`UNITS`)."""
        return self.unit if units == "si" or self.scale == "none" else UNIT_TEXT[self.scale]


def goal_forward(s: ChainState) -> float:
    """The goal's offset [m] from the tip along its heading."""
    return s.cos_h * (s.goal_x - s.tip_x) + s.sin_h * (s.goal_y - s.tip_y)


def goal_left(s: ChainState) -> float:
    """The goal's offset [m] from the tip across its heading (+ = left)."""
    return -s.sin_h * (s.goal_x - s.tip_x) + s.cos_h * (s.goal_y - s.tip_y)


def ray_entries(
    unit: str, bounds: str, high: float, scale: str = "none", per: Callable[[ChainState], float] | None = None
) -> tuple[Entry, ...]:
    """The rangefinder entries ``ray_0`` … of :data:`RAY_ANGLES`: the wall distance [m] ``rays[k]``, divided by
    ``per(state)`` if given, in ``[0, high]``; ``unit``, ``bounds`` (the docstring's range) and ``scale`` as
    :class:`Entry`'s."""
    doc = f"wall distance from the tip at {_RAY_DOC} of the heading"

    def value(k: int) -> Callable[[ChainState], float]:
        if per is None:
            return lambda s: s.rays[k]
        return lambda s: s.rays[k] / per(s)

    return tuple(Entry(f"ray_{k}", doc, unit, bounds, 0.0, high, value(k), scale) for k in range(len(RAY_ANGLES)))


def _length(robot: RobotParams) -> float:
    return robot.length


P = POSITION_BOUND
L = "diameter"  # a length: in target diameters in "diameters" units
_RAY_DOC = ", ".join(f"{math.degrees(a):g}°".replace("-", "−") for a in RAY_ANGLES)

# One entry per row (a table, kept out of the formatter's reach).
# fmt: off
OBSERVATION: tuple[Entry, ...] = (
    Entry("tip_x", "tip position, entry frame", "m", "±0.25", -P, P, lambda s: s.tip_x, L),
    Entry("tip_y", "tip position, entry frame", "m", "±0.25", -P, P, lambda s: s.tip_y, L),
    Entry("tip_heading_cos", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.cos_h),
    Entry("tip_heading_sin", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.sin_h),
    Entry("bend", "commanded tip bend", "rad", "±bend_limit",
          lambda r: -r.bend_limit, lambda r: r.bend_limit, lambda s: s.bend),
    Entry("insertion", "commanded insertion depth", "m", "[0, chain length]", 0.0, _length, lambda s: s.insertion,
          L),
    Entry("bend_measured", "actual tip bend (sum of the bending-section hinges)", "rad", "±bend_joints·joint_range",
          lambda r: -r.max_bend, lambda r: r.max_bend, lambda s: s.bend_measured),
    Entry("insertion_measured", "actual insertion depth (carriage position)", "m", "[0, chain length]",
          0.0, _length, lambda s: s.insertion_measured, L),
    Entry("goal_forward", "goal relative to the tip, tip frame", "m", "±0.25", -P, P, goal_forward, L),
    Entry("goal_left", "goal relative to the tip, tip frame", "m", "±0.25", -P, P, goal_left, L),
    *ray_entries("m", "[0, 0.03]", RAY_RANGE, L),
    Entry("goal_distance", "distance along the centerlines from the tip to the goal", "m", "[0, 0.5]",
          0.0, 2 * P, lambda s: s.goal_distance, L),
    Entry("lateral_offset", "tip offset from the centerline / half the lumen width (+ = left)", "–", "±2",
          -2.0, 2.0, lambda s: s.lateral / s.half_width),
    Entry("heading_error", "tip heading − centerline tangent", "rad", "±π",
          -math.pi, math.pi, lambda s: wrap_angle(s.heading - s.tangent_angle)),
    Entry("carina_distance", "centerline distance to the carina (target side from the trunk; + = before)", "m",
          "±0.25", -P, P, lambda s: s.carina_distance, L),
    Entry("target_side", "+1 if the target daughter lies left (CCW) of the other one, −1 if right", "–", "±1",
          -1.0, 1.0, lambda s: s.target_side),
    Entry("target_diameter", "diameter of the target daughter (the lumen's scale)", "m", "[0, 0.05]",
          0.0, MAX_DIAMETER, lambda s: s.target_diameter, "robot"),
    Entry("in_trunk", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.on_path),
    Entry("in_target", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.on_target),
    Entry("in_other", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.off_path),
)
# fmt: on
"""The observation entries, in order."""

OBSERVATION_NAMES = tuple(entry.name for entry in OBSERVATION)
"""Names of the observation entries, in order."""

SEGMENT_ONE_HOT = ("in_trunk", "in_target", "in_other")
"""The entries of the tip's segment one-hot, read from the lumen's path (``StepState.on_path``, ``on_target``,
``off_path``): a path segment before the target (the trunk), the target, off the path (the other daughter)."""

INDEX = {name: i for i, name in enumerate(OBSERVATION_NAMES)}
"""Observation entry index by name."""


def check_units(units: str) -> str:
    """``units`` if it is one of :data:`UNITS`, else ValueError naming it."""
    if units not in UNITS:
        raise ValueError(f"observation_units={units!r}: must be one of {list(UNITS)}")
    return units


def bounds(
    robot: RobotParams, units: str = "si", table: tuple[Entry, ...] = OBSERVATION
) -> tuple[list[float], list[float]]:
    """(low, high) of every entry of ``table`` for ``robot`` in ``units`` (SI, or the SI bounds divided as
    :attr:`Entry.scale` says: a length by :data:`~mjlumen.lumen.MIN_DIAMETER`, the smallest D), as floats (a
    front end casts them)."""

    def resolve(bound: Bound) -> float:
        return float(bound(robot)) if callable(bound) else float(bound)

    divisor = {"none": 1.0, "diameter": MIN_DIAMETER, "robot": robot.diameter}
    if check_units(units) == "si":
        return [resolve(e.low) for e in table], [resolve(e.high) for e in table]
    return (
        [resolve(e.low) / divisor[e.scale] for e in table],
        [resolve(e.high) / divisor[e.scale] for e in table],
    )


def divisors(units: str, target_diameter: float, robot: RobotParams) -> list[float]:
    """What each entry's SI value is divided by in ``units`` [its SI unit]: all 1 in SI; in ``"diameters"`` the
    target diameter D [m] for lengths, the robot's diameter [m] for the target diameter, 1 for the rest."""
    if check_units(units) == "si":
        return [1.0] * len(OBSERVATION)
    divisor = {"none": 1.0, "diameter": target_diameter, "robot": robot.diameter}
    return [divisor[e.scale] for e in OBSERVATION]


def observe(
    state: ChainState,
    low: list[float],
    high: list[float],
    divisor: list[float] | None = None,
    table: tuple[Entry, ...] = OBSERVATION,
) -> np.ndarray:
    """The flat float32 observation of ``state``: every entry's value of ``table``, clamped to its SI bounds
    ``low``/``high``, then divided by ``divisor`` (:func:`divisors`; None: SI)."""
    if divisor is None:
        return np.array(
            [min(max(e.value(state), lo), hi) for e, lo, hi in zip(table, low, high, strict=True)],
            dtype=np.float32,
        )
    return np.array(
        [
            min(max(e.value(state), lo), hi) / d
            for e, lo, hi, d in zip(table, low, high, divisor, strict=True)
        ],
        dtype=np.float32,
    )


def length_unit(units: str, target_diameter: float) -> float:
    """The length [m] of one observation unit of a length entry: 1 m in SI, the target diameter [m] in diameters."""
    return 1.0 if check_units(units) == "si" else target_diameter


def named(observation: np.ndarray, names: tuple[str, ...] = OBSERVATION_NAMES) -> dict[str, float]:
    """The entries of a flat observation (of the table of ``names``) by name."""
    return dict(zip(names, np.asarray(observation).tolist(), strict=True))


def markdown_table(units: str = "si", table: tuple[Entry, ...] = OBSERVATION) -> str:
    """The observation table of ``table`` in ``units`` (that of the ``LumenEnv`` docstring; of the ``TreeEnv``
    one with :data:`mjlumen.tree_observation.TREE_OBSERVATION`): consecutive entries alike in meaning share a
    row (in ``"diameters"`` units the range column gives the SI range over the divisor; the space's bounds are
    wider, see :func:`bounds`)."""
    check_units(units)
    rows, first = ["| idx | name | meaning | unit | range |", "|---|---|---|---|---|"], 0
    key = lambda e: (e.doc, e.unit_in(units), _range_text(e, units))  # noqa: E731
    for (doc, unit, bounds_text), group in groupby(table, key=key):
        names = [e.name for e in group]
        last = first + len(names) - 1
        idx = str(first) if first == last else f"{first}–{last}"
        name = f"{names[0]} … {names[-1]}" if len(names) > 3 else ", ".join(names)
        rows.append(f"| {idx} | {name} | {doc} | {unit} | {bounds_text} |")
        first = last + 1
    return "\n".join(rows)


def _range_text(entry: Entry, units: str) -> str:
    if units == "si" or entry.scale == "none":
        return entry.bounds
    return f"{entry.bounds}/{UNIT_TEXT[entry.scale]}"  # the SI range [m] over the unit
