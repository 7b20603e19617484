"""The Gymnasium front end of the airway-tree task: a thin adapter over :class:`~mjlumen.tree_task.TreeTask`
and :class:`~mjlumen.physics.LumenPhysics`, as :class:`mjlumen.env.LumenEnv` is for the Bifurcation task."""

from __future__ import annotations

import math
from typing import Any

from mjlumen.env import (
    _TASK_NUMBERS,
    ENV_RANGES,
    ChainEnv,
    PhysicsSettings,
    _from_task,
    check_numbers,
    overridden_robot,
)
from mjlumen.physics import MAX_SUBSTEPS, SETTLE_TOLERANCE, LumenPhysics
from mjlumen.robot import TREE_ROBOT_RANGES, RobotParams, sheathed_catheter
from mjlumen.task import ACTIONS
from mjlumen.tree import TreeParams
from mjlumen.tree.morphometry import WEIBEL_DIAMETER
from mjlumen.tree.params import MAX_DEPTH, TREE_RANGES
from mjlumen.tree_model import TREE_CLEARANCE_FACTOR
from mjlumen.tree_task import TreeTask, path_bound, sheath_park
from mjlumen.validation import Range

TREE_TIMESTEP = 0.0025
"""Default integration timestep [s] of the tree envs (at 5 ms the thin tip wedges at the sheath exit)."""

TREE_ENV_RANGES = {
    **ENV_RANGES,
    "n_links": TREE_ROBOT_RANGES["n_links"],
    "joint_stiffness": TREE_ROBOT_RANGES["joint_stiffness"],
    "depth": TREE_RANGES["depth"],
    "start_generation": TREE_RANGES["start_generation"],
    "pool_depth": TREE_RANGES["depth"],
    "sheath_generation": TREE_RANGES["start_generation"],
    "bifurcations_cap": Range(1, MAX_DEPTH, integer=True),
}
"""Allowed range of every numeric :class:`TreeEnv` argument (the rest as :data:`mjlumen.env.ENV_RANGES`)."""

def sheath_tree(depth: int, seed: int, start_generation: int = 2, sheath_generation: int | None = None) -> TreeParams:
    """The tree a :class:`TreeEnv` simulates for a target ``depth`` bifurcations past ``start_generation``: rooted
    where the bronchoscope is parked (:func:`~mjlumen.tree_task.sheath_park`), with the rest of the path's
    bifurcations, ``seed`` and the other ``TreeParams`` defaults."""
    park = sheath_park(start_generation, depth, sheath_generation)
    return TreeParams(start_generation=park, depth=start_generation + depth - park, seed=seed)


FIXED_TREES: dict[int, TreeParams] = {depth: sheath_tree(depth, seed=0) for depth in (2, 4, 6, 8)}
"""The trees of ``mjlumen/Tree-Depth<d>-v0``: :func:`sheath_tree` with seed 0: ``TreeParams`` defaults from
generation 2 at depths 2, 4, 6; at depth 8 the generation-10 target past a bronchoscope parked in generation 4
(``TreeParams(start_generation=4, depth=6, seed=0)``; until the sheath design it was ``TreeParams(depth=8,
seed=0)``). Each is :func:`~mjlumen.tree_task.reachable` (a test holds it)."""

RESET_OPTIONS = ("tree",)
"""Keys that ``reset(options=...)`` understands."""


