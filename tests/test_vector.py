"""The batched vector env (mjlumen.vector) and its SB3 adapter (mjlumen.sb3): the same as N single envs, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, VectorEnv

import mjlumen
from mjlumen.lumen import SETUPS, built_lumen
from mjlumen.model import CARINA_TIP, POOL_CAPACITY
from mjlumen.physics import LumenPhysics, SimulationUnstableError
from mjlumen.vector import LumenVectorEnv

N = 4


def _batched(env_id: str, n: int = N, **kwargs) -> LumenVectorEnv:
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", nthread=2, **kwargs)


def _sync(env_id: str, n: int = N, mode: AutoresetMode = AutoresetMode.NEXT_STEP) -> gym.vector.SyncVectorEnv:
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode})


def _assert_same(a, b, where: str) -> None:
    assert data_equivalence(a, b, exact=True), f"{where}: {a!r} != {b!r}"


def _compare(batched: VectorEnv, sync: VectorEnv, steps: int, seed: int) -> int:
    """Step both with the same random actions; every returned value equal exactly. Returns episode ends."""
    rng = np.random.default_rng(seed)
    for x, y in zip(batched.reset(seed=seed), sync.reset(seed=seed), strict=True):
        _assert_same(x, y, "reset")
    ends = 0
    ended = np.zeros(batched.num_envs, dtype=bool)
    for t in range(steps):
        if batched.metadata["autoreset_mode"] is AutoresetMode.DISABLED and ended.any():
            for x, y in zip(
                batched.reset(options={"reset_mask": ended.copy()}),
                sync.reset(options={"reset_mask": ended.copy()}),
                strict=True,
            ):
                _assert_same(x, y, f"reset_mask at step {t}")
        actions = rng.integers(0, batched.single_action_space.n, batched.num_envs)
        results = batched.step(actions), sync.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), *results, strict=True):
            _assert_same(x, y, f"step {t} {name}")
        ended = results[0][2] | results[0][3]
        ends += int(ended.sum())
    return ends


@pytest.mark.parametrize("env_id", ["mjlumen/Bifurcation-A-v0", "mjlumen/Bifurcation-v0"])
def test_batched_equals_sync_vector_env_of_single_envs(env_id):
    batched = _batched(env_id)
    assert isinstance(batched, LumenVectorEnv) and isinstance(batched, VectorEnv)
    ends = _compare(batched, _sync(env_id), steps=300, seed=11)
    assert ends >= 4, "the comparison must cross autoresets"
    assert batched.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    if env_id == "mjlumen/Bifurcation-v0":  # a lumen of its own per copy
        assert len({env.task.lumen.params for env in batched.envs}) == N


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_other_autoreset_modes_equal_sync_vector_env(mode):
    env_id = "mjlumen/Bifurcation-v0"
    batched = _batched(env_id, autoreset_mode=mode, pipeline=True)
    assert batched.metadata["autoreset_mode"] is mode
    assert _compare(batched, _sync(env_id, mode=mode), steps=150, seed=5) >= 2


@pytest.mark.parametrize("pipeline", [True, False])
def test_one_thread_and_truncation_equal_sync(pipeline):
    """nthread=1, with or without the pipeline, gives the same; a short time limit truncates as TimeLimit does."""
    env_id = "mjlumen/Bifurcation-B-v0"
    batched = gym.make_vec(
        env_id, num_envs=3, vectorization_mode="vector_entry_point", nthread=1, pipeline=pipeline, max_episode_steps=7
    )
    sync = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync", max_episode_steps=7)
    assert _compare(batched, sync, steps=40, seed=2) >= 9


def test_a_copy_with_a_model_of_its_own_settles_outside_the_batch():
    """A lumen with more wall slots than the pool gets its own model (another layout): it steps on its own."""
    env_id = "mjlumen/Bifurcation-A-v0"
    batched, sync = _batched(env_id, n=3), _sync(env_id, n=3)
    fixed = ("wall_main_cap", "wall_branch_cap", CARINA_TIP)
    larger = {wall: count + (wall not in fixed) for wall, count in POOL_CAPACITY.items()}
    for env in (batched.envs[1], sync.envs[1].unwrapped):
        lumen = built_lumen(SETUPS["A"])
        env.physics = LumenPhysics.for_robot(env.robot, env.wall_stiffness, capacity=larger)
        env.physics.write_lumen(lumen, env.task.goal_point(lumen))
    _compare(batched, sync, steps=60, seed=4)
    assert batched._in_batch.tolist() == [True, False, True]


def test_spaces_seeding_and_returned_arrays():
    venv = _batched("mjlumen/Bifurcation-v0", n=3)
    single = gym.make("mjlumen/Bifurcation-v0")
    assert venv.single_action_space == single.action_space
    assert venv.single_observation_space == single.observation_space
    assert venv.action_space.shape == (3,) and venv.observation_space.shape == (3, 24)
    obs, _ = venv.reset(seed=9)
    assert obs in venv.observation_space
    again, _ = venv.reset(seed=9)
    np.testing.assert_array_equal(obs, again)
    assert venv.np_random_seed == (9, 10, 11)
    other, _ = venv.reset(seed=[9, 10, 12])
    np.testing.assert_array_equal(other[:2], obs[:2])
    assert not np.array_equal(other[2], obs[2])
    first = venv.step(venv.action_space.sample())
    second = venv.step(np.zeros(3, dtype=np.int64))
    assert first[0] is not second[0] and not np.shares_memory(first[0], second[0]), "returned data reused"
    assert second[0] in venv.observation_space
    venv.close()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"num_envs": 0}, ValueError, "num_envs=0"),
        ({"num_envs": -2}, ValueError, "num_envs=-2"),
        ({"num_envs": 2.5}, TypeError, "num_envs=2.5"),
        ({"num_envs": 2, "nthread": -1}, ValueError, "nthread=-1"),
        ({"num_envs": 2, "pipeline": 1}, TypeError, "pipeline=1"),
        ({"num_envs": 2, "autoreset_mode": "later"}, ValueError, "autoreset_mode='later'"),
        ({"num_envs": 2, "wall_stiffness": 5.0}, ValueError, "wall_stiffness=5.0"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make_vec("mjlumen/Bifurcation-A-v0", vectorization_mode="vector_entry_point", **kwargs)


def test_bad_actions_and_calls_are_refused():
    venv = _batched("mjlumen/Bifurcation-A-v0", n=3)
    with pytest.raises(RuntimeError, match=r"reset\(\) before step"):
        venv.step(np.zeros(3, dtype=int))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\), must be \(3,\)"):
        venv.step(np.zeros(2, dtype=int))
    with pytest.raises(ValueError, match=r"shape \(\), must be \(3,\)"):
        venv.step(1)
    with pytest.raises(TypeError, match="must be integers"):
        venv.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"copy 2: action=.*must be in \[0, 2\]"):
        venv.step(np.array([0, 1, 3]))
    with pytest.raises(ValueError, match="seeds, must have num_envs=3"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    with pytest.raises(ValueError, match="unknown key"):
        venv.reset(options={"bogus": 1})


def test_a_diverging_copy_raises_naming_it_and_refuses_until_reset():
    venv = _batched("mjlumen/Bifurcation-A-v0", n=3)
    venv.reset(seed=0)
    venv.step(np.full(3, 2))
    venv.envs[1].physics.data.qvel[3] = np.nan  # the state copy 1 starts its next step from
    with pytest.raises(SimulationUnstableError, match=r"copy 1: the simulation diverged at step 2 .*BADQVEL"):
        venv.step(np.full(3, 2))
    with pytest.raises(SimulationUnstableError, match="copy 1"):
        venv.step(np.full(3, 2))
    with pytest.raises(RuntimeError, match="reset every copy"):
        venv.reset(options={"reset_mask": np.array([False, True, False])})
    obs, _ = venv.reset(seed=0)
    assert np.isfinite(obs).all()
    venv.step(np.full(3, 2))
    # a NaN speed of dof 0 (the carriage): MuJoCo's warning then carries the argument 0, its count 1
    assert venv.envs[2].physics.slide_dof == 0
    venv.envs[2].physics.data.qvel[0] = np.nan
    with pytest.raises(SimulationUnstableError, match=r"copy 2: .*BADQVEL \(x1\)"):
        venv.step(np.full(3, 2))


def test_render_gives_each_copys_frame():
    venv = _batched("mjlumen/Bifurcation-A-v0", n=2, render_mode="rgb_array", width=32, height=32)
    venv.reset(seed=0)
    venv.step(np.array([2, 1]))
    frames = venv.render()
    single = gym.make("mjlumen/Bifurcation-A-v0", render_mode="rgb_array", width=32, height=32)
    single.reset(seed=1)
    single.step(1)
    assert len(frames) == 2 and frames[0].shape == (32, 32, 3)
    np.testing.assert_array_equal(frames[1], single.render())


def test_every_id_has_the_vector_entry_point():
    for env_id in mjlumen.ENV_IDS:
        assert gym.spec(env_id).vector_entry_point == mjlumen.VECTOR_ENTRY_POINT


# -- the SB3 adapter -------------------------------------------------------------------------------------


def test_sb3_batched_vec_env_equals_dummy_vec_env():
    pytest.importorskip("stable_baselines3", reason="the train extra is not installed")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from mjlumen.sb3 import BatchedVecEnv

    env_id = "mjlumen/Bifurcation-v0"
    batched = BatchedVecEnv(env_id, N, nthread=2)
    dummy = DummyVecEnv([lambda: gym.make(env_id) for _ in range(N)])
    batched.seed(3)
    dummy.seed(3)
    _assert_same(batched.reset(), dummy.reset(), "reset")
    _assert_same(batched.reset_infos, dummy.reset_infos, "reset infos")
    rng = np.random.default_rng(1)
    dones = 0
    for t in range(300):
        actions = rng.integers(0, 3, N)
        ours, theirs = batched.step(actions), dummy.step(actions)
        for name, x, y in zip(("obs", "rewards", "dones", "infos"), ours, theirs, strict=True):
            _assert_same(x, y, f"step {t} {name}")
        _assert_same(batched.reset_infos, dummy.reset_infos, f"step {t} reset infos")
        dones += int(ours[2].sum())
        for info, done in zip(ours[3], ours[2], strict=True):
            assert ("terminal_observation" in info) == done
    assert dones >= 4
    assert batched.get_attr("target") == ["branch"] * N
    assert batched.env_method("close") == [None] * N


def test_make_vec_takes_an_env_function_for_the_dummy_kind_only():
    """``deep.make_vec`` builds the dummy VecEnv from an id or a function (an id with keywords or wrappers, as
    ``make_vec_env`` takes it); the batched one needs a registered id and says so."""
    pytest.importorskip("stable_baselines3", reason="the train extra is not installed")
    from mjlumen.experiments.deep import make_vec

    env_id = "mjlumen/Bifurcation-A-v0"
    by_id, by_function = make_vec(env_id, 2, seed=5), make_vec(lambda: gym.make(env_id), 2, seed=5)
    _assert_same(by_id.reset(), by_function.reset(), "reset")
    with pytest.raises(ValueError, match=r"env_id=.*: vec='batched' needs a registered id, not a function"):
        make_vec(lambda: gym.make(env_id), 2, seed=5, vec="batched")


@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_tiny_training_with_the_batched_vec_env(algo, tmp_path):
    pytest.importorskip("stable_baselines3", reason="the train extra is not installed")
    import json

    from mjlumen.experiments import deep

    out = tmp_path / algo
    summary = deep.train(
        algo,
        "mjlumen/Bifurcation-v0",
        0,
        out,
        timesteps=512,
        progress=False,
        eval_freq=256,
        eval_episodes=1,
        command="test",
        vec="batched",
        n_envs=4,
    )
    assert summary["timesteps"] == 512
    config = json.loads((out / "config.json").read_text())
    assert config["vec"] == "batched" and config["hyperparams"]["n_envs"] == 4
    assert (out / "model.zip").is_file()


def test_batched_infos_equal_gymnasiums_add_info():
    venv = _batched("mjlumen/Bifurcation-A-v0", n=3)
    infos = [
        {"a": 0, "b": np.array([1.0, 2.0]), "s": "trunk", "f": np.float32(1.5)},
        {"a": 2.7, "s": "branch", "t": True},
        {"b": np.array([3.0, 4.0]), "a": 5, "t": False},
    ]
    _assert_same(venv._batch_infos(infos), venv._add_infos(infos), "batched infos")
    nested = [{"x": 1}, {"final_info": {"x": 2}, "x": 3}, {}]
    _assert_same(venv._batch_infos(nested), venv._add_infos(nested), "nested infos")


def test_the_settle_schedule_both_front_ends_share():
    from mjlumen.physics import SETTLE_CHECKS, SETTLE_CHUNK, settle_chunks

    chunks = list(settle_chunks(20))
    assert sum(chunks) == 20 and np.cumsum(chunks)[: len(SETTLE_CHECKS)].tolist() == list(SETTLE_CHECKS)
    assert set(chunks[len(SETTLE_CHECKS) :]) <= {SETTLE_CHUNK}
    assert sum(settle_chunks(9)) == 9 and list(settle_chunks(2)) == [2]


def test_copying_is_refused_clearly():
    import copy
    import pickle

    venv = _batched("mjlumen/Bifurcation-A-v0", n=2)
    with pytest.raises(TypeError, match="cannot be copied or pickled"):
        copy.deepcopy(venv)
    with pytest.raises(TypeError, match="cannot be copied or pickled"):
        pickle.dumps(venv)


@pytest.mark.parametrize("twin", [False, True], ids=["next-seed", "same-seed"])
@pytest.mark.parametrize(("episode", "steps"), [(20, 72), (4, 78)])
def test_steps_past_200_substeps_end_as_the_single_envs_do(episode, steps, twin):
    """The progress rule past PROGRESS_START (LumenPhysics.settle): setup C random episode 20 has a slow transient
    that runs on to 540 substeps, episode 4 a carriage limit cycle that stops making progress at 220 substeps
    and settles at half the timestep (``LumenPhysics.settle_at_half_timestep``; the limit-cycle scan's cases);
    the batched copy returns the same, bit for bit. With both copies on the same seed (``twin``) they stop in
    the batch together, so the half-timestep end starts from a copy still in the batch; else from the last
    copy, on its own data."""
    from mjlumen.physics import PROGRESS_START
    from mjlumen.policies import RandomPolicy

    single = gym.make("mjlumen/Bifurcation-C-v0").unwrapped
    policy = RandomPolicy(single, seed=episode)
    obs, _ = single.reset(seed=10_000 + episode)
    actions, expected = [], []
    for _ in range(steps):
        actions.append(policy(obs))
        obs, reward, terminated, truncated, info = single.step(actions[-1])
        expected.append((obs, reward, info["substeps"], info["settled"], single.physics.half_timestep_substeps))
        if terminated or truncated:
            break
    assert max(substeps for _, _, substeps, _, _ in expected) > PROGRESS_START
    batched = _batched("mjlumen/Bifurcation-C-v0", n=2)
    seed = 10_000 + episode
    batched.reset(seed=[seed, seed] if twin else seed)  # else copy 0 is seeded with it, copy 1 with the next
    for t, (action, (obs, reward, substeps, settled, half)) in enumerate(zip(actions, expected, strict=True)):
        got_obs, got_reward, _, _, infos = batched.step(np.array([action, action]))
        for i in (0, 1) if twin else (0,):
            _assert_same(got_obs[i], obs, f"step {t} obs of copy {i}")
            assert (got_reward[i], infos["substeps"][i], infos["settled"][i]) == (reward, substeps, settled), t
            # the substeps at half the timestep are this step's (zeroed at each step, as LumenPhysics.settle)
            assert batched.envs[i].physics.half_timestep_substeps == half, t
    assert any(half for *_, half in expected)


def test_the_batched_settle_criterion_equals_is_quasi_static():
    """speeds_at_rest_rows and walls_at_rest (the batch's split of physics.is_quasi_static) give its answers on
    every check of random steps in setup C (walls relaxing, contacts on and off), on rows at the tolerance and
    on NaN rows."""
    from mjlumen.physics import is_quasi_static, settle_chunks, speeds_at_rest
    from mjlumen.vector import NORM_MARGIN, speeds_at_rest_rows, walls_at_rest

    env = gym.make("mjlumen/Bifurcation-C-v0").unwrapped
    env.reset(seed=3)
    physics, task = env.physics, env.task
    hinges, slide, k2 = physics._hinge_slice, int(physics.slide_dof), physics.wall_stiffness
    tolerance, slide_tolerance = env.settle_tolerance, env.settle_tolerance * physics.link_length
    tissue = frozenset(np.flatnonzero(physics.geom_tissue).tolist())
    rng = np.random.default_rng(0)
    rows, walls = [], {True: 0, False: 0}
    for _ in range(40):
        task.before_step(int(rng.integers(0, 3)), physics)
        for chunk in settle_chunks(60):
            mujoco.mj_step(physics.model, physics.data, chunk)
            rows.append(physics.data.qvel.copy())
            relaxed = walls_at_rest(physics.data, tissue, k2)
            inf = float("inf")  # is_quasi_static with its speed test always passed: its wall part alone
            assert relaxed == is_quasi_static(physics.data, hinges, slide, inf, inf, physics.geom_tissue, k2)
            walls[relaxed] += physics.data.ncon > 0
    assert walls[True] > 20 and walls[False] > 20, walls
    qvel = np.array(rows)
    # rows whose hinge-speed norm lies at the tolerance, within and beyond the margin, and a NaN row
    for scale in (1.0, 1.0 - NORM_MARGIN / 4, 1.0 + NORM_MARGIN / 4, 1.0 - 4 * NORM_MARGIN, 1.0 + 4 * NORM_MARGIN):
        row = qvel[-1].copy()
        row[hinges] *= scale * tolerance / mujoco.mju_norm(row[hinges])
        row[slide] = 0.0
        qvel = np.vstack([qvel, row])
    qvel = np.vstack([qvel, np.full(qvel.shape[1], np.nan)])
    expected = [speeds_at_rest(row, hinges, slide, tolerance, slide_tolerance) for row in qvel]
    assert speeds_at_rest_rows(qvel, hinges, slide, tolerance, slide_tolerance).tolist() == expected
    assert 0 < sum(expected) < len(expected)
