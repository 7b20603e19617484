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
"""

from __future__ import annotations

from importlib import resources
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from mjlumen.contact import WALL_STIFFNESS_RANGE, link_contact_settings

if TYPE_CHECKING:
    from mjlumen.lumen import Lumen
from mjlumen.robot import RobotParams
from mjlumen.validation import Range
from mjlumen.walls import WALL_RADIUS, wall_capsules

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
    for i in range(robot.n_links):
        link = parent.add_body(name=f"link_{i}", pos=[0.0 if i == 0 else robot.link_length, 0.0, 0.0])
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
            fromto=[0.0, 0.0, 0.0, robot.link_length, 0.0, 0.0],
            size=[robot.link_radius, 0.0, 0.0],
            material="robot_tip" if tip else "robot",
        )
        if tip:
            link.add_site(name="tip", default=spec.find_default("robot"), pos=[robot.link_length, 0.0, 0.0])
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
    y_sheath = robot.link_radius + SHEATH_CLEARANCE + WALL_RADIUS
    x_back = -robot.length - 2 * robot.link_length
    half_width = 0.5 * lumen.params.diameter
    for side, sign in (("left", 1.0), ("right", -1.0)):
        start, corner = np.array([x_back, sign * y_sheath]), np.array([-WALL_RADIUS, sign * y_sheath])
        _capsule(sheath_body, f"sheath_{side}", sheath, start, corner, WALL_RADIUS)
        face_end = np.array([-WALL_RADIUS, sign * (half_width + WALL_RADIUS)])
        _capsule(sheath_body, f"entry_{side}", sheath, corner, face_end, WALL_RADIUS)


def _frame_cameras(spec: mujoco.MjSpec, lumen: Lumen, robot: RobotParams) -> None:
    xmin, ymin, xmax, ymax = lumen.bounds()
    xmin = min(xmin, -3 * robot.link_length)
    margin = 0.06 * max(xmax - xmin, ymax - ymin)
    center = [(xmin + xmax) / 2, (ymin + ymax) / 2]
    extent = max(xmax - xmin, ymax - ymin) + 2 * margin
    top = spec.camera("top")
    top.pos = [center[0], center[1], 1.0]
    top.fovy = extent  # orthographic: fovy is the vertical extent [m]
    oblique = spec.camera("oblique")
    distance = 1.3 * extent
    oblique.pos = [center[0], center[1] - 0.6 * distance, 0.8 * distance]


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
    spec = _base_spec()
    if timestep is not None:
        spec.option.timestep = TIMESTEP_RANGE.check("timestep", timestep)
    _add_robot(spec, robot)
    _set_wall_compliance(spec, robot, wall_stiffness)
    _add_walls(spec, lumen, robot)
    marker = [goal[0], goal[1], 0.0] if goal is not None else [0.0, 0.0, -0.01]
    spec.worldbody.add_site(
        name="goal",
        default=spec.find_default("visual"),
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[GOAL_MARKER_SIZE * lumen.params.diameter, 0, 0],
        pos=marker,
        material="goal",
    )
    _frame_cameras(spec, lumen, robot)
    return spec
