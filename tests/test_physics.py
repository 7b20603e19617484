"""Physics checks: the MuJoCo chain behaves like the paper's spring chain in compliant walls; LumenPhysics."""

from __future__ import annotations

import copy
import pickle

import mujoco
import numpy as np
import pytest

from mjlumen.calibration import probe_wall, tip_deflection
from mjlumen.env import LumenEnv
from mjlumen.lumen import SETUPS, Lumen
from mjlumen.observation import RAY_ANGLES, RAY_RANGE
from mjlumen.physics import MAX_SUBSTEPS, LumenPhysics, SimulationUnstableError
from mjlumen.policies import RandomPolicy
from mjlumen.robot import RobotParams
from mjlumen.verification import link_points, wall_axes, wall_depth


def test_tip_deflection_matches_discrete_spring_chain():
    """δ = F·l²·n(n+1)(2n+1)/(6·k1) for a small lateral tip force; tolerance 3%."""
    result = tip_deflection(force=2e-4)  # a 0.5 mm deflection of the 90 mm chain: the linear regime
    assert result.contacts == 0
    assert result.measured == pytest.approx(result.expected, rel=0.03)


@pytest.mark.parametrize("link", [6, 10, 14, 17])
@pytest.mark.parametrize("wall_stiffness", [300.0, 1000.0, 2000.0])  # the accepted range's ends and default
def test_wall_penetration_is_force_over_k2(link, wall_stiffness):
    """A link pressed into a wall with force F settles at penetration F/k2; tolerance 25% (measured < 4%).

    The push acts at the contact point; from link 6 on, the joint springs carry under 4% of it even
    against the softest wall.
    """
    force = 0.02
    probe = probe_wall(link, wall_stiffness=wall_stiffness, force=force)
    assert probe.contact_links == (link,), "exactly one contact, with the pressed link"
    assert probe.penetration == pytest.approx(force / wall_stiffness, rel=0.25)
    # Against the contact's own force the k2 map is exact at rest (see mjlumen.contact).
    assert probe.penetration == pytest.approx(probe.contact_force / wall_stiffness, rel=0.02)


def test_wall_summary_matches_wall_load():
    env = LumenEnv(lumen="D")
    env.reset(seed=0)
    for _ in range(25):
        env.step(2)
        load = env.physics.wall_load()
        peak, energy = env.physics.wall_summary()
        assert peak == pytest.approx(load.peak_force) and energy == pytest.approx(env.physics.wall_energy(load))
    assert peak > 0


def test_wall_readers_count_contacts_in_either_geom_order():
    """MuJoCo lists a wall geom first or second in a contact; every reader must find the wall and the link."""
    env = LumenEnv(lumen="D")
    env.reset(seed=0)
    mech, model, rng, orders = env.physics, env.model, np.random.default_rng(1), set()
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(3)))
        expected: dict[int, float] = {}  # link index -> summed wall force [N], read from the geom names
        for pair, address in zip(env.data.contact.geom, env.data.contact.efc_address, strict=True):
            names = [model.geom(int(g)).name for g in pair]
            if not any(n.startswith("wall_") for n in names):
                continue
            wall_column = 0 if names[0].startswith("wall_") else 1
            orders.add(wall_column)
            link = int(names[1 - wall_column].removeprefix("link_").removesuffix("_geom"))
            expected[link] = expected.get(link, 0.0) + max(float(env.data.efc_force[address]), 0.0)
        load = mech.wall_load()
        measured: dict[int, float] = {}
        for link, force in zip(load.link.tolist(), load.force.tolist(), strict=True):
            measured[link] = measured.get(link, 0.0) + force
        assert measured == pytest.approx(expected)
        assert sum(mech.wall_forces().values()) == pytest.approx(sum(expected.values()))
        assert mech.wall_summary()[0] == pytest.approx(max(expected.values(), default=0.0))
        if terminated or truncated:
            env.reset()
    assert orders == {0, 1}, "both geom orders occurred"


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
    """Two timestep/damping choices settle to the same tip positions: median within 0.2%, every step within 3%
    of the lumen diameter (the settle tolerance's own error: on main before issue 11 the largest was 1.98%,
    with the heavier carriage, the wall-relaxed test and the tip from the returned state 2.5%)."""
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
    assert error.max() < 1.5 * tolerance, f"largest tip difference {error.max() * 1e3:.3f} mm"


