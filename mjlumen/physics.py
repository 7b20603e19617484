"""The physics of one chain in one lumen: quasi-static settling and every measurement of the chain and walls.

:class:`LumenPhysics` is what dm_control calls a Physics: it owns the MuJoCo model and data and every
measurement a task reads (tip pose, rangefinder rays, measured bend and insertion, wall loads, energies,
stability). It knows nothing of rewards, observations or episodes (:mod:`mjlumen.task`), nor of Gymnasium.

Settling is the MuJoCo replacement for the paper's gradient relaxation.

The paper relaxes the chain after every action by following the energy gradient,
``c ← c + ε∇E``, until ``E = ½Σk1θ² + ½Σk2Δ²`` plateaus. Here MuJoCo does the relaxing: every env step
sets the actuator targets, then steps the damped dynamics until the chain is quasi-static (the norm of
the hinge speeds below a tolerance, and the carriage at rest) or a substep cap is hit; a step that stops
moving unsettled (a limit cycle of the integrator) ends at half the timestep. The settled
configuration is a property of the mechanics (springs k1, walls k2), not of the integrator: a test holds
that two different timestep/damping choices settle to the same shape.

Wall stiffness k2 [N/m] maps to per-link soft-contact settings in :mod:`mjlumen.contact`, fixed at build time.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from mjlumen.model import WALL_GROUPS, compile_model, pool_capacity, write_lumen
from mjlumen.robot import RobotParams
from mjlumen.validation import Range

if TYPE_CHECKING:
    from mjlumen.lumen import Lumen

SETTLE_TOLERANCE = 0.05
"""Quasi-static when the hinge-speed norm is below this [rad/s] and the carriage below it × link_length [m/s]."""

SETTLE_CHUNK = 2
"""Substeps run in C between two convergence checks."""

SETTLE_CHECKS = (2, 8)
"""Substep counts of the first convergence checks; then every ``SETTLE_CHUNK``.

An action that changes nothing (the bend at its limit) settles after 2 substeps; nearly every other needs
at least 8 (a free bend step 10; of 6,000 random and heuristic steps in A-D one settled at 6, none at 4),
so the checks at 4 and 6 are skipped: each costs about as much Python as a substep costs physics.
"""

MAX_SUBSTEPS = 1000
"""Hard substep cap of one env step; a step still unsettled after ``PROGRESS_START`` substeps only goes on
while it makes progress (:func:`making_progress`), then for up to ``HALF_TIMESTEP_SUBSTEPS`` at half the
timestep."""

PROGRESS_START = 200
"""Substeps after which an unsettled step stops at the first ``PROGRESS_WINDOW`` in which the chain did not
move (the cap of one step before issue 11) and ends at half the timestep (``HALF_TIMESTEP_SUBSTEPS``).

Most steps that reach it are not moving on: the chain rests, but for a µm chatter of a link between two wall
capsules that keeps the hinge speeds just above the tolerance, and 2,000 more substeps move its tip by less
than 0.05 mm. A few are a slow transient (a chain buckling past a wall bend, setup C): they go on for up to
``MAX_SUBSTEPS`` instead of ending 5-50% of the diameter short of their rest (``python -m
train.scan_limit_cycles``)."""

HALF_TIMESTEP_SUBSTEPS = 400
"""Substeps at half the timestep that a step which stopped making progress unsettled runs before it ends
(within ``max_substeps``); see :meth:`LumenPhysics.settle_at_half_timestep`.

A step that stops moving unsettled after ``PROGRESS_START`` is mostly a limit cycle of the integrator, not of
the mechanics: a carriage pushed end-on into a wall that overshoots every cycle (setup C, 1 mm at 0.8 s
period; it ended 3.7% of the diameter from its rest) or a link chattering between two wall capsules (1.1%).
At half the timestep both settle, in 62 and 110 substeps, within 0.06% of the diameter of their rest; raising
the joint damping 2-10× instead does not settle the first (``python -m train.probe_unsettled``). Over the
limit-cycle scan 78 steps come here, 55 settle, the rest end within 0.27% of their rest, and at most 110 of
the 400 substeps were needed (``python -m train.scan_limit_cycles``)."""

PROGRESS_WINDOW = 20
"""Substeps over which progress is measured after ``PROGRESS_START``."""

PROGRESS_ANGLE = 2e-3
"""A window makes progress when a hinge turned by more than this [rad] ..."""

PROGRESS_SLIDE = 0.02
"""... or the carriage moved by more than this × link_length [m] (measured: a chatter 0.00001-0.003 rad and
up to 0.01 link lengths a window, a transient 0.01-0.04 rad and 0.05-0.6 link lengths)."""

WALL_RELAX_TOLERANCE = 0.03
"""Quasi-static also needs every wall contact at rest on its spring: its normal force F within this fraction
of k2·Δ (plus ``WALL_RELAX_FLOOR``).

