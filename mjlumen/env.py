"""The Gymnasium environment: steer a flexible chain through a bifurcating lumen to a goal."""

from __future__ import annotations

import math
import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from mjlumen.lumen import MAX_GOAL_PAST_CARINA, SETUPS, Lumen, LumenParams, wrap_angle
from mjlumen.mechanics import MAX_SUBSTEPS, SETTLE_TOLERANCE, Mechanics, SimulationUnstableError
from mjlumen.model import TIMESTEP_RANGE, WALL_GROUPS, WALL_RADIUS, WALL_STIFFNESS_RANGE, build_model
from mjlumen.observation import RAY_ANGLES
from mjlumen.robot import ROBOT_RANGES, RobotParams
from mjlumen.validation import Range

RAY_RANGE = 0.03
"""Rangefinder cut-off [m]; farther walls read as this value."""

ESCAPE_MARGIN = 2 * WALL_RADIUS
"""The tip has left the lumen when its centre lies this far [m] outside the wall line: through the wall
capsules (tunnelling). Closer, it is a wall deformation Δ = F/k2, which the wall-force term penalises."""

POSITION_BOUND = 0.25
"""Bound of positions in the observation [m]."""

_SEGMENT_OTHER = {"branch": "main", "main": "branch"}

MAX_REWARD_WEIGHT = 1e9
"""Largest reward weight or bonus: every reward term, and their sum, stays finite."""

ENV_RANGES: dict[str, Range] = {
    "n_links": ROBOT_RANGES["n_links"],
    "joint_stiffness": ROBOT_RANGES["joint_stiffness"],
    "wall_stiffness": WALL_STIFFNESS_RANGE,
    "timestep": TIMESTEP_RANGE,
    "bend_step": Range(1e-3, "bend_limit", "rad"),
    "advance_step": Range(1e-5, "link_length", "m"),
    "progress_weight": Range(0.0, MAX_REWARD_WEIGHT, "1/m"),
    "step_cost": Range(0.0, MAX_REWARD_WEIGHT),
    "goal_bonus": Range(0.0, MAX_REWARD_WEIGHT),
    "wrong_branch_penalty": Range(0.0, MAX_REWARD_WEIGHT),
    "escape_penalty": Range(0.0, MAX_REWARD_WEIGHT),
    "wall_force_weight": Range(0.0, MAX_REWARD_WEIGHT, "1/N"),
    "safe_wall_force": Range(0.0, MAX_REWARD_WEIGHT, "N"),
    "goal_past_carina": Range(0.0, MAX_GOAL_PAST_CARINA, "diameters"),
    "commit_past_carina": Range(0.0, MAX_GOAL_PAST_CARINA, "diameters"),
    "reset_noise_scale": Range(0.0, 1.0),
    "settle_tolerance": Range(1e-8, 10.0, "rad/s"),
    "max_substeps": Range(2, 5000, integer=True),  # 5000 substeps of 60 links pressed on walls: about 0.8 s
    "width": Range(16, 1280, "px", integer=True),  # the model's offscreen buffer
    "height": Range(16, 1280, "px", integer=True),
}
"""Allowed range of every numeric :class:`LumenEnv` argument, the one place these bounds are declared
(``n_links``, ``joint_stiffness``, ``wall_stiffness`` and ``timestep`` are those of :data:`ROBOT_RANGES` and
:mod:`mjlumen.model`); a string upper bound names the :class:`RobotParams` field that bounds it. ``None``
(the default) is also allowed for ``n_links``, ``joint_stiffness`` and ``timestep``."""

RESET_OPTIONS = ("lumen",)
"""Keys that ``reset(options=...)`` understands."""


