"""The airway-tree envs: the fixed-layout model, the robot, the task's episode ends, observation and rewards,
the Gymnasium conformance, determinism and copies, and the heuristic along the planned path."""

from __future__ import annotations

import copy
import math
import pickle

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjlumen
from mjlumen.model import PoolCapacityError, _layout
from mjlumen.policies import Heuristic, RandomPolicy
from mjlumen.robot import RobotParams, TreeRobotParams, sheathed_catheter
from mjlumen.task import REWARD_TERMS
from mjlumen.tree import TreeParams, generate
from mjlumen.tree.capsules import wall_runs
from mjlumen.tree_env import FIXED_TREES, TreeEnv, sheath_tree
from mjlumen.tree_model import WALL_SLOTS, compile_tree_model, slots_needed, write_tree
from mjlumen.tree_observation import TREE_INDEX, TREE_OBSERVATION, markdown_table
from mjlumen.tree_task import CATHETER_DEPTH, lateral_reach, path_bound, reachable, sheath_park, step_limit


def _episode(env: gym.Env, policy, seed: int, options: dict | None = None, limit: int = 10_000):
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    trace = [(obs, info)]
    for _ in range(limit):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        trace.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return trace


# -- model and robot --------------------------------------------------------------------------------------
def test_tree_robot_defaults_and_graded_chain():
    robot = TreeRobotParams()
    assert robot.n_links == 60 and robot.diameter == pytest.approx(1.0e-3)
    assert robot.link_lengths[-3:] == (0.002,) * 3 and robot.link_lengths[0] == 0.0022
    assert robot.length == pytest.approx(57 * 0.0022 + 3 * 0.002)
    model = compile_tree_model(robot, timestep=0.0025)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    tip = data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")]
    assert tip[0] == pytest.approx(0.0, abs=1e-12)  # the retracted chain's tip at the entry: its length is the sum
    # The lumen's chain keeps its verified ranges; the tree robot has its own, each error naming the field.
    with pytest.raises(ValueError, match=r"link_radius=0.0005.*\[0.001, 0.002\] m"):
        RobotParams(link_radius=0.0005)
    with pytest.raises(ValueError, match=r"n_links=81.*\[15, 80\]"):
        TreeRobotParams(n_links=81)
    with pytest.raises(ValueError, match=r"tip_links=60.*\[0, 59\]"):
        TreeRobotParams(tip_links=60)
    with pytest.raises(ValueError, match=r"tip_link_length=0.002.*must be 0 without tip_links"):
        RobotParams(tip_link_length=0.002)
    assert RobotParams().link_lengths == (0.005,) * 18  # the default chain is unchanged


def test_pool_holds_drawn_trees():
    """Every wall of 160 trees drawn at every depth (20 per depth) fits the pool's slots: the most needed is 10
    of 16 (:data:`mjlumen.tree_model.WALL_SLOTS`)."""
    most = max(
        slots_needed(wall_runs(generate(TreeParams(depth=d, seed=s)).tree)) for d in range(1, 9) for s in range(20)
    )
    assert most == 10 and most <= WALL_SLOTS


def test_trees_written_into_one_model_without_recompile():
    """One compiled model takes trees of every depth in turn; each write equals writing into a fresh pool (no
    state of the previous tree is left), the layout never changes, and slots of absent walls are disabled."""
    robot = TreeRobotParams()
    model = compile_tree_model(robot, timestep=0.0025)
    sizes = (model.nbody, model.ngeom, model.nq)
    for depth in (8, 2, 5):
        g = generate(TreeParams(depth=depth, seed=3))
        _, goal = g.tree.goal(g.target)
        write_tree(model, g.tree, g.path, tuple(goal))
        fresh = compile_tree_model(robot, timestep=0.0025)
        write_tree(fresh, g.tree, g.path, tuple(goal))
        assert (model.nbody, model.ngeom, model.nq) == sizes
        for field in (
            "geom_pos",
            "geom_quat",
            "geom_size",
            "geom_rbound",
            "geom_aabb",
            "geom_contype",
            "body_geomnum",
            "bvh_aabb",
            "site_pos",
            "cam_pos",
        ):
            np.testing.assert_array_equal(getattr(model, field), getattr(fresh, field), err_msg=field)
        layout = _layout(model)
        enabled = {model.geom(int(g)).name for g in layout.slots if model.geom_contype[g]}
        walls = {run.wall for run in wall_runs(g.tree) if run.index.size}
        assert {name.rsplit("_", 1)[0] if not name.startswith("wall_carina_tip") else name for name in enabled} == walls


