"""The airway-tree navigation task: steer the chain along a planned path through up to 8 bifurcations.

:class:`TreeTask` is the tree's counterpart of :class:`mjlumen.task.LumenTask` over the same physics
(:class:`~mjlumen.physics.LumenPhysics`, a model from :func:`mjlumen.tree_model.compile_tree_model`): the same
actions and reward terms (it inherits them), with the episode's tree (:mod:`mjlumen.tree`), the planned path to
its target, the tree observation (:mod:`mjlumen.tree_observation`) and the tree's termination:

- success: the tip's projection lies on the target at or past the goal (``goal_past_carina`` target diameters
  past the target's carina: the target's cross-section there);
- failure: the tip commits to any off-path daughter (its projection lies on a stub ``commit_past_carina`` ×
  the stub's diameter past the stub's carina), or leaves the lumen (its centre more than half the local
  diameter outside every airway: through a wall);
- truncation (the front end's): :func:`step_limit`, scaled with the path length.

No Gymnasium here; the front end (:class:`mjlumen.tree_env.TreeEnv`) checks the arguments.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from mjlumen import tree_observation
from mjlumen.observation import RAY_ANGLES, RAY_RANGE
from mjlumen.physics import LumenPhysics
from mjlumen.robot import RobotParams
from mjlumen.task import LumenTask
from mjlumen.tree import GeneratedTree, TreeParams, generate
from mjlumen.tree.capsules import wall_runs
from mjlumen.tree.morphometry import WEIBEL_DIAMETER, length_to_diameter
from mjlumen.tree_model import PoolCapacityError, check_fits, compile_tree_model, slots_needed, write_tree
from mjlumen.tree_observation import TreeStepState

TRUNCATION_ADVANCES = 3.0
"""An episode is truncated after this many times the advances its path needs, plus ``TRUNCATION_SLACK``."""

TRUNCATION_SLACK = 20
"""Steps added to the truncation limit (for the bends)."""

ESCAPE_DIAMETERS = 0.5
"""The tip has left the lumen when its centre lies this many local diameters outside every airway."""

REACH_FRACTION = 0.85
"""A random tree is drawn again when its first carina lies farther from the entry axis than this fraction of the
robot's lateral reach (:func:`lateral_reach`): see :func:`reachable`."""


def lateral_reach(robot: RobotParams) -> float:
    """How far [m] the tip of a free, straight chain reaches sideways from its axis at the full bend: the bending
    section's links (headings k·bend_limit/bend_joints, k = 1 … bend_joints) projected across the axis
    (4.73 mm for :class:`~mjlumen.robot.TreeRobotParams`: three 2 mm links, 90°)."""
    n = robot.bend_joints
    return sum(robot.tip_section_length * math.sin(min(math.pi / 2, k * robot.bend_limit / n)) for k in range(1, n + 1))


def reachable(generated: GeneratedTree, robot: RobotParams) -> bool:
    """Whether the robot can turn into the path's first daughter: its carina lies within ``REACH_FRACTION`` ×
    :func:`lateral_reach` of the entry axis.

    The thin chain lies free along the entry axis in the wide root (8.3 mm at generation 2, the robot 1.0 mm)
    and touches no wall there, so its tip reaches only the bending section's lateral reach from that axis; a
    minor daughter leaving at Murray's 55-60° from a root that curves away has its mouth beyond it, and the tip
    slides past over the carina into the stub. Without the rule the heuristic fails 6 of 100 depth-1 trees and
    7 of 100 depth-2 trees (seeds 0-99), 5 and 6 of them among the 9 the rule redraws (``python -m
    train.tree_heuristic --all --depths 1 2``, results/tree_heuristic_all.md). Deeper airways are narrower
    than the reach, so the chain rides their walls and the rule is needed at the root only."""
    carina = generated.tree.junctions[0].carina
    return abs(carina[1]) <= REACH_FRACTION * lateral_reach(robot)


def drawable(generated: GeneratedTree, robot: RobotParams) -> bool:
    """Whether the random-tree envs keep a drawn tree: the robot fits every path airway (the asymmetry bound
    rarely narrows one below the clearance) and it is :func:`reachable`. Held-out trees (the benchmark's) are
    chosen by the same rule, so that they are trees the env could have drawn."""
    try:
        check_fits(generated.tree, generated.path, robot.diameter)
    except ValueError:
        return False
    return reachable(generated, robot)