@pytest.mark.parametrize("setup", [*sorted(SETUPS), None])
def test_no_tunnelling_in_random_rollouts(setup):
    """Over random rollouts the chain never reaches into the walls further than their modelled deformation.

    Every link is sampled along its axis; its depth into the wall geoms may not exceed the deformation the
    wall forces explain, Δ = F/k2, +25%, +0.3 mm. The 0.3 mm is the settle tolerance's share, not
    physics: a step ends when the hinge speeds fall below 0.05 rad/s, and a tip still receding from a
    wall at the few mm/s that allows lags its equilibrium penetration by up to v·2τζ² ≈ 0.2-0.3 mm (the
    contact's damping term; measured up to 0.26 mm here). Tunnelling would show as millimetres: the walls
    are 4 mm thick. ``setup=None`` rolls out on random lumens (``Bifurcation-v0``), eight of them.
    """
    env = LumenEnv(lumen=setup)
    for episode in range(4 if setup else 8):
        policy = RandomPolicy(env, seed=episode)
        obs, _ = env.reset(seed=episode)
        walls = wall_axes(env)  # static walls, but a new lumen at every reset of v0
        for _ in range(80):
            obs, _, terminated, truncated, info = env.step(policy(obs))
            depth = wall_depth(link_points(env), walls, env.robot.link_radius)  # links sampled, sheath left out
            allowed = 1.25 * info["peak_wall_force"] / env.wall_stiffness + 3e-4
            assert depth <= allowed, f"{depth * 1e3:.3f} mm into the wall, forces explain {allowed * 1e3:.3f} mm"
            assert not info["escaped"]
            if terminated or truncated:
                break


def _physics(setup: str = "A") -> LumenPhysics:
    return LumenPhysics.for_lumen(Lumen(SETUPS[setup]), RobotParams(), 1000.0)


def test_physics_measures_the_start_state_without_an_env():
    """A straight chain at rest in straight setup A: tip pose, measured bend/insertion, rays, no load."""
    physics = _physics("A")
    physics.reset(insertion=0.01)
    x, y, cos_h, sin_h = physics.tip_pose()
    assert (x, y, cos_h, sin_h) == pytest.approx((0.01, 0.0, 1.0, 0.0), abs=1e-12)
    assert physics.tip_heading() == 0.0 and np.array_equal(physics.tip_position(), [x, y])
    assert physics.measured_bend() == 0.0 and physics.measured_insertion() == 0.01
    assert physics.link_radius == RobotParams().link_radius
    half = SETUPS["A"].diameter / 2
    # The walls' inner surfaces are the wall lines: sideways rays read the half-width, ahead the cut-off.
    rays = physics.rays(RAY_ANGLES, RAY_RANGE, cos_h, sin_h)
    assert rays == pytest.approx([half, half * 2**0.5, RAY_RANGE, half * 2**0.5, half], rel=1e-9)
    assert physics.rays((0.0,), 0.001, cos_h, sin_h) == [0.001]  # a shorter cut-off, another fan
    assert physics.wall_summary() == (0.0, 0.0) and physics.wall_forces() == {} and physics.joint_energy() == 0.0
    assert physics.wall_load().force.size == 0


def test_physics_follows_its_actuator_targets():
    physics = _physics("A")
    physics.reset(insertion=0.01)
    physics.set_targets(0.012, 0.3)
    substeps, settled = physics.settle()
    assert settled and 0 < substeps < MAX_SUBSTEPS
    assert physics.measured_bend() == pytest.approx(0.3, rel=0.01)  # the free tip bends as commanded
    assert physics.measured_insertion() == pytest.approx(0.012, abs=1e-5)
    theta = physics.data.qpos[physics.hinge_qpos]
    assert physics.joint_energy() == pytest.approx(0.5 * RobotParams().joint_stiffness * np.sum(theta**2))
    # Planar: the heading sums the hinges (the pose is the returned state's: settle ends with mj_kinematics).
    assert physics.tip_heading() == pytest.approx(theta.sum(), abs=1e-12)
    physics.reset()  # retracted, targets at zero
    assert physics.measured_insertion() == 0.0 and physics.data.ctrl.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copied_physics_settles_bit_identically(how):
    physics = _physics("D")
    physics.reset(insertion=0.004)
    physics.set_targets(0.03, -0.5)
    physics.settle(max_substeps=20)
    clone = copy.deepcopy(physics) if how == "deepcopy" else pickle.loads(pickle.dumps(physics))
    assert clone.data is not physics.data
    for target in (0.03, 0.04):
        for each in (physics, clone):
            each.set_targets(target, -0.5)
        assert physics.settle() == clone.settle()
        assert physics.data.qpos.tobytes() == clone.data.qpos.tobytes()
        assert physics.tip_pose() == clone.tip_pose() and physics.wall_summary() == clone.wall_summary()