def test_write_tree_refuses_what_does_not_fit():
    robot = TreeRobotParams()
    g = generate(TreeParams(depth=6, seed=0))
    with pytest.raises(ValueError, match=r"tree of depth 6: the model's pool holds trees up to depth 4"):
        write_tree(compile_tree_model(robot, depth=4), g.tree, g.path)
    with pytest.raises(PoolCapacityError, match=r"wall slots, the model holds 2"):
        write_tree(compile_tree_model(robot, slots=2), g.tree, g.path)
    thick = TreeRobotParams(link_radius=0.001, link_length=0.0025, tip_link_length=0.0025)
    with pytest.raises(ValueError, match=r"segment \d+ of the path: diameter .* must exceed 1.15 x robot_diameter"):
        write_tree(compile_tree_model(thick), g.tree, g.path)


# -- the env ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", mjlumen.TREE_ENV_IDS)
def test_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


def test_docstring_table_is_the_observation():
    assert markdown_table() in TreeEnv.__doc__.replace("\n    ", "\n")
    env = TreeEnv()
    assert env.observation_space.shape == (len(TREE_OBSERVATION),)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"depth": 0}, r"depth=0: must be an integer in \[1, 8\]"),
        ({"depth": 9}, r"depth=9: must be an integer in \[1, 8\]"),
        ({"depth": 2.5}, r"depth=2.5: must be an integer"),
        ({"start_generation": 9}, r"start_generation=9: must be an integer in \[0, 8\]"),
        ({"depth": 6, "pool_depth": 4}, r"depth=6: must be at most pool_depth=4"),
        ({"depth": 8, "start_generation": 3}, r"generation 11 airways .* must be wider than 1.15 x robot_diameter"),
        ({"tree": TreeParams(depth=8, seed=0), "pool_depth": 4}, r"tree: depth=8 must be at most pool_depth=4"),
        ({"depth": 8, "pool_depth": 4}, r"depth=8: must be at most pool_depth=4 \(here: the 6 bifurcations"),
        ({"sheath_generation": 1}, r"sheath_generation=1: must be an integer in \[2, 5\]"),
        ({"sheath_generation": 6}, r"sheath_generation=6: must be an integer in \[2, 5\]"),
        ({"sheath_generation": 9}, r"sheath_generation=9: must be an integer in \[0, 8\]"),
        ({"sheath_generation": 3.0}, r"sheath_generation=3.0: must be an integer"),
        ({"tree": "deep"}, r"tree='deep': must be a TreeParams or None"),
        ({"n_links": 90}, r"n_links=90: must be an integer in \[15, 80\]"),
        ({"advance_step": 0.01}, r"advance_step=0.01: must be a finite number in \[1e-05, robot.link_length=0.005\]"),
        ({"timestep": 0.01}, r"timestep=0.01: must be a finite number in \[0.002, 0.005\] s"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, pattern):
    with pytest.raises((ValueError, TypeError), match=pattern):
        TreeEnv(**kwargs)


def test_reset_options():
    env = TreeEnv()
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['lumen'\]"):
        env.reset(seed=0, options={"lumen": "A"})
    with pytest.raises(ValueError, match=r"depth=8 exceeds the model's pool_depth=4"):
        TreeEnv(pool_depth=4).reset(seed=0, options={"tree": TreeParams(depth=8, seed=0)})
    _, info = env.reset(seed=0, options={"tree": FIXED_TREES[2]})
    assert info["depth"] == 2 and env.task.generated.params == FIXED_TREES[2]


def test_random_trees_follow_the_seed():
    env = TreeEnv(depth=3)
    env.reset(seed=5)
    first = env.task.generated.params
    env.reset(seed=5)
    assert env.task.generated.params == first and first.depth == 3
    env.reset()
    assert env.task.generated.params != first


