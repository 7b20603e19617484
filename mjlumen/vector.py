"""The batched front end: N copies of the task stepped together on one ``mujoco.batch.Batch``.

:class:`LumenVectorEnv` is a ``gymnasium.vector.VectorEnv`` (``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``). Each copy is a :class:`~mjlumen.env.LumenEnv` used as a
container of one :class:`~mjlumen.task.LumenTask`, one :class:`~mjlumen.physics.LumenPhysics` (its own
model, so its own lumen, and its own data) and one ``np_random``: arguments are checked, lumens loaded and
episodes reset by exactly the single env's code. A step runs the task's stages over the copies, with the
settle stage batched:

    task.before_step(action, physics)                  # per copy: action -> actuator targets
    batch.step(unsettled copies, chunk)                # settle_chunks of mjlumen.physics, then after each chunk:
    speeds_at_rest_rows(batch qvel rows)               #   the speed test of every copy at once (numpy)
    batch.get_data(copy, physics.data)                 #   only a copy whose speeds pass: its whole MjData,
    walls_at_rest(physics.data)                        #   and the wall test on it (is_quasi_static's two parts)
    physics.settle_from(substeps, mark)                # a copy whose walls still relax (and the batch's last
                                                       #   copy) leaves the batch: the single env's loop on
                                                       #   its own data, no copy per check
    physics.settle_at_half_timestep(substeps)          # a copy that stopped making progress unsettled: the
                                                       #   single env's end of such a step, on its own data
    task.after_step(physics, substeps, settled)        # per copy: observation, reward, termination, info

The batch is persistent (one MjData per copy), so that ``get_data`` gives the contacts and the derived
fields one substep behind the state, exactly what ``LumenPhysics.settle`` leaves: observations, rewards and
infos are bit-identical to N single envs (``tests/test_vector.py``). The batch runs each copy on its own
model (``Batch.set_models``, which reads the caller's models in place, no copy; it is set again after
every reset that may have written a lumen). A copy whose lumen needed a model of its own (more
wall slots than the fixed pool) has another data layout and settles on its own with ``LumenPhysics.settle``.
Copies of a fixed setup (one lumen for all) run on one model, which keeps the cache warmer. A copy that
leaves the batch mid-step goes on bit for bit (a batch step is ``mj_step`` on the copy's state row, and
``get_data`` hands it the whole MjData: state, warm start, this step's warning counters); every step
writes each copy's state row anew from its data.

With ``pipeline=True`` the batch runs in a worker thread: it hands each copy over as soon as it has
settled, and this thread computes that copy's observation, reward and info while the other copies still
step (MuJoCo releases the GIL). The numbers do not depend on the order of hand-over; the default (False)
measured faster.
"""

from __future__ import annotations

import queue
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, wait
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco import batch as mjbatch

from mjlumen.env import LumenEnv, action_index
from mjlumen.physics import (
    PROGRESS_SLIDE,
    WALL_RELAX_FLOOR,
    WALL_RELAX_TOLERANCE,
    LumenPhysics,
    SimulationUnstableError,
    making_progress,
    progress_marks,
    settle_chunks,
    speeds_at_rest,
)
from mjlumen.validation import Range

NUM_ENVS_RANGE = Range(1, 4096, integer=True)
"""Allowed number of copies."""

NTHREAD_RANGE = Range(0, 256, integer=True)
"""Allowed batch thread count (0: every CPU, as ``mujoco.batch.Batch``)."""

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _layout(model: mujoco.MjModel) -> tuple[int, ...]:
    """What MjData's layout depends on, to tell which models one batch can run side by side."""
    return (model.nq, model.nv, model.nu, model.na, model.nbody, model.ngeom, model.nsite, model.nbvh, model.ntendon)


