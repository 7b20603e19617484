"""The lumen navigation task: what an episode is, independent of the front end that runs it.

:class:`LumenTask` is what dm_control calls a Task. It owns the episode: the lumen of each episode, the
start state, action → actuator targets (the bend and insertion bookkeeping), the observation (computed
from the one table of :mod:`mjlumen.observation`), the reward terms and the termination. Everything it
measures it reads from a :class:`~mjlumen.physics.LumenPhysics`; it draws random numbers only from the
generator the front end passes. Front ends (the Gymnasium :class:`~mjlumen.env.LumenEnv`; later a
dm_control environment or a batched env) are thin loops over a task and a physics:

    task.initialize_episode(physics, rng)            # reset
    task.before_step(action, physics); physics.settle(...); task.after_step(physics, substeps, settled)

No Gymnasium here. Arguments are trusted: the front end validates them (``mjlumen.env.ENV_RANGES``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mjlumen import observation
from mjlumen.lumen import DAUGHTERS, SEGMENTS, SETUPS, Lumen, LumenParams, sister
from mjlumen.observation import RAY_ANGLES, RAY_RANGE, StepState
from mjlumen.physics import LumenPhysics
from mjlumen.robot import RobotParams
from mjlumen.walls import WALL_RADIUS

ESCAPE_MARGIN = 2 * WALL_RADIUS
"""The tip has left the lumen when its centre lies this far [m] outside the wall line: through the wall
capsules (tunnelling). Closer, it is a wall deformation Δ = F/k2, which the wall-force term penalises."""

ACTIONS = {"paper": 3, "extended": 4}
"""Number of actions of each action set: bend CW, bend CCW, advance (paper), and retract (extended)."""

REWARD_TERMS = (
    "reward_progress",
    "reward_step",
    "reward_goal",
    "reward_wrong_branch",
    "reward_escape",
    "reward_wall_force",
)
"""The reward terms, each reported in ``info`` under its name; they sum to the reward."""

POLICY_VIEW = ("lumen", "target", "robot", "bend_step", "advance_step", "observation_units")
"""What a task exposes to a scripted policy besides the observation (the heuristic reads only these): the
current lumen's geometry, the target daughter, the robot, the action increments and the observation's units."""


class LumenTask:
    """Steer the chain's tip through a bifurcating lumen to a goal in the target daughter.

    The meaning of every argument, the actions, observation, rewards, start state and episode end are
    documented in :class:`mjlumen.env.LumenEnv`, the Gymnasium front end that takes the same arguments.

    Args:
        robot: the chain (its bend limit, length and bending section bound the actions and observation).
        lumen: the lumen of every episode, or None for a new one from :meth:`LumenParams.sample` each time.
        target: ``"branch"`` or ``"main"`` (:data:`mjlumen.lumen.DAUGHTERS`).
        actions: ``"paper"`` or ``"extended"``.
        bend_step: tip bend increment [rad]; advance_step: insertion increment [m].
        progress_weight [1/m], step_cost, goal_bonus, wrong_branch_penalty, escape_penalty,
        wall_force_weight [1/N], safe_wall_force [N]: the reward terms.
        goal_past_carina, commit_past_carina: goal and commitment distances past the carina [diameters].
        reset_noise_scale: spread of the starting insertion (fraction of ``advance_step``).
        observation_units: ``"si"`` or ``"diameters"`` (:data:`mjlumen.observation.UNITS`).
    """

    observation_names = observation.OBSERVATION_NAMES
    """The names of the observation table it computes (read by agents that bin entries by name)."""

    max_steps: int | None = None
    """Steps after which the front end truncates an episode (None: the front end's own limit, the registered
    Bifurcation ids' ``TimeLimit``); :class:`mjlumen.tree_task.TreeTask` sets it with each tree."""

    def __init__(
        self,
        robot: RobotParams,
        lumen: LumenParams | None = None,
        target: str = "branch",
        actions: str = "paper",
        bend_step: float = math.radians(15.0),
        advance_step: float = 0.002,
        progress_weight: float = 100.0,
        step_cost: float = 0.05,
        goal_bonus: float = 10.0,
        wrong_branch_penalty: float = 10.0,
        escape_penalty: float = 10.0,
        wall_force_weight: float = 10.0,
        safe_wall_force: float = 0.05,
        goal_past_carina: float = 1.0,
        commit_past_carina: float = 0.5,
        reset_noise_scale: float = 0.5,
        observation_units: str = "si",
    ) -> None:
        self.robot = robot
        self.fixed_lumen = lumen
        if target not in DAUGHTERS:
            raise ValueError(f"target={target!r}: must be {' or '.join(repr(d) for d in sorted(DAUGHTERS))}")
        self.target = target
        self.other = sister(target)
        self.path: tuple[int, ...] = ()  # segments of the lumen's tree from the entrance to the target, with the lumen
        self.action_mode = actions
        self.n_actions = ACTIONS[actions]
        self.bend_step = bend_step
        self.advance_step = advance_step
        self.progress_weight = progress_weight
        self.step_cost = step_cost
        self.goal_bonus = goal_bonus
        self.wrong_branch_penalty = wrong_branch_penalty
        self.escape_penalty = escape_penalty
        self.wall_force_weight = wall_force_weight
        self.safe_wall_force = safe_wall_force
        self.goal_past_carina = goal_past_carina
        self.commit_past_carina = commit_past_carina
        self.reset_noise_scale = reset_noise_scale
        self.observation_units = observation.check_units(observation_units)
        # The space's bounds, and the SI bounds every value is clamped to before it is divided (the same in SI).
        self.observation_low, self.observation_high = observation.bounds(robot, observation_units)
        self._clamp_low, self._clamp_high = observation.bounds(robot)
        self._divisors: list[float] | None = None  # None: SI; else per entry, set with the lumen
        self.lumen: Lumen | None = None
        # The commands, and the goal distance of the last observation (for the progress reward).
        self.bend = 0.0
        self.insertion = 0.0
        self._goal_distance = 0.0

    # -- the lumen of an episode ---------------------------------------------------------------------
    def choose_lumen(self, rng: np.random.Generator, options: dict[str, Any] | None = None) -> LumenParams:
        """The lumen of the next episode: ``options["lumen"]`` if given, else the fixed one, else a sample.

        Raises:
            ValueError: ``options["lumen"]`` is neither a :class:`LumenParams`, a setup name nor None.
        """
        params = (options or {}).get("lumen", self.fixed_lumen)
        if isinstance(params, str):
            if params not in SETUPS:
                raise ValueError(f"options['lumen']={params!r}: must be one of {sorted(SETUPS)} or a LumenParams")
            params = SETUPS[params]
        if params is None:
            params = LumenParams.sample(rng)
        if not isinstance(params, LumenParams):
            raise ValueError(f"options['lumen']={params!r}: must be a LumenParams or a setup name")
        return params

    def goal_point(self, lumen: Lumen) -> tuple[float, float]:
        """The goal [m] in ``lumen``: on the target centerline, ``goal_past_carina`` diameters past the carina."""
        _, goal = lumen.goal(self.target, self.goal_past_carina)
        return (goal[0], goal[1])

    def set_lumen(self, lumen: Lumen) -> None:
        """Make ``lumen`` the task's lumen: its path, goal, the commitment point and the carina distances (read
        from the lumen's tree: its path to the target, the target's junction and the segments' records)."""
        tree = lumen.tree
        self._target = SEGMENTS.index(self.target)
        self.path = tree.path(self._target)
        self._on_path = frozenset(self.path[:-1])
        self.goal_arclength, self.goal = lumen.goal(self.target, self.goal_past_carina)
        self.commit_arclength = lumen.carina_arclength(self.other) + self.commit_past_carina * 2 * lumen.half_width(
            self.other
        )
        # A daughter's own carina arc length (the root's: unused, 0), from the junctions' records.
        self._carina = [0.0] * len(tree.segments)
        for junction in tree.junctions:
            self._carina[junction.left], self._carina[junction.right] = junction.carina_arclength
        junction = tree.junction_at(self.path[-2])
        self.target_side = 1.0 if junction.left == self._target else -1.0  # the target leaves to the left
        self._half_widths = [s.half_width for s in tree.segments]
        # From a path segment before the target to the target's carina: what is left of that segment, the
        # lengths of the segments between, then the carina arc length (tree.centerline_distance's sum, its order).
        lengths = [s.length for s in tree.segments]
        self._path_between = {
            a: tuple(lengths[i] for i in self.path[k + 1 : -1]) for k, a in enumerate(self.path[:-1])
        }
        self._segment_lengths = lengths
        self.target_diameter = 2.0 * lumen.half_width(self.target)
        if self.observation_units != "si":
            self._divisors = observation.divisors(self.observation_units, self.target_diameter, self.robot)
        self.lumen = lumen

    def local_diameter(self, point: tuple[float, float]) -> float:
        """The lumen's diameter [m] where ``point`` [m] projects (the segment's; what a view of the tip zooms to)."""
        return 2.0 * self._half_widths[self.lumen.tree.project(point).segment]

    # -- the episode ---------------------------------------------------------------------------------
    def initialize_episode(self, physics: LumenPhysics, rng: np.random.Generator) -> StepState:
        """Start an episode on the current lumen: a straight chain with its tip just inside the entrance.

        The insertion depth is ``advance_step`` × (1 + ``reset_noise_scale`` × U(−0.5, 0.5)), from ``rng``.
        Returns the start state (its observation is :meth:`observation`).
        """
        noise = self.reset_noise_scale * (rng.uniform() - 0.5)
        self.insertion = self.advance_step * (1.0 + noise)
        self.bend = 0.0
        physics.reset(self.insertion, self.bend)
        state = self.measure(physics)
        self._goal_distance = state.goal_distance
        return state

    def before_step(self, action: int, physics: LumenPhysics) -> None:
        """Turn an action (an index of the action set, already checked) into the actuator targets."""
        if action == 0:
            self.bend = max(self.bend - self.bend_step, -self.robot.bend_limit)
        elif action == 1:
            self.bend = min(self.bend + self.bend_step, self.robot.bend_limit)
        elif action == 2:
            # From where the carriage is: a stalled chain does not wind up an ever larger target.
            # A carriage pushed back past its (soft) limit reads below 0: the target never goes below 0 + a step.
            reached = max(physics.measured_insertion(), 0.0)
            self.insertion = min(self.insertion, reached) + self.advance_step
            self.insertion = min(self.insertion, self.robot.length)
        else:  # 3, extended actions only
            self.insertion = max(self.insertion - self.advance_step, 0.0)
        physics.set_targets(self.insertion, self.bend)

    def after_step(
        self, physics: LumenPhysics, substeps: int, settled: bool
    ) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """(observation, reward, terminated, info) once the physics has settled after :meth:`before_step`."""
        state = self.measure(physics)
        success, wrong, escaped = self.termination(state)
        terms = self.reward_terms(state, success, wrong, escaped)
        self._goal_distance = state.goal_distance
        info = self.info(physics, state, terms, substeps, settled)
        info["is_success"] = success
        info["wrong_branch"] = wrong
        info["escaped"] = escaped
        return self.observation(state), sum(terms.values()), success or wrong or escaped, info

    # -- measurements --------------------------------------------------------------------------------
    def measure(self, physics: LumenPhysics) -> StepState:
        """Everything the observation, reward and termination need, from the physics and the lumen."""
        # The hot path of every step: plain floats where numpy's per-call overhead would dominate.
        tip_x, tip_y, cos_h, sin_h = physics.tip_pose()
        tree = self.lumen.tree
        proj = tree.project((tip_x, tip_y))
        index, s = proj.segment, proj.arclength
        on_path = index in self._on_path
        # Signed distance to the carina on the path (+ before it); from a daughter, to its own.
        if on_path:  # tree.centerline_distance(index, s, target, target's carina), summed as it sums
            carina_distance = self._segment_lengths[index] - s
            for length in self._path_between[index]:
                carina_distance += length
            carina_distance += self._carina[self._target]
        else:
            carina_distance = self._carina[index] - s
        peak_force, wall_energy = physics.wall_summary()
        return StepState(
            tip_x=tip_x,
            tip_y=tip_y,
            cos_h=cos_h,
            sin_h=sin_h,
            heading=math.atan2(sin_h, cos_h),
            bend=self.bend,
            insertion=self.insertion,
            bend_measured=physics.measured_bend(),
            insertion_measured=physics.measured_insertion(),
            goal_x=self.goal[0],
            goal_y=self.goal[1],
            rays=physics.rays(RAY_ANGLES, RAY_RANGE, cos_h, sin_h),
            segment=SEGMENTS[index],
            arclength=s,
            lateral=proj.lateral,
            half_width=self._half_widths[index],
            tangent_angle=proj.tangent_angle,
            goal_distance=tree.centerline_distance(index, s, self._target, self.goal_arclength),
            carina_distance=carina_distance,
            target=self.target,
            other=self.other,
            on_path=on_path,
            on_target=index == self._target,
            off_path=not on_path and index != self._target,
            target_side=self.target_side,
            target_diameter=self.target_diameter,
            peak_wall_force=peak_force,
            energy_wall=wall_energy,
        )

    def observation(self, state: StepState) -> np.ndarray:
        """The flat float32 observation (:data:`mjlumen.observation.OBSERVATION`, clamped to its SI bounds, in
        ``observation_units``)."""
        return observation.observe(state, self._clamp_low, self._clamp_high, self._divisors)

    def termination(self, state: StepState) -> tuple[bool, bool, bool]:
        """(success, wrong branch, escaped) of a state; any of them ends the episode."""
        success = state.segment == self.target and state.arclength >= self.goal_arclength
        wrong = state.segment == self.other and state.arclength >= self.commit_arclength
        # Inside its own segment's tube the tip is inside the lumen; only near a wall ask the full test.
        escaped = abs(state.lateral) > state.half_width and not self.lumen.contains(state.tip, margin=ESCAPE_MARGIN)
        return success, wrong, escaped

    def reward_terms(self, state: StepState, success: bool, wrong: bool, escaped: bool) -> dict[str, float]:
        """The reward terms (:data:`REWARD_TERMS`) of the step that led to ``state``; the reward is their sum."""
        return {
            "reward_progress": self.progress_weight * (self._goal_distance - state.goal_distance),
            "reward_step": -self.step_cost,
            "reward_goal": self.goal_bonus if success else 0.0,
            "reward_wrong_branch": -self.wrong_branch_penalty if wrong else 0.0,
            "reward_escape": -self.escape_penalty if escaped else 0.0,
            "reward_wall_force": -self.wall_force_weight * max(0.0, state.peak_wall_force - self.safe_wall_force),
        }

    def info(
        self,
        physics: LumenPhysics,
        state: StepState,
        terms: dict[str, float] | None = None,
        substeps: int = 0,
        settled: bool = True,
    ) -> dict[str, Any]:
        """The info of a step (or, without terms, of the start state): reward terms, mechanics, tip, goal."""
        joint = physics.joint_energy()
        wall = state.energy_wall
        return {
            **(terms or {}),
            "substeps": substeps,
            "settled": settled,
            "energy_joint": joint,
            "energy_wall": wall,
            "energy": joint + wall,
            "peak_wall_force": state.peak_wall_force,
            "tip_position": state.tip,
            "tip_heading": state.heading,
            "segment": state.segment,
            "goal_distance": state.goal_distance,
            "is_success": False,
        }