def test_same_seed_same_trajectory_bit_for_bit():
    def trace(policy_seed):
        env = gym.make("mjlumen/Tree-v0", depth=2)
        env.reset(seed=11)
        return _episode(env, RandomPolicy(env, seed=policy_seed), seed=11, limit=40)

    a, b = trace(1), trace(1)
    assert len(a) == len(b)
    for x, y in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4]
        for key, value in x[4].items():
            np.testing.assert_array_equal(value, y[4][key], err_msg=key)


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copies_continue_bit_identically(how):
    env = gym.make("mjlumen/Tree-Depth4-v0")
    policy = Heuristic(env)
    obs, _ = env.reset(seed=3)
    for _ in range(15):
        obs, *_ = env.step(policy(obs))
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    twin_policy = copy.deepcopy(policy)
    twin_policy.task = twin.unwrapped.task
    twin_obs = obs
    for _ in range(10):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        twin_obs, twin_reward, *_, twin_info = twin.step(twin_policy(twin_obs))
        np.testing.assert_array_equal(obs, twin_obs)
        assert reward == twin_reward and info["substeps"] == twin_info["substeps"]
    assert env.unwrapped.np_random.random() == twin.unwrapped.np_random.random()


def test_rewards_sum_and_info_in_si():
    env = gym.make("mjlumen/Tree-Depth2-v0")
    trace = _episode(env, Heuristic(env), seed=0)
    obs0, info0 = trace[0]
    assert info0["path_length"] > 0.02 and info0["local_diameter"] == pytest.approx(
        env.unwrapped.tree.segments[0].diameter
    )
    progress = 0.0
    for obs, reward, _, _, info in trace[1:]:
        assert reward == pytest.approx(sum(info[name] for name in REWARD_TERMS), abs=1e-12)
        progress += info["reward_progress"]
        # Dimensionless entries from the SI values in info.
        assert obs[TREE_INDEX["goal_distance"]] == pytest.approx(
            info["goal_distance"] / info["path_length"], rel=1e-5, abs=1e-6
        )
        assert obs[TREE_INDEX["tip_x"]] == pytest.approx(info["tip_position"][0] / info["path_length"], abs=1e-6)
    assert info["is_success"] and info["reward_goal"] == 10.0
    # The progress reward is the decrease of the distance along the path, start to end.
    assert progress == pytest.approx(100.0 * (info0["goal_distance"] - info["goal_distance"]), rel=1e-9)


def test_observation_entries_order_one():
    """Over heuristic episodes at depths 2 and 8 every length entry stays within a few units, and most entries
    are not clamped (the dimensionless units keep them order 1)."""
    values = []
    for env_id in ("mjlumen/Tree-Depth2-v0", "mjlumen/Tree-Depth8-v0"):
        env = gym.make(env_id)
        values += [step[0] for step in _episode(env, Heuristic(env), seed=0)]
    values = np.array(values)
    spread = values.std(axis=0)
    for name in ("tip_x", "insertion", "goal_distance", "ray_2", "next_bifurcation_distance", "carina_distance"):
        assert 0.05 < spread[TREE_INDEX[name]] < 5.0, (name, spread[TREE_INDEX[name]])
    left = values[:, TREE_INDEX["bifurcations_left"]]  # the catheter's: 6 past the scope in generation 4
    assert left.max() == FIXED_TREES[8].depth == 6 and left.min() == 0


def test_wrong_turn_into_a_stub_ends_the_episode():
    """The heuristic steered along a path into the first off-path stub commits there: failure, with the penalty."""
    env = gym.make("mjlumen/Tree-Depth2-v0")
    env.reset(seed=0)
    task = env.unwrapped.task
    stub = next(s.index for s in task.tree.segments if s.parent == 0 and s.index not in task.path)

    class WrongWay:  # the task's policy view with the path to the stub
        tree, robot, bend_step, advance_step, path_length = (
            task.tree,
            task.robot,
            task.bend_step,
            task.advance_step,
            task.path_length,
        )
        path, target = (0, stub), stub

    trace = _episode(env, Heuristic(WrongWay()), seed=0)
    *_, (obs, reward, terminated, truncated, info) = trace
    assert terminated and info["wrong_branch"] and not info["is_success"]
    assert info["reward_wrong_branch"] == -10.0 and obs[TREE_INDEX["off_path"]] == 1.0


