"""Procedural MJCF: the robot chain inside the lumen walls, built with ``mujoco.MjSpec``.

The base file ``mjlumen/assets/base.xml`` holds everything fixed (options, default classes, materials,
lights, cameras); :func:`build_model` adds only what repeats, dm_control style:

- the insertion carriage ``carriage`` on the slide joint ``insertion`` (entry axis +x), driven by the
  position actuator ``insert`` [m];
- links ``link_0`` … ``link_{N-1}``, each a capsule ``link_i_geom`` on ``hinge_i`` (z) with stiffness k1;
- the fixed tendon ``bend`` summing the last ``bend_joints`` hinge angles, driven by the position actuator
  ``bend`` [rad] (the tip bend);
- the sites ``tip`` (distal end, +x = tip heading) and ``goal`` (green marker);
- the wall capsules ``<wall name>_<k>`` (e.g. ``wall_trunk_left_3``) along every wall polyline of the
  :class:`~mjlumen.lumen.Lumen` and ``wall_carina_tip``, offset outward so that their inner surface is
  the lumen wall (:mod:`mjlumen.walls`);
- the sheath (instrument channel) ``sheath_left``/``sheath_right`` that guides the chain before the entry,
  and the entry faces ``entry_left``/``entry_right`` closing the gap between sheath and lumen.

Wall compliance (k2 in N/m) comes from soft-contact settings on the link geoms (which have the higher
``priority``, so their ``solref``/``solimp`` are the ones used), solved per link at build time; see
:mod:`mjlumen.contact` for how k2 maps to ``solref``/``solimp`` and how it was calibrated.

A lumen without a recompile: :func:`compile_model` compiles the robot once per robot, wall stiffness and
timestep with a fixed pool of wall slots (cached), and :func:`write_lumen` writes a lumen into its fields
(walls, entry faces, goal marker, cameras, and what the compiler derives from them) in about 0.3 ms; the
model is then the one :func:`build_model` compiles for that lumen, with the same contacts, rays and frames,
and every lumen's model has the same layout (``mujoco.batch``). See the section "A lumen written into a
compiled model" below.
"""

from __future__ import annotations

import copy
import functools
import itertools
import math
import weakref
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np

from mjlumen.contact import WALL_STIFFNESS_RANGE, link_contact_settings

if TYPE_CHECKING:
    from mjlumen.lumen import Lumen
from mjlumen.robot import RobotParams
from mjlumen.validation import Range
from mjlumen.walls import CARINA_TIP, WALL_RADIUS, CapsuleTable, WallRun, capsule_table, wall_capsules, wall_runs

GOAL_MARKER_SIZE = 0.175
"""Radius of the goal marker, in lumen diameters (visual only)."""

SHEATH_CLEARANCE = 0.00025
"""Radial clearance between the robot and the sheath wall [m]."""

TIMESTEP_RANGE = Range(2e-3, 5e-3, "s")
"""Accepted integration timesteps [s] of :func:`build_model` (and the env's ``timestep``): where the model is
verified (``python -m train.verify_ranges``, ``tests/test_ranges.py``). Below 2 ms the settled shapes drift
more than 2% of the lumen diameter from the 5 ms ones (the contact time constant is 2 timesteps) and steps
start to hit the substep cap; above 5 ms the insertion servo overshoots (kp·dt/b > 1) and the tip tunnels
through the walls."""

WALL_GROUPS = (1, 3)
"""Geom groups that rangefinder rays see: lumen walls (1) and sheath (3)."""


def _base_spec() -> mujoco.MjSpec:
    xml = resources.files("mjlumen").joinpath("assets/base.xml").read_text()
    return mujoco.MjSpec.from_string(xml)


def _add_robot(spec: mujoco.MjSpec, robot: RobotParams) -> None:
    world = spec.worldbody
    carriage = world.add_body(name="carriage", pos=[-robot.length, 0.0, 0.0])
    # The carriage's dynamics are set by the slide's armature and damping; its marker geom only gives it
    # the small mass that MuJoCo needs for a moving body.
    carriage.add_geom(
        name="carriage_marker",
        default=spec.find_default("visual"),
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[robot.link_radius, 0.0, 0.0],
        mass=1e-5,
        material="sheath",
    )
    carriage.add_joint(
        name="insertion",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[1.0, 0.0, 0.0],
        range=[0.0, robot.length],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        damping=robot.insertion_damping,
        armature=robot.insertion_armature,
    )
    parent = carriage
    first_bend = robot.n_links - robot.bend_joints
    lengths = robot.link_lengths
    for i in range(robot.n_links):
        link = parent.add_body(name=f"link_{i}", pos=[0.0 if i == 0 else lengths[i - 1], 0.0, 0.0])
        link.add_joint(
            name=f"hinge_{i}",
            default=spec.find_default("robot"),
            range=[-robot.joint_range, robot.joint_range],
            stiffness=robot.joint_stiffness,
            damping=robot.joint_damping,
            armature=robot.joint_armature,
        )
        tip = i == robot.n_links - 1
        link.add_geom(
            name=f"link_{i}_geom",
            default=spec.find_default("robot"),
            fromto=[0.0, 0.0, 0.0, lengths[i], 0.0, 0.0],
            size=[robot.link_radius, 0.0, 0.0],
            material="robot_tip" if tip else "robot",
        )
        if tip:
            link.add_site(name="tip", default=spec.find_default("robot"), pos=[lengths[i], 0.0, 0.0])
        parent = link

    tendon = spec.add_tendon(name="bend")
    for i in range(first_bend, robot.n_links):
        tendon.wrap_joint(f"hinge_{i}", 1.0)

    insert = spec.add_actuator(name="insert", target="insertion", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    insert.set_to_position(kp=robot.insertion_gain)
    insert.ctrlrange = [0.0, robot.length]
    insert.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    insert.forcerange = [-robot.insertion_force_limit, robot.insertion_force_limit]
    insert.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    bend = spec.add_actuator(name="bend", target="bend", trntype=mujoco.mjtTrn.mjTRN_TENDON)
    bend.set_to_position(kp=robot.bend_gain)
    # Feed-forward on the bending section's own springs: with gain kp + k1/n_b and bias -kp·bend, the
    # free-space equilibrium bend equals the control exactly, so ctrl is the tip bend angle [rad].
    bend.gainprm[0] = robot.bend_gain + robot.joint_stiffness / robot.bend_joints
    holding = robot.joint_stiffness * robot.bend_limit / robot.bend_joints  # [N·m] to hold the full bend
    bend.forcerange = [-robot.bend_torque_limit * holding, robot.bend_torque_limit * holding]
    bend.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    bend.ctrlrange = [-robot.bend_limit, robot.bend_limit]
    bend.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _capsule(
    body: mujoco.MjsBody, name: str, default: mujoco.MjsDefault, a: np.ndarray, b: np.ndarray, radius: float
) -> None:
    body.add_geom(
        name=name,
        default=default,
        fromto=[float(a[0]), float(a[1]), 0.0, float(b[0]), float(b[1]), 0.0],
        size=[radius, 0.0, 0.0],
    )


def _add_walls(spec: mujoco.MjSpec, lumen: Lumen, robot: RobotParams) -> None:
    # Each wall polyline's capsules go in one static body named after the wall (``wall_main_outer`` holds
    # ``wall_main_outer_0`` ...), the sheath's in ``sheath``: the broadphase then prunes whole walls far from
    # a link, where one world body holding every capsule sends each link through the whole wall tree. With
    # the midphase off a substep costs 23-32% less than that (``python -m train.bench_collision``). Static
    # bodies never collide with each other or move, so the physics is the same.
    world = spec.worldbody
    wall = spec.find_default("wall")
    bodies: dict[str, mujoco.MjsBody] = {}
    for capsule in wall_capsules(lumen):
        if capsule.wall not in bodies:
            bodies[capsule.wall] = world.add_body(name=capsule.wall)
        body = bodies[capsule.wall]
        if np.array_equal(capsule.start, capsule.end):  # the carina's tip: a sphere
            body.add_geom(
                name=capsule.name,
                default=wall,
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                pos=[float(capsule.start[0]), float(capsule.start[1]), 0.0],
                size=[capsule.radius, 0.0, 0.0],
            )
        else:
            _capsule(body, capsule.name, wall, capsule.start, capsule.end, capsule.radius)

    sheath, sheath_body = spec.find_default("sheath"), world.add_body(name="sheath")
    for name, start, end in _sheath_capsules(0.5 * lumen.params.diameter, robot):
        _capsule(sheath_body, name, sheath, start, end, WALL_RADIUS)


def _sheath_capsules(half_width: float, robot: RobotParams) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, start, end) [m] of the sheath's capsules: each side's channel wall, then its entry face up to
    the lumen wall at ±(half_width + WALL_RADIUS); in geom order (left, then right)."""
    x_back = -robot.length - 2 * robot.link_length
    capsules = []
    for face, corner, end in _entry_faces(half_width, robot.link_radius):
        side = face.removeprefix("entry_")
        capsules += [(f"sheath_{side}", np.array([x_back, corner[1]]), corner), (face, corner, end)]
    return capsules


def _entry_faces(half_width: float, link_radius: float) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, start, end) [m] of the entry faces: from the sheath's mouth to the lumen walls (left, right)."""
    y_sheath = link_radius + SHEATH_CLEARANCE + WALL_RADIUS
    return [
        (
            f"entry_{side}",
            np.array([-WALL_RADIUS, sign * y_sheath]),
            np.array([-WALL_RADIUS, sign * (half_width + WALL_RADIUS)]),
        )
        for side, sign in (("left", 1.0), ("right", -1.0))
    ]


