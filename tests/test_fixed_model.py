"""A lumen written into a compiled model (compile_model + write_lumen) is the freshly compiled model of it:
the same geom fields, what MuJoCo derives from them, contacts, rays, renders and env rollouts."""

from __future__ import annotations

import copy
import math

import mujoco
import mujoco.batch
import numpy as np
import pytest

import mjlumen.model
from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS, Lumen, LumenParams, built_lumen
from mjlumen.model import (
    HIDDEN_GROUP,
    POOL_CAPACITY,
    POOL_WALLS,
    WALL_GROUPS,
    PoolCapacityError,
    build_model,
    compile_model,
    pool_capacity,
    pool_spec,
    slots_needed,
    write_lumen,
)
from mjlumen.physics import LumenPhysics
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import RobotParams
from mjlumen.walls import wall_runs

GEOM_FIELDS = ("type", "pos", "quat", "size", "rbound", "aabb", "contype", "conaffinity", "group", "matid", "rgba")
GEOM_FIELDS += ("condim", "priority", "margin", "gap", "solref", "solimp", "solmix", "friction")


def _lumens(sampled: int, seed: int = 0) -> list[Lumen]:
    rng = np.random.default_rng(seed)
    return [Lumen(p) for p in SETUPS.values()] + [Lumen(LumenParams.sample(rng)) for _ in range(sampled)]


def _goal(lumen: Lumen) -> tuple[float, float]:
    _, goal = lumen.goal("branch")
    return float(goal[0]), float(goal[1])


def _fresh(lumen: Lumen, **settings) -> mujoco.MjModel:
    return build_model(lumen, goal=_goal(lumen), **settings).compile()


def _names(model: mujoco.MjModel, ids) -> list[str]:
    return [model.geom(int(g)).name for g in ids]


def _controls(steps: int, seed: int) -> list[np.ndarray]:
    """Seeded advances and bends, like the env's actions (the insertion reaches the chain length)."""
    rng, ctrl, out = np.random.default_rng(seed), np.zeros(2), []
    for _ in range(steps):
        action = rng.integers(4)
        if action < 2:
            ctrl[0] = min(ctrl[0] + 0.003, 0.09)
        else:
            ctrl[1] = float(np.clip(ctrl[1] + (0.26 if action == 2 else -0.26), -math.pi / 2, math.pi / 2))
        out.append(ctrl.copy())
    return out


def _contacts(model: mujoco.MjModel, data: mujoco.MjData) -> list[tuple]:
    """Every contact by geom names, with its distance [m] and normal force [N], in a canonical order."""
    forces = data.efc_force[data.contact.efc_address] if data.ncon else []
    return sorted(
        (*sorted(_names(model, pair)), float(dist), float(force))
        for pair, dist, force in zip(data.contact.geom, data.contact.dist, forces, strict=True)
    )


def _assert_same_contacts(model_a, data_a, model_b, data_b) -> int:
    contacts_a, contacts_b = _contacts(model_a, data_a), _contacts(model_b, data_b)
    assert [c[:2] for c in contacts_a] == [c[:2] for c in contacts_b]
    np.testing.assert_allclose([c[2:] for c in contacts_a], [c[2:] for c in contacts_b], rtol=0, atol=1e-9)
    return len(contacts_a)


def _rays(model: mujoco.MjModel, data: mujoco.MjData, count: int = 24) -> list[tuple[float, str]]:
    """mj_ray from the tip in ``count`` directions over the rangefinders' groups: (distance, geom hit)."""
    groups = np.zeros(6, dtype=np.uint8)
    groups[list(WALL_GROUPS)] = 1
    tip = data.site("tip").xpos.copy()
    hits = []
    for angle in np.linspace(-math.pi, math.pi, count, endpoint=False):
        geom = np.zeros(1, dtype=np.int32)
        distance = mujoco.mj_ray(
            model, data, tip, np.array([math.cos(angle), math.sin(angle), 0.0]), groups, 1, -1, geom
        )
        hits.append((distance, model.geom(int(geom[0])).name if geom[0] >= 0 else ""))
    return hits