def test_physics_refuses_a_divergence():
    physics = _physics("A")
    physics.reset(insertion=0.01)
    physics.data.qvel[:] = 1e30
    with pytest.raises(SimulationUnstableError, match="BADQVEL"):
        physics.settle()


def _wall_rollouts(steps: int = 40):
    """(env, info) at every settled step of a heuristic-with-20%-random and a random rollout in setups A-D."""
    from mjlumen.policies import Heuristic

    for setup in "ABCD":
        env = LumenEnv(lumen=setup)
        for explore in (0.2, 1.0):
            rng = np.random.default_rng(3)
            obs, _ = env.reset(seed=3)
            heuristic, random_policy = Heuristic(env), RandomPolicy(env, seed=3)
            for _ in range(steps):
                action = random_policy(obs) if rng.random() < explore else heuristic(obs)
                obs, _, terminated, truncated, info = env.step(action)
                if info["settled"]:
                    yield env, info
                if terminated or truncated:
                    break


def test_settled_steps_have_relaxed_walls():
    """Issue 11: at a settled step every loaded wall contact carries k2·Δ within 5%, and energy_wall is within
    5% of the equilibrium reached by stepping on with the same controls (before: median 8×). One state in 117
    here is 10% off: its one contact is relaxed (F = k2·Δ within 0.1%) but the chain itself still creeps 0.7 µm
    into the wall within the hinge-speed tolerance (F: 12.6 → 13.3 mN), and the energy goes with F²."""
    import mujoco

    loaded = 0
    energies = []
    for env, info in _wall_rollouts():
        load = env.physics.wall_load()
        spring = env.wall_stiffness * load.penetration
        heavy = spring >= 1e-3
        assert np.all(np.abs(load.force[heavy] / spring[heavy] - 1.0) <= 0.05)
        loaded += heavy.sum()
        saved = mujoco.MjData(env.model)
        mujoco.mj_copyData(saved, env.model, env.data)
        mujoco.mj_step(env.model, env.data, 400)
        after = env.physics.wall_load()
        equilibrium = 0.5 * env.wall_stiffness * np.dot(after.penetration, after.penetration)
        mujoco.mj_copyData(env.data, env.model, saved)
        if max(equilibrium, info["energy_wall"]) >= 1e-9:
            energies.append(info["energy_wall"] / equilibrium)
    ratio = np.array(energies)
    assert loaded > 100 and ratio.size > 100
    assert np.mean(np.abs(ratio - 1.0) <= 0.05) >= 0.98 and np.all(np.abs(ratio - 1.0) <= 0.12)


@pytest.mark.parametrize("seed", [201, 4, 5, 10, 14, 41, 51])
@pytest.mark.parametrize("action", [0, 1])
def test_no_limit_cycle_at_the_issue_11_starts(seed, action):
    """Setup A, these reset seeds, the same action twice: with the carriage mass 2.5e-4 kg the second step swung
    in a 2.5 mm, 60 ms limit cycle to the substep cap (``python -m train.bench_walls --settings old --cycles``)."""
    env = LumenEnv(lumen="A")
    env.reset(seed=seed)
    for _ in range(2):
        _, _, _, _, info = env.step(action)
        assert info["settled"] and info["substeps"] < MAX_SUBSTEPS


def test_tip_is_read_from_the_returned_state():
    """info's tip and the observation come from the returned qpos, not the kinematics one substep before."""
    import mujoco

    env = LumenEnv(lumen="C")
    obs, _ = env.reset(seed=0)
    for action in (2, 2, 1, 2, 2, 0, 2):
        obs, _, _, _, info = env.step(action)
        fresh = mujoco.MjData(env.model)
        fresh.qpos[:] = env.data.qpos
        mujoco.mj_kinematics(env.model, fresh)
        tip = fresh.site_xpos[env.physics.tip_site, :2]
        np.testing.assert_array_equal(info["tip_position"], tip)
        np.testing.assert_allclose(obs[:2], tip.astype(np.float32))