CATHETER_DEPTH = 6
"""Most bifurcations the catheter navigates beyond the bronchoscope in the sheath design (:func:`sheath_park`)."""


def sheath_park(start_generation: int, depth: int, sheath_generation: int | None = None) -> int:
    """The Weibel generation of the airway the bronchoscope is parked in, the simulated tree's root, for a target
    ``depth`` bifurcations past ``start_generation``: ``sheath_generation`` if given, else the sheath design's
    rule ``max(start_generation, start_generation + depth - CATHETER_DEPTH)`` (the catheter navigates at most 6
    bifurcations: a depth-8 target of generation 10 from a scope parked in generation 4, a 4.5 mm airway that a
    3.5 mm robotic bronchoscope enters; depths 1-6 from the root as before)."""
    if sheath_generation is not None:
        return sheath_generation
    return max(start_generation, start_generation + depth - CATHETER_DEPTH)


def path_bound(root_generation: int, target_generation: int, goal_past_carina: float = 1.0) -> float:
    """An upper bound [m] of the path length L from the root (of ``root_generation``) to the goal in the target
    (of ``target_generation``) over the draws of ``TreeParams`` defaults: every path segment at its longest
    (Weibel's length/diameter ratio x (1 + length_jitter), at least min_length_diameters, times its diameter x
    (1 + diameter_jitter)), plus ``goal_past_carina`` + 2 target diameters for the target's carina and goal.
    ``tests/test_tree_env.py`` holds it above sampled draws and within 1.5 × their longest path."""
    p = TreeParams()
    grow = 1.0 + p.diameter_jitter
    path = sum(
        max(p.min_length_diameters, length_to_diameter(g) * (1.0 + p.length_jitter)) * WEIBEL_DIAMETER[g] * grow
        for g in range(root_generation, target_generation)
    )
    return path + (goal_past_carina + 2.0) * WEIBEL_DIAMETER[target_generation] * grow


TREE_POLICY_VIEW = ("tree", "path", "target", "path_length", "robot", "bend_step", "advance_step")
"""What a tree task exposes to a scripted policy besides the observation: the tree's geometry, the planned
path (segment indices from the root), the target segment, the path length L [m] (the observation's unit of
positions), the robot and the action increments."""


def step_limit(path_length: float, advance_step: float) -> int:
    """Steps before truncation: ``TRUNCATION_ADVANCES`` × path length [m] / advance step [m] + ``TRUNCATION_SLACK``
    (depth 4, the median path of 56 mm and 1 mm advances: 187 steps; the Bifurcation envs allow 150 steps for
    about 35 advances)."""
    return math.ceil(TRUNCATION_ADVANCES * path_length / advance_step) + TRUNCATION_SLACK