@pytest.fixture(scope="module")
def pool() -> mujoco.MjModel:
    """One model, written lumen after lumen by the tests of this module (the lumen changes many times)."""
    return compile_model()


def test_written_geoms_are_the_compiled_ones(pool):
    """Every geom of the fresh model has a namesake in the pool with the same fields, bit for bit; the
    pool's other slots are disabled, hidden and out of their body's geom range or parked on a used capsule."""
    for lumen in _lumens(12):
        write_lumen(pool, lumen, _goal(lumen))
        fresh = _fresh(lumen)
        ids = [pool.geom(fresh.geom(g).name).id for g in range(fresh.ngeom)]
        for field in GEOM_FIELDS:
            np.testing.assert_array_equal(getattr(pool, f"geom_{field}")[ids], getattr(fresh, f"geom_{field}"), field)
        unused = np.setdiff1d(np.arange(pool.ngeom), ids)
        assert all(_names(pool, unused)[i].startswith("wall_") for i in range(len(unused)))
        assert (pool.geom_contype[unused] == 0).all() and (pool.geom_conaffinity[unused] == 0).all()
        assert (pool.geom_group[unused] == HIDDEN_GROUP).all() and (pool.geom_rgba[unused, 3] == 0).all()
        for body in range(pool.nbody):
            adr, num = pool.body_geomadr[body], pool.body_geomnum[body]
            in_range = [g for g in range(adr, adr + num) if g in unused]
            # A disabled slot inside a range (an edge left out at the carina's tip) copies a used capsule.
            for g in in_range:
                twin = [
                    u
                    for u in range(adr, adr + num)
                    if u not in unused and np.array_equal(pool.geom_pos[u], pool.geom_pos[g])
                ]
                assert twin, pool.geom(g).name
        for name in ("top", "oblique"):
            for field in ("pos", "fovy", "mat0"):
                np.testing.assert_array_equal(getattr(pool.camera(name), field), getattr(fresh.camera(name), field))
        np.testing.assert_array_equal(pool.site("goal").pos, fresh.site("goal").pos)
        np.testing.assert_array_equal(pool.site("goal").size, fresh.site("goal").size)
        np.testing.assert_array_equal(pool.stat.center, fresh.stat.center)
        assert pool.stat.extent == fresh.stat.extent  # the renderer's clipping planes


def test_the_link_bodies_and_contact_settings_do_not_depend_on_the_lumen(pool):
    lumen = Lumen(SETUPS["D"])
    write_lumen(pool, lumen, _goal(lumen))
    fresh = _fresh(lumen)
    for i in range(RobotParams().n_links):
        for field in ("invweight0", "mass", "inertia", "ipos", "iquat"):
            np.testing.assert_array_equal(
                getattr(pool.body(f"link_{i}"), field), getattr(fresh.body(f"link_{i}"), field)
            )
    np.testing.assert_array_equal(pool.dof_invweight0, fresh.dof_invweight0)
    np.testing.assert_array_equal(pool.dof_length, fresh.dof_length)
    assert pool.stat.meaninertia == fresh.stat.meaninertia  # the solver's scale


def test_a_write_leaves_nothing_for_mj_setConst_to_derive(pool):
    """mj_setConst recomputes what MuJoCo derives from the model at qpos0 (sameframe flags, statistics, the
    cameras' reference poses, bounding volumes ...): after a write it changes nothing (BVH: round-off)."""
    for lumen in _lumens(3, seed=1):
        write_lumen(pool, lumen, _goal(lumen))
        derived = copy.copy(pool)
        mujoco.mj_setConst(derived, mujoco.MjData(derived))
        for name in dir(pool):
            value = getattr(pool, name)
            if name.startswith("_") or not isinstance(value, np.ndarray):
                continue
            if name == "bvh_aabb":
                np.testing.assert_allclose(value, derived.bvh_aabb, rtol=0, atol=1e-15)
            else:
                np.testing.assert_array_equal(value, getattr(derived, name), name)
        for field in ("center", "extent", "meansize", "meanmass", "meaninertia"):
            np.testing.assert_allclose(getattr(pool.stat, field), getattr(derived.stat, field), rtol=1e-12)