def _action_index(action: object, space: spaces.Discrete) -> int:
    """The integer in ``space`` that ``action`` is, or raise naming the action and the space.

    Integers as :meth:`gymnasium.spaces.Discrete.contains` takes them: Python and numpy integers, 0-d and
    shape-(1,) integer arrays; not bools, floats or strings, which would otherwise be cast silently.
    """
    if type(action) is int:  # the common case, first
        index = action
    elif isinstance(action, np.integer):
        index = int(action)
    elif isinstance(action, np.ndarray) and action.shape in ((), (1,)) and np.issubdtype(action.dtype, np.integer):
        index = int(action.reshape(()))
    elif isinstance(action, int) and not isinstance(action, bool):  # an int subclass (e.g. IntEnum)
        index = int(action)
    else:
        kind = type(action).__name__
        raise TypeError(f"action={action!r}: must be an integer of the action space {space}, not {kind}")
    if not 0 <= index < space.n:
        raise ValueError(f"action={action!r}: must be in [0, {space.n - 1}] (the action space {space})")
    return index


TRAIL_LENGTH = 80
"""Past tip positions drawn (fading) in rendered frames."""

PRESSED_FORCE = 0.02
"""Wall force [N] at which a wall capsule is drawn fully in the 'pressed' colour (white)."""

_PRESSED_RGBA = np.array([1.0, 1.0, 1.0, 1.0], dtype=np.float32)
_IDENTITY = np.eye(3).ravel()


def _shade_pressed_walls(scene: mujoco.MjvScene, forces: dict[int, float], tissue_rgba: np.ndarray) -> None:
    """Colour every pressed wall capsule by its contact force [N]: tissue at rest, white at PRESSED_FORCE."""
    if not forces:
        return
    geom_type = int(mujoco.mjtObj.mjOBJ_GEOM)
    for i in range(scene.ngeom):
        geom = scene.geoms[i]
        if geom.objtype == geom_type and geom.objid in forces:
            level = min(forces[geom.objid] / PRESSED_FORCE, 1.0)
            geom.rgba[:] = (1 - level) * tissue_rgba + level * _PRESSED_RGBA


def _draw_trail(scene: mujoco.MjvScene, trail: list, radius: float) -> None:
    """Small spheres at past tip positions, fading with age."""
    count = len(trail)
    for age, point in enumerate(reversed(trail)):
        if scene.ngeom >= scene.maxgeom:
            return
        alpha = 0.9 * (1.0 - age / max(count, 1))
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            mujoco.mjtGeom.mjGEOM_SPHERE,
            np.array([0.45 * radius, 0.0, 0.0]),
            np.array([point[0], point[1], 0.0015]),
            _IDENTITY,
            np.array([1.0, 0.85, 0.2, alpha], dtype=np.float32),
        )
        scene.ngeom += 1