class TreeTask(LumenTask):
    """Steer the chain's tip along the planned path of an airway tree to the goal in its target.

    The arguments are :class:`~mjlumen.task.LumenTask`'s reward terms and increments, and:

    Args:
        robot: the chain.
        tree: the tree of every episode, or None for a new one every episode.
        depth: bifurcations to the target of a new tree (1-8).
        start_generation: Weibel generation of a new tree's root.
        pool_depth: the deepest tree the model's pool holds.
        bifurcations_cap: the ``bifurcations_left`` observation entry is min(bifurcations left, cap) (None:
            uncapped); ``info["bifurcations_left"]`` is never capped.
    """

    observation_names = tree_observation.TREE_OBSERVATION_NAMES
    """The names of the tree observation table."""

    def __init__(
        self,
        robot: RobotParams,
        tree: TreeParams | None = None,
        depth: int = 4,
        start_generation: int = 2,
        pool_depth: int = 8,
        bifurcations_cap: int | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(robot, None, **kwargs)
        self.fixed_tree = tree
        self.depth = depth
        self.start_generation = start_generation
        self.pool_depth = pool_depth
        self.bifurcations_cap = bifurcations_cap
        self.observation_low, self.observation_high = tree_observation.bounds(robot, bifurcations_cap)
        self.generated: GeneratedTree | None = None
        self._drawn: GeneratedTree | None = None  # the tree choose_tree drew last
        self.tree = None
        self.path: tuple[int, ...] = ()
        self.target = -1

    # -- the tree of an episode ------------------------------------------------------------------------
    def choose_tree(self, rng: np.random.Generator, options: dict[str, Any] | None = None) -> TreeParams:
        """The tree of the next episode: ``options["tree"]``, else the fixed one, else a new draw from ``rng``
        (seeds drawn until the robot fits the path's airways and the tree is :func:`reachable`).

        Raises:
            ValueError: ``options["tree"]`` is not a TreeParams, or deeper than the pool.
        """
        params = (options or {}).get("tree", self.fixed_tree)
        while params is None:  # a new tree, drawn again (a new seed from rng) until the robot can reach into it
            seed = int(rng.integers(2**63 - 1))
            params = TreeParams(start_generation=self.start_generation, depth=self.depth, seed=seed)
            self._drawn = generate(params)  # kept for load_tree
            if not drawable(self._drawn, self.robot):
                params = None
        if not isinstance(params, TreeParams):
            raise ValueError(f"options['tree']={params!r}: must be a TreeParams or None")
        if params.depth > self.pool_depth:
            raise ValueError(f"options['tree']: depth={params.depth} exceeds the model's pool_depth={self.pool_depth}")
        return params

    def load_tree(self, physics: LumenPhysics | None, params: TreeParams, settings) -> LumenPhysics:
        """Make ``params`` the tree of the task and of the physics (written into its model; a new physics when
        ``physics`` is None or the tree needs more wall slots than its pool); returns the physics."""
        if self.generated is not None and self.generated.params == params and physics is not None:
            return physics
        drawn = self._drawn
        generated = drawn if drawn is not None and drawn.params == params else generate(params)
        self._drawn = None
        tree, target = generated.tree, generated.target
        goal_arclength, goal = tree.goal(target, self.goal_past_carina)
        goal = (float(goal[0]), float(goal[1]))
        path_length = tree.centerline_distance(0, 0.0, target, goal_arclength)
        if not path_length < self.robot.length:
            raise ValueError(
                f"robot: length {1e3 * self.robot.length:.4g} mm (n_links={self.robot.n_links}) must exceed the "
                f"path to the goal of tree {params!r}, {1e3 * path_length:.4g} mm"
            )
        runs = wall_runs(tree)
        if physics is None:
            physics = _tree_physics(self.robot, settings, self.pool_depth)
        try:
            write_tree(physics.model, tree, generated.path, goal, runs)
        except PoolCapacityError:  # a tree with a wall longer than the default pool's
            physics = _tree_physics(self.robot, settings, self.pool_depth, slots_needed(runs))
            write_tree(physics.model, tree, generated.path, goal, runs)
        self.set_tree(generated, goal)
        return physics

    def set_tree(self, generated: GeneratedTree, goal: tuple[float, float]) -> None:
        """Make ``generated`` the task's tree: its path, goal, commitment points and scales."""
        tree, target, path = generated.tree, generated.target, generated.path
        self.generated, self.tree, self.target, self.path = generated, tree, target, path
        self.goal = goal
        self.goal_arclength, _ = tree.goal(target, self.goal_past_carina)
        self.path_length = tree.centerline_distance(0, 0.0, target, self.goal_arclength)
        self._on_path = set(path[:-1])
        self._path_index = {segment: k for k, segment in enumerate(path)}
        self._lengths = [s.length for s in tree.segments]
        self._half_widths = [s.half_width for s in tree.segments]
        # Per path segment before the target: its junction's path daughter, turn and carina arc length.
        self._next = {}
        for j in tree.junctions:
            if j.parent in self._on_path:
                daughter = path[self._path_index[j.parent] + 1]
                turn = 1.0 if daughter == j.left else -1.0
                self._next[j.parent] = (daughter, turn, tree.carina_arclength(daughter))
        self._commit = {
            s.index: tree.carina_arclength(s.index) + self.commit_past_carina * s.diameter
            for s in tree.segments
            if s.index not in self._path_index
        }
        self._own_carina = {
            s.index: tree.carina_arclength(s.index)
            for s in tree.segments
            if s.parent >= 0 and s.index not in self._on_path
        }
        self.target_diameter = tree.segments[target].diameter
        self.max_steps = step_limit(self.path_length, self.advance_step)

    def local_diameter(self, point: tuple[float, float]) -> float:
        """The airway's diameter [m] where ``point`` [m] projects (what a view of the tip zooms to)."""
        return 2.0 * self._half_widths[self.tree.project(point).segment]

    # -- measurements --------------------------------------------------------------------------------
    def measure(self, physics: LumenPhysics) -> TreeStepState:
        tip_x, tip_y, cos_h, sin_h = physics.tip_pose()
        proj = self.tree.project((tip_x, tip_y))
        segment, s = proj.segment, proj.arclength
        on_path = segment in self._on_path
        if on_path:
            daughter, turn, carina = self._next[segment]
            next_distance = max(0.0, self._lengths[segment] - s)
            carina_distance = next_distance + carina
            left = len(self.path) - 1 - self._path_index[segment]
            next_diameter = 2.0 * self._half_widths[daughter]
        else:
            turn, next_distance, left, next_diameter = 0.0, 0.0, 0, 0.0
            carina_distance = self._own_carina[segment] - s if segment in self._own_carina else 0.0
        peak_force, wall_energy = physics.wall_summary()
        return TreeStepState(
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
            segment=segment,
            arclength=s,
            lateral=proj.lateral,
            half_width=self._half_widths[segment],
            tangent_angle=proj.tangent_angle,
            goal_distance=self.tree.centerline_distance(segment, s, self.target, self.goal_arclength),
            carina_distance=carina_distance,
            next_distance=next_distance,
            next_turn=turn,
            next_diameter=next_diameter,
            bifurcations_left=left,
            on_path=on_path,
            on_target=segment == self.target,
            off_path=segment not in self._path_index,
            path_length=self.path_length,
            robot_diameter=self.robot.diameter,
            peak_wall_force=peak_force,
            energy_wall=wall_energy,
        )

    def observation(self, state: TreeStepState) -> np.ndarray:
        """The flat float32 observation (:data:`mjlumen.tree_observation.TREE_OBSERVATION`, clamped to the
        bounds: ``bifurcations_left`` to ``bifurcations_cap``)."""
        return tree_observation.observe(state, self.observation_low, self.observation_high)

    def termination(self, state: TreeStepState) -> tuple[bool, bool, bool]:
        """(success, wrong branch, escaped) of a state; any of them ends the episode."""
        success = state.on_target and state.arclength >= self.goal_arclength
        wrong = state.off_path and state.arclength >= self._commit[state.segment]
        escaped = abs(state.lateral) > state.half_width and not self.tree.contains(
            state.tip, margin=ESCAPE_DIAMETERS * state.diameter
        )
        return success, wrong, escaped

    def info(
        self,
        physics: LumenPhysics,
        state: TreeStepState,
        terms: dict[str, float] | None = None,
        substeps: int = 0,
        settled: bool = True,
    ) -> dict[str, Any]:
        """The info of a step (or the start state): :meth:`LumenTask.info`'s, and the path's SI values."""
        info = super().info(physics, state, terms, substeps, settled)
        success = info.pop("is_success")  # kept last, after the path's values
        return {
            **info,
            "path_length": self.path_length,
            "local_diameter": state.diameter,
            "next_bifurcation_distance": state.next_distance,
            "carina_distance": state.carina_distance,
            "bifurcations_left": state.bifurcations_left,
            "depth": len(self.path) - 1,
            "target": self.target,
            "is_success": success,
        }


def _tree_physics(robot: RobotParams, settings, depth: int, slots: int | None = None) -> LumenPhysics:
    """A physics of ``robot`` with an empty tree pool (``settings``: the front end's PhysicsSettings)."""
    extra = {} if slots is None else {"slots": slots}
    model = compile_tree_model(robot, settings.wall_stiffness, settings.timestep, depth, **extra)
    return LumenPhysics(model, mujoco.MjData(model), robot.n_links, settings.wall_stiffness)
