"""Physics checks: the MuJoCo chain behaves like the paper's spring chain in compliant walls."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS, Lumen, LumenParams
from mjlumen.mechanics import Mechanics
from mjlumen.model import WALL_RADIUS, build_model
from mjlumen.policies import RandomPolicy
from mjlumen.robot import RobotParams

# A lumen wide and long enough that a fully inserted straight chain touches nothing.
WIDE = LumenParams(
    diameter=0.045, main_radius=math.inf, bifurcation_distance=0.15, branch_radius=math.inf, bifurcation_angle=0.5
)
K2 = 1000.0


def _clamped_chain(robot: RobotParams, spec: mujoco.MjSpec) -> tuple[mujoco.MjModel, mujoco.MjData, Mechanics]:
    """Compile, insert the chain fully (hinge_0 at the lumen entrance) and switch the bend servo off."""
    model = spec.compile()
    data = mujoco.MjData(model)
    bend = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "bend")
    model.actuator_gainprm[bend, 0] = 0.0  # a pure spring chain: no servo on the distal joints
    model.actuator_biasprm[bend, :] = 0.0
    mech = Mechanics(model, data, robot.n_links, K2)
    mech.reset()
    data.qpos[mech.slide_qpos] = robot.length
    data.ctrl[0] = robot.length
    mujoco.mj_forward(model, data)
    return model, data, mech


def _settle_fully(mech: Mechanics) -> None:
    substeps, settled = mech.settle(max_substeps=20000, tolerance=1e-6)
    assert settled, f"did not settle in {substeps} substeps"


def test_tip_deflection_matches_discrete_spring_chain():
    """δ = F·l²·n(n+1)(2n+1)/(6·k1) for a small lateral tip force; tolerance 3%."""
    robot = RobotParams()
    model, data, mech = _clamped_chain(robot, build_model(Lumen(WIDE), robot, wall_stiffness=K2))
    force = 2e-4  # [N]: a 0.5 mm deflection of a 90 mm chain, small enough for the linear formula
    tip_body = mech.link_bodies[-1]
    tip_before = data.site_xpos[mech.tip_site].copy()
    # Force at the tip point: a force at the link's centre of mass plus the moment of its offset.
    arm = data.site_xpos[mech.tip_site] - data.xipos[tip_body]
    data.xfrc_applied[tip_body, :3] = [0.0, force, 0.0]
    data.xfrc_applied[tip_body, 3:] = np.cross(arm, [0.0, force, 0.0])
    _settle_fully(mech)
    n, l, k1 = robot.n_links, robot.link_length, robot.joint_stiffness
    expected = force * l**2 * n * (n + 1) * (2 * n + 1) / (6 * k1)
    measured = data.site_xpos[mech.tip_site, 1] - tip_before[1]
    assert data.ncon == 0
    assert measured == pytest.approx(expected, rel=0.03)


@pytest.mark.parametrize("link", [2, 6, 10, 14, 17])
def test_wall_penetration_is_force_over_k2(link):
    """A link pressed into a wall with force F settles at penetration F/k2; tolerance 25%.

    F is the contact's normal force: near the clamped base the joint springs carry part of the push
    (their lateral stiffness at link 2 is about half of k2), far from it the wall carries nearly all.
    """
    robot = RobotParams()
    spec = build_model(Lumen(WIDE), robot, wall_stiffness=K2)
    # A short wall capsule just touching link `link` from +y (2 mm long: the neighbours cannot reach it),
    # tilted by 3 degrees: exactly parallel capsules make MuJoCo switch between one and two contacts.
    x_center = (link + 0.5) * robot.link_length
    y_axis = robot.link_radius + WALL_RADIUS
    half = 0.001 * np.array([math.cos(math.radians(3)), math.sin(math.radians(3))])
    spec.worldbody.add_geom(
        name="wall_probe",
        default=spec.find_default("wall"),
        fromto=[x_center - half[0], y_axis - half[1], 0.0, x_center + half[0], y_axis + half[1], 0.0],
        size=[WALL_RADIUS, 0.0, 0.0],
    )
    model, data, mech = _clamped_chain(robot, spec)
    force = 0.02  # [N]
    data.xfrc_applied[mech.link_bodies[link], 1] = force  # at the link's centre of mass (its centre)
    _settle_fully(mech)
    load = mech.wall_load()
    assert load.link.tolist() == [link], "exactly one contact, with the pressed link"
    assert 0.5 * force < load.force[0] < 1.5 * force, "the wall carries most of the push"
    assert load.penetration[0] == pytest.approx(load.force[0] / K2, rel=0.25)


def _replay(actions: list[int], **env_kwargs) -> tuple[np.ndarray, np.ndarray]:
    """Tip positions and settled flags after each action."""
    env = LumenEnv(lumen="D", reset_noise_scale=0.0, **env_kwargs)
    env.reset(seed=0)
    tips, settled = [], []
    for action in actions:
        _, _, terminated, _, info = env.step(action)
        tips.append(info["tip_position"])
        settled.append(info["settled"])
        if terminated:
            break
    return np.array(tips), np.array(settled)


def test_settled_shape_does_not_depend_on_integration_settings():
    """Two timestep/damping choices settle to the same tip positions within 2% of the lumen diameter."""
    from mjlumen.policies import Heuristic

    env = LumenEnv(lumen="D", reset_noise_scale=0.0)
    policy = Heuristic(env)
    obs, _ = env.reset(seed=0)
    actions = []
    for _ in range(60):
        actions.append(policy(obs))
        obs, _, terminated, _, _ = env.step(actions[-1])
        if terminated:
            break
    default, settled_default = _replay(actions)
    robot = RobotParams()
    finer, settled_finer = _replay(
        actions,
        timestep=0.0025,
        robot=robot.replace(joint_damping=2 * robot.joint_damping, insertion_damping=2 * robot.insertion_damping),
    )
    n = min(len(default), len(finer))
    both = settled_default[:n] & settled_finer[:n]  # steps that hit the substep cap are not quasi-static
    error = np.linalg.norm(default[:n] - finer[:n], axis=1)[both]
    tolerance = 0.02 * SETUPS["D"].diameter
    assert n >= 15 and both.mean() > 0.8
    assert np.median(error) < 0.1 * tolerance
    assert error.max() < tolerance, f"largest tip difference {error.max() * 1e3:.3f} mm"


def _wall_axes(env: LumenEnv) -> tuple[np.ndarray, np.ndarray]:
    """Start points and axis vectors (k, 2) of the lumen wall capsules, from the compiled model."""
    model, data = env.model, env.data
    walls = np.flatnonzero(env.mechanics.geom_tissue)
    axis = data.geom_xmat[walls][:, [2, 5]] * model.geom_size[walls, 1:2]  # half-length along the local z
    center = data.geom_xpos[walls, :2]
    return center - axis, 2.0 * axis


def _penetration(points: np.ndarray, starts: np.ndarray, axes: np.ndarray, radius: float) -> np.ndarray:
    """Depth [m] of capsules of `radius` around `points` into the wall capsules (< 0: clearance)."""
    rel = points[:, None, :] - starts[None, :, :]
    length2 = np.maximum(np.einsum("kd,kd->k", axes, axes), 1e-18)
    t = np.clip(np.einsum("pkd,kd->pk", rel, axes) / length2, 0.0, 1.0)
    distance = np.linalg.norm(rel - t[..., None] * axes[None], axis=2).min(axis=1)
    return radius + WALL_RADIUS - distance


@pytest.mark.parametrize("setup", sorted(SETUPS))
def test_no_tunnelling_in_random_rollouts(setup):
    """Over random rollouts the chain never leaves the lumen by more than the modelled wall deformation.

    Every link is sampled along its axis; its depth into the wall capsules may not exceed the largest
    deformation the wall forces explain, Δ = F/k2, +25%, +0.25 mm: at the default settle tolerance
    (0.05 rad/s) the last tenth of a millimetre of a contact's approach can still be under way when the
    step ends (measured up to 0.14 mm over these rollouts; ``python -m train.bench_settle`` gives the
    tip error of each tolerance). Tunnelling would show as millimetres. No point may be beyond a wall.
    """
    env = LumenEnv(lumen=setup)
    env.reset(seed=0)  # computes the (static) wall poses
    starts, axes = _wall_axes(env)
    samples = np.linspace(0.0, 1.0, 5)
    for episode in range(4):
        policy = RandomPolicy(env, seed=episode)
        obs, _ = env.reset(seed=episode)
        for _ in range(80):
            obs, _, terminated, truncated, info = env.step(policy(obs))
            anchors = env.data.xanchor[env.mechanics.hinge_joints, :2]
            ends = np.vstack([anchors[1:], info["tip_position"][None]])
            points = (anchors[:, None, :] + samples[None, :, None] * (ends - anchors)[:, None, :]).reshape(-1, 2)
            points = points[points[:, 0] > 0.0]  # the part in the sheath is not in the lumen
            depth = _penetration(points, starts, axes, env.robot.link_radius).max()
            allowed = 1.25 * info["peak_wall_force"] / env.wall_stiffness + 2.5e-4
            assert depth <= allowed, f"{depth * 1e3:.3f} mm into the wall, forces explain {allowed * 1e3:.3f} mm"
            assert env.lumen.contains_many(points, margin=2 * WALL_RADIUS).all(), "a link is beyond a wall"
            if terminated or truncated:
                break
        assert not info["escaped"]
