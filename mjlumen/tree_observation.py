"""The observation of the airway-tree task, declared once: every entry's name, bounds, unit, meaning and value.

One fixed-size layout for every depth (so one policy can be trained across depths): what the Bifurcation envs
observe (:mod:`mjlumen.observation`), with the planned path seen from the tip in place of the one carina, and
every length dimensionless, in one of two documented units so that each entry spreads over order 1:

- ``L``, the path length: the centerline distance [m] from the entrance to the goal (positions, insertion,
  the goal's offset and distance);
- ``d``, the local diameter [m]: the diameter of the airway the tip's projection lies in (rangefinder
  distances, distances to the next bifurcation and carina, the next daughter's diameter).

The SI values are in the step's ``info`` (:meth:`mjlumen.tree_task.TreeTask.info`). No MuJoCo, no Gymnasium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import groupby

import numpy as np

from mjlumen.lumen import wrap_angle
from mjlumen.observation import RAY_ANGLES, Entry
from mjlumen.robot import RobotParams
from mjlumen.tree.params import MAX_DEPTH

RAY_CUTOFF = 5.0
"""Rangefinder cut-off, in local diameters (the rays are cast to :data:`mjlumen.observation.RAY_RANGE` [m])."""


@dataclass(slots=True)
class TreeStepState:
    """What the tree task measured after a step (or a reset). Positions in the entry frame [m], angles [rad];
    the airway quantities are those of the tip's projection onto the centerlines."""

    tip_x: float
    tip_y: float
    cos_h: float
    sin_h: float
    heading: float
    bend: float
    insertion: float
    bend_measured: float
    insertion_measured: float
    goal_x: float
    goal_y: float
    rays: list[float]
    """Wall distances [m] along :data:`~mjlumen.observation.RAY_ANGLES`."""
    segment: int
    arclength: float
    lateral: float
    half_width: float
    tangent_angle: float
    goal_distance: float
    """Centerline distance [m] from the tip's projection to the goal."""
    carina_distance: float
    """Centerline distance [m] to the next carina on the path (on a stub or the target: to its own carina,
    negative past it)."""
    next_distance: float
    """Centerline distance [m] to the next bifurcation node on the path (0 when none is left)."""
    next_turn: float
    """+1 the path turns left there, −1 right, 0 none left."""
    next_diameter: float
    """Diameter [m] of the path's daughter there (0 when none is left)."""
    bifurcations_left: int
    on_path: bool
    """The tip's segment is a path segment before the target."""
    on_target: bool
    off_path: bool
    path_length: float
    """L [m]."""
    robot_diameter: float
    peak_wall_force: float
    energy_wall: float

    @property
    def tip(self) -> np.ndarray:
        return np.array((self.tip_x, self.tip_y))

    @property
    def diameter(self) -> float:
        """The local diameter d [m]."""
        return 2.0 * self.half_width


def _goal_forward(s: TreeStepState) -> float:
    return (s.cos_h * (s.goal_x - s.tip_x) + s.sin_h * (s.goal_y - s.tip_y)) / s.path_length


def _goal_left(s: TreeStepState) -> float:
    return (-s.sin_h * (s.goal_x - s.tip_x) + s.cos_h * (s.goal_y - s.tip_y)) / s.path_length


def _ray(k: int):
    return lambda s: s.rays[k] / s.diameter


_RAY_DOC = ", ".join(f"{math.degrees(a):g}°".replace("-", "−") for a in RAY_ANGLES)

