"""Reference policies: random, and a geometric heuristic that proves every lumen solvable.

Both are callables from an observation to an action, like every agent of the benchmark.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from mjlumen.lumen import SEGMENTS, wrap_angle
from mjlumen.observation import INDEX, length_unit
from mjlumen.task import LumenTask
from mjlumen.tree import Tree
from mjlumen.validation import Range

_BEND, _INSERTION = INDEX["bend"], INDEX["insertion"]
_BEND_MEASURED, _INSERTION_MEASURED = INDEX["bend_measured"], INDEX["insertion_measured"]


TREE_RECOVERIES = ("align", "cap", "cycle")
"""The heuristic's stall recoveries in a tree task (:class:`Heuristic`'s ``tree_recovery``)."""

TREE_STALL_RANGE = Range(0.0, 1.0)
"""Allowed ``tree_stall`` (a fraction of an advance step)."""


def is_start(observation: np.ndarray) -> bool:
    """Whether an observation is that of an episode's start state.

    An episode starts with the chain straight and at rest where its carriage was placed: commanded and
    measured bend exactly 0, measured insertion exactly the commanded one. After any step the chain has
    moved under MuJoCo's dynamics and settled only to within a speed tolerance: a hinge is bent, or the
    carriage lags its target (measured: of 2,661 steps of the heuristic and random policies in every
    registered env, the 259 that left the chain straight left the carriage at least 0.7 µm short).
    """
    return (
        observation[_BEND] == 0.0
        and observation[_BEND_MEASURED] == 0.0
        and observation[_INSERTION_MEASURED] == observation[_INSERTION]
    )


class RandomPolicy:
    """Uniformly random actions from the env's action space, seeded.

    Args:
        env: the environment (wrapped or not).
        seed: seed of the policy's own generator.
    """

    def __init__(self, env: gym.Env, seed: int | None = None) -> None:
        self.n_actions = int(env.action_space.n)
        self.rng = np.random.default_rng(seed)

    def __call__(self, observation: np.ndarray) -> int:
        return int(self.rng.integers(self.n_actions))


class Heuristic:
    """Pure pursuit along the target centerline with the paper's three actions.

    It looks ``lookahead`` target diameters ahead of the tip's projection along the path entrance → P →
    target daughter and steers the tip bend toward that point: ``desired bend = gain·α``, with α the
    angle between the heading of the chain behind the bending section and the line from the base of the
    bending section (estimated from the tip pose and the commanded bend) to the look-ahead point.
    It bends (CW/CCW) while the bend is more than ``hysteresis`` bend steps off, and advances otherwise.
    Because the look-ahead point swings into the target daughter before the tip reaches the carina, the
    heuristic sets the bend toward the target well ahead of the bifurcation, as the paper notes one must.

    Stall recovery: when an advance moves the tip less than a fifth of a step (the bent tip is hooked on
    a wall, typically the carina), the largest bend it allows drops by one step;
    every advance that makes progress raises it again by one step.
    In a tree task (``tree_recovery="align"``, the default) a stall instead turns the tip parallel to the
    airway at the tip (bend = airway tangent − heading of the chain behind the bending section) before the next
    advance: in the 1.2-1.4 mm airways of generations 9-10 the 1.0 mm chain jams with its tip tilted across the
    airway (about 30° in a 1.22 mm airway), where a lower bend cap (``"cap"``, the lumen's rule) only holds the
    tilt and stops it there. ``python -m train.tree_heuristic --depths 8 --recovery R --stall S``, 100 trees:
    ``cap`` 60% (S = 0.2), 69% (0.05), 72% (0.02), 29% (0, no recovery); ``align`` 99% (0.2 and 0.02);
    ``cycle`` (the cap back to the full bend when it reached 0) solved none of the 28 trees ``cap`` at 0.02
    fails (``--seeds``).

    It reads what the task exposes to a policy (:data:`~mjlumen.task.POLICY_VIEW`: the lumen geometry,
    which a learning agent does not see, the target, the robot, the action increments and the observation's
    units, to read the tip position in metres in either) and the observation; nothing of the front end.
    It keeps the previous tip position: call :meth:`reset` at every episode start, or let it notice a
    new episode by its start-state observation (:func:`is_start`).

    Args:
        env: the environment (wrapped or not) whose ``unwrapped.task`` it reads, or a
            :class:`~mjlumen.task.LumenTask` (anything with the attributes of ``POLICY_VIEW``).
        lookahead: look-ahead distance along the path, in target diameters.
        tree_lookahead: in a tree task (:class:`~mjlumen.tree_task.TreeTask`, whose policy view
            :data:`~mjlumen.tree_task.TREE_POLICY_VIEW` it reads instead of the lumen), the look-ahead distance
            along the planned path, in local diameters (of the airway the tip's projection lies in: a target
            diameter is too short in the root and too long near the target); results/tree_heuristic.md is
            measured with 1.
        gain: steering gain on α.
        hysteresis: dead band in bend steps.
        tree_stall: in a tree task, an advance that moves the tip less than this fraction of an advance step is a
            stall ([0, 1]; the lumen's rule uses 0.2).
        tree_recovery: in a tree task, what a stall does (:data:`TREE_RECOVERIES`): ``"align"`` turns the tip
            parallel to the airway, ``"cap"`` lowers the bend cap as in the lumen, ``"cycle"`` lowers it and
            restores the full bend once it reached 0.

    Raises:
        ValueError: ``tree_recovery`` not one of :data:`TREE_RECOVERIES`, or ``tree_stall`` outside [0, 1].
    """

    def __init__(
        self,
        env: gym.Env,
        lookahead: float = 2.0,
        gain: float = 1.5,
        hysteresis: float = 0.75,
        tree_lookahead: float = 1.0,
        tree_stall: float = 0.2,
        tree_recovery: str = "align",
    ) -> None:
        if tree_recovery not in TREE_RECOVERIES:
            raise ValueError(f"tree_recovery={tree_recovery!r}: must be one of {', '.join(TREE_RECOVERIES)}")
        self.task: LumenTask = env.unwrapped.task if hasattr(env, "unwrapped") else env
        self.lookahead = lookahead
        self.tree_lookahead = tree_lookahead
        self.tree_stall = float(TREE_STALL_RANGE.check("tree_stall", tree_stall))
        self.tree_recovery = tree_recovery
        self.gain = gain
        self.hysteresis = hysteresis
        self._path_tree: Tree | None = None
        self._path: tuple[int, ...] = ()
        self.reset()

    def _path_point(self, tree: Tree, path: tuple[int, ...], x: float, y: float, ahead_of: float | None) -> np.ndarray:
        """The look-ahead point [m]: ``ahead_of`` [m] (None: ``tree_lookahead`` local diameters) ahead of the tip's
        projection along the planned ``path`` of ``tree`` (on an off-path segment, from the end of the path segment
        it leaves): the Bifurcation envs' lumen is the depth-1 tree, its path the trunk and the target."""
        if self._path_tree is not tree or self._path != path:  # the path's start arc lengths, once per tree
            self._path_tree, self._path = tree, path
            self._path_start, start = {}, 0.0
            for seg in path:
                self._path_start[seg] = start
                start += tree.segments[seg].length
        proj = tree.project((x, y))
        segment = tree.segments[proj.segment]
        if proj.segment in self._path_start:
            s = self._path_start[proj.segment] + proj.arclength
        else:
            s = self._path_start[segment.parent] + tree.segments[segment.parent].length
        ahead = s + (self.tree_lookahead * segment.diameter if ahead_of is None else ahead_of)
        for seg in path:
            start, length = self._path_start[seg], tree.segments[seg].length
            if ahead <= start + length or seg == path[-1]:
                point, _ = tree.point_at(seg, min(max(ahead - start, 0.0), length))
                return point
        raise AssertionError("unreachable: the loop returns at the path's last segment")

    def reset(self) -> None:
        """Forget the previous step (call at every episode start)."""
        self._previous_tip: tuple[float, float] | None = None
        self._advanced = False
        self._bend_cap = self.task.robot.bend_limit

    def __call__(self, observation: np.ndarray) -> int:
        task = self.task
        robot, lumen, target = task.robot, getattr(task, "lumen", None), task.target
        x, y, cos_h, sin_h, bend = (float(v) for v in observation[:5])
        if lumen is None:  # a tree task: the observation's positions are in path lengths
            x, y = x * task.path_length, y * task.path_length
        elif task.observation_units != "si":  # lengths in target diameters: the tip in metres
            unit = length_unit(task.observation_units, 2.0 * lumen.half_width(target))
            x, y = x * unit, y * unit
        if self._previous_tip is None or is_start(observation):
            self.reset()  # first call, or a new episode began
        align = False
        if self._advanced:
            moved = math.hypot(x - self._previous_tip[0], y - self._previous_tip[1])
            if lumen is not None:  # the Bifurcation envs' rule
                if moved < 0.2 * task.advance_step:  # stalled: the bent tip is hooked on a wall
                    self._bend_cap = max(0.0, min(self._bend_cap, abs(bend)) - task.bend_step)
                else:
                    self._bend_cap = min(robot.bend_limit, self._bend_cap + task.bend_step)
            elif moved < self.tree_stall * task.advance_step:  # a tree task, stalled
                if self.tree_recovery == "align":
                    align = True
                elif self.tree_recovery == "cycle" and self._bend_cap == 0.0:
                    self._bend_cap = robot.bend_limit
                else:
                    self._bend_cap = max(0.0, min(self._bend_cap, abs(bend)) - task.bend_step)
            else:
                self._bend_cap = min(robot.bend_limit, self._bend_cap + task.bend_step)
        self._previous_tip = (x, y)

        if lumen is None:  # a tree task: tree_lookahead local diameters along the planned path
            point = self._path_point(task.tree, task.path, x, y, None)
        else:  # the lumen's tree: lookahead target diameters along entrance -> P -> target
            path = lumen.tree.path(SEGMENTS.index(target))
            point = self._path_point(lumen.tree, path, x, y, self.lookahead * 2.0 * lumen.half_width(target))
        # Aim from the base of the bending section, which bending does not move (aiming from the tip,
        # every bend would swing the tip and the angle to the look-ahead point, and the bend would chatter).
        base_heading = math.atan2(sin_h, cos_h) - bend
        section = robot.tip_section_length
        for j in range(robot.bend_joints, 0, -1):
            link_heading = base_heading + bend * j / robot.bend_joints
            x -= section * math.cos(link_heading)
            y -= section * math.sin(link_heading)
        alpha = math.atan2(point[1] - y, point[0] - x) - base_heading
        alpha = wrap_angle(alpha)
        cap = self._bend_cap
        error = max(-cap, min(cap, self.gain * alpha)) - bend
        if align:  # turn the tip parallel to the airway at the tip: tip heading = base heading + bend
            tangent = task.tree.project(self._previous_tip).tangent_angle
            error = max(-robot.bend_limit, min(robot.bend_limit, wrap_angle(tangent - base_heading))) - bend
        self._advanced = False
        if error > self.hysteresis * task.bend_step:
            return 1  # bend CCW
        if error < -self.hysteresis * task.bend_step:
            return 0  # bend CW
        self._advanced = True
        return 2  # advance
