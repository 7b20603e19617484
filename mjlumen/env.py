"""The Gymnasium front end: steer a flexible chain through a bifurcating lumen to a goal.

:class:`LumenEnv` is a thin adapter, in the way dm_control's ``control.Environment`` is a loop over a Task
and a Physics: it validates its arguments, makes the spaces from the task's declared observation table,
and runs :class:`~mjlumen.task.LumenTask` (the episode) over :class:`~mjlumen.physics.LumenPhysics` (the
chain and walls) with one random generator, ``np_random``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from mjlumen.lumen import DAUGHTERS, MAX_GOAL_PAST_CARINA, SETUPS, Lumen, LumenParams, built_lumen
from mjlumen.model import TIMESTEP_RANGE, WALL_STIFFNESS_RANGE, PoolCapacityError
from mjlumen.observation import UNITS
from mjlumen.physics import MAX_SUBSTEPS, SETTLE_TOLERANCE, LumenPhysics, SimulationUnstableError
from mjlumen.render import CAMERAS, LumenScene, open_renderer, render_view
from mjlumen.robot import ROBOT_RANGES, RobotParams
from mjlumen.task import ACTIONS, LumenTask
from mjlumen.validation import Range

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


def action_index(action: object, space: spaces.Discrete) -> int:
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


_TASK_NUMBERS = (
    "bend_step",
    "advance_step",
    "progress_weight",
    "step_cost",
    "goal_bonus",
    "wrong_branch_penalty",
    "escape_penalty",
    "wall_force_weight",
    "safe_wall_force",
    "goal_past_carina",
    "commit_past_carina",
    "reset_noise_scale",
)
"""The numeric arguments the env passes on to its :class:`~mjlumen.task.LumenTask`."""


def _from_task(name: str) -> property:
    """A read-only view of the task's argument ``name`` (the env's own argument of that name)."""
    return property(lambda self: getattr(self.task, name), doc=f"The ``{name}`` argument (held by the task).")


@dataclass(frozen=True)
class PhysicsSettings:
    """The checked physics arguments of a front end: the model's (k2 [N/m], timestep [s] or None for the base
    model's) and the settling criterion of every step (``settle_tolerance`` [rad/s], ``max_substeps``)."""

    wall_stiffness: float
    timestep: float | None
    settle_tolerance: float
    max_substeps: int

    @classmethod
    def of(cls, checked: dict[str, Any]) -> PhysicsSettings:
        """The settings among a front end's checked arguments (:func:`check_numbers`; no ``timestep``: None)."""
        return cls(
            checked["wall_stiffness"], checked.get("timestep"), checked["settle_tolerance"], checked["max_substeps"]
        )


def overridden_robot(
    robot: RobotParams, ranges: dict[str, Range], n_links: int | None, joint_stiffness: float | None
) -> RobotParams:
    """``robot`` with the ``n_links`` and ``joint_stiffness`` arguments that are not None, checked in ``ranges``."""
    overrides = {
        name: ranges[name].check(name, value)
        for name, value in (("n_links", n_links), ("joint_stiffness", joint_stiffness))
        if value is not None
    }
    return robot.replace(**overrides) if overrides else robot


def check_numbers(
    ranges: dict[str, Range], robot: RobotParams, numbers: dict[str, Any], timestep: float | None
) -> dict[str, Any]:
    """Every numeric argument of ``numbers`` (and ``timestep`` unless None) checked in ``ranges`` for ``robot``:
    the front ends' one numeric check (:func:`make_task`, :class:`mjlumen.tree_env.TreeEnv`)."""
    if timestep is not None:
        numbers = {**numbers, "timestep": timestep}
    return {name: ranges[name].check(name, value, robot) for name, value in numbers.items()}


