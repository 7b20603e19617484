"""Calibration experiments: the chain as a spring chain, the walls as k2 springs.

Used by ``tests/test_physics.py`` (which holds the tolerances) and ``python -m train.calibrate_walls``
(which prints the tables in docs/physics.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mjlumen.lumen import Lumen, LumenParams
from mjlumen.model import WALL_RADIUS, build_model
from mjlumen.physics import LumenPhysics
from mjlumen.robot import RobotParams

WIDE = LumenParams(
    diameter=0.045, main_radius=math.inf, bifurcation_distance=0.15, branch_radius=math.inf, bifurcation_angle=0.5
)
"""A lumen wide and long enough that the fully inserted straight default chain touches nothing."""

PROBE_TILT = math.radians(3.0)
"""Tilt of the probe wall [rad]: exactly parallel capsules make MuJoCo switch between one and two contacts."""


def _clamped_chain(robot: RobotParams, spec: mujoco.MjSpec, wall_stiffness: float) -> LumenPhysics:
    """Compile, insert the chain fully (hinge_0 at the lumen entrance) and switch the bend servo off."""
    model = spec.compile()
    data = mujoco.MjData(model)
    bend = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "bend")
    model.actuator_gainprm[bend, 0] = 0.0  # a pure spring chain: no servo on the distal joints
    model.actuator_biasprm[bend, :] = 0.0
    mech = LumenPhysics(model, data, robot.n_links, wall_stiffness)
    mech.reset()
    data.qpos[mech.slide_qpos] = robot.length
    data.ctrl[0] = robot.length
    mujoco.mj_forward(model, data)
    return mech


def _settle_fully(mech: LumenPhysics) -> None:
    substeps, settled = mech.settle(max_substeps=20000, tolerance=1e-6)
    if not settled:
        raise RuntimeError(f"calibration experiment did not settle in {substeps} substeps")


@dataclass(frozen=True)
class TipDeflection:
    """A lateral tip force on the clamped free chain: measured and spring-chain deflection [m]."""

    force: float
    measured: float
    expected: float
    contacts: int


def tip_deflection(robot: RobotParams | None = None, force: float = 2e-4) -> TipDeflection:
    """Deflection of the clamped chain's tip under a lateral tip force [N].

    The discrete spring chain (n links of length l, springs k1) deflects by
    δ = F·l²·n(n+1)(2n+1)/(6·k1) for small deflections.
    """
    robot = robot or RobotParams()
    mech = _clamped_chain(robot, build_model(Lumen(WIDE), robot), 1000.0)
    data = mech.data
    tip_body = mech.link_bodies[-1]
    before = data.site_xpos[mech.tip_site, 1]
    # A force at the tip point: the same force at the link's centre of mass plus the moment of the offset.
    arm = data.site_xpos[mech.tip_site] - data.xipos[tip_body]
    data.xfrc_applied[tip_body, :3] = [0.0, force, 0.0]
    data.xfrc_applied[tip_body, 3:] = np.cross(arm, [0.0, force, 0.0])
    _settle_fully(mech)
    n, length, k1 = robot.n_links, robot.link_length, robot.joint_stiffness
    expected = force * length**2 * n * (n + 1) * (2 * n + 1) / (6 * k1)
    return TipDeflection(force, float(data.site_xpos[mech.tip_site, 1] - before), expected, int(data.ncon))


@dataclass(frozen=True)
class WallProbe:
    """One link pressed into a short wall: the contact's penetration [m] and normal force [N]."""

    link: int
    applied_force: float
    contact_links: tuple[int, ...]
    penetration: float
    contact_force: float
    wall_stiffness: float

    @property
    def measured_stiffness(self) -> float:
        """Contact force / penetration [N/m]."""
        return self.contact_force / self.penetration