def test_truncation_scales_with_the_path():
    env = TreeEnv(tree=FIXED_TREES[2])
    _, info = env.reset(seed=0)
    assert info["max_steps"] == step_limit(info["path_length"], env.task.advance_step)
    assert info["max_steps"] == math.ceil(3 * info["path_length"] / 0.001) + 20
    steps = 0
    while True:
        *_, terminated, truncated, info = env.step(0)  # bend CW only: never reaches anything
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == info["max_steps"]


# -- the heuristic through trees ------------------------------------------------------------------------------
@pytest.mark.parametrize("depth", mjlumen.TREE_DEPTHS)
def test_heuristic_reaches_every_fixed_tree(depth):
    env = gym.make(f"mjlumen/Tree-Depth{depth}-v0")
    *_, (_, _, terminated, _, info) = _episode(env, Heuristic(env), seed=0)
    assert terminated and info["is_success"] and info["bifurcations_left"] == 0


def test_heuristic_on_random_depth4_trees_sample():
    env = gym.make("mjlumen/Tree-v0", depth=4)
    ends = [_episode(env, Heuristic(env), seed=s)[-1][4]["is_success"] for s in range(8)]
    assert sum(ends) >= 7


def test_heuristic_tree_stall_recovery_aligns_a_jammed_tip():
    """Depth-8 tree seed 19 (a 1.22 mm target airway for the 1.0 mm chain): with the lumen's stall rule (lower the bend
    cap) the tip jams tilted across the target airway until truncation; turning it parallel to the airway on a stall
    (the default) reaches the goal. Measured on the full-length design (60 links from generation 2), where the jam
    was found (``python -m train.tree_heuristic --full-chain --depths 8 --recovery cap``)."""
    env = gym.make("mjlumen/Tree-v0", depth=8, sheath_generation=2, robot=TreeRobotParams())
    options = {"tree": TreeParams(depth=8, seed=19)}
    ends = {}
    for recovery in ("cap", "align"):
        policy = Heuristic(env, tree_recovery=recovery)
        obs, _ = env.reset(seed=19, options=options)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        ends[recovery] = ("success" if info["is_success"] else "truncated" if truncated else "other", info["segment"])
    assert ends["cap"] == ("truncated", env.unwrapped.task.target)
    assert ends["align"][0] == "success"


def test_heuristic_refuses_bad_tree_arguments():
    env = gym.make("mjlumen/Tree-Depth2-v0")
    with pytest.raises(ValueError, match="tree_recovery='wiggle'"):
        Heuristic(env, tree_recovery="wiggle")
    with pytest.raises(ValueError, match=r"tree_stall=1.5: .*\[0, 1\]"):
        Heuristic(env, tree_stall=1.5)


@pytest.mark.slow
def test_heuristic_on_100_random_depth4_trees():
    """100 random depth-4 trees as the env draws them (reset seeds 0-99): at least 90 reached."""
    env = gym.make("mjlumen/Tree-v0", depth=4)
    policy = Heuristic(env)
    ends = [_episode(env, policy, seed=s)[-1][4]["is_success"] for s in range(100)]
    assert sum(ends) >= 90


def test_random_trees_are_reachable_and_fixed_ones_too():
    """The envs draw again a tree whose first carina lies beyond the robot's reach (9 of 100 seeds at every depth
    with TreeParams defaults); the fixed trees are reachable."""
    robot = TreeRobotParams()
    assert lateral_reach(robot) == pytest.approx(0.002 * (math.sin(math.pi / 6) + math.sin(math.pi / 3) + 1.0))
    assert all(reachable(generate(p), robot) for p in FIXED_TREES.values())
    assert sum(not reachable(generate(TreeParams(depth=1, seed=s)), robot) for s in range(100)) == 9
    env = TreeEnv(depth=1)
    for seed in range(12):
        env.reset(seed=seed)
        assert reachable(env.task.generated, robot)


