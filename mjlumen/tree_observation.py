"""The observation of the airway-tree task, declared once: every entry's name, bounds, unit, meaning and value.

One fixed-size layout for every depth (so one policy can be trained across depths): what the Bifurcation envs
observe (:mod:`mjlumen.observation`), with the planned path seen from the tip in place of the one carina, and
every length dimensionless, in one of two documented units so that each entry spreads over order 1:

- ``L``, the path length: the centerline distance [m] from the entrance to the goal (positions, insertion,
  the goal's offset and distance);
- ``d``, the local diameter [m]: the diameter of the airway the tip's projection lies in (rangefinder
  distances, distances to the next bifurcation and carina, the next daughter's diameter).

The SI values are in the step's ``info`` (:meth:`mjlumen.tree_task.TreeTask.info`). No MuJoCo, no Gymnasium.
What is the same as the Bifurcation observation is its code: the measured state (:class:`TreeStepState` extends
:class:`~mjlumen.observation.ChainState`), the entries that mean the same (the heading, bends, heading error),
the goal offsets and rays (divided here by L and d) and the table functions (bounds, clamping, the docstring
table) of :mod:`mjlumen.observation`, over :data:`TREE_OBSERVATION`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjlumen import observation
from mjlumen.observation import INDEX, OBSERVATION, ChainState, Entry, goal_forward, goal_left, ray_entries
from mjlumen.robot import RobotParams
from mjlumen.tree.params import MAX_DEPTH

RAY_CUTOFF = 5.0
"""Rangefinder cut-off, in local diameters (the rays are cast to :data:`mjlumen.observation.RAY_RANGE` [m])."""


@dataclass(slots=True)
class TreeStepState(ChainState):
    """What the tree task measured after a step (or a reset): the :class:`~mjlumen.observation.ChainState`
    (positions in the entry frame [m], angles [rad], the airway quantities those of the tip's projection onto
    the centerlines; ``carina_distance`` [m] to the next carina on the path, on a stub or the target to its own
    carina, negative past it), the tip's segment by index, the planned path ahead and the scales."""

    segment: int
    next_distance: float
    """Centerline distance [m] to the next bifurcation node on the path (0 when none is left)."""
    next_turn: float
    """+1 the path turns left there, −1 right, 0 none left."""
    next_diameter: float
    """Diameter [m] of the path's daughter there (0 when none is left)."""
    bifurcations_left: int
    path_length: float
    """L [m]."""
    robot_diameter: float

    @property
    def diameter(self) -> float:
        """The local diameter d [m]."""
        return 2.0 * self.half_width


def _lumen_entries(*names: str) -> tuple[Entry, ...]:
    """The Bifurcation observation's entries of these names: the same in the tree's (angles and the bend)."""
    return tuple(OBSERVATION[INDEX[name]] for name in names)


# fmt: off
TREE_OBSERVATION: tuple[Entry, ...] = (
    Entry("tip_x", "tip position, entry frame", "L", "±2", -2.0, 2.0, lambda s: s.tip_x / s.path_length),
    Entry("tip_y", "tip position, entry frame", "L", "±2", -2.0, 2.0, lambda s: s.tip_y / s.path_length),
    *_lumen_entries("tip_heading_cos", "tip_heading_sin", "bend"),
    Entry("insertion", "commanded insertion depth", "L", "[0, 4]", 0.0, 4.0, lambda s: s.insertion / s.path_length),
    *_lumen_entries("bend_measured"),
    Entry("insertion_measured", "actual insertion depth (carriage position)", "L", "[0, 4]", 0.0, 4.0,
          lambda s: s.insertion_measured / s.path_length),
    Entry("goal_forward", "goal relative to the tip, tip frame", "L", "±2", -2.0, 2.0,
          lambda s: goal_forward(s) / s.path_length),
    Entry("goal_left", "goal relative to the tip, tip frame", "L", "±2", -2.0, 2.0,
          lambda s: goal_left(s) / s.path_length),
    *ray_entries("d", "[0, 5]", RAY_CUTOFF, per=lambda s: s.diameter),
    Entry("goal_distance", "distance along the centerlines from the tip to the goal", "L", "[0, 2]",
          0.0, 2.0, lambda s: s.goal_distance / s.path_length),
    Entry("lateral_offset", "tip offset from the centerline / half the airway width (+ = left)", "–", "±2",
          -2.0, 2.0, lambda s: s.lateral / s.half_width),
    *_lumen_entries("heading_error"),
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


def bounds(robot: RobotParams, bifurcations_cap: int | None = None) -> tuple[list[float], list[float]]:
    """(low, high) of every entry for ``robot``; with ``bifurcations_cap`` the ``bifurcations_left`` entry's
    upper bound is that cap instead of :data:`~mjlumen.tree.params.MAX_DEPTH`, so :func:`observe` clamps it to
    min(bifurcations left, cap) (``Tree-*-v1``: 2, "0, 1, or 2 and more left"; None: uncapped, v0)."""
    low, high = observation.bounds(robot, table=TREE_OBSERVATION)
    if bifurcations_cap is not None:
        high[TREE_INDEX["bifurcations_left"]] = float(bifurcations_cap)
    return low, high


def observe(state: TreeStepState, low: list[float], high: list[float]) -> np.ndarray:
    """The flat float32 observation of ``state``, every entry clamped to its bounds."""
    return observation.observe(state, low, high, table=TREE_OBSERVATION)


def named(obs: np.ndarray) -> dict[str, float]:
    """The entries of a flat tree observation by name."""
    return observation.named(obs, TREE_OBSERVATION_NAMES)


def markdown_table() -> str:
    """The observation table of the ``TreeEnv`` docstring: consecutive entries alike in meaning share a row."""
    return observation.markdown_table(table=TREE_OBSERVATION)