def make_task(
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
    observation_units: str = "si",
) -> tuple[LumenTask, PhysicsSettings]:
    """The task and physics settings of the :class:`LumenEnv` arguments of these names, every one checked.

    The front ends' one argument check: :class:`LumenEnv` and the dm_control suite (:mod:`mjlumen.suite`)
    build their task with it. The arguments mean what they mean for :class:`LumenEnv` (its defaults are
    these; a test holds them equal).

    Raises:
        ValueError, TypeError: an argument outside :data:`ENV_RANGES` or of the wrong kind, naming it.
    """
    if isinstance(lumen, str):
        if lumen not in SETUPS:
            raise ValueError(f"lumen={lumen!r}: must be one of {sorted(SETUPS)}, a LumenParams or None")
        lumen = SETUPS[lumen]
    if lumen is not None and not isinstance(lumen, LumenParams):
        raise ValueError(f"lumen={lumen!r}: must be a LumenParams, a setup name or None")
    if target not in DAUGHTERS:
        raise ValueError(f"target={target!r}: must be {' or '.join(repr(d) for d in sorted(DAUGHTERS))}")
    if actions not in ACTIONS:
        raise ValueError(f"actions={actions!r}: must be 'paper' or 'extended'")
    if observation_units not in UNITS:
        raise ValueError(f"observation_units={observation_units!r}: must be one of {list(UNITS)}")
    if robot is not None and not isinstance(robot, RobotParams):
        raise ValueError(f"robot={robot!r}: must be a RobotParams or None, not {type(robot).__name__}")
    robot = overridden_robot(robot or RobotParams(), ENV_RANGES, n_links, joint_stiffness)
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
    }
    checked = check_numbers(ENV_RANGES, robot, numbers, timestep)
    task = LumenTask(
        robot,
        lumen,
        target=target,
        actions=actions,
        observation_units=observation_units,
        **{name: checked[name] for name in _TASK_NUMBERS},
    )
    settings = PhysicsSettings.of(checked)
    return task, settings


def load_lumen(
    task: LumenTask, physics: LumenPhysics | None, params: LumenParams, settings: PhysicsSettings
) -> LumenPhysics:
    """Make ``params`` the lumen of ``task`` and of the physics (only when the lumen changes); returns the physics.

    That is ``physics`` with the lumen written into its compiled model; a new one when ``physics`` is None
    (the model compiled for the robot, or taken from the cache) or when the lumen needs more wall capsules
    than the pool holds (a model of its own): a front end then drops what it made for the old model. The
    physics is built before the task takes the lumen, so that a lumen the model refuses changes nothing.
    """
    if task.lumen is not None and task.lumen.params == params and physics is not None:
        return physics
    lumen = built_lumen(params)
    goal = task.goal_point(lumen)
    if physics is None:
        physics = LumenPhysics.for_robot(task.robot, settings.wall_stiffness, settings.timestep)
    try:
        # One compiled model, each lumen written into its fields; the episode's start (every reset, after
        # this) resets the data, so it is not reset here too.
        physics.write_lumen(lumen, goal, reset=False)
    except PoolCapacityError:  # a user's lumen with more wall capsules than the default pool holds
        physics = LumenPhysics.for_lumen(lumen, task.robot, settings.wall_stiffness, goal, settings.timestep)
    task.set_lumen(lumen)
    return physics


def diverged_message(episode_step: int, error: SimulationUnstableError) -> str:
    """Why a front end refuses to step after ``error`` at ``episode_step``, until it is reset."""
    return (
        f"the simulation diverged at step {episode_step} of this episode ({error.summary}); "
        "call reset() before step()"
    )


