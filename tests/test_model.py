"""Procedural MJCF: naming, collision filtering, cameras, exported assets."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from gymnasium.utils import seeding

from mjlumen.contact import link_contact_settings
from mjlumen.lumen import SETUPS, Lumen, LumenParams
from mjlumen.model import build_model
from mjlumen.robot import RobotParams
from mjlumen.tree.capsules import CARINA_TIP_RADIUS, MIN_EDGE
from mjlumen.walls import wall_capsules
from train.export_assets import setup_xml

ASSETS = Path(__file__).resolve().parent.parent / "assets"


@pytest.fixture(scope="module")
def model_d() -> mujoco.MjModel:
    return build_model(Lumen(SETUPS["D"]), goal=(0.05, 0.01)).compile()


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) for i in range(count)]


def test_every_element_is_named(model_d):
    m = model_d
    for obj, count in (
        (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        (mujoco.mjtObj.mjOBJ_CAMERA, m.ncam),
    ):
        names = _names(m, obj, count)
        assert all(names[1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0 :]), f"unnamed {obj.name}"
    robot = RobotParams()
    joints = _names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt)
    assert joints == ["insertion", *(f"hinge_{i}" for i in range(robot.n_links))]
    geoms = _names(m, mujoco.mjtObj.mjOBJ_GEOM, m.ngeom)
    assert {f"link_{i}_geom" for i in range(robot.n_links)} <= set(geoms)
    assert "wall_trunk_left_0" in geoms and any(g.startswith("wall_branch_inner_") for g in geoms)
    assert _names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu) == ["insert", "bend"]
    assert _names(m, mujoco.mjtObj.mjOBJ_CAMERA, m.ncam) == ["top", "oblique"]
    assert m.vis.global_.offwidth >= 480 and m.vis.global_.offheight >= 480


def _collides(m: mujoco.MjModel, a: int, b: int) -> bool:
    return bool(m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a])


def test_links_touch_walls_only(model_d):
    m = model_d
    geoms = _names(m, mujoco.mjtObj.mjOBJ_GEOM, m.ngeom)
    links = [i for i, g in enumerate(geoms) if g.startswith("link_")]
    walls = [i for i, g in enumerate(geoms) if g.startswith(("wall_", "sheath_", "entry_"))]
    assert all(not _collides(m, a, b) for a in links for b in links)
    assert all(not _collides(m, a, b) for a in walls for b in walls)
    assert all(_collides(m, a, b) for a in links for b in walls)
    assert (m.geom_priority[links] > m.geom_priority[walls[0]]).all(), "link contact settings win"
    assert (m.geom_condim[links] == 1).all()


def _clearance(points: np.ndarray, capsules) -> np.ndarray:
    """Distance [m] from each point to the nearest capsule surface (< 0: inside a capsule)."""
    starts = np.array([c.start for c in capsules])
    axes = np.array([c.end - c.start for c in capsules])
    radii = np.array([c.radius for c in capsules])
    rel = points[:, None, :] - starts[None]
    t = np.clip(np.einsum("pkd,kd->pk", rel, axes) / np.maximum(np.einsum("kd,kd->k", axes, axes), 1e-24), 0, 1)
    return (np.linalg.norm(rel - t[..., None] * axes[None], axis=2) - radii[None]).min(axis=1)


def _lumens() -> list[Lumen]:
    rng = np.random.default_rng(0)
    return [Lumen(p) for p in SETUPS.values()] + [Lumen(LumenParams.sample(rng)) for _ in range(30)]


def test_wall_capsules_never_reach_into_the_lumen():
    """Every point inside the lumen is outside every wall capsule (up to the chord sagitta)."""
    for lumen in _lumens():
        xmin, ymin, xmax, ymax = lumen.bounds()
        grid = np.stack(np.meshgrid(np.arange(xmin, xmax, 2e-4), np.arange(ymin, ymax, 2e-4)), axis=-1).reshape(-1, 2)
        inside = grid[lumen.contains_many(grid)]
        assert _clearance(inside, wall_capsules(lumen)).min() > -(lumen.max_sagitta + 1e-6), lumen.params


TIP = "wall_carina_tip"  # the one sphere among the wall geoms


@pytest.mark.parametrize("seed", [619, 868, 1404])  # sampled lumens whose carina taper left µm-short capsules
def test_sampled_lumens_compile(seed):
    params = LumenParams.sample(seeding.np_random(seed)[0])
    capsules = [c for c in wall_capsules(Lumen(params)) if c.name != TIP]
    assert min(np.linalg.norm(c.end - c.start) for c in capsules) >= MIN_EDGE
    build_model(Lumen(params)).compile()


def test_wall_capsules_are_never_degenerate():
    lengths = [
        min(np.linalg.norm(c.end - c.start) for c in wall_capsules(Lumen(LumenParams.sample(rng))) if c.name != TIP)
        for rng in (np.random.default_rng(seed) for seed in range(300))
    ]
    assert min(lengths) >= MIN_EDGE


def test_wall_capsules_cover_the_walls():
    """The capsules' surfaces follow every wall line, except the rounded carina tip and filleted corner K."""
    for lumen in _lumens():
        capsules = wall_capsules(lumen)
        for name, polyline in lumen.walls.items():
            t = np.linspace(0.0, 1.0, 40)[:, None]
            points = np.concatenate([a + t * (b - a) for a, b in itertools.pairwise(polyline)])
            points = points[
                (np.linalg.norm(points - lumen.carina, axis=1) > 1.5e-3)
                & (np.linalg.norm(points - lumen.outer_corner, axis=1) > 1.5e-3)
            ]
            gap = _clearance(points, capsules)
            assert gap.max() < 2 * lumen.max_sagitta + 1e-5, f"{name}: {gap.max() * 1e3:.3f} mm"
        # The recesses stay small: the carina tip and the corner are rounded, not removed. The tip sphere
        # lies R·(1/sin α − 1) behind the geometric tip (α: half the wedge angle), plus the taper step.
        w1, w2 = (lumen.walls[n][1] - lumen.walls[n][0] for n in ("wall_main_inner", "wall_branch_inner"))
        half_angle = 0.5 * np.arccos(np.dot(w1, w2) / np.linalg.norm(w1) / np.linalg.norm(w2))
        rounding = CARINA_TIP_RADIUS * (1 / np.sin(half_angle) - 1)
        assert _clearance(lumen.carina[None], capsules)[0] < rounding + 1e-4
        assert _clearance(lumen.outer_corner[None], capsules)[0] < 0.5e-3