# -- the settle criterion over the batch: physics.is_quasi_static, split so that most checks read no copy's data ----
NORM_MARGIN = 1e-9
"""Relative margin around the squared hinge-speed tolerance within which :func:`speeds_at_rest_rows` asks
``speeds_at_rest`` itself: numpy's sum of squares and ``mju_norm``'s differ only in summation order (~1e-15)."""


def speeds_at_rest_rows(
    qvel: np.ndarray, hinges: slice, slide_dof: int, tolerance: float, slide_tolerance: float
) -> np.ndarray:
    """``speeds_at_rest`` of mjlumen.physics for every row of ``qvel`` (copies x nv) at once: a bool per row,
    the same answers as a loop of it (a row within ``NORM_MARGIN`` of the tolerance is decided by that loop)."""
    hinge = qvel[:, hinges]
    norm2 = np.einsum("ij,ij->i", hinge, hinge)
    limit = tolerance * tolerance
    carriage = np.abs(qvel[:, slide_dof]) < slide_tolerance
    rest = carriage & (norm2 < limit * (1.0 - NORM_MARGIN))
    unsure = carriage & ~rest & ~(norm2 > limit * (1.0 + NORM_MARGIN))  # NaN rows too
    for k in np.flatnonzero(unsure).tolist():
        rest[k] = speeds_at_rest(qvel[k], hinges, slide_dof, tolerance, slide_tolerance)
    return rest


def walls_at_rest(data: mujoco.MjData, tissue: frozenset[int], wall_stiffness: float) -> bool:
    """The wall part of ``is_quasi_static`` of mjlumen.physics on one copy's data: every contact with a geom
    in ``tissue`` has |F − k2·Δ| ≤ ``WALL_RELAX_TOLERANCE``·k2·Δ + k2·``WALL_RELAX_FLOOR``.

    The same arithmetic in plain Python floats (a handful of contacts: numpy's per-call cost is most of the
    numpy version's time), so the same answer bit for bit (``tests/test_vector.py`` holds it against
    ``is_quasi_static``); a change of the wall rule there is mirrored here.
    """
    if data.ncon == 0:
        return True
    contact = data.contact
    force = data.efc_force
    floor = wall_stiffness * WALL_RELAX_FLOOR
    for (first, second), dist, address in zip(
        contact.geom.tolist(), contact.dist.tolist(), contact.efc_address.tolist(), strict=True
    ):
        if first in tissue or second in tissue:
            spring = wall_stiffness * max(-dist, 0.0)
            if not abs(float(force[address]) - spring) <= WALL_RELAX_TOLERANCE * spring + floor:
                return False
    return True


class _InlineExecutor:
    """An executor that runs each call at once in the calling thread (``pipeline=False``)."""

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args))
        except BaseException as error:  # handed to the caller, as a thread pool's future does
            future.set_exception(error)
        return future

    def shutdown(self) -> None:
        pass


