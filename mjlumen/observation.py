"""The observation of the lumen task, declared once: every entry's name, bounds, unit, meaning and value.

:data:`OBSERVATION` is the one table. The task (:class:`mjlumen.task.LumenTask`) computes the flat float32
vector from it, the front ends take their spaces' bounds from it, :func:`named` reads a vector by name and
:func:`markdown_table` writes the table of the ``LumenEnv`` docstring (a test holds that they agree).
No MuJoCo and no Gymnasium here, so that agents can read observations by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import groupby

import numpy as np

from mjlumen.lumen import MAX_DIAMETER, wrap_angle
from mjlumen.robot import RobotParams

RAY_ANGLES = (-math.pi / 2, -math.pi / 4, 0.0, math.pi / 4, math.pi / 2)
"""Rangefinder directions relative to the tip heading [rad] (right, front-right, front, front-left, left)."""

RAY_RANGE = 0.03
"""Rangefinder cut-off [m]; farther walls read as this value."""

POSITION_BOUND = 0.25
"""Bound of positions in the observation [m]."""


@dataclass(slots=True)
class StepState:
    """What the task measured after a step (or a reset), from which every observation entry is computed.

    Positions in the entry frame [m], angles [rad]; the lumen quantities are those of the tip's projection
    onto the centerlines.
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
    segment: str
    arclength: float
    lateral: float
    """Signed offset from the centerline [m] (+ = left)."""
    half_width: float
    """Half the width of the tip's segment [m]."""
    tangent_angle: float
    goal_distance: float
    carina_distance: float
    target: str
    other: str
    target_side: float
    target_diameter: float
    peak_wall_force: float
    energy_wall: float

    @property
    def tip(self) -> np.ndarray:
        """Tip position (x, y) [m]."""
        return np.array((self.tip_x, self.tip_y))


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
        low, high: its bounds; the value is clamped to them.
        value: how it is computed from a :class:`StepState`.
    """

    name: str
    doc: str
    unit: str
    bounds: str
    low: Bound
    high: Bound
    value: Callable[[StepState], float]


def _goal_forward(s: StepState) -> float:
    return s.cos_h * (s.goal_x - s.tip_x) + s.sin_h * (s.goal_y - s.tip_y)


def _goal_left(s: StepState) -> float:
    return -s.sin_h * (s.goal_x - s.tip_x) + s.cos_h * (s.goal_y - s.tip_y)


def _ray(k: int) -> Callable[[StepState], float]:
    return lambda s: s.rays[k]


def _length(robot: RobotParams) -> float:
    return robot.length


P = POSITION_BOUND
_RAY_DOC = ", ".join(f"{math.degrees(a):g}°".replace("-", "−") for a in RAY_ANGLES)

# One entry per row (a table, kept out of the formatter's reach).
# fmt: off
OBSERVATION: tuple[Entry, ...] = (
    Entry("tip_x", "tip position, entry frame", "m", "±0.25", -P, P, lambda s: s.tip_x),
    Entry("tip_y", "tip position, entry frame", "m", "±0.25", -P, P, lambda s: s.tip_y),
    Entry("tip_heading_cos", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.cos_h),
    Entry("tip_heading_sin", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.sin_h),
    Entry("bend", "commanded tip bend", "rad", "±bend_limit",
          lambda r: -r.bend_limit, lambda r: r.bend_limit, lambda s: s.bend),
    Entry("insertion", "commanded insertion depth", "m", "[0, chain length]", 0.0, _length, lambda s: s.insertion),
    Entry("bend_measured", "actual tip bend (sum of the bending-section hinges)", "rad", "±bend_joints·joint_range",
          lambda r: -r.max_bend, lambda r: r.max_bend, lambda s: s.bend_measured),
    Entry("insertion_measured", "actual insertion depth (carriage position)", "m", "[0, chain length]",
          0.0, _length, lambda s: s.insertion_measured),
    Entry("goal_forward", "goal relative to the tip, tip frame", "m", "±0.25", -P, P, _goal_forward),
    Entry("goal_left", "goal relative to the tip, tip frame", "m", "±0.25", -P, P, _goal_left),
    *(Entry(f"ray_{k}", f"wall distance from the tip at {_RAY_DOC} of the heading", "m", "[0, 0.03]",
            0.0, RAY_RANGE, _ray(k)) for k in range(len(RAY_ANGLES))),
    Entry("goal_distance", "distance along the centerlines from the tip to the goal", "m", "[0, 0.5]",
          0.0, 2 * P, lambda s: s.goal_distance),
    Entry("lateral_offset", "tip offset from the centerline / half the lumen width (+ = left)", "–", "±2",
          -2.0, 2.0, lambda s: s.lateral / s.half_width),
    Entry("heading_error", "tip heading − centerline tangent", "rad", "±π",
          -math.pi, math.pi, lambda s: wrap_angle(s.heading - s.tangent_angle)),
    Entry("carina_distance", "centerline distance to the carina (target side from the trunk; + = before)", "m",
          "±0.25", -P, P, lambda s: s.carina_distance),
    Entry("target_side", "+1 if the target daughter lies left (CCW) of the other one, −1 if right", "–", "±1",
          -1.0, 1.0, lambda s: s.target_side),
    Entry("target_diameter", "diameter of the target daughter (the lumen's scale)", "m", "[0, 0.05]",
          0.0, MAX_DIAMETER, lambda s: s.target_diameter),
    Entry("in_trunk", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.segment == "trunk"),
    Entry("in_target", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.segment == s.target),
    Entry("in_other", "segment of the tip's projection (one-hot)", "–", "{0, 1}", 0.0, 1.0,
          lambda s: s.segment == s.other),
)
# fmt: on
"""The observation entries, in order."""

OBSERVATION_NAMES = tuple(entry.name for entry in OBSERVATION)
"""Names of the observation entries, in order."""

INDEX = {name: i for i, name in enumerate(OBSERVATION_NAMES)}
"""Observation entry index by name."""


def bounds(robot: RobotParams) -> tuple[list[float], list[float]]:
    """(low, high) of every entry for ``robot`` [SI], as floats (a front end casts them to its dtype)."""

    def resolve(bound: Bound) -> float:
        return float(bound(robot)) if callable(bound) else float(bound)

    return [resolve(e.low) for e in OBSERVATION], [resolve(e.high) for e in OBSERVATION]


def observe(state: StepState, low: list[float], high: list[float]) -> np.ndarray:
    """The flat float32 observation of ``state``: every entry's value, clamped to its bounds ``low``/``high``."""
    return np.array(
        [min(max(e.value(state), lo), hi) for e, lo, hi in zip(OBSERVATION, low, high, strict=True)],
        dtype=np.float32,
    )


def named(observation: np.ndarray) -> dict[str, float]:
    """The entries of a flat observation by name."""
    return dict(zip(OBSERVATION_NAMES, np.asarray(observation).tolist(), strict=True))


def markdown_table() -> str:
    """The observation table of the ``LumenEnv`` docstring: consecutive entries alike in meaning share a row."""
    rows, first = ["| idx | name | meaning | unit | range |", "|---|---|---|---|---|"], 0
    for (doc, unit, bounds_text), group in groupby(OBSERVATION, key=lambda e: (e.doc, e.unit, e.bounds)):
        names = [e.name for e in group]
        last = first + len(names) - 1
        idx = str(first) if first == last else f"{first}–{last}"
        name = f"{names[0]} … {names[-1]}" if len(names) > 3 else ", ".join(names)
        rows.append(f"| {idx} | {name} | {doc} | {unit} | {bounds_text} |")
        first = last + 1
    return "\n".join(rows)