class ChainEnv(gym.Env):
    """The Gymnasium loop shared by the chain envs (:class:`LumenEnv`, :class:`mjlumen.tree_env.TreeEnv`): one
    task over one physics with one random generator, ``np_random``; the rendering, copies and refusals.

    A front end sets ``task`` and ``settings`` in its ``__init__``, then calls :meth:`_init_loop`; it names the
    keys its ``reset`` options take (``reset_options``) and loads an episode's lumen or tree
    (:meth:`_load_episode`). A task with a ``max_steps`` (not None) is truncated here after that many steps
    (``info["max_steps"]``); the Bifurcation ids take their ``TimeLimit`` from the registry instead.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    reset_options: tuple[str, ...] = ()
    """Keys that ``reset(options=...)`` understands."""
    task: LumenTask
    settings: PhysicsSettings

    @classmethod
    def _check_view(cls, render_mode: str | None, camera_name: str) -> None:
        """Raise naming ``render_mode`` or ``camera_name`` when it is not one the env renders."""
        if render_mode not in (None, *cls.metadata["render_modes"]):
            raise ValueError(f"render_mode={render_mode!r}: must be one of {cls.metadata['render_modes']} or None")
        if camera_name not in CAMERAS:
            raise ValueError(f"camera_name={camera_name!r}: must be one of {CAMERAS}")

    def _init_loop(self, render_mode: str | None, width: int, height: int, camera_name: str) -> None:
        """The loop's state once ``task`` and ``settings`` are set (``width``, ``height`` checked): the settling
        arguments, the view, the spaces from the task's observation table, no physics yet, refusing ``step()``."""
        self.wall_stiffness: float = self.settings.wall_stiffness
        self.timestep: float | None = self.settings.timestep
        self.settle_tolerance: float = self.settings.settle_tolerance
        self.max_substeps: int = self.settings.max_substeps
        self.render_mode = render_mode
        self.width: int = width
        self.height: int = height
        self.camera_name = camera_name
        self.action_space = spaces.Discrete(self.task.n_actions)
        low, high = self.task.observation_low, self.task.observation_high
        self.observation_space = spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)
        self.physics: LumenPhysics | None = None
        self.scene_callback = LumenScene() if render_mode is not None else None
        """Decorates rendered frames (trail, pressed walls); None without a render mode."""
        self._renderer: mujoco.Renderer | None = None
        self.episode_step = 0
        # Why step() is refused (the error to raise), None when it is not.
        self._refusal: tuple[type[Exception], str] | None = (RuntimeError, "call reset() before step()")

    @property
    def model(self) -> mujoco.MjModel | None:
        """The physics' MjModel (None before the first lumen is loaded)."""
        return None if self.physics is None else self.physics.model

    @property
    def data(self) -> mujoco.MjData | None:
        """The physics' MjData (None before the first lumen is loaded)."""
        return None if self.physics is None else self.physics.data

    def _load_episode(self, options: dict[str, Any] | None) -> LumenPhysics:
        """The physics of the next episode, its lumen or tree chosen from ``options`` and loaded into the task."""
        raise NotImplementedError

    def _set_physics(self, physics: LumenPhysics) -> None:
        """Make ``physics`` the env's; a new one drops the renderer, which was made for the previous model."""
        if self.physics is not None and physics is not self.physics:
            self.close()
        self.physics = physics

    # -- copies and pickles --------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """State for ``copy.deepcopy`` and pickle: without the renderer.

        The physics copies and pickles itself (MjModel, MjData, its views rebuilt); the renderer (an OpenGL
        context) is recreated on the copy's first ``render()``.
        """
        state = self.__dict__.copy()
        for name in ("_renderer", "_scene_option"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._renderer = None

    # -- gymnasium API -------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        keys = list(self.reset_options)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options={options!r}: must be a dict (keys {keys}) or None")
        unknown = sorted(set(options or ()) - set(keys), key=str)
        if unknown:
            raise ValueError(f"options: unknown key(s) {unknown}; reset understands {keys}")
        super().reset(seed=seed)
        self._set_physics(self._load_episode(options))
        state = self.task.initialize_episode(self.physics, self.np_random)
        self.episode_step = 0
        if self.scene_callback is not None:
            self.scene_callback.reset(self.physics)
        self._refusal = None
        info = self.task.info(self.physics, state)
        if self.task.max_steps is not None:
            info["max_steps"] = self.task.max_steps
        return self.task.observation(state), info

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._refusal is not None:
            kind, message = self._refusal
            raise kind(message)
        self.task.before_step(action_index(action, self.action_space), self.physics)
        self.episode_step += 1
        try:
            substeps, settled = self.physics.settle(self.max_substeps, self.settle_tolerance)
        except SimulationUnstableError as error:
            # MuJoCo has reset the state after the warning; stepping on would silently start over.
            self._refusal = (SimulationUnstableError, diverged_message(self.episode_step, error))
            raise
        obs, reward, terminated, info = self.task.after_step(self.physics, substeps, settled)
        truncated = False
        if self.task.max_steps is not None:
            info["max_steps"] = self.task.max_steps
            truncated = not terminated and self.episode_step >= self.task.max_steps
        if self.scene_callback is not None:
            self.scene_callback.record(self.physics)
        return obs, reward, terminated, truncated, info

    # -- rendering -----------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array' to the env")
            return None
        if self.physics is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            self._renderer, self._scene_option = open_renderer(self.physics.model, self.height, self.width)
        return render_view(
            self.physics,
            self._renderer,
            self._scene_option,
            self.camera_name,
            self.task.local_diameter,
            self.scene_callback,
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class LumenEnv(ChainEnv):
    """Steer a planar hinged chain (bronchoscope-like robot) through a bifurcating lumen to a goal.

    The robot is the paper's chain of N links with rotational springs k1; the proximal end is held by an
    insertion carriage and advanced along the entry axis, the distal bending section is steered CW/CCW.
    The lumen walls are compliant (stiffness k2 [N/m]). After every action MuJoCo relaxes the chain until
    it is quasi-static, the replacement for the paper's energy-gradient relaxation (see
    :mod:`mjlumen.physics`). All quantities are SI (m, rad, N, J) in the entry frame: origin at the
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
    ``Box(24,)`` float32 with finite bounds (every value is clamped to them); the table is
    :data:`mjlumen.observation.OBSERVATION`, which also computes the values (a test holds this table to it):

    | idx | name | meaning | unit | range |
    |---|---|---|---|---|
    | 0–1 | tip_x, tip_y | tip position, entry frame | m | ±0.25 |
    | 2–3 | tip_heading_cos, tip_heading_sin | tip heading (entry frame) | – | ±1 |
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

    **Units.** ``observation_units="si"`` (the ``-v0`` ids, the default) observes the table above, lengths in
    metres. ``observation_units="diameters"`` (the ``-v1`` ids) observes every length in target diameters D
    (the episode's target-daughter diameter, 2 × its half-width), and the target diameter itself in robot
    diameters d (``robot.diameter``), so that every entry is dimensionless with a spread of order 1 over random
    rollouts (std 0.24–2.1; in SI the lengths' std is 0.0012–0.019 m beside angles and one-hots of 0.24–0.99;
    ``python -m train.obs_scale``). Each value is clamped to its SI range [m], then divided (the range column:
    the SI range over D or d); the space's bounds are the SI ones over the smallest lumen diameter (1 mm) or d.
    Physics, actions, rewards, termination and ``info`` (SI) are the same in both:

    | idx | name | meaning | unit | range |
    |---|---|---|---|---|
    | 0–1 | tip_x, tip_y | tip position, entry frame | D | ±0.25/D |
    | 2–3 | tip_heading_cos, tip_heading_sin | tip heading (entry frame) | – | ±1 |
    | 4 | bend | commanded tip bend | rad | ±bend_limit |
    | 5 | insertion | commanded insertion depth | D | [0, chain length]/D |
    | 6 | bend_measured | actual tip bend (sum of the bending-section hinges) | rad | ±bend_joints·joint_range |
    | 7 | insertion_measured | actual insertion depth (carriage position) | D | [0, chain length]/D |
    | 8–9 | goal_forward, goal_left | goal relative to the tip, tip frame | D | ±0.25/D |
    | 10–14 | ray_0 … ray_4 | wall distance from the tip at −90°, −45°, 0°, 45°, 90° of the heading | D | [0, 0.03]/D |
    | 15 | goal_distance | distance along the centerlines from the tip to the goal | D | [0, 0.5]/D |
    | 16 | lateral_offset | tip offset from the centerline / half the lumen width (+ = left) | – | ±2 |
    | 17 | heading_error | tip heading − centerline tangent | rad | ±π |
    | 18 | carina_distance | centerline distance to the carina (target side from the trunk; + = before) | D | ±0.25/D |
    | 19 | target_side | +1 if the target daughter lies left (CCW) of the other one, −1 if right | – | ±1 |
    | 20 | target_diameter | diameter of the target daughter (the lumen's scale) | d | [0, 0.05]/d |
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
    raises :class:`~mjlumen.physics.SimulationUnstableError`. MuJoCo has then reset the state, so the env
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
    - ``settle_tolerance`` [rad/s], ``max_substeps``: quasi-static criterion (hinge and carriage speeds, and
      every wall contact's force within 3% of k2·Δ; see :func:`mjlumen.physics.is_quasi_static`) and substep
      cap of one step (default 1000). A step not settled after 200 substeps that stops moving (20 substeps
      in which no hinge turned 2 mrad and the carriage moved under 0.02 link lengths:
      :func:`mjlumen.physics.making_progress`) goes on at half the timestep for up to 400 more substeps
      (within the cap; the model's timestep is restored after it,
      :meth:`~mjlumen.physics.LumenPhysics.settle_at_half_timestep`), where a limit cycle of the integrator
      settles; every step that settles at the model's timestep is unchanged by this. A step that settles
      there neither, or is still moving at the cap, returns ``info["settled"]`` False: the state where it
      ended as it is (observation, reward, termination and info all of that state, the chain chattering or
      its walls not yet relaxed: ``energy_wall`` is ½ΣF²/k2 of the current forces), and the next action
      starts from it. Over 37,748 steps of two-action starts and random episodes in every env, 78 stop
      moving unsettled, 55 of them settle at half the timestep, and the 23 unsettled ones end within 0.27%
      of the diameter of their equilibrium (before the half-timestep end 78 ended unsettled, worst 3.7%;
      ``python -m train.scan_limit_cycles``). The cap is at most 5000, which bounds one step to under a
      second of wall-clock even for 60 links pressed on walls.
    - ``observation_units``: ``"si"`` (default, the ``-v0`` ids) or ``"diameters"`` (the ``-v1`` ids: lengths
      in target diameters; see *Units* above).
    - ``render_mode``: ``"rgb_array"`` or ``None``; ``width``, ``height``: frame size [px]; ``camera_name``:
      the view (:data:`mjlumen.render.CAMERAS`): ``"top"`` the whole lumen from above (default), ``"oblique"``,
      ``"tip"``, a top-down view that follows the tip, :data:`~mjlumen.render.TIP_VIEW_DIAMETERS` lumen
      diameters high (of the segment the tip is in), or ``"top+tip"``, the two side by side (2 × ``width``).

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
    - v0, internal restructuring (issue 10; behaviour unchanged: the same observations, rewards, infos and
      frames): the env is a thin adapter over :class:`~mjlumen.task.LumenTask` (actions, observation, rewards,
      termination, start state) and :class:`~mjlumen.physics.LumenPhysics` (settling and measurements); the
      trail and wall shading are the scene callback :class:`mjlumen.render.LumenScene`; ``mjlumen.mechanics``
      is now ``mjlumen.physics``.
    - v1 (issue 12, observation scale for neural networks): the same envs with ``observation_units="diameters"``:
      lengths observed in target diameters, the target diameter in robot diameters (entries' std 0.24–2.1
      instead of 0.0012–0.019 m beside angles and one-hots of 0.24–0.99); physics, actions, rewards, termination and
      the SI ``info`` unchanged, v0 unchanged. Q-tables record their observation units and refuse the other
      version.
    """

    reset_options = RESET_OPTIONS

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
        observation_units: str = "si",
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str = "top",
    ) -> None:
        self._check_view(render_mode, camera_name)
        self.task, self.settings = make_task(
            lumen=lumen,
            robot=robot,
            n_links=n_links,
            joint_stiffness=joint_stiffness,
            wall_stiffness=wall_stiffness,
            target=target,
            actions=actions,
            bend_step=bend_step,
            advance_step=advance_step,
            progress_weight=progress_weight,
            step_cost=step_cost,
            goal_bonus=goal_bonus,
            wrong_branch_penalty=wrong_branch_penalty,
            escape_penalty=escape_penalty,
            wall_force_weight=wall_force_weight,
            safe_wall_force=safe_wall_force,
            goal_past_carina=goal_past_carina,
            commit_past_carina=commit_past_carina,
            reset_noise_scale=reset_noise_scale,
            timestep=timestep,
            settle_tolerance=settle_tolerance,
            max_substeps=max_substeps,
            observation_units=observation_units,
        )
        size = {name: ENV_RANGES[name].check(name, value) for name, value in (("width", width), ("height", height))}
        self._init_loop(render_mode, size["width"], size["height"], camera_name)
        if self.fixed_lumen is not None:
            self._load(self.fixed_lumen)
            self.physics.reset()  # measurable before the first reset, as a model built for the lumen is

    # The arguments the task holds, readable here as on any env.
    fixed_lumen = _from_task("fixed_lumen")
    robot = _from_task("robot")
    target = _from_task("target")
    action_mode = _from_task("action_mode")
    bend_step = _from_task("bend_step")
    advance_step = _from_task("advance_step")
    progress_weight = _from_task("progress_weight")
    step_cost = _from_task("step_cost")
    goal_bonus = _from_task("goal_bonus")
    wrong_branch_penalty = _from_task("wrong_branch_penalty")
    escape_penalty = _from_task("escape_penalty")
    wall_force_weight = _from_task("wall_force_weight")
    safe_wall_force = _from_task("safe_wall_force")
    goal_past_carina = _from_task("goal_past_carina")
    commit_past_carina = _from_task("commit_past_carina")
    reset_noise_scale = _from_task("reset_noise_scale")
    observation_units = _from_task("observation_units")

    @property
    def lumen(self) -> Lumen | None:
        """The current lumen's geometry (None before the first lumen is loaded)."""
        return self.task.lumen

    # -- physics -------------------------------------------------------------------------------------
    def _load(self, params: LumenParams) -> None:
        """Make ``params`` the lumen of the task and the physics (:func:`load_lumen`)."""
        self._set_physics(load_lumen(self.task, self.physics, params, self.settings))

    def _load_episode(self, options: dict[str, Any] | None) -> LumenPhysics:
        return load_lumen(self.task, self.physics, self.task.choose_lumen(self.np_random, options), self.settings)