class LumenVectorEnv(VectorEnv):
    """N copies of an mjlumen env, their settling batched on a thread pool (``mujoco.batch``).

    The same observations, rewards, terminations, truncations and infos, bit for bit, as
    ``gymnasium.vector.SyncVectorEnv`` of N ``gymnasium.make`` single envs with the same seeds and autoreset
    mode; only faster, because the substeps of all unsettled copies run in C on ``nthread`` threads, while
    the copies that have settled are masked out.

    ## Action space
    ``MultiDiscrete([n] * num_envs)`` (``single_action_space`` is the single env's ``Discrete(n)``): one
    integer action per copy, an integer array of shape ``(num_envs,)``. Another shape raises ValueError,
    non-integers TypeError, an integer outside the action set ValueError naming the copy.

    ## Observation space
    ``Box(num_envs, 24)`` float32: row i is copy i's observation (the table of :class:`~mjlumen.env.LumenEnv`).

    ## Rewards, starting state, episode end
    As :class:`~mjlumen.env.LumenEnv`, per copy. Truncation at ``max_episode_steps`` (the registered 150 from
    ``make_vec``), as the ``TimeLimit`` wrapper of ``gymnasium.make``.

    ## Autoreset
    ``autoreset_mode`` as ``SyncVectorEnv``'s (``metadata["autoreset_mode"]``): ``NEXT_STEP`` (default: the
    step after an episode's end resets that copy, returning its start observation, reward 0, no termination
    and its reset info), ``SAME_STEP`` (reset in the ending step; ``info["final_obs"]`` and
    ``info["final_info"]`` hold the last observation and info) or ``DISABLED`` (reset with
    ``reset(options={"reset_mask": mask})``). Infos are dicts of arrays with ``_key`` masks
    (``VectorEnv._add_info``), as ``SyncVectorEnv`` returns them.

    ## Seeding
    ``reset(seed=s)`` seeds copy i with ``s + i`` (a list seeds each copy); every copy has its own
    ``np_random``, so ``Bifurcation-v0`` gives each copy its own lumen per episode.

    ## Unstable simulation
    A MuJoCo divergence warning (NaN, inf, huge state) or full contact buffer in any copy raises
    :class:`~mjlumen.physics.SimulationUnstableError` naming the copy; the env then refuses to step until
    ``reset()``.

    ## Arguments
    - ``num_envs``: number of copies (1–4096).
    - ``nthread``: threads of the batch (0: every CPU, default; 1: one thread).
    - ``pipeline``: run the batch in a worker thread and measure each copy (its observation, reward, info:
      Python) in this thread as soon as it has settled, while the others still step; False (default) does it
      all in this thread, which measured faster (``python -m train.bench_vec``: the GIL hand-overs cost more
      than the overlap saves). Both give the same numbers.
    - ``max_episode_steps``: truncation (None: none).
    - ``autoreset_mode``: an ``AutoresetMode`` or its value.
    - every other keyword: an argument of :class:`~mjlumen.env.LumenEnv` (``lumen``, ``render_mode``, ...),
      checked by it.

    ## Copies
    Not supported: ``copy.deepcopy`` and pickle raise TypeError (the batch and its thread cannot be copied).

    ## Version history
    - v0: first release (issue 11): one ``mujoco.batch.Batch`` over per-copy models.
    """

    def __init__(
        self,
        num_envs: int,
        nthread: int = 0,
        pipeline: bool = False,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **env_kwargs: Any,
    ) -> None:
        self.num_envs = NUM_ENVS_RANGE.check("num_envs", num_envs)
        self.nthread = NTHREAD_RANGE.check("nthread", nthread)
        if max_episode_steps is not None:
            max_episode_steps = Range(1, 10**9, integer=True).check("max_episode_steps", max_episode_steps)
        self.max_episode_steps = max_episode_steps
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            allowed = [mode.value for mode in AutoresetMode]
            raise ValueError(f"autoreset_mode={autoreset_mode!r}: must be one of {allowed}") from None
        self.envs = [LumenEnv(**env_kwargs) for _ in range(self.num_envs)]
        """The copies: each holds its task, physics and np_random (never stepped through ``LumenEnv.step``)."""
        first = self.envs[0]
        self.metadata = {**LumenEnv.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = first.render_mode
        self.single_action_space = first.action_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = first.observation_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.max_substeps = first.max_substeps
        self.settle_tolerance = first.settle_tolerance

        # The batch runs on a template model of the shared layout; each copy's own model is set at every step.
        self._template = LumenPhysics.for_robot(first.robot, first.wall_stiffness, first.timestep)
        self._layout = _layout(self._template.model)
        self.batch = mjbatch.Batch(self._template.model, self.num_envs, self.nthread, persistent=True)
        if not isinstance(pipeline, bool):
            raise TypeError(f"pipeline={pipeline!r}: must be a bool")
        self.pipeline = pipeline
        self._executor = ThreadPoolExecutor(1, "mjlumen-batch") if pipeline else _InlineExecutor()
        # Copies whose walls still relax settle on their own data on this many threads (mj_step releases the GIL).
        nrelax = self.batch.nthread
        self._relax_pool = ThreadPoolExecutor(nrelax, "mjlumen-relax") if nrelax > 1 else None
        self._qvel = self.batch.bind("qvel")
        self._rows = list(self._qvel)  # views: copy i's qvel row, read by the speed test
        self._qpos_rows = list(self.batch.bind("qpos"))  # copy i's qpos row, read by the progress test
        self._hinge_qpos = self._template.hinge_qpos_slice
        self._slide_qpos = int(self._template.slide_qpos)
        self._progress_slide = PROGRESS_SLIDE * self._template.link_length
        self._hinges = self._template._hinge_slice
        self._slide_dof = int(self._template.slide_dof)
        self._slide_tolerance = self.settle_tolerance * self._template.link_length
        self._in_batch = np.zeros(self.num_envs, dtype=bool)
        self._tissue: list[frozenset[int]] = [frozenset()] * self.num_envs  # copy i's wall geoms (walls_at_rest)
        self._tissue_of: list[LumenPhysics | None] = [None] * self.num_envs  # the physics _tissue[i] is of

        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._terminations = np.zeros(self.num_envs, dtype=bool)
        self._truncations = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._observations = np.zeros(self.observation_space.shape, dtype=np.float32)
        self._rewards = np.zeros(self.num_envs, dtype=np.float64)
        # Why step() is refused (the error to raise), None when it is not.
        self._refusal: tuple[type[Exception], str] | None = (RuntimeError, "call reset() before step()")

    # -- the models of the batch -----------------------------------------------------------------------
    def _sync_models(self) -> None:
        """Run each copy on its own model (after a reset may have written a lumen or replaced the model)."""
        models = []
        for i, env in enumerate(self.envs):
            model = env.physics.model
            self._in_batch[i] = _layout(model) == self._layout
            if self._tissue_of[i] is not env.physics:
                self._tissue[i] = frozenset(np.flatnonzero(env.physics.geom_tissue).tolist())
                self._tissue_of[i] = env.physics
            models.append(model if self._in_batch[i] else self._template.model)
        # One model for all when every copy has the same lumen (a fixed setup): the copies' models are then
        # equal field by field, and one model in the cache makes a substep cheaper than N of them.
        lumens = {env.task.lumen.params for env in self.envs}
        if len(lumens) == 1 and self._in_batch.all():
            models = models[0]
        # Set again even if the same objects: set_models documents that an edited model is set again.
        self.batch.set_models(models)

    # -- gymnasium API -------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the copies (all, or ``options["reset_mask"]``); ``seed`` as ``SyncVectorEnv.reset``."""
        infos: dict[str, Any] = {}
        for i, info in enumerate(self.reset_copies(seed=seed, options=options)):
            if info is not None:
                infos = self._add_info(infos, info, i)
        return self._observations.copy(), infos

    def reset_copies(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> list[dict[str, Any] | None]:
        """The reset of :meth:`reset` with per-copy infos (None for a copy not reset); observations in
        :attr:`buffers`."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, Sequence) and not isinstance(seed, str):
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: a list of {len(seeds)} seeds, must have num_envs={self.num_envs}")
        else:
            raise TypeError(f"seed={seed!r}: must be an int, a list of num_envs ints (or None), or None")
        options = dict(options) if options is not None else None
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = options.pop("reset_mask")
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask']={mask!r}: must be a bool array of shape ({self.num_envs},)")
            if not mask.any():
                raise ValueError("options['reset_mask']: must reset at least one copy")
        if self._refusal is not None and not mask.all():
            raise RuntimeError(f"reset every copy first ({self._refusal[1]}): options['reset_mask'] resets only some")
        infos: list[dict[str, Any] | None] = [None] * self.num_envs
        for i in np.flatnonzero(mask).tolist():
            self._observations[i], infos[i] = self.envs[i].reset(seed=seeds[i], options=options)
        self._elapsed[mask] = 0
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset[mask] = False
        self._sync_models()
        self._refusal = None
        return infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every copy (or, in ``NEXT_STEP`` mode, reset the copies whose episode ended at the last step)."""
        infos, finals = self.step_copies(actions)
        if finals:
            vector_infos: dict[str, Any] = {}
            for i, info in enumerate(infos):
                if i in finals:
                    obs, final_info = finals[i]
                    vector_infos = self._add_info(vector_infos, {"final_obs": obs, "final_info": final_info}, i)
                vector_infos = self._add_info(vector_infos, info, i)
        else:
            vector_infos = self._batch_infos(infos)
        return (
            self._observations.copy(),
            self._rewards.copy(),
            self._terminations.copy(),
            self._truncations.copy(),
            vector_infos,
        )

    def _batch_infos(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        """``VectorEnv._add_info`` over the copies in order, one key at a time (the same arrays and ``_key``
        masks; each array typed from the first copy that has the key), for infos of plain values."""
        columns: dict[str, tuple[list[int], list[Any]]] = {}
        for i, info in enumerate(infos):
            for key, value in info.items():
                if key == "final_obs" or isinstance(value, dict):
                    return self._add_infos(infos)
                column = columns.get(key)
                if column is None:
                    column = columns[key] = ([], [])
                column[0].append(i)
                column[1].append(value)
        out: dict[str, Any] = {}
        n = self.num_envs
        for key, (rows, values) in columns.items():
            first = values[0]
            if type(first) in (int, float, bool) or isinstance(first, np.number):
                array = np.zeros(n, dtype=type(first))
                array[rows] = values
            elif isinstance(first, np.ndarray):
                array = np.zeros((n, *first.shape), dtype=first.dtype)
                for row, value in zip(rows, values, strict=True):
                    array[row] = value
            else:
                array = np.full(n, fill_value=None, dtype=object)
                for row, value in zip(rows, values, strict=True):
                    array[row] = value
            mask = np.zeros(n, dtype=np.bool_)
            mask[rows] = True
            out[key] = array
            out[f"_{key}"] = mask
        return out

    def _add_infos(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        vector_infos: dict[str, Any] = {}
        for i, info in enumerate(infos):
            vector_infos = self._add_info(vector_infos, info, i)
        return vector_infos

    def step_copies(self, actions: Any) -> tuple[list[dict[str, Any]], dict[int, tuple[np.ndarray, dict[str, Any]]]]:
        """The step of :meth:`step` with per-copy results, for other vector APIs (``mjlumen.sb3``).

        Leaves the observations, rewards, terminations and truncations in the env's buffers (read them
        with :attr:`buffers`). Returns each copy's info (the single env's dict) and, in ``SAME_STEP`` mode,
        ``{copy: (final observation, final info)}`` of the copies that ended and were reset.
        """
        if self._refusal is not None:
            kind, message = self._refusal
            raise kind(message)
        indices = self._actions(actions)
        mode = self.autoreset_mode
        if mode is AutoresetMode.DISABLED and self._autoreset.any():
            ended = np.flatnonzero(self._autoreset).tolist()
            raise RuntimeError(
                f"copies {ended} ended their episodes: reset them (options={{'reset_mask': mask}}) before step()"
            )
        resetting = self._autoreset if mode is AutoresetMode.NEXT_STEP else np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{}] * self.num_envs
        for i in np.flatnonzero(resetting):
            self._observations[i], infos[i] = self.envs[i].reset()
            self._elapsed[i] = 0
            self._rewards[i] = 0.0
            self._terminations[i] = self._truncations[i] = False
        if resetting.any():
            self._sync_models()
        stepping = ~resetting
        for i in np.flatnonzero(stepping):
            env = self.envs[i]
            env.task.before_step(indices[i], env.physics)
            env.episode_step += 1
        measured = self._settle_and_measure(stepping)
        finals: dict[int, tuple[np.ndarray, dict[str, Any]]] = {}
        for i in np.flatnonzero(stepping).tolist():
            env = self.envs[i]
            obs, reward, terminated, info = measured[i]
            self._elapsed[i] += 1
            truncated = self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps
            self._observations[i] = obs
            self._rewards[i] = reward
            self._terminations[i] = terminated
            self._truncations[i] = truncated
            if mode is AutoresetMode.SAME_STEP and (terminated or truncated):
                finals[i] = (obs, info)
                self._observations[i], info = env.reset()
                self._elapsed[i] = 0
            infos[i] = info
        if finals:
            self._sync_models()
        self._autoreset = self._terminations | self._truncations
        return infos, finals

    @property
    def buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(observations, rewards, terminations, truncations) of the last step or reset: the env's own arrays."""
        return self._observations, self._rewards, self._terminations, self._truncations

    def _actions(self, actions: Any) -> list[int]:
        """One checked action index per copy."""
        array = np.asarray(actions)
        if array.shape != (self.num_envs,):
            raise ValueError(
                f"actions: shape {array.shape}, must be ({self.num_envs},): one action of "
                f"{self.single_action_space} per copy"
            )
        if not np.issubdtype(array.dtype, np.integer):
            raise TypeError(f"actions={actions!r}: must be integers of {self.single_action_space}, not {array.dtype}")
        out = []
        for i, action in enumerate(array):
            try:
                out.append(action_index(action, self.single_action_space))
            except ValueError as error:
                raise ValueError(f"copy {i}: {error}") from None
        return out

    # -- settling --------------------------------------------------------------------------------------
    def _settle_and_measure(self, stepping: np.ndarray) -> dict[int, tuple[np.ndarray, float, bool, dict[str, Any]]]:
        """Settle the stepping copies (the batched ``LumenPhysics.settle``) and measure each: its
        ``task.after_step`` (observation, reward, terminated, info).

        A worker thread runs the batch and hands over each copy once it has settled (its MjData copied back);
        meanwhile this thread measures the copies already handed over (the batch releases the GIL). Every
        copy's numbers depend only on its own model and data, so the order of hand-over changes nothing.
        """
        substeps = np.zeros(self.num_envs, dtype=np.int64)
        settled = np.zeros(self.num_envs, dtype=bool)
        unstable = np.zeros(self.num_envs, dtype=bool)
        batched = stepping & self._in_batch
        state = self.batch.state
        for i in np.flatnonzero(batched).tolist():
            physics = self.envs[i].physics
            mujoco.mj_getState(physics.model, physics.data, state[i], _STATE)
            physics.half_timestep_substeps = 0  # as LumenPhysics.settle at its start: this step's count
        self.batch.warning[batched] = 0
        handed: queue.SimpleQueue[int | None] = queue.SimpleQueue()
        work = self._executor.submit(
            self._settle_batch, np.flatnonzero(batched).tolist(), substeps, settled, unstable, handed
        )
        measured: dict[int, tuple[np.ndarray, float, bool, dict[str, Any]]] = {}
        failures: dict[int, str] = {}
        try:
            # A copy with a model of its own (another layout) settles on its own, as the single env does.
            for i in np.flatnonzero(stepping & ~self._in_batch).tolist():
                try:
                    substeps[i], settled[i] = self.envs[i].physics.settle(self.max_substeps, self.settle_tolerance)
                except SimulationUnstableError as error:
                    failures[i] = error.summary
                    continue
                measured[i] = self._measure(i, int(substeps[i]), bool(settled[i]))
            while (i := handed.get()) is not None:
                if unstable[i]:  # its data holds the counters (copied from the batch, then its own substeps)
                    counts = [warning.number for warning in self.envs[i].physics.data.warning]
                    fired = [f"{mujoco.mjtWarning(w).name} (x{n})" for w, n in enumerate(counts) if n]
                    failures[i] = f"MuJoCo warning at t={self.envs[i].physics.data.time:.3f} s: {', '.join(fired)}"
                    continue
                measured[i] = self._measure(i, int(substeps[i]), bool(settled[i]))
        finally:
            error = work.exception()  # waits for the worker
        if isinstance(error, mjbatch.SimulationError):
            failures.setdefault(int(error.ids[0]), str(error))
        elif error is not None:
            raise error
        if failures:
            first = min(failures)
            self._fail(first, failures[first])
        return measured

    def _settle_batch(
        self,
        active: list[int],
        substeps: np.ndarray,
        settled: np.ndarray,
        unstable: np.ndarray,
        handed: queue.SimpleQueue[int | None],
    ) -> None:
        """The batched settle loop (worker thread): ``settle_chunks`` and ``is_quasi_static`` of mjlumen.physics
        for the ``active`` copies, each handed over (its data copied back) once settled, after the half-timestep
        end of a copy that stopped making progress (``LumenPhysics.settle_at_half_timestep``), or at the cap.

        After each chunk the speed test runs on every active copy's batch row at once
        (:func:`speeds_at_rest_rows`); a copy whose speeds pass is copied back for the wall test
        (:func:`walls_at_rest`) on its own data. Settled, it is handed over; if not (its walls still relax,
        mostly for a few more checks), it leaves the batch and goes on settling on its own data
        (``LumenPhysics.settle_from``, the single env's loop), each further check then without a copy. So does
        the last copy left in the batch. With several threads these copies settle after the batch, shared
        among them.
        """
        batch, envs = self.batch, self.envs
        hinges, slide = self._hinges, self._slide_dof
        tolerance, slide_tolerance = self.settle_tolerance, self._slide_tolerance

        def hand_over(i: int, run: int, fetched: bool = False) -> None:
            substeps[i] = run
            physics = envs[i].physics
            if not fetched:
                batch.get_data(i, physics.data)
            unstable[i] = physics.has_warned()  # the batch's counters of this step came with the data
            handed.put(i)

        qpos_rows, hinge_qpos, slide_qpos = self._qpos_rows, self._hinge_qpos, self._slide_qpos
        marks: dict[int, np.ndarray] = {}  # copy -> qpos at the last progress mark (LumenPhysics.settle)

        def moving(i: int) -> bool:
            # LumenPhysics.settle's progress test after PROGRESS_START: False sends copy i to the half-timestep end.
            mark = marks.get(i)
            marks[i] = qpos_rows[i].copy()
            return mark is None or making_progress(mark, qpos_rows[i], hinge_qpos, slide_qpos, self._progress_slide)

        def half_timestep(i: int, run: int, fetched: bool) -> None:
            # a copy that stopped making progress unsettled: LumenPhysics.settle_from's end, on its own data
            physics = envs[i].physics
            if not fetched:
                batch.get_data(i, physics.data)
            run, settled[i] = physics.settle_at_half_timestep(run, self.max_substeps, tolerance)
            hand_over(i, run, fetched=True)

        def relax(copies: list[tuple[int, int, np.ndarray | None]]) -> None:
            # (copy, substeps run in the batch, its last progress mark): settled on its own data (the single env's loop)
            for i, run, mark in copies:
                run, settled[i] = envs[i].physics.settle_from(run, mark, self.max_substeps, tolerance)
                hand_over(i, run, fetched=True)

        pool = self._relax_pool
        pending: list[tuple[int, int, np.ndarray | None]] = []
        qvel = self._qvel
        total = 0  # every active copy has run the same substeps of this step
        try:
            ids = np.asarray(active, dtype=np.int32)
            progress_at = progress_marks(self.max_substeps)
            for chunk in settle_chunks(self.max_substeps):
                if not ids.size:
                    break
                batch.step(ids, chunk)
                total += chunk
                # every copy's row (cheaper than picking the active ones first)
                rest = speeds_at_rest_rows(qvel, hinges, slide, tolerance, slide_tolerance)[ids]
                done = rest.copy()  # a copy whose speeds pass leaves the batch, settled or not
                relaxing = []
                for k in rest.nonzero()[0].tolist():
                    i = int(ids[k])
                    physics = envs[i].physics
                    batch.get_data(i, physics.data)
                    if walls_at_rest(physics.data, self._tissue[i], physics.wall_stiffness):
                        settled[i] = True
                        hand_over(i, total, fetched=True)
                    else:
                        relaxing.append(i)
                if total in progress_at:
                    for k in (~rest).nonzero()[0].tolist():
                        i = int(ids[k])
                        if not moving(i):  # unsettled, ends as LumenPhysics.settle ends it
                            done[k] = True
                            half_timestep(i, total, fetched=False)
                    still = []
                    for i in relaxing:
                        if moving(i):
                            still.append(i)
                        else:
                            half_timestep(i, total, fetched=True)
                    relaxing = still
                if done.any():
                    ids = ids[~done]
                if ids.size == 1:  # the last copy in the batch: on its own data too, without a batch call a chunk
                    i = int(ids[0])
                    batch.get_data(i, envs[i].physics.data)
                    relaxing.append(i)
                    ids = ids[:0]
                if pool is None:  # one thread: at once, while the copy's data is in cache
                    relax([(i, total, marks.get(i)) for i in relaxing])
                else:
                    pending.extend((i, total, marks.get(i)) for i in relaxing)
            for i in ids.tolist():  # at the cap
                hand_over(i, total)
            if pending:  # after the batch, on its threads: a share of the copies each
                threads = min(len(pending), self.batch.nthread)
                shares = [pool.submit(relax, pending[t::threads]) for t in range(threads)]
                wait(shares)  # all of them, so none still steps when a failure is raised
                for share in shares:
                    share.result()
        finally:
            handed.put(None)

    def _measure(self, i: int, substeps: int, settled: bool) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """Copy i's ``task.after_step`` once settled, and its scene callback's record (as ``LumenEnv.step``)."""
        env = self.envs[i]
        env.physics.finish_step()  # the returned state's kinematics, as LumenPhysics.settle ends
        result = env.task.after_step(env.physics, substeps, settled)
        if env.scene_callback is not None:
            env.scene_callback.record(env.physics)
        return result

    def _fail(self, copy: int, summary: str) -> None:
        """Raise SimulationUnstableError naming the copy; refuse further steps until reset()."""
        step = self.envs[copy].episode_step
        message = f"copy {copy}: the simulation diverged at step {step} of its episode ({summary})"
        self._refusal = (SimulationUnstableError, f"{message}; call reset() before step()")
        raise SimulationUnstableError(message, summary)

    def __getstate__(self) -> dict[str, Any]:
        # The batch (MuJoCo's thread pool and per-copy MjData) and the worker thread cannot be copied.
        raise TypeError(
            "LumenVectorEnv cannot be copied or pickled (it holds a mujoco.batch.Batch and a worker thread): "
            "make a new one with gymnasium.make_vec, or copy the single envs of a SyncVectorEnv"
        )

    # -- rendering and closing -----------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray | None, ...] | None:
        """Each copy's frame (``render_mode="rgb_array"``), as ``SyncVectorEnv.render``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array' to make_vec")
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        self._executor.shutdown()
        if self._relax_pool is not None:
            self._relax_pool.shutdown()
        for env in self.envs:
            env.close()

    @property
    def np_random_seed(self) -> tuple[int, ...]:
        """The seed of each copy's np_random."""
        return tuple(env.np_random_seed for env in self.envs)

    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:
        """Each copy's np_random."""
        return tuple(env.np_random for env in self.envs)