def _settle_both(pool: mujoco.MjModel, fresh: mujoco.MjModel, steps: int, seed: int, check) -> None:
    """Drive both models with the same controls (20 substeps each) and call ``check`` after every step."""
    data_pool, data_fresh = mujoco.MjData(pool), mujoco.MjData(fresh)
    for ctrl in _controls(steps, seed):
        for model, data in ((pool, data_pool), (fresh, data_fresh)):
            data.ctrl[:] = ctrl
            mujoco.mj_step(model, data, 20)
            mujoco.mj_forward(model, data)
        check(data_pool, data_fresh)


def _assert_same_physics(pool: mujoco.MjModel, lumen: Lumen, steps: int, seed: int) -> int:
    """Contacts (pairs, distances, forces), rays and the state after each settled step; returns the contacts seen."""
    write_lumen(pool, lumen, _goal(lumen))
    fresh = _fresh(lumen)
    ids = [pool.geom(fresh.geom(g).name).id for g in range(fresh.ngeom)]
    seen = []

    def check(data_pool: mujoco.MjData, data_fresh: mujoco.MjData) -> None:
        np.testing.assert_allclose(data_pool.qpos, data_fresh.qpos, rtol=0, atol=1e-9)
        np.testing.assert_allclose(data_pool.geom_xpos[ids], data_fresh.geom_xpos, rtol=0, atol=1e-9)
        seen.append(_assert_same_contacts(pool, data_pool, fresh, data_fresh))
        rays_pool, rays_fresh = _rays(pool, data_pool), _rays(fresh, data_fresh)
        assert [r[1] for r in rays_pool] == [r[1] for r in rays_fresh]
        np.testing.assert_allclose([r[0] for r in rays_pool], [r[0] for r in rays_fresh], rtol=0, atol=1e-12)

    _settle_both(pool, fresh, steps, seed, check)
    return sum(seen)


@pytest.mark.parametrize("name", sorted(SETUPS))
def test_contacts_and_rays_are_those_of_the_compiled_lumen(pool, name):
    assert _assert_same_physics(pool, Lumen(SETUPS[name]), steps=40, seed=0) > 0, "the chain met the walls"


NO_BRANCH_CAP = LumenParams(  # drawn by Bifurcation-v0: its branch's end cap has no capsule (tissue too thin)
    diameter=0.011890477843512416,
    main_radius=math.inf,
    bifurcation_distance=0.02720920763261961,
    branch_radius=0.06336801839357317,
    bifurcation_angle=-0.6564744400129436,
    branch_diameter=0.010049293025519747,
)


def test_a_wall_without_capsules_is_written_as_compiled(pool):
    lumen = Lumen(NO_BRANCH_CAP)
    assert slots_needed(lumen)["wall_branch_cap"] == 0
    _assert_same_physics(pool, lumen, steps=30, seed=0)
    written = [pool.geom(g).name for g in range(pool.ngeom) if pool.geom(g).name.startswith("wall_branch_cap")]
    assert all(pool.geom(name).contype[0] == 0 for name in written)  # its slot disabled
    _assert_same_physics(pool, Lumen(SETUPS["A"]), steps=10, seed=0)  # and enabled again by the next lumen


def test_contacts_and_rays_after_many_lumens_in_one_model(pool):
    """The same model, rewritten for one sampled lumen after another (and back to a setup)."""
    contacts = sum(_assert_same_physics(pool, lumen, steps=25, seed=i) for i, lumen in enumerate(_lumens(6, seed=2)))
    assert contacts > 0
    _assert_same_physics(pool, Lumen(SETUPS["A"]), steps=10, seed=0)