def _camera_frames(
    bounds: tuple[float, float, float, float], link_length: float
) -> tuple[list[float], float, list[float]]:
    """Position [m] and orthographic extent [m] of the camera ``top``, and position [m] of ``oblique``,
    framing the lumen's ``bounds`` (xmin, ymin, xmax, ymax) [m] and the chain's exit from the sheath (three
    links of ``link_length`` [m])."""
    xmin, ymin, xmax, ymax = bounds
    xmin = min(xmin, -3 * link_length)
    margin = 0.06 * max(xmax - xmin, ymax - ymin)
    center = [(xmin + xmax) / 2, (ymin + ymax) / 2]
    extent = max(xmax - xmin, ymax - ymin) + 2 * margin
    distance = 1.3 * extent
    return [center[0], center[1], 1.0], extent, [center[0], center[1] - 0.6 * distance, 0.8 * distance]


def _frame_cameras(spec: mujoco.MjSpec, lumen: Lumen, robot: RobotParams) -> None:
    top_pos, top_fovy, oblique_pos = _camera_frames(lumen.bounds(), robot.link_length)
    top = spec.camera("top")
    top.pos = top_pos
    top.fovy = top_fovy  # orthographic: fovy is the vertical extent [m]
    spec.camera("oblique").pos = oblique_pos


def _goal_marker(lumen: Lumen, goal: tuple[float, float] | None) -> tuple[list[float], float]:
    """Position [m] and radius [m] of the goal marker (hidden below the floor without a goal)."""
    marker = [float(goal[0]), float(goal[1]), 0.0] if goal is not None else [0.0, 0.0, -0.01]
    return marker, GOAL_MARKER_SIZE * lumen.params.diameter


def _set_wall_compliance(spec: mujoco.MjSpec, robot: RobotParams, wall_stiffness: float) -> None:
    """Give every link geom the soft-contact settings that make its wall contacts k2 [N/m] stiff."""
    try:
        model = spec.compile()  # robot only: body_invweight0 does not depend on the static walls
    except ValueError as error:  # e.g. links too thin and short for MuJoCo's smallest mass and inertia
        raise ValueError(
            f"robot: link_radius={robot.link_radius:g} m, link_length={robot.link_length:g} m, "
            f"n_links={robot.n_links}: MuJoCo refuses the model ({str(error).splitlines()[0]})"
        ) from error
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"link_{i}") for i in range(robot.n_links)]
    solref, solimp = link_contact_settings(wall_stiffness, model.body_invweight0[bodies, 0], model.opt.timestep)
    for i in range(robot.n_links):
        geom = spec.geom(f"link_{i}_geom")
        geom.solref = solref[i].tolist()
        geom.solimp = solimp[i].tolist()


def build_model(
    lumen: Lumen,
    robot: RobotParams | None = None,
    wall_stiffness: float = 1000.0,
    goal: tuple[float, float] | None = None,
    timestep: float | None = None,
) -> mujoco.MjSpec:
    """Build the MJCF spec of the robot in the lumen.

    Args:
        lumen: the lumen geometry.
        robot: robot parameters; defaults to ``RobotParams()``.
        wall_stiffness: k2, the lumen wall stiffness [N/m], in ``WALL_STIFFNESS_RANGE``.
        goal: position of the goal marker in the entry frame [m]; hidden below the floor if None.
        timestep: integration timestep [s] in ``TIMESTEP_RANGE``; None keeps the base model's 5 ms. The
            settled shapes do not depend on it (``tests/test_ranges.py`` holds this); the contact settings
            are solved for it.

    Returns:
        The ``mujoco.MjSpec``; call ``.compile()`` for an ``MjModel`` or ``.to_xml()`` for MJCF text.
    """
    robot = robot or RobotParams()
    wall_stiffness = WALL_STIFFNESS_RANGE.check("wall_stiffness", wall_stiffness)
    lumen.params.validate(robot_diameter=robot.diameter)
    spec = _settings_spec(robot, wall_stiffness, timestep)
    _add_walls(spec, lumen, robot)
    marker, radius = _goal_marker(lumen, goal)
    _add_goal(spec, marker, radius)
    _frame_cameras(spec, lumen, robot)
    return spec


def _add_goal(spec: mujoco.MjSpec, pos: list[float], radius: float) -> None:
    spec.worldbody.add_site(
        name="goal",
        default=spec.find_default("visual"),
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, 0, 0],
        pos=pos,
        material="goal",
    )


def _settings_spec(robot: RobotParams | None, wall_stiffness: float, timestep: float | None) -> mujoco.MjSpec:
    """The base model with the robot and its wall compliance: what every lumen's model shares."""
    robot = robot or RobotParams()
    wall_stiffness = WALL_STIFFNESS_RANGE.check("wall_stiffness", wall_stiffness)
    spec = _base_spec()
    if timestep is not None:
        spec.option.timestep = TIMESTEP_RANGE.check("timestep", timestep)
    _add_robot(spec, robot)
    _set_wall_compliance(spec, robot, wall_stiffness)
    return spec