# fmt: off
TREE_OBSERVATION: tuple[Entry, ...] = (
    Entry("tip_x", "tip position, entry frame", "L", "±2", -2.0, 2.0, lambda s: s.tip_x / s.path_length),
    Entry("tip_y", "tip position, entry frame", "L", "±2", -2.0, 2.0, lambda s: s.tip_y / s.path_length),
    Entry("tip_heading_cos", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.cos_h),
    Entry("tip_heading_sin", "tip heading (entry frame)", "–", "±1", -1.0, 1.0, lambda s: s.sin_h),
    Entry("bend", "commanded tip bend", "rad", "±bend_limit",
          lambda r: -r.bend_limit, lambda r: r.bend_limit, lambda s: s.bend),
    Entry("insertion", "commanded insertion depth", "L", "[0, 4]", 0.0, 4.0, lambda s: s.insertion / s.path_length),
    Entry("bend_measured", "actual tip bend (sum of the bending-section hinges)", "rad", "±bend_joints·joint_range",
          lambda r: -r.max_bend, lambda r: r.max_bend, lambda s: s.bend_measured),
    Entry("insertion_measured", "actual insertion depth (carriage position)", "L", "[0, 4]", 0.0, 4.0,
          lambda s: s.insertion_measured / s.path_length),
    Entry("goal_forward", "goal relative to the tip, tip frame", "L", "±2", -2.0, 2.0, _goal_forward),
    Entry("goal_left", "goal relative to the tip, tip frame", "L", "±2", -2.0, 2.0, _goal_left),
    *(Entry(f"ray_{k}", f"wall distance from the tip at {_RAY_DOC} of the heading", "d", "[0, 5]",
            0.0, RAY_CUTOFF, _ray(k)) for k in range(len(RAY_ANGLES))),
    Entry("goal_distance", "distance along the centerlines from the tip to the goal", "L", "[0, 2]",
          0.0, 2.0, lambda s: s.goal_distance / s.path_length),
    Entry("lateral_offset", "tip offset from the centerline / half the airway width (+ = left)", "–", "±2",
          -2.0, 2.0, lambda s: s.lateral / s.half_width),
    Entry("heading_error", "tip heading − centerline tangent", "rad", "±π",
          -math.pi, math.pi, lambda s: wrap_angle(s.heading - s.tangent_angle)),
    Entry("carina_distance", "distance along the path to its next carina (stub, target: own; + = before)",
          "d", "±20", -20.0, 20.0, lambda s: s.carina_distance / s.diameter),
    Entry("next_turn", "side of the path's next turn: +1 left, −1 right, 0 none left", "–", "±1",
          -1.0, 1.0, lambda s: s.next_turn),
    Entry("next_diameter", "diameter of the path's next daughter (0 when none is left)", "d", "[0, 2]",
          0.0, 2.0, lambda s: s.next_diameter / s.diameter),
    Entry("bifurcations_left", "bifurcations left on the path ahead of the tip", "–", f"[0, {MAX_DEPTH}]",
          0.0, float(MAX_DEPTH), lambda s: s.bifurcations_left),
    Entry("next_bifurcation_distance", "distance along the path to its next bifurcation (0: none left)",
          "d", "[0, 30]", 0.0, 30.0, lambda s: s.next_distance / s.diameter),
    Entry("clearance", "local diameter / robot diameter", "–", "[0, 20]", 0.0, 20.0,
          lambda s: s.diameter / s.robot_diameter),
    Entry("on_path", "tip's segment: path / target / off-path stub (one-hot)",
          "–", "{0, 1}", 0.0, 1.0, lambda s: s.on_path),
    Entry("on_target", "tip's segment: path / target / off-path stub (one-hot)",
          "–", "{0, 1}", 0.0, 1.0, lambda s: s.on_target),
    Entry("off_path", "tip's segment: path / target / off-path stub (one-hot)",
          "–", "{0, 1}", 0.0, 1.0, lambda s: s.off_path),
)
# fmt: on
"""The tree observation entries, in order."""

TREE_OBSERVATION_NAMES = tuple(entry.name for entry in TREE_OBSERVATION)
TREE_INDEX = {name: i for i, name in enumerate(TREE_OBSERVATION_NAMES)}
"""Tree observation entry index by name."""

TREE_SEGMENT_ONE_HOT = ("on_path", "on_target", "off_path")
"""The entries of the tip's segment one-hot: a path segment before the target, the target, off the path."""


def bounds(robot: RobotParams) -> tuple[list[float], list[float]]:
    """(low, high) of every entry for ``robot``."""

    def resolve(bound) -> float:
        return float(bound(robot)) if callable(bound) else float(bound)

    return [resolve(e.low) for e in TREE_OBSERVATION], [resolve(e.high) for e in TREE_OBSERVATION]


def observe(state: TreeStepState, low: list[float], high: list[float]) -> np.ndarray:
    """The flat float32 observation of ``state``, every entry clamped to its bounds."""
    return np.array(
        [min(max(e.value(state), lo), hi) for e, lo, hi in zip(TREE_OBSERVATION, low, high, strict=True)],
        dtype=np.float32,
    )


def named(observation: np.ndarray) -> dict[str, float]:
    """The entries of a flat tree observation by name."""
    return dict(zip(TREE_OBSERVATION_NAMES, np.asarray(observation).tolist(), strict=True))


def markdown_table() -> str:
    """The observation table of the ``TreeEnv`` docstring: consecutive entries alike in meaning share a row."""
    rows, first = ["| idx | name | meaning | unit | range |", "|---|---|---|---|---|"], 0
    for (doc, unit, bounds_text), group in groupby(TREE_OBSERVATION, key=lambda e: (e.doc, e.unit, e.bounds)):
        names = [e.name for e in group]
        last = first + len(names) - 1
        idx = str(first) if first == last else f"{first}–{last}"
        name = f"{names[0]} … {names[-1]}" if len(names) > 3 else ", ".join(names)
        rows.append(f"| {idx} | {name} | {doc} | {unit} | {bounds_text} |")
        first = last + 1
    return "\n".join(rows)