@pytest.mark.slow
def test_contacts_and_rays_for_many_sampled_lumens(pool):
    for i, lumen in enumerate(_lumens(400, seed=3)):
        _assert_same_physics(pool, lumen, steps=30, seed=i)


def test_midphase_and_multiray_use_the_refitted_trees(pool):
    """With the midphase on, the tree walk finds the same contacts; mj_multiRay's body bounds are current."""
    lumen = Lumen(SETUPS["C"])
    write_lumen(pool, lumen, _goal(lumen))
    fresh, model = _fresh(lumen), copy.copy(pool)
    for m in (fresh, model):
        m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)

    def check(data_pool: mujoco.MjData, data_fresh: mujoco.MjData) -> None:
        _assert_same_contacts(model, data_pool, fresh, data_fresh)
        groups = np.zeros(6, dtype=np.uint8)
        groups[list(WALL_GROUPS)] = 1
        angles = np.linspace(-math.pi, math.pi, 12, endpoint=False)
        directions = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1).ravel()
        distance, geom = np.zeros(len(angles)), np.zeros(len(angles), dtype=np.int32)
        mujoco.mj_multiRay(
            model,
            data_pool,
            data_pool.site("tip").xpos,
            directions,
            groups,
            1,
            -1,
            geom,
            distance,
            None,
            len(angles),
            1.0,
        )
        singles = _rays(model, data_pool, len(angles))
        np.testing.assert_allclose(np.where(distance < 0, -1, distance), [r[0] for r in singles], atol=1e-12)

    _settle_both(model, fresh, 30, 1, check)


def test_renders_are_those_of_the_compiled_lumen(pool):
    """Top-camera frames of the written and of the freshly compiled model are the same, pixel for pixel."""
    option = mujoco.MjvOption()
    option.geomgroup[3] = 1  # the sheath, as the env renders it
    with mujoco.Renderer(pool, 160, 160) as renderer:  # one renderer, kept across lumens
        for lumen in _lumens(1, seed=4)[3:]:  # setup D, then a sampled lumen
            write_lumen(pool, lumen, _goal(lumen))
            fresh = _fresh(lumen)
            written, states = [], []

            def check(data_pool, data_fresh, written=written, states=states) -> None:
                renderer.update_scene(data_pool, "top", option)
                written.append(renderer.render())
                states.append(copy.copy(data_fresh))

            _settle_both(pool, fresh, 12, 5, check)
            with mujoco.Renderer(fresh, 160, 160) as other:
                for frame, state in zip(written[::4], states[::4], strict=True):
                    other.update_scene(state, "top", option)
                    assert (frame != frame[0, 0]).any(), "the frame shows the lumen"
                    np.testing.assert_array_equal(frame, other.render())


def test_every_lumen_gives_the_same_layout_for_mujoco_batch():
    lumens = [Lumen(SETUPS[name]) for name in "AD"]
    models = []
    for lumen in lumens:
        model = compile_model()
        write_lumen(model, lumen, _goal(lumen))
        models.append(model)
    batch = mujoco.batch.Batch(models[0], nsim=2)
    batch.set_models(models)
    batch.step()
    with pytest.raises(Exception, match="layout"):
        mujoco.batch.Batch(_fresh(lumens[0]), nsim=2).set_models([_fresh(lumen) for lumen in lumens])


def test_compile_model_is_cached_and_returns_independent_copies():
    first, second = compile_model(), compile_model()
    assert first is not second
    lumen = Lumen(SETUPS["B"])
    write_lumen(first, lumen, _goal(lumen))
    assert not np.array_equal(first.geom_pos, second.geom_pos), "writing one leaves the other alone"
    third = compile_model(RobotParams(n_links=20), wall_stiffness=500.0, timestep=0.004)
    assert third.nbody == first.nbody + 2 and third.opt.timestep == 0.004
    write_lumen(third, lumen, _goal(lumen))
    fresh = _fresh(lumen, robot=RobotParams(n_links=20), wall_stiffness=500.0, timestep=0.004)
    np.testing.assert_array_equal(third.geom("link_19_geom").solref, fresh.geom("link_19_geom").solref)