def test_tendon_and_actuators(model_d):
    m = model_d
    robot = RobotParams()
    bend = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "bend")
    assert m.tendon_num[bend] == robot.bend_joints
    ctrl = m.actuator_ctrlrange
    assert ctrl[1].tolist() == pytest.approx([-robot.bend_limit, robot.bend_limit])
    assert ctrl[0].tolist() == pytest.approx([0.0, robot.length])
    assert m.jnt_stiffness[1:].tolist() == pytest.approx([robot.joint_stiffness] * robot.n_links)


def test_free_bend_equals_command():
    """The bend servo feeds forward the section springs: in free space the tip bend equals the control."""
    from mjlumen.env import LumenEnv

    env = LumenEnv(lumen="A", settle_tolerance=1e-5, max_substeps=5000)
    env.reset(seed=0)
    for action in [2] * 9 + [1]:  # out of the sheath, then bend CCW in the straight trunk
        _, _, _, _, info = env.step(action)
    assert info["peak_wall_force"] == 0.0
    bend = env.data.qpos[env.physics.hinge_qpos[-RobotParams().bend_joints :]].sum()
    assert bend == pytest.approx(env.task.bend, abs=1e-4)


@pytest.mark.parametrize("name", sorted(SETUPS))
def test_exported_assets_match_the_generator(name):
    path = ASSETS / f"setup_{name}.xml"
    assert path.read_text() == setup_xml(name), f"{path} is stale: run `make assets`"
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 2 and model.ncam == 2


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"wall_stiffness": 0.0}, "wall_stiffness"),
        ({"wall_stiffness": math.inf}, "wall_stiffness"),
        ({"timestep": 0.5}, "timestep"),
    ],
)
def test_build_model_rejects_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        build_model(Lumen(SETUPS["A"]), **kwargs)


def test_wall_stiffness_beyond_what_the_timestep_supports_is_refused():
    """The contact solver's own refusal, for a link lighter than any accepted robot has (inside the accepted
    ranges the lightest link, A ≈ 1.2e4 /kg, supports 3.8e3 N/m at 5 ms, above the largest accepted k2)."""
    with pytest.raises(ValueError, match="largest wall stiffness"):
        link_contact_settings(2000.0, np.array([100.0, 1e5]), 0.005)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_links", 2),
        ("link_length", -1.0),
        ("joint_stiffness", math.inf),
        ("bend_joints", 40),
        ("bend_limit", 3.0),
        ("joint_range", 0.0),
        ("link_radius", 0.004),
    ],
)
def test_robot_params_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        RobotParams(**{field: value})


def test_walls_sit_in_one_static_body_per_wall_and_the_collision_benchmark_unwraps_them():
    from train.bench_collision import _world_body_xml

    xml = build_model(Lumen(SETUPS["D"])).to_xml()
    shipped, flat = mujoco.MjModel.from_xml_string(xml), mujoco.MjModel.from_xml_string(_world_body_xml(xml))
    walls = [g for g in range(shipped.ngeom) if shipped.geom(g).name.startswith(("wall_", "sheath_", "entry_"))]
    for g in walls:
        body = shipped.body(int(shipped.geom_bodyid[g]))
        assert shipped.body_weldid[body.id] == 0, "static"
        name = shipped.geom(g).name  # wall_main_outer_3 sits in wall_main_outer; sheath_left, entry_left in sheath
        if name.startswith(("sheath_", "entry_")):
            expected = "sheath"
        else:
            expected = name.rsplit("_", 1)[0] if name[-1].isdigit() else name
        assert body.name == expected, "a wall's capsules sit in the body named after the wall"
    assert flat.ngeom == shipped.ngeom and flat.nbody < shipped.nbody
    for g in walls:  # the same geom, now in the world body (geom ids differ: MuJoCo orders geoms by body)
        twin = flat.geom(shipped.geom(g).name)
        assert flat.geom_bodyid[twin.id] == 0
        np.testing.assert_array_equal(twin.size, shipped.geom_size[g])