def test_indentation_stiffness_map():
    """Issue 11 item 3, the measured map: one contact on a straight wall and at a hinge (the loaded link's cap
    takes it; 1.17·k2 at 300 N/m, where the neighbour's cap touches too), two coinciding contacts at a wall
    polyline vertex (both capsules' end caps): 2·k2 there (``python -m train.calibrate_walls``)."""
    from mjlumen.calibration import probe_indentation

    for site, (low, high) in {"straight": (0.95, 1.05), "hinge": (0.95, 1.25), "vertex": (1.9, 2.1)}.items():
        for k2 in (300.0, 2000.0):
            probe = probe_indentation(site, k2)
            effective = probe.applied_force / probe.penetration / k2
            assert low <= effective <= high, f"{site} at k2={k2:g}: effective stiffness {effective:.3f}·k2"
            assert probe.contact_force == pytest.approx(probe.applied_force, rel=0.05)



def test_settle_from_continues_a_settle_bit_for_bit():
    """LumenPhysics.settle_from (the batched env's loop for a copy whose walls still relax), from a count of
    substeps already run and the last progress mark taken, gives what settle gives from 0, bit for bit; on a
    step of setup C that runs past PROGRESS_START (a slow transient, random episode 20, that stops making
    progress at 540 substeps and then settles at half the timestep), from before and after PROGRESS_START."""
    from mjlumen.physics import PROGRESS_SLIDE, PROGRESS_START, making_progress, progress_marks, settle_chunks

    env = LumenEnv(lumen=SETUPS["C"])
    policy = RandomPolicy(env, seed=20)
    obs, _ = env.reset(seed=10_020)
    while True:  # to the step that runs longest
        action = policy(obs)
        before = copy.deepcopy(env.physics), copy.deepcopy(env.task)
        obs, _, terminated, truncated, info = env.step(action)
        if info["substeps"] > PROGRESS_START + 100 or terminated or truncated:
            break
    assert info["substeps"] > PROGRESS_START + 100
    physics, task = before
    task.before_step(action, physics)
    expected = copy.deepcopy(physics)
    result = expected.settle()
    assert result == (info["substeps"], info["settled"])
    stop = result[0] - expected.half_timestep_substeps  # where it stopped making progress at the model's timestep
    assert expected.half_timestep_substeps > 0 and stop > PROGRESS_START + 100
    marks = progress_marks(MAX_SUBSTEPS)
    for start in (8, 40, PROGRESS_START, PROGRESS_START + 40, stop - 2):
        other = copy.deepcopy(physics)
        run, mark = 0, None
        for chunk in settle_chunks(MAX_SUBSTEPS):  # the batch's part: the substeps and marks up to start
            if run == start:
                break
            mujoco.mj_step(other.model, other.data, chunk)
            run += chunk
            if run in marks:
                window = PROGRESS_SLIDE * other.link_length
                hinges, slide = other.hinge_qpos_slice, int(other.slide_qpos)
                assert mark is None or making_progress(mark, other.data.qpos, hinges, slide, window)
                mark = other.data.qpos.copy()
        assert run == start
        assert other.settle_from(start, mark) == result, start
        other.finish_step()
        for field in ("qpos", "qvel", "site_xpos", "efc_force"):
            assert np.array_equal(getattr(other.data, field), getattr(expected.data, field)), (start, field)