def test_an_empty_pool_has_no_lumen_walls():
    model = compile_model()
    walls = [g for g in range(model.ngeom) if model.geom(g).name.startswith("wall_")]
    assert (model.geom_contype[walls] == 0).all() and (model.geom_group[walls] == HIDDEN_GROUP).all()
    for wall in POOL_WALLS:
        assert model.body(wall).geomnum[0] == 0 and model.body_contype[model.body(wall).id] == 0
    data = mujoco.MjData(model)
    data.ctrl[0] = 0.05
    mujoco.mj_step(model, data, 50)
    assert all(name.startswith(("sheath_", "entry_", "link_")) for c in data.contact.geom for name in _names(model, c))


def test_a_lumen_beyond_the_pool_is_refused_with_the_fix():
    lumen = Lumen(SETUPS["C"])  # curved: its walls have several capsules each
    small = dict(POOL_CAPACITY, wall_main_outer=2)
    with pytest.raises(PoolCapacityError, match=r"wall_main_outer: the lumen needs \d+ wall slots, the model holds 2"):
        write_lumen(compile_model(capacity=small), lumen)
    assert pool_capacity(lumen) == POOL_CAPACITY  # the default pool holds it
    needed = slots_needed(lumen)["wall_main_outer"]
    model = compile_model(capacity=dict(small, wall_main_outer=needed))
    write_lumen(model, lumen)  # exactly enough


@pytest.mark.parametrize(
    ("capacity", "match"),
    [
        ({"wall_main_outer": 3}, "keys"),
        (dict(POOL_CAPACITY, wall_main_cap=2), "wall_main_cap"),
        (dict(POOL_CAPACITY, wall_main_inner=0), "wall_main_inner"),
    ],
)
def test_compile_model_rejects_bad_capacities(capacity, match):
    with pytest.raises(ValueError, match=match):
        compile_model(capacity=capacity)


def test_write_lumen_refuses_other_models_and_narrow_lumens():
    lumen = Lumen(SETUPS["A"])
    with pytest.raises(ValueError, match="compile_model"):
        write_lumen(_fresh(lumen), lumen)
    reloaded = mujoco.MjModel.from_xml_string(pool_spec().to_xml())
    with pytest.raises(ValueError, match="massless"):
        write_lumen(reloaded, lumen)
    narrow = Lumen(LumenParams(0.007, math.inf, 0.02, math.inf, 0.6))  # under twice the 4 mm robot
    with pytest.raises(ValueError, match=r"robot_diameter=0\.004"):
        write_lumen(compile_model(RobotParams(link_radius=0.002)), narrow)


def test_the_pool_holds_the_sampled_lumens():
    """POOL_CAPACITY holds the lumens the sampler draws (measured over 20,000: results/pool_capacity.md)."""
    for lumen in _lumens(100, seed=6):
        assert all(count <= POOL_CAPACITY[wall] for wall, count in slots_needed(lumen).items()), lumen.params


# -- env rollouts on written models --------------------------------------------------------------------------


def _rollouts(env_kwargs: dict, seeds: range, episodes: int) -> list[np.ndarray]:
    env = LumenEnv(**env_kwargs)
    records = []
    for seed in seeds:
        for episode in range(episodes):
            policy = Heuristic(env) if (seed + episode) % 2 == 0 else RandomPolicy(env, seed=seed)
            obs, info = env.reset(seed=seed if episode == 0 else None)
            record = [obs]
            for _ in range(60):
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                numbers = [info[k] for k in sorted(info) if isinstance(info[k], int | float | bool | np.ndarray)]
                record.append(np.concatenate([obs, [reward, terminated], *map(np.ravel, numbers)]))
                if terminated or truncated:
                    break
            records.append(np.concatenate([np.ravel(r) for r in record]))
    return records


