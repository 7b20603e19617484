"""Reference policies: random, and a geometric heuristic that proves every lumen solvable.

Both are callables from an observation to an action, like every agent of the benchmark.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from mjlumen.lumen import wrap_angle
from mjlumen.observation import INDEX, length_unit
from mjlumen.task import LumenTask

_BEND, _INSERTION = INDEX["bend"], INDEX["insertion"]
_BEND_MEASURED, _INSERTION_MEASURED = INDEX["bend_measured"], INDEX["insertion_measured"]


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
    """

    def __init__(
        self,
        env: gym.Env,
        lookahead: float = 2.0,
        gain: float = 1.5,
        hysteresis: float = 0.75,
        tree_lookahead: float = 1.0,
    ) -> None:
        self.task: LumenTask = env.unwrapped.task if hasattr(env, "unwrapped") else env
        self.lookahead = lookahead
        self.tree_lookahead = tree_lookahead
        self.gain = gain
        self.hysteresis = hysteresis
        self._path_tree = None
        self.reset()

    def _tree_point(self, x: float, y: float) -> np.ndarray:
        """The look-ahead point [m] of a tree task: ``tree_lookahead`` local diameters ahead of the tip's
        projection along the planned path (on an off-path stub, from the stub's junction)."""
        task = self.task
        tree, path = task.tree, task.path
        if self._path_tree is not tree:  # the path's start arc lengths, once per tree
            self._path_tree = tree
            self._path_start = {seg: tree.path_length(seg) - tree.segments[seg].length for seg in path}
        proj = tree.project((x, y))
        segment = tree.segments[proj.segment]
        if proj.segment in self._path_start:
            s = self._path_start[proj.segment] + proj.arclength
        else:
            s = tree.path_length(segment.parent)
        ahead = s + self.tree_lookahead * segment.diameter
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
        if self._advanced:
            moved = math.hypot(x - self._previous_tip[0], y - self._previous_tip[1])
            if moved < 0.2 * task.advance_step:  # stalled: the bent tip is hooked on a wall
                self._bend_cap = max(0.0, min(self._bend_cap, abs(bend)) - task.bend_step)
            else:
                self._bend_cap = min(robot.bend_limit, self._bend_cap + task.bend_step)
        self._previous_tip = (x, y)

        if lumen is None:  # a tree task: the look-ahead along the planned path
            point = self._tree_point(x, y)
        else:
            # The look-ahead point, measured from the tip's projection along entrance -> P -> target (the
            # other daughter counts as the trunk's end).
            proj = lumen.project(np.array([x, y]))
            trunk = lumen.segment_length("trunk")
            on_target = proj.segment == target
            s = proj.arclength if proj.segment == "trunk" else trunk + (proj.arclength if on_target else 0.0)
            ahead = s + self.lookahead * 2.0 * lumen.half_width(target)
            if ahead <= trunk:
                point, _ = lumen.point_at("trunk", ahead)
            else:
                point, _ = lumen.point_at(target, min(ahead - trunk, lumen.segment_length(target)))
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
        self._advanced = False
        if error > self.hysteresis * task.bend_step:
            return 1  # bend CCW
        if error < -self.hysteresis * task.bend_step:
            return 0  # bend CW
        self._advanced = True
        return 2  # advance