class LumenEnv(gym.Env):
    """Steer a planar hinged chain (bronchoscope-like robot) through a bifurcating lumen to a goal.

    The robot is the paper's chain of N links with rotational springs k1; the proximal end is held by an
    insertion carriage and advanced along the entry axis, the distal bending section is steered CW/CCW.
    The lumen walls are compliant (stiffness k2 [N/m]). After every action MuJoCo relaxes the chain until
    it is quasi-static, the replacement for the paper's energy-gradient relaxation (see
    :mod:`mjlumen.mechanics`). All quantities are SI (m, rad, N, J) in the entry frame: origin at the
    lumen entrance, +x along the entry axis, angles counter-clockwise.

    ## Action space
    ``Discrete(3)`` with ``actions="paper"`` (default), ``Discrete(4)`` with ``actions="extended"``:

    | action | meaning |
    |---|---|
    | 0 | bend CW: tip bend target −= ``bend_step`` (clipped at −``robot.bend_limit``) |
    | 1 | bend CCW: tip bend target += ``bend_step`` (clipped at +``robot.bend_limit``) |
    | 2 | advance: insertion target = min(target, reached depth) + ``advance_step`` (clipped at the chain length) |
    | 3 | retract (extended only): insertion target −= ``advance_step`` (clipped at 0) |

    An action is an integer of the space: a Python or numpy integer, or a 0-d or shape-(1,) integer array.
    Floats, bools and strings raise TypeError, integers outside the space ValueError (nothing is cast).

    ## Observation space
    ``Box(24,)`` float32 with finite bounds (values that could leave them are clamped):

    | idx | name | meaning | unit | range |
    |---|---|---|---|---|
    | 0–1 | tip_x, tip_y | tip position, entry frame | m | ±0.25 |
    | 2–3 | tip_heading_cos/sin | tip heading (entry frame) | – | ±1 |
    | 4 | bend | commanded tip bend | rad | ±bend_limit |
    | 5 | insertion | commanded insertion depth | m | [0, chain length] |
    | 6 | bend_measured | actual tip bend (sum of the bending-section hinges) | rad | ±bend_joints·joint_range |
    | 7 | insertion_measured | actual insertion depth (carriage position) | m | [0, chain length] |
    | 8–9 | goal_forward, goal_left | goal relative to the tip, tip frame | m | ±0.25 |
    | 10–14 | ray_0 … ray_4 | wall distance from the tip at −90°, −45°, 0°, 45°, 90° of the heading | m | [0, 0.03] |
    | 15 | goal_distance | distance along the centerlines from the tip to the goal | m | [0, 0.5] |
    | 16 | lateral_offset | tip offset from the centerline / half the lumen width (+ = left) | – | ±2 |
    | 17 | heading_error | tip heading − centerline tangent | rad | ±π |
    | 18 | carina_distance | centerline distance to the carina (target side from the trunk; + = before) | m | ±0.25 |
    | 19 | target_side | +1 if the target daughter lies left (CCW) of the other one, −1 if right | – | ±1 |
    | 20 | target_diameter | diameter of the target daughter (the lumen's scale) | m | [0, 0.05] |
    | 21–23 | in_trunk, in_target, in_other | segment of the tip's projection (one-hot) | – | {0, 1} |

    ## Rewards
    The reward is the sum of these terms, each reported in ``info`` under its name:

    - ``reward_progress`` = ``progress_weight`` × (decrease of ``goal_distance`` this step) [1/m × m];
    - ``reward_step`` = −``step_cost`` every step;
    - ``reward_goal`` = +``goal_bonus`` when the tip reaches the goal;
    - ``reward_wrong_branch`` = −``wrong_branch_penalty`` when the tip commits to the wrong daughter;
    - ``reward_escape`` = −``escape_penalty`` if the tip leaves the lumen (tunnelling; should not happen);
    - ``reward_wall_force`` = −``wall_force_weight`` × max(0, peak wall force − ``safe_wall_force``) [1/N × N].

    ## Starting state
    A straight chain in the sheath with its tip just inside the lumen entrance: insertion depth
    ``advance_step`` × (1 + ``reset_noise_scale`` × U(−0.5, 0.5)), tip bend 0. With ``lumen=None`` a new
    lumen is drawn from :meth:`LumenParams.sample` at every reset; ``reset(options={"lumen": params})``
    overrides the lumen for that episode.

    ## Episode end
    - Termination, success: the tip's projection lies on the target daughter at or past the goal's arc
      length (``info["is_success"] = True``). The goal is the target centerline point ``goal_past_carina``
      × the target diameter past the carina, shown by the green marker.
    - Termination, failure: the tip commits to the other daughter (its projection there lies
      ``commit_past_carina`` × that diameter past the carina) or leaves the lumen (its centre more than
      the wall thickness, 4 mm, outside the wall line: it went through the wall; ``info["escaped"]``).
    - Truncation: the registered ``max_episode_steps`` (``TimeLimit``).

    ## Unstable simulation
    If MuJoCo reports a divergence (NaN, inf or huge state) or full contact buffers during a step, that step
    raises :class:`~mjlumen.mechanics.SimulationUnstableError`. MuJoCo has then reset the state, so the env
    refuses every further ``step()`` (the same error, naming the step at which it diverged) until ``reset()``.

    ## Copies
    ``copy.deepcopy`` and pickle round trips (also of the ``gymnasium.make`` wrappers) give an independent env
    that continues bit-identically to the original: same observations, rewards, infos and ``np_random``
    stream. A renderer is not copied; the copy makes its own at its first ``render()``.

    ## Arguments
    - ``lumen``: ``LumenParams``, a setup name ``"A"``–``"D"``, or ``None`` (new random lumen every reset).
    - ``robot``: ``RobotParams``; ``n_links`` (15-60) and ``joint_stiffness`` (k1, 0.0075-0.025 N·m/rad)
      override its fields.
    - ``wall_stiffness``: k2 [N/m] (default 1000, accepted 300-2000).
    - ``target``: ``"branch"`` (default) or ``"main"``.
    - ``actions``: ``"paper"`` (default) or ``"extended"``.
    - ``bend_step`` [rad], ``advance_step`` [m]: action increments (default 15°, 2 mm).
    - ``progress_weight`` [1/m], ``step_cost``, ``goal_bonus``, ``wrong_branch_penalty``,
      ``escape_penalty``, ``wall_force_weight`` [1/N], ``safe_wall_force`` [N]: reward terms.
    - ``goal_past_carina``, ``commit_past_carina``: distances past the carina in target/other diameters.
    - ``reset_noise_scale``: spread of the starting insertion (fraction of ``advance_step``).
    - ``timestep``: integration timestep [s] (default 5 ms, accepted 2-5 ms); the settled shapes do not depend
      on it. The accepted ranges are where the model is verified (``python -m train.verify_ranges``).
    - ``settle_tolerance`` [rad/s], ``max_substeps``: quasi-static criterion and substep cap of one step
      (see :mod:`mjlumen.mechanics`); ``info["settled"]`` is False when the cap was hit. The cap is at most
      5000, which bounds one step to under a second of wall-clock even for 60 links pressed on walls.
    - ``render_mode``: ``"rgb_array"`` or ``None``; ``width``, ``height``: frame size [px].

    Numeric arguments take Python or numpy numbers (stored as plain ``float``/``int``). Their allowed ranges
    are :data:`ENV_RANGES`; a value outside, or not finite, raises ValueError, a bool, string or other
    non-number TypeError, each naming the argument, its value and the range. ``reset(options=...)`` takes a
    dict with the key ``"lumen"`` only; another key or type raises ValueError.

    ## Version history
    - v0: first release (MuJoCo 4, Gymnasium 1.x).
    - v0, reliability changes (issue 9; trajectories of valid inputs unchanged): a diverged env refuses to
      step until ``reset()``; non-integer actions, bools and strings are refused instead of cast; numpy numbers
      are accepted as arguments, bools refused (TypeError); ``max_substeps`` ≤ 5000 and reward weights
      ≤ 1e9; unknown ``reset`` options refused; deepcopy and pickle supported; an advance never commands an
      insertion below 0 + ``advance_step`` (a carriage swung back past its soft limit made it negative).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        lumen: LumenParams | str | None = None,
        robot: RobotParams | None = None,
        n_links: int | None = None,
        joint_stiffness: float | None = None,
        wall_stiffness: float = 1000.0,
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
        timestep: float | None = None,
        settle_tolerance: float = SETTLE_TOLERANCE,
        max_substeps: int = MAX_SUBSTEPS,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        if isinstance(lumen, str):
            if lumen not in SETUPS:
                raise ValueError(f"lumen={lumen!r}: must be one of {sorted(SETUPS)}, a LumenParams or None")
            lumen = SETUPS[lumen]
        if lumen is not None and not isinstance(lumen, LumenParams):
            raise ValueError(f"lumen={lumen!r}: must be a LumenParams, a setup name or None")
        if target not in ("branch", "main"):
            raise ValueError(f"target={target!r}: must be 'branch' or 'main'")
        if actions not in ("paper", "extended"):
            raise ValueError(f"actions={actions!r}: must be 'paper' or 'extended'")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode={render_mode!r}: must be one of {self.metadata['render_modes']} or None")
        if robot is not None and not isinstance(robot, RobotParams):
            raise ValueError(f"robot={robot!r}: must be a RobotParams or None, not {type(robot).__name__}")
        robot = robot or RobotParams()
        overrides = {
            name: ENV_RANGES[name].check(name, value)
            for name, value in (("n_links", n_links), ("joint_stiffness", joint_stiffness))
            if value is not None
        }
        robot = robot.replace(**overrides) if overrides else robot
        numbers = {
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
        if timestep is not None:
            numbers["timestep"] = timestep
        checked = {name: ENV_RANGES[name].check(name, value, robot) for name, value in numbers.items()}

        self.fixed_lumen = lumen
        self.robot = robot
        self.wall_stiffness: float = checked["wall_stiffness"]
        self.target = target
        self.other = _SEGMENT_OTHER[target]
        self.action_mode = actions
        self.bend_step: float = checked["bend_step"]
        self.advance_step: float = checked["advance_step"]
        self.progress_weight: float = checked["progress_weight"]
        self.step_cost: float = checked["step_cost"]
        self.goal_bonus: float = checked["goal_bonus"]
        self.wrong_branch_penalty: float = checked["wrong_branch_penalty"]
        self.escape_penalty: float = checked["escape_penalty"]
        self.wall_force_weight: float = checked["wall_force_weight"]
        self.safe_wall_force: float = checked["safe_wall_force"]
        self.goal_past_carina: float = checked["goal_past_carina"]
        self.commit_past_carina: float = checked["commit_past_carina"]
        self.reset_noise_scale: float = checked["reset_noise_scale"]
        self.timestep: float | None = checked.get("timestep")
        self.settle_tolerance: float = checked["settle_tolerance"]
        self.max_substeps: int = checked["max_substeps"]
        self.render_mode = render_mode
        self.width: int = checked["width"]
        self.height: int = checked["height"]

        self.action_space = spaces.Discrete(4 if actions == "extended" else 3)
        self._bend_bound = robot.bend_joints * robot.joint_range  # the hinge limits bound the measured bend
        low = np.array(
            [-POSITION_BOUND, -POSITION_BOUND, -1, -1, -robot.bend_limit, 0.0, -self._bend_bound, 0.0]
            + [-POSITION_BOUND, -POSITION_BOUND]
            + [0.0] * len(RAY_ANGLES)
            + [0.0, -2.0, -math.pi, -POSITION_BOUND, -1.0, 0.0, 0.0, 0.0, 0.0],
            dtype=np.float32,
        )
        high = np.array(
            [POSITION_BOUND, POSITION_BOUND, 1, 1, robot.bend_limit, robot.length, self._bend_bound, robot.length]
            + [POSITION_BOUND, POSITION_BOUND]
            + [RAY_RANGE] * len(RAY_ANGLES)
            + [2 * POSITION_BOUND, 2.0, math.pi, POSITION_BOUND, 1.0, 0.05, 1.0, 1.0, 1.0],
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

        self.lumen: Lumen | None = None
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.mechanics: Mechanics | None = None
        self._renderer: mujoco.Renderer | None = None
        self._trail: list[np.ndarray] = []
        self.episode_step = 0
        # Why step() is refused (the error to raise), None when it is not.
        self._refusal: tuple[type[Exception], str] | None = (RuntimeError, "call reset() before step()")
        self._ray_geom = np.zeros(1, dtype=np.int32)
        self._ray_groups = np.zeros(6, dtype=np.uint8)
        self._ray_groups[list(WALL_GROUPS)] = 1
        # Ray directions in the tip frame, and one world-frame direction buffer per ray (reused every step).
        self._ray_tip_frame = [(math.cos(a), math.sin(a)) for a in RAY_ANGLES]
        self._ray_dirs = [np.zeros(3) for _ in RAY_ANGLES]
        if self.fixed_lumen is not None:
            self._load(self.fixed_lumen)

    # -- model ---------------------------------------------------------------------------------------
    def _load(self, params: LumenParams) -> None:
        """Build and compile the model of a lumen (only when the lumen changes)."""
        if self.lumen is not None and self.lumen.params == params:
            return
        lumen = Lumen(params)
        goal_arclength, goal = lumen.goal(self.target, self.goal_past_carina)
        spec = build_model(
            lumen, self.robot, wall_stiffness=self.wall_stiffness, goal=(goal[0], goal[1]), timestep=self.timestep
        )
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.mechanics = Mechanics(self.model, self.data, self.robot.n_links, self.wall_stiffness)
        self._bind()
        self.lumen = lumen
        self.goal = goal
        self.goal_arclength = goal_arclength
        self.commit_arclength = lumen.carina_arclength(self.other) + self.commit_past_carina * 2 * lumen.half_width(
            self.other
        )
        self._carina_target = lumen.carina_arclength(self.target)
        self._carina_other = lumen.carina_arclength(self.other)
        self._trunk_length = params.bifurcation_distance
        turn = math.copysign(1.0, params.bifurcation_angle)
        self._target_side = turn if self.target == "branch" else -turn
        self._half_widths = {s: lumen.half_width(s) for s in lumen.segments}
        self._target_diameter = 2.0 * lumen.half_width(self.target)
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _bind(self) -> None:
        """Cache views into ``data`` that the hot path reads (rebuilt for a copy's own ``data``)."""
        self._slide_qpos = self.data.qpos[self.mechanics.slide_qpos : self.mechanics.slide_qpos + 1]
        first_bend = self.mechanics.hinge_qpos[-self.robot.bend_joints]
        self._bend_angles = self.data.qpos[first_bend : first_bend + self.robot.bend_joints]

    # -- copies and pickles --------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """State for ``copy.deepcopy`` and pickle: without the views into ``data`` and the renderer.

        MjModel and MjData copy and pickle themselves; the views are rebuilt on the copy's own ``data``
        and the renderer (an OpenGL context) is recreated on the copy's first ``render()``.
        """
        state = self.__dict__.copy()
        for name in ("_slide_qpos", "_bend_angles", "_renderer", "_scene_option", "_tissue_rgba"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._renderer = None
        if self.mechanics is not None:
            self._bind()

    # -- gymnasium API -------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options={options!r}: must be a dict (keys {list(RESET_OPTIONS)}) or None")
        unknown = sorted(set(options or ()) - set(RESET_OPTIONS), key=str)
        if unknown:
            raise ValueError(f"options: unknown key(s) {unknown}; reset understands {list(RESET_OPTIONS)}")
        super().reset(seed=seed)
        options = options or {}
        params = options.get("lumen", self.fixed_lumen)
        if isinstance(params, str):
            if params not in SETUPS:
                raise ValueError(f"options['lumen']={params!r}: must be one of {sorted(SETUPS)} or a LumenParams")
            params = SETUPS[params]
        if params is None:
            params = LumenParams.sample(self.np_random)
        if not isinstance(params, LumenParams):
            raise ValueError(f"options['lumen']={params!r}: must be a LumenParams or a setup name")
        self._load(params)
        mech = self.mechanics
        mech.reset()
        noise = self.reset_noise_scale * (self.np_random.uniform() - 0.5)
        self.insertion = self.advance_step * (1.0 + noise)
        self.bend = 0.0
        self.data.qpos[mech.slide_qpos] = self.insertion
        self.data.ctrl[:] = (self.insertion, self.bend)
        mujoco.mj_forward(self.model, self.data)
        obs, state = self._observe()
        self._goal_distance = state["goal_distance"]
        self.substeps, self.settled = 0, True
        self.episode_step = 0
        self._trail = [state["tip"]]
        self._refusal = None
        return obs, self._info(state, {})

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._refusal is not None:
            kind, message = self._refusal
            raise kind(message)
        action = _action_index(action, self.action_space)
        if action == 0:
            self.bend = max(self.bend - self.bend_step, -self.robot.bend_limit)
        elif action == 1:
            self.bend = min(self.bend + self.bend_step, self.robot.bend_limit)
        elif action == 2:
            # From where the carriage is: a stalled chain does not wind up an ever larger target.
            # A carriage pushed back past its (soft) limit reads below 0: the target never goes below 0 + a step.
            reached = max(float(self._slide_qpos[0]), 0.0)
            self.insertion = min(self.insertion, reached) + self.advance_step
            self.insertion = min(self.insertion, self.robot.length)
        else:  # 3, extended actions only (_action_index checked the range)
            self.insertion = max(self.insertion - self.advance_step, 0.0)
        self.data.ctrl[0] = self.insertion
        self.data.ctrl[1] = self.bend
        self.episode_step += 1
        try:
            self.substeps, self.settled = self.mechanics.settle(self.max_substeps, self.settle_tolerance)
        except SimulationUnstableError as error:
            # MuJoCo has reset the state after the warning; stepping on would silently start over.
            self._refusal = (
                SimulationUnstableError,
                f"the simulation diverged at step {self.episode_step} of this episode ({error.summary}); "
                "call reset() before step()",
            )
            raise

        obs, state = self._observe()
        if self.render_mode is not None:
            self._trail = [*self._trail[-(TRAIL_LENGTH - 1) :], state["tip"]]
        success = state["segment"] == self.target and state["arclength"] >= self.goal_arclength
        wrong = state["segment"] == self.other and state["arclength"] >= self.commit_arclength
        # Inside its own segment's tube the tip is inside the lumen; only near a wall ask the full test.
        escaped = abs(state["lateral"]) > self._half_widths[state["segment"]] and not self.lumen.contains(
            state["tip"], margin=ESCAPE_MARGIN
        )
        peak = state["peak_wall_force"]
        terms = {
            "reward_progress": self.progress_weight * (self._goal_distance - state["goal_distance"]),
            "reward_step": -self.step_cost,
            "reward_goal": self.goal_bonus if success else 0.0,
            "reward_wrong_branch": -self.wrong_branch_penalty if wrong else 0.0,
            "reward_escape": -self.escape_penalty if escaped else 0.0,
            "reward_wall_force": -self.wall_force_weight * max(0.0, peak - self.safe_wall_force),
        }
        self._goal_distance = state["goal_distance"]
        reward = sum(terms.values())
        info = self._info(state, terms)
        info["is_success"] = success
        info["wrong_branch"] = wrong
        info["escaped"] = escaped
        return obs, reward, success or wrong or escaped, False, info

    # -- observation ---------------------------------------------------------------------------------
    def _observe(self) -> tuple[np.ndarray, dict[str, Any]]:
        # The hot path of every step: plain floats where numpy's per-call overhead would dominate.
        mech, d = self.mechanics, self.data
        tip = d.site_xpos[mech.tip_site]
        tip_x, tip_y = float(tip[0]), float(tip[1])
        frame = d.site_xmat[mech.tip_site]  # the tip's x axis is its heading: (cos, sin) in column 0
        cos_h, sin_h = float(frame[0]), float(frame[3])
        heading = math.atan2(sin_h, cos_h)
        # One mj_ray per direction is faster here than mj_multiRay (measured 7.8 vs 11.5 µs for 5 rays).
        model, groups, geom = self.model, self._ray_groups, self._ray_geom
        rays = []
        for (ray_cos, ray_sin), direction in zip(self._ray_tip_frame, self._ray_dirs, strict=True):
            direction[0] = ray_cos * cos_h - ray_sin * sin_h  # the ray rotated by the tip heading
            direction[1] = ray_cos * sin_h + ray_sin * cos_h
            distance = mujoco.mj_ray(model, d, tip, direction, groups, 1, -1, geom)
            rays.append(RAY_RANGE if distance < 0.0 or distance > RAY_RANGE else distance)

        tip_xy = np.array((tip_x, tip_y))
        proj = self.lumen.project((tip_x, tip_y))
        segment, s = proj.segment, proj.arclength
        goal_distance = self.lumen.centerline_distance(segment, s, self.target, self.goal_arclength)
        # Signed distance to the carina on the target side (+ before it); from the other daughter, to its own.
        if segment == "trunk":
            carina_distance = self._trunk_length - s + self._carina_target
        else:
            carina_distance = (self._carina_target if segment == self.target else self._carina_other) - s
        dx, dy = self.goal[0] - tip_x, self.goal[1] - tip_y
        peak_force, wall_energy = mech.wall_summary()
        # Clamp what can leave the (generous) bounds; the rest is bounded by construction.
        p, g, lateral = POSITION_BOUND, 2 * POSITION_BOUND, proj.lateral / self._half_widths[segment]
        obs = np.array(
            (
                min(max(tip_x, -p), p),
                min(max(tip_y, -p), p),
                cos_h,
                sin_h,
                self.bend,
                self.insertion,
                min(max(sum(self._bend_angles.tolist()), -self._bend_bound), self._bend_bound),
                min(max(float(self._slide_qpos[0]), 0.0), self.robot.length),
                min(max(cos_h * dx + sin_h * dy, -p), p),
                min(max(-sin_h * dx + cos_h * dy, -p), p),
                *rays,
                min(goal_distance, g),
                min(max(lateral, -2.0), 2.0),
                wrap_angle(heading - proj.tangent_angle),
                min(max(carina_distance, -p), p),
                self._target_side,
                self._target_diameter,
                segment == "trunk",
                segment == self.target,
                segment == self.other,
            ),
            dtype=np.float32,
        )
        state = {
            "tip": tip_xy,
            "heading": heading,
            "segment": segment,
            "arclength": s,
            "lateral": proj.lateral,
            "goal_distance": goal_distance,
            "energy_wall": wall_energy,
            "peak_wall_force": peak_force,
        }
        return obs, state

    def _info(self, state: dict[str, Any], terms: dict[str, float]) -> dict[str, Any]:
        mech = self.mechanics
        joint = mech.joint_energy()
        wall = state["energy_wall"]
        info = {
            **terms,
            "substeps": self.substeps,
            "settled": self.settled,
            "energy_joint": joint,
            "energy_wall": wall,
            "energy": joint + wall,
            "peak_wall_force": state["peak_wall_force"],
            "tip_position": state["tip"],
            "tip_heading": state["heading"],
            "segment": state["segment"],
            "goal_distance": state["goal_distance"],
            "is_success": False,
        }
        return info

    # -- rendering -----------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array' to the env")
            return None
        if self.mechanics is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self.model, self.height, self.width)
            except mujoco.FatalError as error:
                raise RuntimeError(
                    f"cannot create a headless OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): set "
                    "MUJOCO_GL=egl (or osmesa) before mujoco is first imported, e.g. import mjlumen first"
                ) from error
            tissue = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_MATERIAL, "tissue")
            self._tissue_rgba = self.model.mat_rgba[tissue].copy()
            self._scene_option = mujoco.MjvOption()
            self._scene_option.geomgroup[3] = 1  # the instrument sheath
        self._renderer.update_scene(self.data, camera="top", scene_option=self._scene_option)
        scene = self._renderer.scene
        _shade_pressed_walls(scene, self.mechanics.wall_forces(), self._tissue_rgba)
        _draw_trail(scene, self._trail, self.robot.link_radius)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