@pytest.mark.parametrize("lumen", [None, "A", "D"])
def test_env_rollouts_on_the_written_model_equal_the_recompiled_ones(monkeypatch, lumen):
    """LumenEnv, whose one pool model is rewritten at every new lumen, gives the observations, rewards and
    infos of an env that builds and compiles a new model (build_model) for every lumen."""
    kwargs = {"lumen": lumen}
    written = _rollouts(kwargs, range(2), episodes=3)

    def recompile(cls, lumen, robot, wall_stiffness, goal=None, timestep=None):
        model = build_model(lumen, robot, wall_stiffness=wall_stiffness, goal=goal, timestep=timestep).compile()
        return cls(model, mujoco.MjData(model), robot.n_links, wall_stiffness)

    def refuse(self, lumen, goal=None, reset=True):
        raise PoolCapacityError("test: recompile every lumen")

    # The env's fallback for a lumen beyond the pool is a new physics for that lumen: make it a recompile.
    monkeypatch.setattr(LumenPhysics, "for_lumen", classmethod(recompile))
    monkeypatch.setattr(LumenPhysics, "write_lumen", refuse)
    recompiled = _rollouts(kwargs, range(2), episodes=3)
    for a, b in zip(recompiled, written, strict=True):
        assert a.shape == b.shape
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)


def test_the_env_compiles_once_and_writes_every_new_lumen():
    env = LumenEnv()
    env.reset(seed=0)
    model, walls = env.model, env.model.geom_pos.copy()
    for seed in range(1, 4):
        env.reset(seed=seed)
        assert env.model is model  # the same compiled model ...
        assert not np.array_equal(env.model.geom_pos, walls)  # ... with another lumen written into it
        walls = env.model.geom_pos.copy()


def test_a_lumen_beyond_the_pool_gets_a_model_of_its_own(monkeypatch):
    reference = _rollouts({"lumen": "C"}, range(1), episodes=2)
    monkeypatch.setattr(mjlumen.model, "POOL_CAPACITY", dict(POOL_CAPACITY, wall_main_outer=2))
    env = LumenEnv(lumen="C")  # setup C needs more than 2 slots on that wall: a pool sized for it
    assert env.model.ngeom > compile_model().ngeom  # more slots than the (patched) default pool
    np.testing.assert_array_equal(
        np.concatenate(_rollouts({"lumen": "C"}, range(1), episodes=2)), np.concatenate(reference)
    )


def test_precomputed_runs_and_the_drawn_lumen_are_reused():
    params = LumenParams.sample(np.random.default_rng(11))
    assert built_lumen(params) is built_lumen(params), "creating the params built it; the env reuses it"
    lumen = built_lumen(params)
    one, other = compile_model(), compile_model()
    write_lumen(one, lumen, _goal(lumen))
    write_lumen(other, lumen, _goal(lumen), runs=wall_runs(lumen))
    for name in ("geom_pos", "geom_quat", "geom_size", "geom_contype", "body_geomnum", "bvh_aabb", "cam_pos"):
        np.testing.assert_array_equal(getattr(one, name), getattr(other, name))


@pytest.mark.parametrize(
    ("module", "argv", "expected"),
    [
        ("train.bench_reset", ["--lumens", "2"], "env reset with a new lumen"),
        ("train.pool_capacity", ["--lumens", "2"], "| wall_main_inner |"),
        (
            "train.bench_collision",
            ["--steps", "3", "--repeats", "1", "--setups", "B"],
            "| B | pool | world body | on |",
        ),
    ],
)
def test_the_measurement_scripts_run(capsys, module, argv, expected):
    __import__(module, fromlist=["main"]).main(argv)
    assert expected in capsys.readouterr().out