# ----------------------------------------------------------------------------------------------------------
# A lumen written into a compiled model
# ----------------------------------------------------------------------------------------------------------
#
# compile_model() compiles the robot with a fixed pool of wall slots, once per robot and physics settings;
# write_lumen() writes a lumen's capsules (the same wall_runs() that build_model() turns into geoms) into the
# slots' model fields, with no recompile. Every lumen's model thus has the same layout (mujoco.batch can run
# them side by side). What MuJoCo's compiler derives from wall geometry is written too, or made independent
# of it:
#
# - per geom: geom_pos/geom_quat/geom_size from the capsule's ends, exactly as the compiler turns a fromto
#   into them (bit for bit), geom_rbound and geom_aabb (the broadphase, midphase and rays read them), and
#   geom_sameframe (mj_kinematics skips a geom whose frame is its body's), by mj_setConst's own rule;
# - per wall body: its bounding-volume tree (bvh_aabb), refitted over the new geoms (the tree's topology is
#   the compiled one; a node bounds the leaves below it, so the midphase and mj_multiRay stay exact), and
#   body_geomnum (below); the wall bodies are massless with their inertial frame at the origin, so that
#   body_ipos/iquat/mass/inertia (which the compiler derives from the geoms, and which the bounding volumes
#   are expressed in) do not depend on the lumen. Static bodies' inertia takes no part in the physics;
# - the sheath's entry faces, the goal marker (site_pos, site_size), the cameras (cam_pos, cam_fovy and
#   mj_setConst's cam_pos0/cam_poscom0) and the model statistics stat.center/extent/meansize (the renderer's
#   clipping planes and scales), as mj_setConst computes them.
#
# The link bodies' body_invweight0, from which the wall compliance is solved, depends on the robot only.
# tests/test_fixed_model.py holds that mj_setConst after a write changes nothing, that every field of the
# written walls equals a freshly compiled model's, and that contacts, rays, renders and rollouts are those of
# the freshly compiled model of the same lumen.
#
# Slot k of wall W is the geom ``W_k``: the capsule of edge k, named as in build_model()'s spec. Unused
# slots are disabled (contype = conaffinity = 0; hidden: group HIDDEN_GROUP, no material, transparent, so
# that neither rays nor renders see them) and parked on a used capsule of their wall (they then widen no
# bounding volume). Each wall body's geom range ends at its last used slot (body_geomnum): the collision
# loops, which walk a body's geom range, never visit the unused tail. A substep then costs what it costs in
# the freshly compiled model (within ±5%); with every slot in range it would cost 20-54% more
# (``python -m train.bench_collision``, results/bench_collision.md).

POOL_WALLS: tuple[str, ...] = (
    "wall_trunk_left",
    "wall_trunk_right",
    "wall_main_outer",
    "wall_main_inner",
    "wall_branch_outer",
    "wall_branch_inner",
    "wall_main_cap",
    "wall_branch_cap",
    CARINA_TIP,
)
"""The wall bodies of :func:`compile_model`, in body order; each holds the slots of one wall."""

POOL_CAPACITY: dict[str, int] = {
    "wall_trunk_left": 12,
    "wall_trunk_right": 12,
    "wall_main_outer": 16,
    "wall_main_inner": 48,
    "wall_branch_outer": 18,
    "wall_branch_inner": 44,
    "wall_main_cap": 1,
    "wall_branch_cap": 1,
    CARINA_TIP: 1,
}
"""Slots per wall body of :func:`compile_model`: the most each wall needed over 20,004 lumens (the setups and
:meth:`~mjlumen.lumen.LumenParams.sample` seeds 0-19,999: 9, 9, 13, 40, 15, 36 slots for the six long walls,
where the median lumen needs 4, 4, 6, 12, 6, 12; ``python -m train.pool_capacity``, results/pool_capacity.md)
plus 20%, at least 3 more. Caps and the tip are one capsule each. A lumen that needs more raises
:class:`PoolCapacityError`; :func:`pool_capacity` sizes a pool for given lumens."""

HIDDEN_GROUP = 5
"""Geom group of unused wall slots: not one of :data:`WALL_GROUPS`, nor shown by default."""

_SLOT_STEP = 0.001
"""Spacing [m] of the slots in the compiled (empty) pool: in a row, so that each body's bounding-volume
tree splits its slots by index, as a wall's edges follow each other along the wall."""

_SAMEFRAME_EPS = 1e-6  # mj_setConst's tolerance for a frame equal to the body's (kSameFrameEps)
_MJ_EPS = 1e-14  # the compiler's mjEPS: flat bounding boxes are inflated by it


class PoolCapacityError(ValueError):
    """A lumen needs more wall slots than the compiled pool holds."""


def slots_needed(lumen: Lumen) -> dict[str, int]:
    """Slots each wall body needs for ``lumen``: its highest capsule index + 1 (edges left out at the
    carina's tip keep their slot, so that slot k is always the capsule of edge k)."""
    return {run.wall: int(run.index[-1]) + 1 if run.index.size else 0 for run in wall_runs(lumen)}


def pool_capacity(*lumens: Lumen) -> dict[str, int]:
    """:data:`POOL_CAPACITY`, raised where one of ``lumens`` needs more slots (for :func:`compile_model`)."""
    capacity = dict(POOL_CAPACITY)
    for lumen in lumens:
        for wall, count in slots_needed(lumen).items():
            capacity[wall] = max(capacity[wall], count)
    return capacity


def _static_body(spec: mujoco.MjSpec, name: str) -> mujoco.MjsBody:
    """A massless static body at the origin: its inertial frame is the body frame, whatever its geoms."""
    body = spec.worldbody.add_body(name=name, mass=0.0, inertia=[0.0, 0.0, 0.0])
    body.explicitinertial = True
    return body


def pool_spec(
    robot: RobotParams | None = None,
    wall_stiffness: float = 1000.0,
    timestep: float | None = None,
    capacity: dict[str, int] | None = None,
) -> mujoco.MjSpec:
    """The spec that :func:`compile_model` compiles: the robot, the wall pool (slots in a row, all enabled),
    the sheath and the goal marker; arguments as there."""
    robot = robot or RobotParams()
    capacity = _check_capacity(capacity)
    spec = _settings_spec(robot, wall_stiffness, timestep)
    wall = spec.find_default("wall")
    for row, name in enumerate(POOL_WALLS):
        body = _static_body(spec, name)
        y = 0.1 + 0.01 * row
        for k in range(capacity[name]):
            a, b = np.array([k * _SLOT_STEP, y]), np.array([(k + 1) * _SLOT_STEP, y])
            if name == CARINA_TIP:
                body.add_geom(
                    name=name, default=wall, type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[*a, 0.0], size=[WALL_RADIUS, 0, 0]
                )
            else:
                _capsule(body, f"{name}_{k}", wall, a, b, WALL_RADIUS)
    sheath, sheath_body = spec.find_default("sheath"), _static_body(spec, "sheath")
    for name, start, end in _sheath_capsules(4 * robot.diameter, robot):
        _capsule(sheath_body, name, sheath, start, end, WALL_RADIUS)
    _add_goal(spec, [0.0, 0.0, -0.01], GOAL_MARKER_SIZE * 4 * robot.diameter)
    return spec


def _check_capacity(capacity: dict[str, int] | None) -> dict[str, int]:
    if capacity is None:
        return dict(POOL_CAPACITY)
    if set(capacity) != set(POOL_WALLS):
        raise ValueError(f"capacity: keys {sorted(capacity)} must be the wall bodies {sorted(POOL_WALLS)}")
    for wall, count in capacity.items():
        fixed = wall in ("wall_main_cap", "wall_branch_cap", CARINA_TIP)
        if not isinstance(count, int | np.integer) or count < 1 or (fixed and count != 1):
            allowed = "1" if fixed else "an integer >= 1"
            raise ValueError(f"capacity[{wall!r}]={count!r}: must be {allowed}")
    return {wall: int(capacity[wall]) for wall in POOL_WALLS}


@functools.lru_cache(maxsize=16)
def _compiled(
    robot: RobotParams, wall_stiffness: float, timestep: float | None, capacity: tuple[tuple[str, int], ...]
) -> mujoco.MjModel:
    model = pool_spec(robot, wall_stiffness, timestep, dict(capacity)).compile()
    _clear(model, _layout(model))
    return model


