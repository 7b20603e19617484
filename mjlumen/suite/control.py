"""The dm_control front end: a ``dm_control.rl.control.Task`` and ``mujoco.Physics`` over mjlumen's own.

A thin adapter, as :class:`mjlumen.env.LumenEnv` is for Gymnasium, over the same
:class:`~mjlumen.task.LumenTask` (actions, observation, rewards, termination, start state) and
:class:`~mjlumen.physics.LumenPhysics` (settling and measurements):

- :class:`LumenControlPhysics` is a ``dm_control.mujoco.Physics`` around the very ``MjModel``/``MjData`` of a
  ``LumenPhysics`` (wrapped, not copied: ``physics.named.data.qpos["hinge_3"]`` reads the chain the task
  steers). ``step()`` is one quasi-static step, ``LumenPhysics.settle``, so one ``control.Environment`` step
  is one env step of ``LumenEnv``.
- :class:`LumenControlTask` is the ``control.Task``: it turns the dm_env action into the task's targets and
  reads back an ``OrderedDict`` observation (one 0-d float32 array per entry of
  :data:`mjlumen.observation.OBSERVATION`, in its order, so ``flat_observation=True`` gives the Gymnasium
  vector), the reward, and the discount (0 on termination; 1 at the step limit, a truncation).

The task's argument checks and lumen loading are :func:`mjlumen.env.make_task` and
:func:`mjlumen.env.load_lumen`, the ones ``LumenEnv`` runs; its random numbers come from one
``numpy.random.Generator``, seeded as ``LumenEnv.reset(seed=...)`` seeds ``np_random``, so the same seed gives
the same trajectory (a test compares them step by step).
"""

from __future__ import annotations

import collections
import copy
import threading
from typing import Any

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs
from gymnasium import spaces
from gymnasium.utils import seeding

from mjlumen.env import PhysicsSettings, action_index, diverged_message, load_lumen
from mjlumen.observation import OBSERVATION_NAMES
from mjlumen.physics import LumenPhysics, SimulationUnstableError
from mjlumen.task import LumenTask
from mjlumen.validation import Range

MAX_EPISODE_STEPS_RANGE = Range(1, 10**7, integer=True)
"""Allowed step limit of an episode (``task_kwargs["max_episode_steps"]``)."""

ENVIRONMENT_KWARGS = ("flat_observation", "legacy_step")
"""The ``control.Environment`` arguments that ``environment_kwargs`` may set. Not ``time_limit``,
``control_timestep`` nor ``n_sub_steps``: a step settles for as many substeps as it needs, so it has no fixed
duration; the episode's limit is ``task_kwargs["max_episode_steps"]``. ``legacy_step`` has no effect (a
step ends with ``mj_step``, as ``LumenEnv``'s does)."""


class PhysicsDivergedError(SimulationUnstableError, control.PhysicsError):
    """The simulation diverged in a step (see :class:`~mjlumen.physics.SimulationUnstableError`); also a
    ``dm_control.rl.control.PhysicsError``, dm_control's error for a divergent state."""