class TreeEnv(ChainEnv):
    """Steer a thin hinged chain along the planned path of a planar airway tree to a target up to 8
    bifurcations deep.

    The target lies ``depth`` bifurcations past ``start_generation`` (generation start + depth). The tree
    (:mod:`mjlumen.tree`) is the planned path to it from the airway where the bronchoscope is parked, every
    off-path daughter a closed stub; its walls are written into one compiled model whose wall pool holds trees
    up to ``pool_depth`` (:mod:`mjlumen.tree_model`), with the Bifurcation envs' calibrated wall compliance k2
    [N/m]. Physics, actions and reward terms are the Bifurcation envs' (:class:`mjlumen.env.LumenEnv`), at a
    2.5 ms timestep.

    ## The sheath design (the default)
    As robotic bronchoscopy works (Intuitive Ion, Auris Monarch: a 3.5-4.2 mm scope driven to a generation 3-5
    airway, a thin tool extended through its working channel beyond it), the robot is the free part of a
    1.0 mm catheter leaving a bronchoscope parked in the tree's root airway: the root is generation
    ``sheath_generation`` (default :func:`~mjlumen.tree_task.sheath_park`: the catheter navigates at most
    ``CATHETER_DEPTH`` = 6 bifurcations, so depths 1-6 start at ``start_generation`` as before, depth 7 at
    generation 3 and depth 8 at generation 4, a 4.5 mm airway), and the simulated chain
    (:func:`~mjlumen.robot.sheathed_catheter`) is only as long as the longest path beyond the scope
    (:func:`~mjlumen.tree_task.path_bound`): 15 distal links of 2 mm, then 5 mm links (depth 2: 20 links,
    depth 4: 25, depth 6: 29, depth 7 and 8: 25 (80 mm), against the full-length design's 60 links). A substep
    costs about links^1.6. What it costs: at depths 7-8 the catheter makes only the last 6 turns (the scope's
    first ones are not the agent's), and the 5 mm links are 2.3x stiffer in bending than 2.2 mm ones. The
    full-length design (issue 12's prototype: the 60-link :class:`~mjlumen.robot.TreeRobotParams` from
    generation 2 at every depth) is ``sheath_generation=start_generation, robot=TreeRobotParams()``.

    ## Action space
    ``Discrete(3)`` (``actions="paper"``) or ``Discrete(4)`` (``"extended"``): 0 bend CW (tip bend −=
    ``bend_step``), 1 bend CCW, 2 advance (insertion = min(target, reached) + ``advance_step``), 3 retract.

    ## Observation space
    ``Box(27,)`` float32, one layout for every depth (:data:`mjlumen.tree_observation.TREE_OBSERVATION`, a test
    holds this table to it). Lengths are dimensionless: ``L`` is the path length (the centerline distance from
    the entrance to the goal), ``d`` the local diameter (of the airway the tip's projection lies in); their SI
    values, and every length below in metres, are in ``info``. ``bifurcations_cap`` (the v1 ids: 2) caps
    ``bifurcations_left`` at that value, its upper bound with it ("0, 1, or 2 and more left"), so that trees
    deeper than the training trees read as the training trees do near their target; ``info["bifurcations_left"]``
    stays uncapped.

    | idx | name | meaning | unit | range |
    |---|---|---|---|---|
    | 0–1 | tip_x, tip_y | tip position, entry frame | L | ±2 |
    | 2–3 | tip_heading_cos, tip_heading_sin | tip heading (entry frame) | – | ±1 |
    | 4 | bend | commanded tip bend | rad | ±bend_limit |
    | 5 | insertion | commanded insertion depth | L | [0, 4] |
    | 6 | bend_measured | actual tip bend (sum of the bending-section hinges) | rad | ±bend_joints·joint_range |
    | 7 | insertion_measured | actual insertion depth (carriage position) | L | [0, 4] |
    | 8–9 | goal_forward, goal_left | goal relative to the tip, tip frame | L | ±2 |
    | 10–14 | ray_0 … ray_4 | wall distance from the tip at −90°, −45°, 0°, 45°, 90° of the heading | d | [0, 5] |
    | 15 | goal_distance | distance along the centerlines from the tip to the goal | L | [0, 2] |
    | 16 | lateral_offset | tip offset from the centerline / half the airway width (+ = left) | – | ±2 |
    | 17 | heading_error | tip heading − centerline tangent | rad | ±π |
    | 18 | carina_distance | distance along the path to its next carina (stub, target: own; + = before) | d | ±20 |
    | 19 | next_turn | side of the path's next turn: +1 left, −1 right, 0 none left | – | ±1 |
    | 20 | next_diameter | diameter of the path's next daughter (0 when none is left) | d | [0, 2] |
    | 21 | bifurcations_left | bifurcations left on the path ahead of the tip | – | [0, 8] |
    | 22 | next_bifurcation_distance | distance along the path to its next bifurcation (0: none left) | d | [0, 30] |
    | 23 | clearance | local diameter / robot diameter | – | [0, 20] |
    | 24–26 | on_path, on_target, off_path | tip's segment: path / target / off-path stub (one-hot) | – | {0, 1} |

    ## Rewards
    The sum of ``reward_progress`` (``progress_weight`` × decrease of the centerline distance to the goal
    along the path [1/m × m]), ``reward_step`` (−``step_cost``), ``reward_goal`` (+``goal_bonus``),
    ``reward_wrong_branch`` (−``wrong_branch_penalty`` when the tip commits to any off-path daughter),
    ``reward_escape`` (−``escape_penalty``) and ``reward_wall_force`` (−``wall_force_weight`` × max(0, peak
    wall force − ``safe_wall_force``)); each is in ``info`` under its name. In the distal airways of the depth-8
    tree the chain presses on the walls at rest (the heuristic's last four airways: 83-272 mN mean peak force per
    step), so with the default ``wall_force_weight`` reaching the goal returns less than stopping short after
    two or three bifurcations, and the learners stop there; ``wall_force_weight=1`` makes the goal worth the most
    (``python -m train.study_deep_trees``, results/study_deep_trees.md): the v1 ids have ``wall_force_weight=1``.

    ## Starting state
    A straight chain in the sheath with its tip just inside the root airway: insertion ``advance_step`` ×
    (1 + ``reset_noise_scale`` × U(−0.5, 0.5)). With ``tree=None`` every reset draws a new tree from the
    sheath's generation to the target (:func:`sheath_tree`; its seed from ``np_random``, drawn again until
    the robot can reach into the first daughter: :func:`mjlumen.tree_task.reachable`: 9 of 100 seeds from
    generation 2, none from 4);
    ``reset(options={"tree": TreeParams(...)})`` overrides the tree for that episode (taken as it is).

    ## Episode end
    - Success: the tip's projection lies on the target at or past the goal, ``goal_past_carina`` target
      diameters past the target's carina (the green marker; ``info["is_success"]``).
    - Failure: the tip commits to an off-path daughter (its projection lies ``commit_past_carina`` × that
      daughter's diameter past its carina; ``info["wrong_branch"]``) or leaves the lumen (its centre half a
      local diameter outside every airway; ``info["escaped"]``).
    - Truncation: after :func:`mjlumen.tree_task.step_limit` steps, 3 × the path length / ``advance_step`` +
      20 (``info["max_steps"]``): the env truncates itself, so the registered ids have no ``TimeLimit``.

    ## Arguments
    - ``tree``: ``TreeParams`` (a fixed tree) or ``None`` (a new tree every reset).
    - ``depth`` (1-8, default 4), ``start_generation`` (0-8, default 2): the new trees' target, ``depth``
      bifurcations past ``start_generation`` (ignored with a fixed tree, which has its own).
    - ``sheath_generation`` (None or ``start_generation`` to start + depth - 1): the generation the bronchoscope
      is parked in, the new trees' root (``TreeParams(start_generation=sheath_generation, depth=start + depth -
      sheath_generation)``); None: :func:`~mjlumen.tree_task.sheath_park`.
    - ``pool_depth`` (1-8, default 8): the deepest tree the model's pool holds; trees deeper are refused.
    - ``bifurcations_cap`` (None or 1-8, default None: uncapped): the observation's ``bifurcations_left`` is
      min(bifurcations left, cap), its bound the cap.
    - ``robot``: ``RobotParams`` (default :func:`~mjlumen.robot.sheathed_catheter` of
      :func:`~mjlumen.tree_task.path_bound` from the root to the target: the fixed tree's or the new trees');
      ``n_links`` (15-80) and ``joint_stiffness`` (1e-3-0.025 N·m/rad) override its fields. A tree whose path
      to the goal is longer than the robot is refused at reset.
    - ``timestep`` [s] (default 2.5 ms), ``wall_stiffness`` k2 [N/m], ``settle_tolerance``, ``max_substeps``,
      ``actions``, ``bend_step`` [rad] (default 15°), ``advance_step`` [m] (default 1 mm), the reward weights,
      ``goal_past_carina``, ``commit_past_carina``, ``reset_noise_scale``, ``render_mode``, ``width``,
      ``height``: as :class:`mjlumen.env.LumenEnv`.
    - ``camera_name``: the view (:data:`mjlumen.render.CAMERAS`), as :class:`mjlumen.env.LumenEnv`: ``"top"``
      the whole tree (default; the camera is framed to each tree's bounds), ``"tip"`` a top-down view that
      follows the tip, :data:`~mjlumen.render.TIP_VIEW_DIAMETERS` diameters high of the airway the tip is in
      (it zooms in generation by generation), ``"top+tip"`` the two side by side, ``"oblique"``.

    Numeric arguments outside :data:`TREE_ENV_RANGES` raise ValueError (TypeError for non-numbers), naming the
    argument, its value and the range.

    ## Version history
    - v0: first release (issue 12); the sheath design became the default in the same release (before it: the
      60-link robot from generation 2 at every depth, and ``Tree-Depth8-v0``'s tree ``TreeParams(depth=8,
      seed=0)``), and so did the catheter's faster hinges (armature 1.75e-7 kg·m², damping 7e-5 N·m·s/rad;
      before: 7e-7, 1.4e-4; the same statics, about a fifth fewer substeps a step).
    - v1 (``mjlumen/Tree-v1``, ``Tree-Depth{2,4,6,8}-v1``; the v0 ids unchanged): ``wall_force_weight=1``
      (v0: 10 /N) and ``bifurcations_cap=2`` (v0: None); physics, actions, trees, terminations and ``info``
      (but ``reward_wall_force`` and the reward) are v0's. Why (results/study_deep_trees.md, written by
      ``python -m train.study_deep_trees --levers baseline,wall1,ppo_wall1,ppo_wall1_g99,t_baseline,t_clip,t8_wall1
      --seeds 2 --out results/study_deep_trees.md``): at 10 /N the chain's rest force on the
      distal walls of the depth-8 tree (83-272 mN peak per step against ``safe_wall_force`` 50 mN) costs a
      successful episode about 29, more than the goal bonus (10) and the progress (5.6), and DQN stops short
      (0% of 2 seeds on ``Tree-Depth8-v0``); at 1 /N it reaches the goal (100%, 2 of 2 seeds). Trained on
      depth-4 trees, ``bifurcations_left`` reads 5-6 at depth 8, values depth-4 training never shows;
      clipped to at most 2 DQN's held-out success rose from 72% / 83% to 94% / 85% at depth 4 and from
      18% / 22% to 26% / 33% at depth 8 (seeds 0 / 1).
    """

    reset_options = RESET_OPTIONS

    def __init__(
        self,
        tree: TreeParams | None = None,
        depth: int = 4,
        start_generation: int = 2,
        sheath_generation: int | None = None,
        pool_depth: int = 8,
        bifurcations_cap: int | None = None,
        robot: RobotParams | None = None,
        n_links: int | None = None,
        joint_stiffness: float | None = None,
        wall_stiffness: float = 1000.0,
        actions: str = "paper",
        bend_step: float = math.radians(15.0),
        advance_step: float = 0.001,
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
        timestep: float | None = TREE_TIMESTEP,
        settle_tolerance: float = SETTLE_TOLERANCE,
        max_substeps: int = MAX_SUBSTEPS,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str = "top",
    ) -> None:
        self._check_view(render_mode, camera_name)
        if tree is not None and not isinstance(tree, TreeParams):
            raise ValueError(f"tree={tree!r}: must be a TreeParams or None, not {type(tree).__name__}")
        if actions not in ACTIONS:
            raise ValueError(f"actions={actions!r}: must be 'paper' or 'extended'")
        if robot is not None and not isinstance(robot, RobotParams):
            raise ValueError(f"robot={robot!r}: must be a RobotParams or None, not {type(robot).__name__}")
        ranges = TREE_ENV_RANGES
        start = ranges["start_generation"].check("start_generation", start_generation)
        cap = bifurcations_cap
        if cap is not None:
            cap = ranges["bifurcations_cap"].check("bifurcations_cap", cap)
        depth_ = ranges["depth"].check("depth", depth)
        if tree is not None:
            park, target = tree.start_generation, tree.target_generation
        else:
            target = start + depth_
            if sheath_generation is not None:
                ranges["sheath_generation"].check("sheath_generation", sheath_generation)
                if not start <= sheath_generation < target:
                    raise ValueError(
                        f"sheath_generation={sheath_generation!r}: must be an integer in [{start}, {target - 1}] "
                        f"(start_generation to the target's generation {target} - 1: the catheter navigates at "
                        "least one bifurcation)"
                    )
            park = sheath_park(start, depth_, sheath_generation)
        if robot is None:
            goal = ranges["goal_past_carina"].check("goal_past_carina", goal_past_carina)
            robot = sheathed_catheter(path_bound(park, target, goal))
        robot = overridden_robot(robot, ranges, n_links, joint_stiffness)
        numbers = {
            "depth": depth,
            "start_generation": start_generation,
            "pool_depth": pool_depth,
            "wall_stiffness": wall_stiffness,
            "bend_step": bend_step,
            "advance_step": advance_step,
            "progress_weight": progress_weight,
            "step_cost": step_cost,
            "goal_bonus": goal_bonus,
            "wrong_branch_penalty": wrong_branch_penalty,
            "escape_penalty": escape_penalty,
            "wall_force_weight": wall_force_weight,
            "safe_wall_force": safe_wall_force,
            "goal_past_carina": goal_past_carina,
            "commit_past_carina": commit_past_carina,
            "reset_noise_scale": reset_noise_scale,
            "settle_tolerance": settle_tolerance,
            "max_substeps": max_substeps,
            "width": width,
            "height": height,
        }
        checked = check_numbers(ranges, robot, numbers, timestep)
        if tree is None and target - park > checked["pool_depth"]:
            raise ValueError(
                f"depth={depth!r}: must be at most pool_depth={pool_depth!r} (here: the {target - park} bifurcations "
                f"past the bronchoscope in generation {park})"
            )
        if tree is None:
            target = checked["start_generation"] + checked["depth"]
            narrowest = WEIBEL_DIAMETER[target] * (1.0 - TreeParams().diameter_jitter)
            if not narrowest > TREE_CLEARANCE_FACTOR * robot.diameter:
                raise ValueError(
                    f"start_generation={start_generation!r}, depth={depth!r}: the target's generation {target} "
                    f"airways (Weibel's {1e3 * WEIBEL_DIAMETER[target]:.3g} mm, from {1e3 * narrowest:.3g} mm) must "
                    f"be wider than {TREE_CLEARANCE_FACTOR:g} x robot_diameter = "
                    f"{1e3 * TREE_CLEARANCE_FACTOR * robot.diameter:.3g} mm"
                )
        if tree is not None and tree.depth > checked["pool_depth"]:
            raise ValueError(f"tree: depth={tree.depth} must be at most pool_depth={pool_depth!r}")
        self.sheath_generation = park
        """Weibel generation of the airway the bronchoscope is parked in: the simulated tree's root."""
        self.task = TreeTask(
            robot,
            tree,
            depth=target - park,
            start_generation=park,
            pool_depth=checked["pool_depth"],
            bifurcations_cap=cap,
            actions=actions,
            **{name: checked[name] for name in _TASK_NUMBERS},
        )
        self.settings = PhysicsSettings.of(checked)
        self._init_loop(render_mode, checked["width"], checked["height"], camera_name)

    # What the v1 ids change, readable on the env (held by the task).
    wall_force_weight = _from_task("wall_force_weight")
    bifurcations_cap = _from_task("bifurcations_cap")

    @property
    def robot(self) -> RobotParams:
        return self.task.robot

    @property
    def tree(self):
        """The current tree's geometry (:class:`mjlumen.tree.Tree`; None before the first reset)."""
        return self.task.tree

    def _load_episode(self, options: dict[str, Any] | None) -> LumenPhysics:
        return self.task.load_tree(self.physics, self.task.choose_tree(self.np_random, options), self.settings)