def compile_model(
    robot: RobotParams | None = None,
    wall_stiffness: float = 1000.0,
    timestep: float | None = None,
    capacity: dict[str, int] | None = None,
) -> mujoco.MjModel:
    """The model of the robot with an empty wall pool, to write lumens into with :func:`write_lumen`.

    Compiled once per robot, wall stiffness, timestep and capacity (cached); every call returns a copy of
    its own. Until a lumen is written, the model has no lumen walls (only the sheath).

    Args:
        robot: robot parameters; defaults to ``RobotParams()``.
        wall_stiffness: k2, the lumen wall stiffness [N/m], in ``WALL_STIFFNESS_RANGE``.
        timestep: integration timestep [s] in ``TIMESTEP_RANGE``; None keeps the base model's 5 ms.
        capacity: slots per wall body (keys :data:`POOL_WALLS`); None is :data:`POOL_CAPACITY`, which holds
            every lumen the default sampler draws. :func:`pool_capacity` sizes it for other lumens.

    Returns:
        A new ``MjModel``; all of them, for every lumen written, give ``MjData`` the same layout.
    """
    robot = robot or RobotParams()
    wall_stiffness = WALL_STIFFNESS_RANGE.check("wall_stiffness", wall_stiffness)
    if timestep is not None:
        timestep = TIMESTEP_RANGE.check("timestep", timestep)
    capacity = _check_capacity(capacity)
    return copy.copy(_compiled(robot, wall_stiffness, timestep, tuple(capacity.items())))


@dataclass(frozen=True)
class _Layout:
    """Where write_lumen writes in one model: geom, body, node ids and the lumen-independent parts."""

    walls: tuple[str, ...]  # the pool's wall bodies in body order (POOL_WALLS for a lumen's pool)
    tips: tuple[str, ...]  # those of them holding one carina tip sphere
    slots: np.ndarray  # (S,) geom ids of the wall slots, walls order, slot k of a wall at first[w] + k
    first: dict[str, int]  # index into slots of each wall's slot 0
    capacity: dict[str, int]
    slot_wall: np.ndarray  # (S,) row in walls of each slot
    tip: np.ndarray  # (T,) index into slots of each carina tip sphere, in tips order
    enabled: dict[str, np.ndarray]  # the slots' compiled (enabled) contype, conaffinity, group, matid, rgba
    entry: np.ndarray  # (2,) geom ids of entry_left, entry_right
    written: np.ndarray  # (S + 2,) slots then entry faces
    bodies: np.ndarray  # (B,) bodies holding written geoms (static, at the origin)
    body_of: np.ndarray  # (S + 2,) row in bodies of each written geom (non-decreasing)
    body_starts: np.ndarray  # (B,) index into written of each body's first written geom
    body_adr: np.ndarray  # (B,) first geom of each body
    body_fixed_end: np.ndarray  # (B,) one past the last geom of the body that is not written (adr if none)
    nodes: np.ndarray  # (N,) ids of the refitted nodes of these bodies' trees
    node_ranges: np.ndarray  # (2N,) each node's leaves [lo, hi) in leaf_rows, interleaved for reduceat
    leaf_rows: np.ndarray  # (L + 1,) each leaf depth-first: its row in written, or S + 2 + row in fixed_*; one more
    fixed_low: np.ndarray  # (F, 3) boxes of the leaves that are not written (the sheath's channel)
    fixed_high: np.ndarray
    box_min: np.ndarray  # (3,) mj_setConst's bounding box of all but the written geoms and the goal
    box_max: np.ndarray
    body_fixed_contype: np.ndarray  # (B,) OR of the contype of the body's geoms that are not written
    body_fixed_conaffinity: np.ndarray
    written_contype: np.ndarray  # (S + 2,) contype of the written geoms where used (slots: the wall class)
    written_conaffinity: np.ndarray
    written_end: np.ndarray  # (S + 2,) written + 1
    live: np.ndarray  # (S + 2,) True: the template of which written geoms are used (the faces always)
    face_rows: np.ndarray  # (2,) index into written of the entry faces
    fixed_rows: np.ndarray  # (F,) 0 ... F - 1, the rows of fixed_low / fixed_high
    sizes: np.ndarray  # (nbody,) mj_setConst's body sizes from all but the written geoms
    com0: np.ndarray  # (3,) centre of mass of the model at qpos0 (the walls are massless) [m]
    goal: int
    cameras: tuple[int, int]  # top, oblique
    robot_diameter: float  # as compiled [m], to validate lumens
    link_length: float  # as compiled [m], to frame the cameras
    slot_index: slice | np.ndarray  # slots as a slice where they are consecutive geoms (they are, in the pool)
    entry_index: slice | np.ndarray  # entry as a slice where evenly spaced (they are, in the pool)
    node_index: slice | np.ndarray  # the refitted nodes in id order (a slice where consecutive)
    node_order_ranges: np.ndarray  # (2N,) node_ranges in that order
    written_body: np.ndarray  # (S + 2,) body id of each written geom
    written_sameframe: np.ndarray  # (S + 2,) mjSAMEFRAME_NONE: a planar capsule's quat is never the identity
    fixed_boxes: np.ndarray  # (6, F) fixed_low, −fixed_high (transposed)
    leaf_order: np.ndarray  # (L,) leaf_rows without its last entry
    table_levels: int  # levels of write_lumen's sparse table: 1 + floor(log2(most leaves of a node))
    query_a: np.ndarray  # (N,) per node in id order: the two rows of the sparse table whose minimum it is
    query_b: np.ndarray


_SAMEFRAME_BODY = int(mujoco.mjtSameFrame.mjSAMEFRAME_BODY)
_SAMEFRAME_BODYROT = int(mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT)

_GEOM_FIELDS = ("geom_pos", "geom_quat", "geom_size", "geom_rbound", "geom_aabb")
"""The geom fields write_lumen computes per written geom (as _capsule_fields)."""