# -- the sheath design ------------------------------------------------------------------------------------
def test_sheathed_catheter_covers_its_free_length():
    robot = sheathed_catheter(0.0755)
    assert robot.n_links == 25 and robot.link_lengths == (0.005,) * 10 + (0.002,) * 15
    assert robot.length == pytest.approx(0.080) and robot.diameter == pytest.approx(1.0e-3)
    assert sheathed_catheter(0.080).n_links == 25 and sheathed_catheter(0.0801).n_links == 26
    with pytest.raises(ValueError, match=r"free_length=0.01: must be a finite number in \[0.035, 0.355\] m"):
        sheathed_catheter(0.01)
    with pytest.raises(TypeError, match=r"free_length='long'"):
        sheathed_catheter("long")


def test_sheath_park_rule_and_path_bound():
    assert CATHETER_DEPTH == 6
    assert [sheath_park(2, d) for d in range(1, 9)] == [2, 2, 2, 2, 2, 2, 3, 4]
    assert sheath_park(2, 8, sheath_generation=2) == 2
    # The bound holds over sampled draws (and is not loose by more than a third).
    for root, target in ((2, 4), (2, 8), (4, 10)):
        lengths = []
        for seed in range(8):
            g = generate(TreeParams(start_generation=root, depth=target - root, seed=seed))
            arclength, _ = g.tree.goal(g.target, 1.0)
            lengths.append(g.tree.centerline_distance(0, 0.0, g.target, arclength))
        assert max(lengths) < path_bound(root, target) < 1.5 * max(lengths)


def test_depth_eight_env_parks_the_scope_in_generation_four():
    env = TreeEnv(depth=8)
    assert env.sheath_generation == 4 and env.robot == sheathed_catheter(path_bound(4, 10))
    assert env.robot.n_links == 25 and env.observation_space.shape == (len(TREE_OBSERVATION),)
    _, info = env.reset(seed=3)
    params = env.task.generated.params
    assert (params.start_generation, params.depth, info["depth"]) == (4, 6, 6)
    assert params.target_generation == 10 and info["path_length"] < env.robot.length
    assert sheath_tree(8, params.seed) == params
    assert FIXED_TREES[8] == TreeParams(start_generation=4, depth=6, seed=0)
    # The full-length design stays reachable by kwargs.
    full = TreeEnv(depth=8, sheath_generation=2, robot=TreeRobotParams())
    _, info = full.reset(seed=3)
    assert full.robot.n_links == 60 and (full.task.generated.params.start_generation, info["depth"]) == (2, 8)


def test_a_robot_shorter_than_the_path_is_refused_at_reset():
    env = TreeEnv(tree=TreeParams(depth=8, seed=0), robot=sheathed_catheter(0.05))
    with pytest.raises(ValueError, match=r"robot: length 50 mm \(n_links=19\) must exceed the path to the goal"):
        env.reset(seed=0)


def test_tree_settle_levers_faster_hinges_keep_the_statics(tmp_path):
    """train.tree_settle_levers: a catheter whose hinges relax faster (armature / 4, damping / 2) settles to the
    statics of the default: its settled states lie as far from the default physics' rest as from their own."""
    from train import tree_settle_levers

    out = tmp_path / "levers.md"
    small = ["--seeds", "1", "--steps", "20", "--trees", "1", "--every", "4"]
    tree_settle_levers.main([*small, "--variants", "default", "hinges-x2", "--out", str(out)])
    lines = [line for line in out.read_text().splitlines() if line.startswith("| ")]
    rows = {line.split(" | ")[0].strip("| "): line.split(" | ") for line in lines}
    own, default = rows["hinges-x2"][-3], rows["hinges-x2"][-2]
    assert own != "–" and own == default
    assert rows["default"][-2] == "–"  # the default against itself is not compared


def test_tree_heuristic_report_names_every_option_it_ran_with(tmp_path):
    """train.tree_heuristic's header is the command that wrote it, the recovery and stall options included."""
    from train import tree_heuristic

    out = tmp_path / "heuristic.md"
    tree_heuristic.main(["--depths", "1", "--trees", "1", "--recovery", "cap", "--stall", "0.05", "--out", str(out)])
    header = out.read_text().splitlines()[0]
    assert header.endswith(f"--goal-past-carina 1 --stall 0.05 --recovery cap --out {out}` -->"), header
    assert "| 1 | 0-0 | 0 | 100% |" in out.read_text()  # depth 1, seed 0: reached