@pytest.fixture(scope="module")
def settle_physics():
    env = LumenEnv(lumen="A")
    env.reset(seed=0)
    return env.physics


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"max_substeps": 0}, ValueError, r"^max_substeps=0: must be an integer in \[1, 100000\]$"),
        ({"max_substeps": 10**6}, ValueError, r"^max_substeps=1000000: must be an integer in \[1, 100000\]$"),
        ({"max_substeps": 20.0}, TypeError, r"^max_substeps=20.0: must be an integer in \[1, 100000\], not float$"),
        ({"max_substeps": True}, TypeError, r"^max_substeps=True: .*not bool$"),
        ({"tolerance": 0.0}, ValueError, r"^tolerance=0.0: must be a finite number in \(0, 10\] rad/s$"),
        ({"tolerance": -0.05}, ValueError, r"^tolerance=-0.05: must be a finite number in \(0, 10\] rad/s$"),
        ({"tolerance": float("nan")}, ValueError, r"^tolerance=nan: must be a finite number in \(0, 10\] rad/s$"),
        ({"tolerance": "0.05"}, TypeError, r"^tolerance='0.05': .*not str$"),
        ({"substeps": -2}, ValueError, r"^substeps=-2: must be an integer in \[0, 1000\]$"),
        ({"substeps": 1002}, ValueError, r"^substeps=1002: must be an integer in \[0, 1000\]$"),
        ({"substeps": 9}, ValueError, r"^substeps=9: must be 0 or a count at which a settle of max_substeps=1000 "
                                      r"checks convergence \(2, 8, 10, 12, … every 2, up to 1000\)$"),
        ({"substeps": 8.0}, TypeError, r"^substeps=8.0: must be an integer in \[0, 1000\], not float$"),
        ({"substeps": 8, "mark": np.zeros(3)}, ValueError, r"^mark: must be None or a qpos array of shape \(\d+,\), "
                                                           r"not \(3,\)$"),
        ({"substeps": 8, "mark": [0.0]}, ValueError, r"^mark: must be None or a qpos array .*, not list$"),
        ({"relax_walls": 1}, TypeError, r"^relax_walls=1: must be a bool, not int$"),
    ],
)
def test_settle_from_refuses_bad_arguments(settle_physics, kwargs, error, message):
    """Each bad argument of LumenPhysics.settle_from (and settle, which goes through it) raises naming it, its
    value and what is allowed, before any substep runs."""
    physics = settle_physics
    qpos = physics.data.qpos.copy()
    arguments = {"substeps": 0, "mark": None, **kwargs}
    with pytest.raises(error, match=message):
        physics.settle_from(**arguments)
    if "substeps" not in kwargs and "mark" not in kwargs:
        with pytest.raises(error, match=message):
            physics.settle(**{name: value for name, value in arguments.items() if name not in ("substeps", "mark")})
    np.testing.assert_array_equal(physics.data.qpos, qpos)


def test_settle_from_takes_numpy_numbers_and_check_counts(settle_physics):
    """numpy integers and floats are numbers like any (as validation.Range takes them); substeps at a check
    count of the settle (8: after the second check) continues it."""
    for substeps, max_substeps, tolerance in ((0, np.int64(40), np.float32(0.05)), (8, 40, 0.05), (40, 40, 0.05)):
        physics = copy.deepcopy(settle_physics)
        run, settled = physics.settle_from(substeps, None, max_substeps, tolerance)
        assert substeps <= run <= 40 and isinstance(settled, bool)


def test_settling_takes_the_wall_relaxing_path():
    """Setup C, 12 advances from reset seed 0, then 4 more: each of these steps presses the chain on a wall. With
    ``relax_walls=True`` (the env's settle) the step runs on until every loaded wall contact (k2·Δ ≥ 1 mN) carries
    F = k2·Δ within 5% (measured 1.5-3%); with ``relax_walls=False`` (hinge and carriage speeds alone) it stops
    earlier, a loaded contact 50-92% off its spring force. The env's step is the relaxing one, substep for
    substep."""
    env = LumenEnv(lumen="C")
    env.reset(seed=0)
    for _ in range(12):
        env.step(2)

    def worst(physics: LumenPhysics) -> float:
        load = physics.wall_load()
        spring = env.wall_stiffness * load.penetration
        heavy = spring >= 1e-3
        assert heavy.any()
        return float(np.max(np.abs(load.force[heavy] / spring[heavy] - 1.0)))

    for _ in range(4):
        runs = {}
        for relax_walls in (False, True):
            physics, task = copy.deepcopy(env.physics), copy.deepcopy(env.task)
            task.before_step(2, physics)
            substeps, settled = physics.settle(env.max_substeps, env.settle_tolerance, relax_walls=relax_walls)
            assert settled
            runs[relax_walls] = substeps, worst(physics)
        assert runs[True][0] > runs[False][0], runs
        assert runs[True][1] <= 0.05 < runs[False][1], runs
        _, _, _, _, info = env.step(2)
        assert info["substeps"] == runs[True][0]