class LumenControlPhysics(dm_mujoco.Physics):
    """A ``dm_control.mujoco.Physics`` over the model and data of a :class:`~mjlumen.physics.LumenPhysics`.

    Everything of dm_control's ``Physics`` works on the shared data (named indexing, ``render``,
    ``get_state``, the viewer), and :attr:`lumen` is the mjlumen physics that the task measures.
    :meth:`step` is one quasi-static step (``lumen.settle`` with ``settings``); after it, :attr:`substeps`
    and :attr:`settled` are its count and outcome.

    Args:
        lumen: the mjlumen physics whose ``MjModel`` and ``MjData`` this one wraps.
        settings: the settling criterion of a step (``settle_tolerance``, ``max_substeps``).
    """

    def __init__(self, lumen: LumenPhysics, settings: PhysicsSettings) -> None:
        self.settings = settings
        self.substeps = 0
        self.settled = True
        # Why step() is refused (a divergence in this episode), None when it is not.
        self.refusal: str | None = None
        self.lumen = lumen
        super().__init__(wrapper.MjData(lumen.data))

    def bind(self, lumen: LumenPhysics) -> None:
        """Wrap ``lumen``'s model and data from now on (a lumen that needed a model of its own)."""
        if lumen is not self.lumen:
            self.lumen = lumen
            self._reload_from_data(wrapper.MjData(lumen.data))

    def step(self, nstep: int = 1) -> None:
        """One quasi-static step: ``LumenPhysics.settle`` until the chain is at rest or the substep cap.

        Raises:
            ValueError: ``nstep`` is not 1 (``control.Environment`` passes its ``n_sub_steps``, 1 here).
            PhysicsDivergedError: MuJoCo warned (NaN, inf or huge state, full buffers) in this step, or did in
                an earlier step of this episode (then nothing is stepped until the next reset).
        """
        if nstep != 1:
            raise ValueError(f"nstep={nstep!r}: must be 1 (a step settles the chain for as many substeps as it needs)")
        if self.refusal is not None:
            raise PhysicsDivergedError(self.refusal)
        try:
            self.substeps, self.settled = self.lumen.settle(self.settings.max_substeps, self.settings.settle_tolerance)
        except SimulationUnstableError as error:
            # MuJoCo has reset the state after the warning; stepping on would silently start over.
            self.refusal = str(error.summary)
            raise PhysicsDivergedError(str(error), error.summary) from error

    def reset(self, keyframe_id: int | None = None) -> None:
        """The chain straight and at rest (``LumenPhysics.reset``); the task then sets the start state."""
        if keyframe_id is not None:
            raise ValueError(f"keyframe_id={keyframe_id!r}: the mjlumen model has no keyframes; use None")
        self.lumen.reset()
        self.refusal = None

    def after_reset(self) -> None:
        """``mj_forward`` of the start state, actuators on: the derived quantities that ``LumenPhysics.reset``
        left (dm_control's default turns the actuators off, which would change the wall forces read)."""
        mujoco.mj_forward(self.model.ptr, self.data.ptr)

    def copy(self, share_model: bool = False) -> LumenControlPhysics:
        """An independent copy (model, data and the mjlumen physics; ``share_model=True`` is not supported)."""
        if share_model:
            raise ValueError("share_model=True: not supported (each lumen is written into the model)")
        return copy.deepcopy(self)

    def __getstate__(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in ("lumen", "settings", "substeps", "settled", "refusal")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._contexts_lock = threading.Lock()  # made in __new__, which unpickling skips
        self._warnings_cause_exception = True
        self.__dict__.update(state)
        self._reload_from_data(wrapper.MjData(self.lumen.data))


def generator(random: object) -> np.random.Generator:
    """The task's generator from dm_control's ``random`` argument.

    An integer seeds it exactly as ``LumenEnv.reset(seed=random)`` seeds ``np_random``
    (``gymnasium.utils.seeding.np_random``); a ``numpy.random.Generator`` is used as it is; None draws fresh
    entropy. A ``numpy.random.RandomState`` (what ``shimmy``'s ``reset(seed=s)`` writes into
    ``task._random``) that is exactly ``RandomState(s)`` for an integer ``s`` counts as the seed ``s``, so the
    Gymnasium view through shimmy reproduces ``LumenEnv`` too; another RandomState seeds a generator from
    its stream.

    Raises:
        TypeError: ``random`` is none of these.
    """
    if isinstance(random, np.random.Generator):
        return random
    if isinstance(random, np.random.RandomState):
        seed = _legacy_seed(random)
        return seeding.np_random(seed if seed is not None else int(random.randint(2**31)))[0]
    if random is None:
        return seeding.np_random(None)[0]
    if isinstance(random, int | np.integer) and not isinstance(random, bool):
        if random < 0:
            raise ValueError(f"random={random!r}: must be a seed >= 0 (an integer), a generator or None")
        return seeding.np_random(int(random))[0]
    raise TypeError(
        f"random={random!r}: must be an integer seed, a numpy.random.Generator, a numpy.random.RandomState or None, "
        f"not {type(random).__name__}"
    )


def _legacy_seed(state: np.random.RandomState) -> int | None:
    """``s`` if ``state`` is in the state of a fresh ``RandomState(s)`` for an integer ``s``, else None."""
    name, key, position, *_ = state.get_state()
    if name != "MT19937" or position != 624:
        return None
    fresh = np.random.RandomState(int(key[0])).get_state()  # an integer seed s puts s in the first word
    same = all(np.array_equal(a, b) for a, b in zip(fresh, state.get_state(), strict=True))
    return int(key[0]) if same else None


class LumenControlTask(control.Task):
    """A ``dm_control.rl.control.Task`` that delegates to a :class:`~mjlumen.task.LumenTask`.

    The actions, observation entries, rewards, start state and episode end are those of
    :class:`mjlumen.env.LumenEnv` (see its docstring). The action is an integer of
    ``DiscreteArray(num_values=3)`` (4 with ``actions="extended"``); the observation an ``OrderedDict`` of
    0-d float32 arrays by entry name; the reward the sum of the reward terms; the discount 0.0 when the
    episode terminates (success, wrong branch, escape) and 1.0 when it reaches ``max_episode_steps``.

    It exposes what a scripted policy reads (:data:`mjlumen.task.POLICY_VIEW`), so ``Heuristic(env.task)``
    steers it from the flat observation. After every reset and step, :attr:`last_info` is ``LumenEnv``'s
    ``info`` of that step: the reward terms, ``substeps``, ``settled``, the energies, ``peak_wall_force``,
    ``is_success``, ...

    Args:
        task: the mjlumen task (from :func:`mjlumen.env.make_task`).
        settings: its physics settings.
        max_episode_steps: the step limit of an episode (a truncation: discount 1).
        random: the seed or generator of every episode (see :func:`generator`).
    """

    def __init__(
        self, task: LumenTask, settings: PhysicsSettings, max_episode_steps: int, random: object = None
    ) -> None:
        self.lumen_task = task
        self.settings = settings
        self.max_episode_steps = MAX_EPISODE_STEPS_RANGE.check("max_episode_steps", max_episode_steps)
        self._random = random
        self._space = spaces.Discrete(task.n_actions)
        self.episode_step = 0
        self.last_info: dict[str, Any] = {}
        """``LumenEnv``'s info of the last reset or step (reward terms, mechanics, ``is_success``)."""
        self._observation: np.ndarray | None = None
        self._reward = 0.0
        self._terminated = False
        low, high = task.observation_low, task.observation_high
        self._observation_spec = collections.OrderedDict(
            (name, specs.BoundedArray((), np.float32, np.float32(lo), np.float32(hi), name=name))
            for name, lo, hi in zip(OBSERVATION_NAMES, low, high, strict=True)
        )

    # What a scripted policy reads besides the observation (POLICY_VIEW), so that Heuristic(env.task) works.
    lumen = property(lambda self: self.lumen_task.lumen, doc="The current lumen's geometry.")
    target = property(lambda self: self.lumen_task.target, doc="The target daughter.")
    robot = property(lambda self: self.lumen_task.robot, doc="The chain.")
    bend_step = property(lambda self: self.lumen_task.bend_step, doc="Tip bend increment [rad].")
    advance_step = property(lambda self: self.lumen_task.advance_step, doc="Insertion increment [m].")
    observation_units = property(lambda self: self.lumen_task.observation_units, doc="The observation's units.")

    @property
    def random(self) -> np.random.Generator:
        """The generator of the task's random numbers (the lumen of a random task, the start's noise)."""
        return self._generator

    @property
    def _random(self) -> np.random.Generator:
        # dm_control's attribute, which shimmy's reset(seed=...) sets to a RandomState.
        return self._generator

    @_random.setter
    def _random(self, value: object) -> None:
        self._generator = generator(value)

    # -- the episode -----------------------------------------------------------------------------------
    def initialize_episode(self, physics: LumenControlPhysics) -> None:
        """``LumenEnv.reset``: the episode's lumen loaded, the start state set and measured."""
        task = self.lumen_task
        physics.bind(load_lumen(task, physics.lumen, task.choose_lumen(self._generator), self.settings))
        state = task.initialize_episode(physics.lumen, self._generator)
        self.episode_step = 0
        self._observation = task.observation(state)
        self._reward, self._terminated = 0.0, False
        self.last_info = task.info(physics.lumen, state)

    def before_step(self, action: object, physics: LumenControlPhysics) -> None:
        """The action (an integer of the action spec, checked as ``LumenEnv`` checks it) → actuator targets.

        Raises:
            TypeError, ValueError: the action is not an integer of the spec (nothing is cast).
            PhysicsDivergedError: the simulation diverged earlier in this episode; reset first.
        """
        if physics.refusal is not None:
            raise PhysicsDivergedError(diverged_message(self.episode_step, SimulationUnstableError(physics.refusal)))
        self.lumen_task.before_step(action_index(action, self._space), physics.lumen)
        self.episode_step += 1

    def after_step(self, physics: LumenControlPhysics) -> None:
        """Measure the settled state: observation, reward, termination and info of the step."""
        obs, reward, terminated, info = self.lumen_task.after_step(physics.lumen, physics.substeps, physics.settled)
        self._observation, self._reward, self._terminated, self.last_info = obs, reward, terminated, info

    # -- what the environment reads --------------------------------------------------------------------
    def action_spec(self, physics: LumenControlPhysics) -> specs.DiscreteArray:
        return specs.DiscreteArray(self.lumen_task.n_actions, dtype=np.int64, name="action")

    def observation_spec(self, physics: LumenControlPhysics) -> collections.OrderedDict[str, specs.BoundedArray]:
        return copy.copy(self._observation_spec)

    def get_observation(self, physics: LumenControlPhysics) -> collections.OrderedDict[str, np.ndarray]:
        if self._observation is None:
            raise RuntimeError("call reset() before reading an observation")
        return collections.OrderedDict(
            (name, np.array(value)) for name, value in zip(OBSERVATION_NAMES, self._observation, strict=True)
        )

    def get_reward(self, physics: LumenControlPhysics) -> float:
        return self._reward

    def get_termination(self, physics: LumenControlPhysics) -> float | None:
        """0.0 when the episode terminates, 1.0 at ``max_episode_steps`` (truncation), else None."""
        if self._terminated:
            return 0.0
        return 1.0 if self.episode_step >= self.max_episode_steps else None