def probe_wall(
    link: int, wall_stiffness: float = 1000.0, force: float = 0.02, robot: RobotParams | None = None
) -> WallProbe:
    """Press link ``link`` of the clamped chain with a lateral force [N] into a short wall capsule.

    The wall (``wall_probe``, 2 mm long, so that the neighbouring links cannot reach it) just touches the
    link's side at its centre; the force acts at the contact point. The joint springs still carry a share
    of the push near the clamped base (their lateral stiffness at link 2 is about 90 N/m, at link 6 7 N/m).
    """
    robot = robot or RobotParams()
    spec = build_model(Lumen(WIDE), robot, wall_stiffness=wall_stiffness)
    x_center = (link + 0.5) * robot.link_length
    y_axis = robot.link_radius + WALL_RADIUS
    half = 0.001 * np.array([math.cos(PROBE_TILT), math.sin(PROBE_TILT)])
    spec.worldbody.add_geom(
        name="wall_probe",
        default=spec.find_default("wall"),
        fromto=[x_center - half[0], y_axis - half[1], 0.0, x_center + half[0], y_axis + half[1], 0.0],
        size=[WALL_RADIUS, 0.0, 0.0],
    )
    mech = _clamped_chain(robot, spec, wall_stiffness)
    data, body = mech.data, mech.link_bodies[link]
    push = np.array([0.0, force, 0.0])
    data.xfrc_applied[body, :3] = push
    _settle_fully(mech)
    # Then push at the contact point itself (force at the centre of mass plus the moment of the offset),
    # so that the wall, not the joint springs, balances the push: the contact force is then F.
    for _ in range(2):
        if data.ncon:
            data.xfrc_applied[body, 3:] = np.cross(data.contact.pos[0] - data.xipos[body], push)
            _settle_fully(mech)
    return _probe(mech, link, force, wall_stiffness)


def _probe(mech, link: int, force: float, wall_stiffness: float) -> WallProbe:
    """The wall contacts of the settled probe as a WallProbe (deepest penetration, summed force)."""
    load = mech.wall_load()
    return WallProbe(
        link=link,
        applied_force=force,
        contact_links=tuple(int(i) for i in load.link),
        penetration=float(load.penetration.max()) if load.penetration.size else 0.0,
        contact_force=float(load.force.sum()),
        wall_stiffness=wall_stiffness,
    )


INDENTATION_SITES = ("straight", "hinge", "vertex")
"""Where :func:`probe_indentation` presses: a link's middle on a straight wall, a hinge (two links' end caps
over one wall point) and a wall polyline vertex (two wall capsules' end caps at one point)."""

VERTEX_ANGLE = math.radians(20.0)
"""Bend of the probe wall polyline at its vertex [rad] (the wall turns away from the chain on both sides)."""


def probe_indentation(
    site: str, wall_stiffness: float = 1000.0, force: float = 0.02, link: int = 10, robot: RobotParams | None = None
) -> WallProbe:
    """The effective wall stiffness of one indentation: ``force`` [N] pushed into the wall at ``site`` (one of
    ``INDENTATION_SITES``) at link ``link`` of the clamped chain; ``penetration`` is the deepest contact's Δ
    and ``contact_force`` the sum over the contacts, so ``applied_force / penetration`` is the stiffness the
    chain feels there (k2 for one contact; each further contact on the same wall point adds another k2).
    """
    if site not in INDENTATION_SITES:
        raise ValueError(f"site={site!r}: must be one of {INDENTATION_SITES}")
    robot = robot or RobotParams()
    spec = build_model(Lumen(WIDE), robot, wall_stiffness=wall_stiffness)
    x_point = (link + (1.0 if site == "hinge" else 0.5)) * robot.link_length
    y_axis = robot.link_radius + WALL_RADIUS
    wall = spec.find_default("wall")
    if site == "vertex":
        for i, sign in enumerate((-1.0, 1.0)):
            direction = np.array([sign * math.cos(VERTEX_ANGLE / 2), math.sin(VERTEX_ANGLE / 2)])
            end = np.array([x_point, y_axis]) + 0.002 * direction
            spec.worldbody.add_geom(
                name=f"wall_probe_{i}", default=wall, fromto=[x_point, y_axis, 0.0, end[0], end[1], 0.0],
                size=[WALL_RADIUS, 0.0, 0.0],
            )
    else:
        half = 0.001 * np.array([math.cos(PROBE_TILT), math.sin(PROBE_TILT)])
        spec.worldbody.add_geom(
            name="wall_probe", default=wall,
            fromto=[x_point - half[0], y_axis - half[1], 0.0, x_point + half[0], y_axis + half[1], 0.0],
            size=[WALL_RADIUS, 0.0, 0.0],
        )
    mech = _clamped_chain(robot, spec, wall_stiffness)
    data = mech.data
    body = mech.link_bodies[link + 1 if site == "hinge" else link]
    push = np.array([0.0, force, 0.0])
    point = np.array([x_point, robot.link_radius, 0.0])  # the chain's side under the wall point
    data.xfrc_applied[body, :3] = push
    data.xfrc_applied[body, 3:] = np.cross(point - data.xipos[body], push)
    _settle_fully(mech)
    return _probe(mech, link, force, wall_stiffness)