MuJoCo's soft contact is a spring-damper whose penetration relaxes with the slow pole of its reference
dynamics (about 39 ms at τ = 10 ms, ζ = 1.5), slower than the overdamped chain: tested on the hinge and
carriage speeds alone, a step reported settled with the median F/(k2·Δ) at 0.9 and a p10 of 0.37, and a
contact separating from the wall (F = 0, Δ > 0) counted in the wall energy (``python -m train.bench_walls``)."""

WALL_RELAX_FLOOR = 2e-8
"""Penetration [m] of F − k2·Δ always accepted (0.02 mN at k2 = 1000 N/m): together with the 3% a contact
loaded with k2·Δ ≥ 1 mN is within 5%; those below only graze the wall."""


MAX_SETTLE_SUBSTEPS = 100_000
"""Largest substep cap :meth:`LumenPhysics.settle` takes (the envs cap a step at 5000; the offline settles of
calibration and verification run up to 20,000)."""

SETTLE_RANGES: dict[str, Range] = {
    "max_substeps": Range(1, MAX_SETTLE_SUBSTEPS, integer=True),
    "tolerance": Range(0.0, 10.0, "rad/s", open_low=True),  # 0 would never settle
}
"""Allowed ranges of the numeric arguments of :meth:`LumenPhysics.settle` and :meth:`LumenPhysics.settle_from`
(``substeps``: 0 or a count of :func:`check_counts`)."""
_SUBSTEPS_RANGE, _TOLERANCE_RANGE = SETTLE_RANGES["max_substeps"], SETTLE_RANGES["tolerance"]


def speeds_at_rest(qvel: np.ndarray, hinges: slice, slide_dof: int, tolerance: float, slide_tolerance: float) -> bool:
    """The speed part of :func:`is_quasi_static`: hinge-speed norm [rad/s] below ``tolerance`` and carriage
    speed [m/s] below ``slide_tolerance``, from a ``qvel`` vector (the batched env passes a batch row, to skip
    copying a copy's data back while it still moves)."""
    return mujoco.mju_norm(qvel[hinges]) < tolerance and abs(qvel[slide_dof]) < slide_tolerance


def is_quasi_static(
    data: mujoco.MjData,
    hinges: slice,
    slide_dof: int,
    tolerance: float,
    slide_tolerance: float,
    tissue: np.ndarray,
    wall_stiffness: float,
) -> bool:
    """The settle criterion of one chain, from its data alone (a batch evaluates it per copy).

    True when the Euclidean norm of the hinge speeds ``data.qvel[hinges]`` is below ``tolerance``
    [rad/s], the carriage speed ``data.qvel[slide_dof]`` below ``slide_tolerance`` [m/s], and every wall
    contact (one with a geom where the per-geom bool array ``tissue`` is set) carries its spring force:
    |F − k2·Δ| ≤ ``WALL_RELAX_TOLERANCE``·k2·Δ + k2·``WALL_RELAX_FLOOR``, with Δ = −``contact.dist`` and F its
    ``efc_force``, both from the last substep's forward pass. The instrument sheath is left out: its contacts
    at the chain's hinges chatter on a µm scale (two links' end caps on one sheath point, the solver's split of
    the force between them not unique), and it is not tissue.
    """
    if not speeds_at_rest(data.qvel, hinges, slide_dof, tolerance, slide_tolerance):
        return False
    if data.ncon == 0:
        return True
    # A Python loop over the few contacts: half the time of the numpy expression (each small numpy call
    # costs about a µs), with the same float arithmetic, so the same decisions.
    contact = data.contact
    force = data.efc_force
    floor = wall_stiffness * WALL_RELAX_FLOOR
    for (first, second), dist, address in zip(
        contact.geom.tolist(), contact.dist.tolist(), contact.efc_address.tolist(), strict=True
    ):
        if tissue[first] or tissue[second]:
            spring = wall_stiffness * max(-dist, 0.0)
            if not abs(force[address] - spring) <= WALL_RELAX_TOLERANCE * spring + floor:
                return False
    return True


# -- the settle schedule and warnings, shared by LumenPhysics.settle and the batched env (mjlumen.vector) ------
UNSTABLE_WARNINGS = tuple(
    int(w)
    for w in (
        mujoco.mjtWarning.mjWARN_BADQACC,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_CONTACTFULL,
        mujoco.mjtWarning.mjWARN_CNSTRFULL,
    )
)
"""The MuJoCo warnings that make a step unstable (see :meth:`LumenPhysics.check_stable`)."""


def making_progress(
    qpos_before: np.ndarray, qpos: np.ndarray, hinges: slice, slide_qpos: int, slide_tolerance: float
) -> bool:
    """Did the chain move over a ``PROGRESS_WINDOW``: a hinge by more than ``PROGRESS_ANGLE`` [rad] or the
    carriage by more than ``slide_tolerance`` [m] (``PROGRESS_SLIDE`` × link_length)? From two qpos vectors."""
    turned = float(np.abs(qpos[hinges] - qpos_before[hinges]).max())
    return turned > PROGRESS_ANGLE or abs(float(qpos[slide_qpos] - qpos_before[slide_qpos])) > slide_tolerance


@functools.lru_cache(maxsize=8)
def progress_marks(max_substeps: int) -> frozenset[int]:
    """Substep counts at which a settle compares qpos with the last mark: every ``PROGRESS_WINDOW`` from
    ``PROGRESS_START`` on (the first mark is taken one window before); cached, as every step asks."""
    return frozenset(range(PROGRESS_START - PROGRESS_WINDOW, max_substeps, PROGRESS_WINDOW))


def settle_chunks(max_substeps: int) -> Iterator[int]:
    """The substeps to run before each convergence check of one settle: ``SETTLE_CHECKS``, then every
    ``SETTLE_CHUNK``, the last chunk cut at ``max_substeps``."""
    substeps = 0
    checks = iter(SETTLE_CHECKS)
    while substeps < max_substeps:
        chunk = min(next(checks, substeps + SETTLE_CHUNK), max_substeps) - substeps
        yield chunk
        substeps += chunk


@functools.lru_cache(maxsize=8)
def check_counts(max_substeps: int) -> frozenset[int]:
    """The substep counts at which a settle of ``max_substeps`` checks convergence (the ends of
    :func:`settle_chunks`): where :meth:`LumenPhysics.settle_from` may continue a step."""
    counts, done = set(), 0
    for chunk in settle_chunks(max_substeps):
        done += chunk
        counts.add(done)
    return frozenset(counts)


class SimulationUnstableError(RuntimeError):
    """The simulation produced NaN/inf state or MuJoCo raised a warning (divergence, full buffers).

    Attributes:
        summary: the warnings and the sim time, without the state dump of the message.
    """

    def __init__(self, message: str, summary: str | None = None) -> None:
        super().__init__(message)
        self.summary = summary or message


@dataclass
class WallLoad:
    """Wall contacts of the current state.

    Attributes:
        penetration: Δ of every link-wall contact [m] (≥ 0).
        force: normal force of every link-wall contact [N] (≥ 0).
        link: index of the link in each contact.
    """

    penetration: np.ndarray
    force: np.ndarray
    link: np.ndarray

    @property
    def peak_force(self) -> float:
        """Largest total wall force on one link [N] (0 without contact).

        A link touching two wall capsules where a wall polyline bends (a capsule joint) has two contacts;
        their forces add up, as the tissue there feels both.
        """
        if not self.force.size:
            return 0.0
        return float(np.bincount(self.link, weights=self.force).max())


_NUMBER = attrgetter("number")
_BOUND = ("_hinge_qvel", "_hinge_angles", "_slide_qvel", "_slide_qpos", "_bend_angles", "_warnings")  # see _bind
_NO_LOAD = WallLoad(np.zeros(0), np.zeros(0), np.zeros(0, dtype=int))

SceneCallback = Callable[["LumenPhysics", mujoco.MjvScene], None]
"""Decorates a scene after ``update_scene`` and before it is drawn (dm_control's ``scene_callback``)."""


class LumenPhysics:
    """Runtime physics of one compiled mjlumen model: settle, check stability, measure the chain and walls.

    Args:
        model: a compiled model from :func:`mjlumen.model.build_model`.
        data: its data.
        n_links: number of links.
        wall_stiffness: k2 [N/m].
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, n_links: int, wall_stiffness: float):
        self.model = model
        self.data = data
        self.n_links = n_links
        self.wall_stiffness = float(wall_stiffness)
        name = mujoco.mj_name2id
        obj = mujoco.mjtObj
        self.link_geoms = np.array([name(model, obj.mjOBJ_GEOM, f"link_{i}_geom") for i in range(n_links)])
        self.link_bodies = np.array([name(model, obj.mjOBJ_BODY, f"link_{i}") for i in range(n_links)])
        hinges = [name(model, obj.mjOBJ_JOINT, f"hinge_{i}") for i in range(n_links)]
        self.hinge_joints = np.array(hinges)
        self.hinge_qpos = model.jnt_qposadr[hinges]
        self.hinge_dof = model.jnt_dofadr[hinges]
        slide = name(model, obj.mjOBJ_JOINT, "insertion")
        self.slide_dof = model.jnt_dofadr[slide]
        self.slide_qpos = model.jnt_qposadr[slide]
        self.tip_site = name(model, obj.mjOBJ_SITE, "tip")
        self.insert_actuator = name(model, obj.mjOBJ_ACTUATOR, "insert")
        self.bend_actuator = name(model, obj.mjOBJ_ACTUATOR, "bend")
        # The bending section: the hinges the tendon ``bend`` sums (the last ones of the chain).
        tendon = name(model, obj.mjOBJ_TENDON, "bend")
        first = model.tendon_adr[tendon]
        bend_joints = model.wrap_objid[first : first + model.tendon_num[tendon]]
        self.bend_qpos = model.jnt_qposadr[bend_joints]
        self.stiffness = model.jnt_stiffness[hinges].copy()
        self.link_length = float(model.body_pos[self.link_bodies[1], 0])
        self.link_radius = float(model.geom_size[self.link_geoms[0], 0])
        consecutive = (np.diff(self.hinge_dof) == 1).all() and (np.diff(self.hinge_qpos) == 1).all()
        if not consecutive or (np.diff(self.bend_qpos) != 1).any():
            raise ValueError("model layout: the hinges must be consecutive degrees of freedom (chain order)")
        self.hinge_qpos_slice = slice(int(self.hinge_qpos[0]), int(self.hinge_qpos[-1]) + 1)
        self._bind()
        self._warnings_seen = self._warning_count()  # counted once per step; reset() zeroes it
        self.half_timestep_substeps = 0  # of the last settle (settle_at_half_timestep)
        # geom id → link index (or -1), and which geoms are lumen tissue (walls, not the sheath).
        self.geom_link = np.full(model.ngeom, -1)
        self.geom_link[self.link_geoms] = np.arange(n_links)
        self.geom_tissue = np.array([model.geom(g).name.startswith("wall_") for g in range(model.ngeom)])
        self._no_tissue = np.zeros_like(self.geom_tissue)
        self._tissue_set = frozenset(np.flatnonzero(self.geom_tissue).tolist())
        self._geom_link_list = self.geom_link.tolist()
        if (model.body_weldid[model.geom_bodyid[self.geom_tissue]] != 0).any():
            raise ValueError("model layout: the wall_* geoms must belong to static bodies (welded to the world)")
        # Rangefinders: the geom groups they see, and the fan of directions of the last rays() call.
        self._ray_geom = np.zeros(1, dtype=np.int32)
        self._ray_groups = np.zeros(6, dtype=np.uint8)
        self._ray_groups[list(WALL_GROUPS)] = 1
        self._ray_angles: tuple[float, ...] = ()
        self._ray_tip_frame: list[tuple[float, float]] = []
        self._ray_dirs: list[np.ndarray] = []

    @classmethod
    def for_robot(
        cls,
        robot: RobotParams,
        wall_stiffness: float,
        timestep: float | None = None,
        capacity: dict[str, int] | None = None,
    ) -> LumenPhysics:
        """The physics of ``robot`` with an empty wall pool (:func:`~mjlumen.model.compile_model`, compiled once
        per robot and settings): :meth:`write_lumen` writes each lumen into it, with no recompile.

        Args:
            robot: the chain.
            wall_stiffness: k2 [N/m].
            timestep: integration timestep [s]; None keeps the base model's.
            capacity: wall slots per wall body; None holds every lumen the default sampler draws.
        """
        model = compile_model(robot, wall_stiffness, timestep, capacity)
        return cls(model, mujoco.MjData(model), robot.n_links, wall_stiffness)

    @classmethod
    def for_lumen(
        cls,
        lumen: Lumen,
        robot: RobotParams,
        wall_stiffness: float,
        goal: tuple[float, float] | None = None,
        timestep: float | None = None,
    ) -> LumenPhysics:
        """The physics of ``robot`` in ``lumen`` (a pool sized for it, the lumen written; see :meth:`for_robot`).

        Args:
            lumen: the lumen geometry.
            robot: the chain.
            wall_stiffness: k2 [N/m].
            goal: position of the goal marker in the entry frame [m] (visual only), hidden if None.
            timestep: integration timestep [s]; None keeps the base model's.
        """
        physics = cls.for_robot(robot, wall_stiffness, timestep, pool_capacity(lumen))
        physics.write_lumen(lumen, goal)
        return physics

    def write_lumen(self, lumen: Lumen, goal: tuple[float, float] | None = None, reset: bool = True) -> None:
        """Make ``lumen`` the model's lumen: its walls, entry faces, goal marker [m] and cameras written into the
        model's fields (:func:`~mjlumen.model.write_lumen`), the layout unchanged; then :meth:`reset`, unless
        ``reset`` is False (the caller resets before it measures, e.g. at an episode's start: the data's
        derived quantities are the previous lumen's until then).

        Raises:
            PoolCapacityError: the lumen needs more wall slots than the pool holds (nothing is written).
            ValueError: the lumen is too narrow for the robot (nothing is written).
        """
        write_lumen(self.model, lumen, goal)
        if reset:
            self.reset()

    def _bind(self) -> None:
        """Cache views into ``data`` and its warning counters: the settle loop and the measurements read them.

        A copy or an unpickled physics rebinds them to its own ``data``; copied views would point at
        detached arrays, and MuJoCo's warning objects cannot be pickled.
        """
        data = self.data
        self._hinge_slice = slice(int(self.hinge_dof[0]), int(self.hinge_dof[-1]) + 1)
        self._hinge_qvel = data.qvel[self._hinge_slice]
        self._slide_qvel = data.qvel[self.slide_dof : self.slide_dof + 1]
        self._hinge_angles = data.qpos[self.hinge_qpos[0] : self.hinge_qpos[-1] + 1]
        self._slide_qpos = data.qpos[self.slide_qpos : self.slide_qpos + 1]
        self._bend_angles = data.qpos[self.bend_qpos[0] : self.bend_qpos[-1] + 1]
        self._warnings = [data.warning[w] for w in UNSTABLE_WARNINGS]

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for name in _BOUND:
            del state[name]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()

    # -- state -----------------------------------------------------------------------------------
    def reset(self, insertion: float | None = None, bend: float = 0.0) -> None:
        """Chain straight and at rest, derived quantities computed.

        Args:
            insertion: carriage position and insertion target [m]; None leaves the chain retracted (tip at
                the lumen entry) with both actuator targets at zero.
            bend: tip bend target [rad] (with ``insertion``).
        """
        mujoco.mj_resetData(self.model, self.data)  # also zeroes the warning counters
        self._warnings_seen = 0
        if insertion is not None:
            # Set before the one mj_forward: a forward of qpos0 first leaves nothing that the second does not
            # overwrite (mj_forward reads only the state; the warm start is written by mj_step), so the data
            # is that of resetting, forwarding, setting and forwarding again, bit for bit (test_reset_shortcuts).
            self.data.qpos[self.slide_qpos] = insertion
            self.set_targets(insertion, bend)
        mujoco.mj_forward(self.model, self.data)

    def set_targets(self, insertion: float, bend: float) -> None:
        """Actuator targets: insertion depth of the carriage [m] and tip bend [rad]."""
        ctrl = self.data.ctrl
        ctrl[self.insert_actuator] = insertion
        ctrl[self.bend_actuator] = bend

    # -- settling ----------------------------------------------------------------------------------
    def settle(
        self, max_substeps: int = MAX_SUBSTEPS, tolerance: float = SETTLE_TOLERANCE, relax_walls: bool = True
    ) -> tuple[int, bool]:
        """Step until quasi-static or the cap; returns (substeps run, settled).

        Quasi-static (:func:`is_quasi_static`): the Euclidean norm of the hinge speeds is below ``tolerance``
        [rad/s], the carriage speed below ``tolerance`` × link_length [m/s] and every wall contact at rest on
        its spring (F within ``WALL_RELAX_TOLERANCE`` of k2·Δ). Checked after ``SETTLE_CHECKS`` substeps,
        then every ``SETTLE_CHUNK``; then the kinematics of the returned state (:meth:`finish_step`). After
        ``PROGRESS_START`` substeps an unsettled step stops at the first ``PROGRESS_WINDOW`` in which the chain
        did not move (:func:`making_progress`) and ends at half the timestep
        (:meth:`settle_at_half_timestep`: settled, or False after ``HALF_TIMESTEP_SUBSTEPS``), and at
        ``max_substeps`` at the latest.
        ``relax_walls=False`` drops the wall test (the criterion before issue 11, for comparisons).

        Raises:
            SimulationUnstableError: MuJoCo warned during these substeps (see :meth:`check_stable`).
        """
        warnings_before = self._warnings_seen
        self.half_timestep_substeps = 0
        substeps, settled = self.settle_from(0, None, max_substeps, tolerance, relax_walls)
        self.check_stable(warnings_before)
        self.finish_step()
        return substeps, settled

    def settle_from(
        self,
        substeps: int,
        mark: np.ndarray | None,
        max_substeps: int = MAX_SUBSTEPS,
        tolerance: float = SETTLE_TOLERANCE,
        relax_walls: bool = True,
    ) -> tuple[int, bool]:
        """The loop of :meth:`settle` from a step that has run ``substeps`` substeps (a count after one of its
        checks, which found it unsettled) and took its last progress mark ``mark`` (qpos, or None): returns
        (substeps run in all, settled). The batched env continues a copy here once its speeds have passed.
        Neither checks the warnings nor calls :meth:`finish_step` (:meth:`settle` does both).

        Raises:
            ValueError, TypeError: an argument outside :data:`SETTLE_RANGES` or of the wrong kind, ``substeps``
                not 0 nor a count of :func:`check_counts` (up to ``max_substeps``), ``mark`` not None nor a qpos
                vector, ``relax_walls`` not a bool; each naming it, its value and what is allowed.
        """
        max_substeps, tolerance = self._checked(substeps, max_substeps, tolerance, relax_walls)
        if mark is not None and getattr(mark, "shape", None) != (self.model.nq,):
            shape = getattr(mark, "shape", type(mark).__name__)
            raise ValueError(f"mark: must be None or a qpos array of shape ({self.model.nq},), not {shape}")
        m, d = self.model, self.data
        hinges, slide, k2 = self._hinge_slice, int(self.slide_dof), self.wall_stiffness
        tissue = self.geom_tissue if relax_walls else self._no_tissue
        slide_tolerance = tolerance * self.link_length
        marks = progress_marks(max_substeps)
        hinge_qpos, slide_qpos = self.hinge_qpos_slice, int(self.slide_qpos)
        progress_slide = PROGRESS_SLIDE * self.link_length
        done = 0
        for chunk in settle_chunks(max_substeps):
            done += chunk
            if done <= substeps:  # run before
                continue
            mujoco.mj_step(m, d, chunk)
            if is_quasi_static(d, hinges, slide, tolerance, slide_tolerance, tissue, k2):
                return done, True
            if done in marks:
                if mark is not None and not making_progress(mark, d.qpos, hinge_qpos, slide_qpos, progress_slide):
                    return self.settle_at_half_timestep(done, max_substeps, tolerance, relax_walls)
                mark = d.qpos.copy()
        return done, False

    def settle_at_half_timestep(
        self,
        substeps: int,
        max_substeps: int = MAX_SUBSTEPS,
        tolerance: float = SETTLE_TOLERANCE,
        relax_walls: bool = True,
    ) -> tuple[int, bool]:
        """The end of a step that has run ``substeps`` substeps and stopped making progress unsettled: up to
        ``HALF_TIMESTEP_SUBSTEPS`` more (and ``max_substeps`` in all) at half the model's timestep, checked
        every ``SETTLE_CHUNK`` with :func:`is_quasi_static`; returns (substeps run in all, settled). The
        timestep is restored before it returns, and the substeps run at half of it are kept in
        ``half_timestep_substeps`` (which :meth:`settle` zeroes at its start). Only a step that would otherwise
        end unsettled comes here, so every step that settles at the model's timestep is unchanged.

        Raises:
            ValueError, TypeError: as :meth:`settle_from` (``substeps`` a check count of a settle of
                ``max_substeps``, ``max_substeps`` and ``tolerance`` in :data:`SETTLE_RANGES`, ``relax_walls``
                a bool).
        """
        max_substeps, tolerance = self._checked(substeps, max_substeps, tolerance, relax_walls)
        m, d = self.model, self.data
        hinges, slide, k2 = self._hinge_slice, int(self.slide_dof), self.wall_stiffness
        tissue = self.geom_tissue if relax_walls else self._no_tissue
        slide_tolerance = tolerance * self.link_length
        budget = min(max_substeps, substeps + HALF_TIMESTEP_SUBSTEPS)
        first = substeps
        timestep = m.opt.timestep
        m.opt.timestep = timestep / 2.0
        try:
            while substeps < budget:
                chunk = min(SETTLE_CHUNK, budget - substeps)
                mujoco.mj_step(m, d, chunk)
                substeps += chunk
                if is_quasi_static(d, hinges, slide, tolerance, slide_tolerance, tissue, k2):
                    return substeps, True
        finally:
            m.opt.timestep = timestep
            self.half_timestep_substeps = substeps - first
        return substeps, False

    @classmethod
    def _checked(
        cls, substeps: object, max_substeps: object, tolerance: object, relax_walls: object
    ) -> tuple[int, float]:
        """The arguments of a settle's loop checked (each error naming the parameter, its value and what is
        allowed): (max_substeps, tolerance) as numbers. The common case (a plain int and float inside the
        ranges, a first check) skips the checks' cost, 5 µs of a step."""
        if type(max_substeps) is not int or not _SUBSTEPS_RANGE.low <= max_substeps <= _SUBSTEPS_RANGE.high:
            max_substeps = _SUBSTEPS_RANGE.check("max_substeps", max_substeps)
        if type(tolerance) is not float or not _TOLERANCE_RANGE.low < tolerance <= _TOLERANCE_RANGE.high:
            tolerance = _TOLERANCE_RANGE.check("tolerance", tolerance)
        if substeps != 0 or type(substeps) is not int:
            cls._check_start(substeps, max_substeps)
        if not isinstance(relax_walls, bool | np.bool_):
            raise TypeError(f"relax_walls={relax_walls!r}: must be a bool, not {type(relax_walls).__name__}")
        return max_substeps, tolerance

    @staticmethod
    def _check_start(substeps: object, max_substeps: int) -> None:
        """Raise naming ``substeps`` unless it is 0 or a check count of a settle of ``max_substeps``."""
        Range(0, max_substeps, integer=True).check("substeps", substeps)
        if substeps and substeps not in check_counts(max_substeps):
            first = sorted(check_counts(max_substeps))[:4]
            raise ValueError(
                f"substeps={substeps!r}: must be 0 or a count at which a settle of max_substeps={max_substeps} checks "
                f"convergence ({', '.join(map(str, first))}, … every {SETTLE_CHUNK}, up to {max_substeps})"
            )

    def finish_step(self) -> None:
        """Positions, frames and geom poses of the returned state (``mj_kinematics``).

        ``mj_step`` integrates after its forward pass, so ``site_xpos`` and the geom poses it leaves describe
        the state one substep before the returned ``qpos``; the tip, the rangefinders and the renderer read
        them. Contacts and forces stay those of that forward pass, the pair they were computed from.
        """
        mujoco.mj_kinematics(self.model, self.data)

    def _warning_count(self) -> int:
        return sum(map(_NUMBER, self._warnings))

    def has_warned(self) -> bool:
        """Whether one of the warnings :meth:`check_stable` raises on has fired (counted in the data since its
        reset, or since the batched env zeroed its batch's counters at a step's start).

        The counts, not ``lastinfo``: that is the warning's argument (the dof of a NaN speed, 0 for the carriage).
        """
        return self._warning_count() > 0

    def check_stable(self, warnings_before: int = 0) -> None:
        """Raise SimulationUnstableError on MuJoCo warnings raised since ``warnings_before``.

        MuJoCo checks every substep for NaN, inf or huge positions, velocities and accelerations
        (mjWARN_BADQPOS, BADQVEL, BADQACC); it then resets the data and carries on, which would hide the
        divergence. Full contact/constraint buffers would drop contacts (tunnelling). Either is an error.
        """
        count = self._warning_count()
        self._warnings_seen = count
        if count > warnings_before:
            d = self.data
            fired = [f"{mujoco.mjtWarning(i).name} (x{w.number})" for i, w in enumerate(d.warning) if w.number > 0]
            summary = f"MuJoCo warning at t={d.time:.3f} s: {', '.join(fired)}"
            raise SimulationUnstableError(f"{summary}; qpos={d.qpos}, qvel={d.qvel}", summary)

    # -- the chain -------------------------------------------------------------------------------
    def tip_pose(self) -> tuple[float, float, float, float]:
        """(x [m], y [m], cos, sin of the heading) of the tip in the entry frame, as plain floats."""
        tip = self.data.site_xpos[self.tip_site]
        frame = self.data.site_xmat[self.tip_site]  # the tip's x axis is its heading: (cos, sin) in column 0
        return float(tip[0]), float(tip[1]), float(frame[0]), float(frame[3])

    def tip_position(self) -> np.ndarray:
        """Tip position (x, y) [m] in the entry frame (a new array)."""
        return self.data.site_xpos[self.tip_site, :2].copy()

    def tip_heading(self) -> float:
        """Tip heading [rad], counter-clockwise from the entry axis +x."""
        _, _, cos_h, sin_h = self.tip_pose()
        return math.atan2(sin_h, cos_h)

    def measured_bend(self) -> float:
        """Actual tip bend [rad]: the sum of the bending section's hinge angles."""
        return sum(self._bend_angles.tolist())

    def measured_insertion(self) -> float:
        """Actual insertion depth [m]: the carriage position (a pushed-back carriage reads below 0)."""
        return float(self._slide_qpos[0])

    def rays(self, angles: Sequence[float], cutoff: float, cos_h: float, sin_h: float) -> list[float]:
        """Distances [m] from the tip to the walls and the sheath along a fan of rays, cut off at ``cutoff``.

        Args:
            angles: ray directions relative to the tip heading [rad] (the same sequence every call is cheapest).
            cutoff: range of the rangefinders [m]; farther walls (or none) read as this value.
            cos_h, sin_h: the tip heading, as :meth:`tip_pose` returns it.
        """
        if angles is not self._ray_angles:
            self._ray_angles = angles
            self._ray_tip_frame = [(math.cos(a), math.sin(a)) for a in angles]
            self._ray_dirs = [np.zeros(3) for _ in angles]
        # One mj_ray per direction is faster here than mj_multiRay (measured 7.8 vs 11.5 µs for 5 rays).
        model, d, groups, geom = self.model, self.data, self._ray_groups, self._ray_geom
        tip = d.site_xpos[self.tip_site]
        distances = []
        for (ray_cos, ray_sin), direction in zip(self._ray_tip_frame, self._ray_dirs, strict=True):
            direction[0] = ray_cos * cos_h - ray_sin * sin_h  # the ray rotated by the tip heading
            direction[1] = ray_cos * sin_h + ray_sin * cos_h
            distance = mujoco.mj_ray(model, d, tip, direction, groups, 1, -1, geom)
            distances.append(cutoff if distance < 0.0 or distance > cutoff else distance)
        return distances

    # -- loads and energy --------------------------------------------------------------------------
    def wall_load(self) -> WallLoad:
        """Penetrations [m] and normal forces [N] of all link-wall contacts (frictionless, condim 1).

        Only lumen tissue counts (``wall_*`` geoms); contacts with the instrument sheath are left out.
        """
        d = self.data
        if d.ncon == 0:
            return _NO_LOAD
        contact = d.contact
        geom = contact.geom
        # Either column may hold the wall geom (MuJoCo orders a pair by geom type, then by body).
        first_is_wall = self.geom_tissue[geom[:, 0]]
        tissue = first_is_wall | self.geom_tissue[geom[:, 1]]
        if not tissue.any():
            return _NO_LOAD
        penetration = -contact.dist[tissue]
        np.maximum(penetration, 0.0, out=penetration)
        force = d.efc_force[contact.efc_address[tissue]]
        np.maximum(force, 0.0, out=force)
        link_geom = np.where(first_is_wall, geom[:, 1], geom[:, 0])[tissue]
        return WallLoad(penetration, force, self.geom_link[link_geom])

    def _tissue_contacts(self) -> list[tuple[int, int, float, float]]:
        """(wall geom, link index, distance [m], normal force [N]) of every link-wall contact.

        Either geom of a MuJoCo contact may be the wall (it orders a pair by geom type, then by body).
        A Python loop over a handful of contacts beats a chain of small numpy calls here.
        """
        d = self.data
        if d.ncon == 0:
            return []
        contact, tissue, link_of, force = d.contact, self._tissue_set, self._geom_link_list, d.efc_force
        found = []
        for (first, second), dist, address in zip(
            contact.geom.tolist(), contact.dist.tolist(), contact.efc_address.tolist(), strict=True
        ):
            if first in tissue:
                found.append((first, link_of[second], dist, float(force[address])))
            elif second in tissue:
                found.append((second, link_of[first], dist, float(force[address])))
        return found

    def wall_summary(self) -> tuple[float, float]:
        """(peak wall contact force [N], wall energy ½ΣF²/k2 [J]) of the current state, cheaply.

        The same numbers as :meth:`wall_load` and :meth:`wall_energy`, for the hot path of every step (no
        per-contact arrays kept).
        """
        per_link: dict[int, float] = {}
        force2 = 0.0
        for _, link, _, force in self._tissue_contacts():
            if force > 0.0:
                per_link[link] = per_link.get(link, 0.0) + force
                force2 += force * force
        peak = max(per_link.values(), default=0.0)
        return peak, 0.5 * force2 / self.wall_stiffness

    def wall_forces(self) -> dict[int, float]:
        """Total normal force [N] on each lumen wall geom in contact (geom id → force), for rendering."""
        forces: dict[int, float] = {}
        for wall, _, _, force in self._tissue_contacts():
            forces[wall] = forces.get(wall, 0.0) + max(force, 0.0)
        return forces

    def joint_energy(self) -> float:
        """½Σk1θ² [J], from ``mj_energyPos`` (the joint springs' potential; no gravity, no tendon springs)."""
        mujoco.mj_energyPos(self.model, self.data)
        return float(self.data.energy[0])

    def wall_energy(self, load: WallLoad | None = None) -> float:
        """Wall energy ½Σk2Δ² [J] over wall contacts, as ½ΣF²/k2 from their forces.

        At rest on its spring a contact has F = k2·Δ and both agree; the force form is the equilibrium's
        value also while a penetration still lags its force (by up to ``WALL_RELAX_TOLERANCE`` at a settled
        step), as the force is what the chain's balance sets.
        """
        load = load or self.wall_load()
        return float(0.5 * np.dot(load.force, load.force) / self.wall_stiffness)

    # -- rendering -------------------------------------------------------------------------------
    def render(
        self,
        renderer: mujoco.Renderer,
        camera: str | int | mujoco.MjvCamera = -1,
        scene_option: mujoco.MjvOption | None = None,
        scene_callback: SceneCallback | None = None,
    ) -> np.ndarray:
        """A frame of the current state, as dm_control's ``Physics.render``: (H, W, 3) uint8.

        The renderer (an OpenGL context) belongs to the caller, so that the physics copies and pickles;
        ``scene_callback(physics, scene)`` may decorate the scene before it is drawn.
        """
        renderer.update_scene(self.data, camera=camera, scene_option=scene_option)
        if scene_callback is not None:
            scene_callback(self, renderer.scene)
        return renderer.render()