def _as_slice(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice if they are evenly spaced, increasing (a slice assigns faster than an index array),
    else as is."""
    steps = np.diff(ids)
    if len(ids) == 1 or (len(ids) > 1 and steps[0] > 0 and (steps == steps[0]).all()):
        return slice(int(ids[0]), int(ids[-1]) + 1, int(steps[0]) if len(steps) else 1)
    return ids

_LAYOUTS: weakref.WeakKeyDictionary[mujoco.MjModel, _Layout] = weakref.WeakKeyDictionary()


def _layout(model: mujoco.MjModel) -> _Layout:
    """The layout of a compile_model() model (computed once per model object; copies compute their own)."""
    layout = _LAYOUTS.get(model)
    if layout is None:
        layout = _LAYOUTS[model] = _make_layout(model)
    return layout


def _wall_class(model: mujoco.MjModel, count: int) -> dict[str, np.ndarray]:
    """contype, conaffinity, group, matid and rgba of ``count`` enabled wall slots: the base model's ``wall``
    class (read from it, not from the model, whose unused slots are disabled)."""
    wall = _base_spec().find_default("wall").geom
    matid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, wall.material)
    return {
        "contype": np.full(count, wall.contype),
        "conaffinity": np.full(count, wall.conaffinity),
        "group": np.full(count, wall.group),
        "matid": np.full(count, matid),
        "rgba": np.tile(np.asarray(wall.rgba, dtype=np.float32), (count, 1)),
        # write_lumen's steps from a disabled slot's value (HIDDEN_GROUP, matid −1) to the enabled one
        "group_step": np.full(count, wall.group - HIDDEN_GROUP),
        "matid_step": np.full(count, matid + 1),
    }


def _geom_id(model: mujoco.MjModel, name: str) -> int:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if index < 0:
        raise ValueError(f"model has no geom {name!r}: write_lumen needs a model from compile_model()")
    return index


def _pool_walls(model: mujoco.MjModel) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(wall bodies, carina tip bodies) of a pool: the bodies named ``wall_*`` in body order; a tip body holds
    one sphere named as the body, a wall body the capsule slots ``<body>_<k>``. For a lumen's pool this is
    :data:`POOL_WALLS` and (``CARINA_TIP``,) (also without such bodies: the slots are then found by name); for
    a tree's (:mod:`mjlumen.tree_model`) its segments' walls and one tip per junction."""
    walls, tips = [], []
    for body in range(model.nbody):
        name = model.body(body).name
        if not name.startswith("wall_"):
            continue
        walls.append(name)
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0:
            tips.append(name)
    if not walls:  # the pool's slots in other bodies (e.g. all in the world body): a lumen's pool by geom names
        return POOL_WALLS, (CARINA_TIP,)
    return tuple(walls), tuple(tips)


def _make_layout(model: mujoco.MjModel) -> _Layout:
    name2id, obj = mujoco.mj_name2id, mujoco.mjtObj
    walls, tips = _pool_walls(model)
    slots, first, capacity, slot_wall = [], {}, {}, []
    for row, wall in enumerate(walls):
        first[wall] = len(slots)
        if wall in tips:
            ids = [_geom_id(model, wall)]
        else:
            ids, k = [], 0
            while (g := name2id(model, obj.mjOBJ_GEOM, f"{wall}_{k}")) >= 0:
                ids.append(g)
                k += 1
        if not ids:
            raise ValueError(f"model has no slots of {wall!r}: write_lumen needs a model from compile_model()")
        capacity[wall] = len(ids)
        slots += ids
        slot_wall += [row] * len(ids)
    slots = np.array(slots)
    entry = np.array([_geom_id(model, "entry_left"), _geom_id(model, "entry_right")])
    written = np.concatenate([slots, entry])
    geom_body = model.geom_bodyid[written]
    bodies, body_of = np.unique(geom_body, return_inverse=True)
    if (np.diff(body_of) < 0).any():
        raise ValueError("model layout: the wall slots and entry faces must be in body order")
    if (model.body_weldid[bodies] != 0).any() or (model.body_pos[bodies] != 0).any():
        raise ValueError("model layout: the wall slots must belong to static bodies at the origin")
    identity = [1.0, 0.0, 0.0, 0.0]
    frames = (model.body_quat[bodies] != identity).any() or (model.body_iquat[bodies] != identity).any()
    if frames or (model.body_ipos[bodies] != 0).any():
        raise ValueError(
            "model layout: the wall bodies must be massless, unrotated and at the origin, as compile_model() "
            "makes them (a model reloaded from the pool's MJCF text gives them the mass of their geoms)"
        )

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    is_written = np.zeros(model.ngeom, dtype=bool)
    is_written[written] = True
    goal = name2id(model, obj.mjOBJ_SITE, "goal")

    # mj_setConst's bounding box, without what write_lumen writes.
    lo, hi = np.full(3, 1e10), np.full(3, -1e10)
    for points in (data.xpos[1:], data.xipos[1:], data.xanchor, np.delete(data.site_xpos, goal, axis=0)):
        if len(points):
            lo, hi = np.minimum(lo, points.min(axis=0)), np.maximum(hi, points.max(axis=0))
    for g in np.flatnonzero(~is_written):
        bound = _stat_rbound(model, g)
        lo, hi = np.minimum(lo, data.geom_xpos[g] - bound), np.maximum(hi, data.geom_xpos[g] + bound)

    sizes = _body_sizes(model, data, is_written)
    adr = model.body_geomadr[bodies]
    fixed_end = np.array(
        [
            max([g + 1 for g in range(a, a + n) if not is_written[g]], default=a)
            for a, n in zip(adr, model.body_geomnum[bodies], strict=True)
        ]
    )

    # The trees of the bodies holding written geoms: every node's leaves, a contiguous depth-first range.
    leaves, nodes, ranges = [], [], []
    for body in bodies:
        base = model.body_bvhadr[body]
        if base < 0:
            continue

        def visit(node: int, base: int = base) -> None:
            lo = len(leaves)
            nodes.append(base + node)
            at = len(ranges)
            ranges.extend((0, 0))
            left, right = model.bvh_child[base + node]
            if left < 0 and right < 0:
                leaves.append(int(model.bvh_nodeid[base + node]))
            for child in (left, right):
                if child >= 0:
                    visit(int(child))
            ranges[at : at + 2] = (lo, len(leaves))

        visit(0)
    # A leaf that is written takes its row in written; the others (fixed) follow, with their boxes now.
    row_of = {int(g): i for i, g in enumerate(written)}
    fixed = [g for g in leaves if g not in row_of]
    fixed_low, fixed_high = _boxes(model.geom_pos[fixed], model.geom_quat[fixed], model.geom_aabb[fixed])
    rows = [row_of[g] if g in row_of else len(written) + fixed.index(g) for g in leaves]
    leaf_rows = np.array([*rows, rows[0] if rows else 0], dtype=int)  # reduceat's last range ends at L
    tip = np.array([first[name] for name in tips], dtype=int)
    link = _geom_id(model, "link_0_geom")
    fixed = [
        [g for g in range(a, a + n) if not is_written[g]] for a, n in zip(adr, model.body_geomnum[bodies], strict=True)
    ]
    enabled = _wall_class(model, len(slots))
    nodes = np.array(nodes, dtype=int)
    order = np.argsort(nodes, kind="stable")
    ranges = np.array(ranges, dtype=int)
    node_lo, node_hi = ranges.reshape(-1, 2)[order].T
    # The largest 2^k within each range (every node has a leaf).
    level = np.array([int(count).bit_length() - 1 for count in node_hi - node_lo], dtype=int)
    leaf_count = len(leaf_rows) - 1
    return _Layout(
        walls=walls,
        tips=tips,
        slots=slots,
        first=first,
        capacity=capacity,
        slot_wall=np.array(slot_wall),
        tip=tip,
        enabled=enabled,
        entry=entry,
        written=written,
        bodies=bodies,
        body_of=body_of,
        body_starts=np.searchsorted(body_of, np.arange(len(bodies))),
        body_adr=adr,
        body_fixed_end=fixed_end,
        nodes=nodes,
        node_ranges=ranges,
        leaf_rows=leaf_rows,
        fixed_low=fixed_low,
        fixed_high=fixed_high,
        box_min=lo,
        box_max=hi,
        body_fixed_contype=np.array([np.bitwise_or.reduce(model.geom_contype[f]) if f else 0 for f in fixed]),
        body_fixed_conaffinity=np.array([np.bitwise_or.reduce(model.geom_conaffinity[f]) if f else 0 for f in fixed]),
        written_contype=np.concatenate([enabled["contype"], model.geom_contype[entry]]),
        written_conaffinity=np.concatenate([enabled["conaffinity"], model.geom_conaffinity[entry]]),
        written_end=written + 1,
        live=np.ones(len(written), dtype=bool),
        face_rows=np.arange(len(slots), len(written)),
        fixed_rows=np.arange(len(fixed_low)),
        sizes=sizes,
        com0=data.subtree_com[0].copy(),
        goal=goal,
        cameras=(name2id(model, obj.mjOBJ_CAMERA, "top"), name2id(model, obj.mjOBJ_CAMERA, "oblique")),
        robot_diameter=2.0 * float(model.geom_size[link, 0]),
        link_length=2.0 * float(model.geom_size[link, 1]),
        slot_index=_as_slice(slots),
        entry_index=_as_slice(entry),
        node_index=_as_slice(nodes[order]),
        node_order_ranges=ranges.reshape(-1, 2)[order].reshape(-1),
        written_body=bodies[body_of],
        written_sameframe=np.full(len(written), int(mujoco.mjtSameFrame.mjSAMEFRAME_NONE), dtype=np.uint8),
        fixed_boxes=np.concatenate([fixed_low, -fixed_high], axis=1).T.copy(),
        leaf_order=leaf_rows[:-1],
        table_levels=int(level.max()) + 1 if len(level) else 1,
        query_a=level * leaf_count + node_lo,
        query_b=level * leaf_count + node_hi - (1 << level),
    )


def _stat_rbound(model: mujoco.MjModel, geom: int) -> float:
    """The radius mj_setConst's bounding box gives a geom (a plane: a tenth of its size, or 0.01)."""
    if model.geom_rbound[geom] > 0:
        return float(model.geom_rbound[geom])
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_PLANE:
        size = model.geom_size[geom]
        return 0.1 * max(size[0], size[1]) if size[0] or size[1] else 0.01
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_HFIELD:
        return 0.1 * float(model.hfield_size[model.geom_dataid[geom]].max())
    return 0.0


def _body_sizes(model: mujoco.MjModel, data: mujoco.MjData, skip: np.ndarray) -> np.ndarray:
    """mj_setConst's body sizes (before its 1e-5 floor) at ``data``'s pose, leaving out geoms where ``skip``."""
    size = np.zeros(model.nbody)
    for joint in range(model.njnt):
        body = model.jnt_bodyid[joint]
        for b in (body, model.body_parentid[body]):
            size[b] = max(size[b], float(np.linalg.norm(data.xipos[b] - data.xanchor[joint])))
    size[0] = 0.0
    for b in range(1, model.nbody):
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            if model.geom_rbound[g] > 0 and not skip[g]:
                size[b] = max(size[b], model.geom_rbound[g] + float(np.linalg.norm(data.xipos[b] - data.geom_xpos[g])))
    return size


_Z2XY = math.atan2(1.0, 0.0)  # mjuu_z2quat's angle from +z to any axis in the xy plane
_Z2XY_COS, _Z2XY_SIN = math.cos(_Z2XY / 2), math.sin(_Z2XY / 2)


def _capsule_fields(a: np.ndarray, b: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, ...]:
    """geom_pos, geom_quat, geom_size, geom_rbound, geom_aabb of capsules from a to b (n, 2) [m] in the plane,
    radii (n,) [m]: what MuJoCo's compiler makes of ``fromto`` (mjCGeom::Compile, mjuu_z2quat), bit for bit.

    Returned transposed, a row per component ((3, n), (4, n), (3, n), (n,), (6, n)): numpy runs an (n, k)
    array with small k a row at a time, a (k, n) one in k loops."""
    n = len(radius)
    a, b = a.T, b.T
    pos = np.zeros((3, n))
    np.add(a, b, out=pos[:2])
    pos[:2] /= 2
    vec = a - b  # the compiler's axis runs from "to" to "from"
    square = vec * vec
    length = np.sqrt(square[0] + square[1])
    scale = np.abs(length - 1) > _MJ_EPS
    # The unit axis (a capsule 1 m long, within mjEPS, keeps its vector).
    unit = vec / length if scale.all() else np.where(scale, vec / length, vec)
    # The rotation axis z × unit = (0·0 − 1·uy, 1·ux − 0·0, 0·uy − 0·ux), signed zeros as the compiler's,
    # normalised unless within mjEPS of unit length (its norm² is uy² + ux², the z term being +0).
    zero = 0.0 * unit
    axis = np.empty((3, n))
    np.subtract(0.0, unit[1], out=axis[0])
    axis[1] = unit[0]
    np.subtract(zero[1], zero[0], out=axis[2])
    square = unit * unit
    norm = np.sqrt(square[1] + square[0])
    renorm = np.abs(norm - 1) > _MJ_EPS
    if renorm.any():
        axis = np.where(renorm, axis / norm, axis)
    quat = np.empty((4, n))
    quat[0] = _Z2XY_COS
    np.multiply(axis, _Z2XY_SIN, out=quat[1:])
    half = length / 2
    size = np.zeros((3, n))
    size[0], size[1] = radius, half
    rbound = radius + half
    aabb = np.zeros((6, n))
    aabb[3], aabb[4], aabb[5] = radius, radius, rbound
    return pos, quat, size, rbound, aabb


def _sameframe(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """geom_sameframe of geoms at pos (n, 3), quat (n, 4) in bodies whose inertial frame is the body frame:
    mj_setConst's rule (setSameframe), so that mj_kinematics places the written geoms where they are."""
    null_quat = (np.abs(np.abs(quat[:, 0]) - 1) < _SAMEFRAME_EPS) & (np.abs(quat[:, 1:]) < _SAMEFRAME_EPS).all(axis=1)
    frame = np.full(len(pos), int(mujoco.mjtSameFrame.mjSAMEFRAME_NONE), dtype=np.uint8)
    frame[null_quat] = mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT
    frame[null_quat & (np.abs(pos) < _SAMEFRAME_EPS).all(axis=1)] = mujoco.mjtSameFrame.mjSAMEFRAME_BODY
    return frame


def _boxes(pos: np.ndarray, quat: np.ndarray, aabb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners (n, 3) [m], in their (unrotated, origin-centred) body's frame, of the boxes
    bounding primitive geoms (local box centred on the geom) at pos, quat with local half sizes aabb[:, 3:]:
    the leaves of a body's bounding-volume tree."""
    w, x, y, z = quat.T
    xx, yy, zz, xy, xz, yz, wx, wy, wz = x * x, y * y, z * z, x * y, x * z, y * z, w * x, w * y, w * z
    rotation = np.abs(
        np.stack(
            [
                1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
                2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
                2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
            ],
            axis=1,
        ).reshape(-1, 3, 3)
    )  # fmt: skip
    half = np.einsum("nij,nj->ni", rotation, aabb[:, 3:])
    return pos - half, pos + half


_HALF_TERMS = (np.array([1, 3, 4]), np.array([4, 5, 2]), np.array([3, 0, 5]))
"""Rows of _planar_half's entries [r11, r00, r22, r01, r02, r12] that multiply hx, hz and hy in the rows
of the rotation (|R| is symmetric here: r10 = r01, r20 = r02, r21 = r12)."""


def _planar_half(quat: np.ndarray, hx: np.ndarray, hy: np.ndarray, hz: np.ndarray) -> np.ndarray:
    """The half sizes (3, n) [m] of :func:`_boxes` of geoms with quat (4, n) (transposed) without a z
    component (the wall capsules, the tip sphere) and local half sizes hx, hy, hz (n,), bit for bit: the
    terms of z are ±0, which leave every sum, and after abs() every entry, as they are; each half size is
    summed in the order einsum sums it, (j = 0) + (j = 2), then + (j = 1)."""
    entries = np.empty((6, quat.shape[1]))
    np.multiply(quat[1:3], quat[1:3], out=entries[:2])  # xx, yy
    np.add(entries[0], entries[1], out=entries[2])  # xx + yy (+ zz)
    np.multiply(quat[1], quat[2], out=entries[3])  # xy (∓ wz)
    np.multiply(quat[0], quat[2:0:-1], out=entries[4:])  # wy (± xz), wx (∓ yz)
    entries *= 2
    np.subtract(1, entries[:3], out=entries[:3])  # 1 - 2 (xx + zz), 1 - 2 (yy + zz), 1 - 2 (xx + yy)
    np.abs(entries, out=entries)
    x_terms, z_terms, y_terms = _HALF_TERMS
    half = entries.take(x_terms, 0) * hx  # take: indexing's gather, without its overhead
    half += entries.take(z_terms, 0) * hz
    half += entries.take(y_terms, 0) * hy
    return half


def _clear(model: mujoco.MjModel, layout: _Layout) -> None:
    """No lumen: every wall slot disabled and hidden, and out of its body's geom range."""
    slots = layout.slots
    model.geom_contype[slots] = 0
    model.geom_conaffinity[slots] = 0
    model.geom_group[slots] = HIDDEN_GROUP
    model.geom_matid[slots] = -1
    model.geom_rgba[slots] = 0.0
    model.body_geomnum[layout.bodies] = layout.body_fixed_end - layout.body_adr
    model.body_contype[layout.bodies] = layout.body_fixed_contype
    model.body_conaffinity[layout.bodies] = layout.body_fixed_conaffinity


def write_lumen(
    model: mujoco.MjModel,
    lumen: Lumen,
    goal: tuple[float, float] | None = None,
    runs: list[WallRun] | None = None,
) -> None:
    """Write a lumen's walls, sheath entry faces, goal marker and camera framing into a model, in place.

    The model is one from :func:`compile_model` (or a copy of one); after the write it is the model that
    :func:`build_model` compiles for the same lumen and goal, in a fixed layout (see the section comment).
    MjData of the model stays valid; its derived quantities are those of the previous lumen until
    ``mj_forward`` (``mj_resetData`` then ``mj_forward`` at a reset).

    Args:
        model: a model from :func:`compile_model`.
        lumen: the lumen geometry; every lumen diameter must exceed twice the robot diameter.
        goal: position of the goal marker in the entry frame [m]; hidden below the floor if None.
        runs: ``wall_runs(lumen)`` if already computed (e.g. to write one lumen into several models).

    Raises:
        PoolCapacityError: a wall of the lumen has more capsules than the model's pool holds.
        ValueError: the model is not from :func:`compile_model`, or the lumen is too narrow for the robot.
    """
    layout = _layout(model)
    lumen.params.validate(robot_diameter=layout.robot_diameter)
    table = capsule_table(lumen) if runs is None else _runs_table(runs, layout)
    marker, marker_radius = _goal_marker(lumen, goal)
    source = _LumenSource(lumen.params)  # formatted only for an error: a dataclass repr costs µs per reset
    _write_table(model, layout, table, 0.5 * lumen.params.diameter, marker, marker_radius, lumen.bounds(), source)


class _LumenSource(NamedTuple):
    """What an error of :func:`_write_table` names: the lumen's parameters."""

    params: object

    def __str__(self) -> str:
        return f"params: {self.params}"


def write_runs(
    model: mujoco.MjModel,
    runs: list[WallRun],
    entry_half_width: float,
    marker: list[float],
    marker_radius: float,
    bounds: tuple[float, float, float, float],
    source: str = "",
) -> None:
    """Write wall capsule runs into a pool model's slots (the general part of :func:`write_lumen`), in place.

    Every run names a wall body of the pool (a carina tip run, one sphere, names a tip body); the pool's walls
    without a run keep every slot disabled and out of their body's range, as a wall with an empty run does.
    The entry faces close the gap from the sheath to ±(``entry_half_width`` + wall radius) [m], the goal
    marker goes to ``marker`` [m] with radius ``marker_radius`` [m], the cameras frame ``bounds`` (xmin, ymin,
    xmax, ymax) [m] and the chain's exit from the sheath.

    Raises:
        PoolCapacityError: a run has more capsules than its wall's slots (``source`` names the lumen).
        ValueError: a run names no wall body of the pool.
    """
    layout = _layout(model)
    _write_table(model, layout, _runs_table(runs, layout), entry_half_width, marker, marker_radius, bounds, source)


class _Tips(NamedTuple):
    """The carina tip spheres of a write: their slots, centres (T, 2) [m] and radii (T,) [m]."""

    slots: np.ndarray
    centers: np.ndarray
    radii: np.ndarray


def _runs_table(runs: list[WallRun], layout: _Layout) -> tuple[CapsuleTable, _Tips]:
    """The runs a caller passed (in any order, the tips' among them) as one table, walls in slot order."""
    by_wall = {run.wall: run for run in runs}
    unknown = sorted(set(by_wall) - set(layout.walls))
    if unknown:
        raise ValueError(f"the model's pool has no wall bodies {unknown} (it holds {list(layout.walls)})")
    tips = set(layout.tips)
    walls = [wall for wall in layout.walls if wall not in tips and wall in by_wall]
    parts = [by_wall[wall] for wall in walls]
    bounds = [0]
    for run in parts:
        bounds.append(bounds[-1] + len(run.index))
    columns = ([run.index for run in parts], [run.start for run in parts], [run.end for run in parts])
    index, start, end = (np.concatenate(column) if parts else np.zeros((0, 2)) for column in columns)
    radius = np.concatenate([run.radius for run in parts]) if parts else np.zeros(0)
    rows = [k for k, name in enumerate(layout.tips) if name in by_wall]
    centers = np.array([by_wall[layout.tips[k]].start[0] for k in rows]).reshape(-1, 2)
    radii = np.array([float(by_wall[layout.tips[k]].radius[0]) for k in rows])
    table = CapsuleTable(walls, bounds, index.astype(int), start, end, radius, np.zeros((0, 2)), 0.0)
    return table, _Tips(layout.tip.take(rows), centers, radii)


def _write_table(
    model: mujoco.MjModel,
    layout: _Layout,
    capsules: CapsuleTable | tuple[CapsuleTable, _Tips],
    entry_half_width: float,
    marker: list[float],
    marker_radius: float,
    bounds: tuple[float, float, float, float],
    source: object,
) -> None:
    """Write a table of wall capsules and its carina tips (a :class:`CapsuleTable` alone: the lumen's one tip,
    in the pool's one tip slot) into the pool's slots, the entry faces, the goal marker, the cameras and what
    MuJoCo derives from them (body ranges and collision masks, bounding-volume trees, model statistics)."""
    if isinstance(capsules, CapsuleTable):
        table = capsules
        tips = _Tips(layout.tip, table.tips, np.full(len(table.tips), float(table.tip_radius)))
    else:
        table, tips = capsules
    bounds_w, index, position = table.bounds, table.index, {wall: w for w, wall in enumerate(table.walls)}
    unknown = sorted(set(table.walls) - set(layout.walls))
    if unknown:
        raise ValueError(f"the model's pool has no wall bodies {unknown} (it holds {list(layout.walls)})")
    first_row = None  # the first row in slot order
    for wall in layout.walls:
        w = position.get(wall)
        if w is None:  # a tip, or a wall without capsules here: its slots stay disabled (below)
            continue
        lo, hi = bounds_w[w], bounds_w[w + 1]
        if lo == hi:  # e.g. a daughter's end cap dropped where it would reach into the lumen
            continue  # all its slots stay disabled, out of the body's range: as build_model, which adds none
        if first_row is None:
            first_row = lo
        if index[hi - 1] >= layout.capacity[wall]:
            raise PoolCapacityError(
                f"{wall}: the lumen needs {int(index[hi - 1]) + 1} wall slots, the model holds "
                f"{layout.capacity[wall]}; compile the model with a larger capacity, e.g. "
                f"capacity=pool_capacity(lumen, ...) ({source})"
            )
    counts = [hi - lo for lo, hi in itertools.pairwise(bounds_w)]
    # Each capsule's slot (walls in table order, each wall's in slot order), then the tips'.
    first = np.array([layout.first[wall] for wall in table.walls], dtype=int).repeat(counts)
    used = np.concatenate((index + first, tips.slots)).astype(int)
    faces = _entry_faces(entry_half_width, 0.5 * layout.robot_diameter)
    (_, face_a0, face_b0), (_, face_a1, face_b1) = faces
    n_tips = len(tips.slots)
    # Rows of the inputs: the walls' capsules, the entry faces, the tips (their dummy axes are overwritten
    # below). A used slot takes its capsule's row, an unused one that of the last used slot of its wall (the
    # first row in slot order where its wall has none); the entry faces follow the slots.
    starts = np.concatenate((table.start.reshape(-1, 2), [face_a0, face_a1], tips.centers))
    dummy = tips.centers + np.array([1.0, 0.0])  # a tip's axis: any, not of zero length
    ends = np.concatenate((table.end.reshape(-1, 2), [face_b0, face_b1], dummy))
    radii = np.concatenate((table.radius, [WALL_RADIUS, WALL_RADIUS], tips.radii))
    walls = len(used) - n_tips
    rows = np.arange(len(used))
    rows[walls:] += len(faces)
    last = np.full(len(layout.walls), first_row or 0)
    # The last write per wall wins: each wall's capsules are in slot order (the walls in any order).
    last[layout.slot_wall.take(used)] = rows
    slots = layout.slots
    row = np.empty(len(layout.written), dtype=int)
    row[: len(slots)] = last.take(layout.slot_wall)
    row[used] = rows
    row[len(slots) :] = (walls, walls + 1)
    # Every written geom is computed from its row (the same arithmetic as computing each row once, then
    # copying it), in written order: slots, then faces. The tip slots are spheres. (take: the gathers of
    # indexing, without its overhead.)
    pos, quat, size, rbound, aabb = _capsule_fields(starts.take(row, 0), ends.take(row, 0), radii.take(row))
    frame = layout.written_sameframe.copy()
    for t, center, tip_radius in zip(tips.slots.tolist(), tips.centers.tolist(), tips.radii.tolist(), strict=True):
        pos[:, t] = (center[0], center[1], 0.0)
        quat[:, t] = (1.0, 0.0, 0.0, 0.0)
        size[:, t] = (tip_radius, 0.0, 0.0)
        rbound[t] = tip_radius
        aabb[:, t] = (0.0, 0.0, 0.0, tip_radius, tip_radius, tip_radius)
        # The tip's quat is the identity: its frame is its body's rotation, and its body's frame at the origin.
        at_origin = abs(center[0]) < _SAMEFRAME_EPS and abs(center[1]) < _SAMEFRAME_EPS
        frame[t] = _SAMEFRAME_BODY if at_origin else _SAMEFRAME_BODYROT
    n_slots, index, entry = len(slots), layout.slot_index, layout.entry_index
    for name, values in zip(_GEOM_FIELDS, (pos.T, quat.T, size.T, rbound, aabb.T), strict=True):
        field = getattr(model, name)
        field[index] = values[:n_slots]
        field[entry] = values[n_slots:]
    model.geom_sameframe[index] = frame[:n_slots]
    model.geom_sameframe[entry] = frame[n_slots:]

    enabled = np.zeros(n_slots, dtype=bool)
    enabled[used] = True
    on = layout.enabled
    # Each field as np.where(enabled, on, off): off + (on − off)·enabled is exact in integers, and the rgba
    # (finite, >= 0) times 1 or 0 are themselves or +0.
    model.geom_contype[index] = on["contype"] * enabled
    model.geom_conaffinity[index] = on["conaffinity"] * enabled
    model.geom_group[index] = on["group_step"] * enabled + HIDDEN_GROUP
    model.geom_matid[index] = on["matid_step"] * enabled - 1
    model.geom_rgba[index] = on["rgba"] * enabled[:, None]

    # Each body's geom range ends at its last used geom; a body collides by the geoms in its range.
    live = layout.live.copy()
    live[:n_slots] = enabled
    body_starts = layout.body_starts  # written is in body order
    # np.where(live, x, 0) as x·live (integers)
    end = np.maximum(layout.body_fixed_end, np.maximum.reduceat(layout.written_end * live, body_starts))
    bodies = layout.bodies
    model.body_geomnum[bodies] = end - layout.body_adr
    model.body_contype[bodies] = layout.body_fixed_contype | np.bitwise_or.reduceat(
        layout.written_contype * live, body_starts
    )
    model.body_conaffinity[bodies] = layout.body_fixed_conaffinity | np.bitwise_or.reduceat(
        layout.written_conaffinity * live, body_starts
    )

    # The bodies' bounding-volume trees: each node bounds the leaves below it.
    if len(layout.nodes):
        _refit(model, layout, pos, quat, aabb)

    model.site_pos[layout.goal] = marker
    model.site_size[layout.goal, 0] = marker_radius
    top_pos, top_fovy, oblique_pos = _camera_frames(bounds, layout.link_length)
    for camera, camera_pos in zip(layout.cameras, (top_pos, oblique_pos), strict=True):
        model.cam_pos[camera] = camera_pos
        model.cam_pos0[camera] = camera_pos  # mj_setConst: relative to the (world) body
        model.cam_poscom0[camera] = np.asarray(camera_pos) - layout.com0  # relative to the centre of mass
    model.cam_fovy[layout.cameras[0]] = top_fovy
    used_pos, used_rbound, used_body = pos.compress(live, 1), rbound.compress(live), layout.written_body.compress(live)
    _write_stat(model, layout, used_pos, used_rbound, np.asarray(marker), used_body)


def _refit(model: mujoco.MjModel, layout: _Layout, pos: np.ndarray, quat: np.ndarray, aabb: np.ndarray) -> None:
    """The wall bodies' bounding-volume trees (bvh_aabb) over the written geoms (pos, quat, aabb transposed),
    their compiled topology kept: each node bounds the leaves below it."""
    # Every leaf's box as (low, −high), so that one minimum gives both; then each node's leaves (a
    # contiguous range of the depth-first leaves) by a sparse table: level k holds the minimum of 2^k
    # leaves from each start, and a range is the minimum of two overlapping runs of one level. Minima
    # select, they do not round: the bounds are those of reducing each range (no bound is −0).
    half = _planar_half(quat, aabb[3], aabb[4], aabb[5])
    written = pos.shape[1]
    boxes = np.empty((6, written + layout.fixed_boxes.shape[1]))
    np.subtract(pos, half, out=boxes[:3, :written])
    np.add(pos, half, out=boxes[3:, :written])
    np.negative(boxes[3:, :written], out=boxes[3:, :written])
    boxes[:, written:] = layout.fixed_boxes
    leaves, levels = len(layout.leaf_order), layout.table_levels
    table = np.empty((6, levels, leaves))
    boxes.take(layout.leaf_order, 1, out=table[:, 0])
    for k in range(1, levels):
        width, count = 1 << (k - 1), leaves - (1 << k) + 1
        np.minimum(table[:, k - 1, :count], table[:, k - 1, width : width + count], out=table[:, k, :count])
    table = table.reshape(6, levels * leaves)
    bounds = np.minimum(table.take(layout.query_a, 1), table.take(layout.query_b, 1))
    low, high = bounds[:3], np.negative(bounds[3:])
    span = high - low
    flat = span < _MJ_EPS  # the compiler inflates flat boxes
    if flat.any():
        low[flat] -= _MJ_EPS
        high[flat] += _MJ_EPS
        span = high - low
    bvh = model.bvh_aabb
    bvh[layout.node_index, :3] = ((high + low) / 2).T
    bvh[layout.node_index, 3:] = (span / 2).T


def _write_stat(
    model: mujoco.MjModel, layout: _Layout, pos: np.ndarray, rbound: np.ndarray, goal: np.ndarray, body: np.ndarray
) -> None:
    """stat.center, extent and meansize as mj_setConst computes them (setStat) for the written lumen, from the
    distinct written geoms (pos (3, n) transposed, rbound) and their bodies (every one in its body's geom
    range)."""
    low = np.minimum(np.minimum(layout.box_min, np.minimum.reduce(pos - rbound, axis=1)), goal)
    high = np.maximum(np.maximum(layout.box_max, np.maximum.reduce(pos + rbound, axis=1)), goal)
    sizes = layout.sizes.copy()
    offset = pos  # from the bodies' inertial frames, at the origin
    square = offset * offset
    reach = rbound + np.sqrt(square[0] + square[1] + square[2])
    np.maximum.at(sizes, body, reach)
    meansize = float((np.maximum(sizes[1:], 1e-5) / (len(sizes) - 1)).cumsum()[-1])
    stat = model.stat
    extent = float(stat.extent)
    if high[0] > low[0]:
        extent = max(1e-5, float((high - low).max()))
    stat.center[:] = (low + high) * 0.5
    stat.extent = max(extent, 2 * meansize)
    stat.meansize = meansize
