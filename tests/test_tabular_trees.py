"""The tabular agent on the airway trees: the Discretiser over the tree observation, the CLI, the refusals."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mjlumen.agents.tabular import LAYOUTS, Discretiser, QLearningAgent, layout_of
from mjlumen.experiments import tabular
from mjlumen.observation import INDEX
from mjlumen.tree import TreeParams
from mjlumen.tree_observation import TREE_INDEX, TREE_OBSERVATION_NAMES
from train import tabular_trees

TREE_ID = "mjlumen/Tree-Depth2-v0"


@pytest.fixture(scope="module")
def tree_env():
    env = gym.make(TREE_ID)
    yield env
    env.close()


def _observation(**entries: float) -> np.ndarray:
    """A tree observation of zeros (on the path) with ``entries`` set."""
    obs = np.zeros(len(TREE_OBSERVATION_NAMES), dtype=np.float32)
    obs[TREE_INDEX["on_path"]] = 1.0
    for name, value in entries.items():
        obs[TREE_INDEX[name]] = value
    return obs


def test_the_discretiser_is_chosen_by_the_observation_table(tree_env):
    discretiser = Discretiser.for_env(tree_env)
    assert discretiser.observation == "tree" and layout_of(tree_env) == "tree"
    assert discretiser.bend_step == tree_env.unwrapped.task.bend_step
    assert discretiser.bend_limit == tree_env.unwrapped.robot.bend_limit
    bifurcation = gym.make("mjlumen/Bifurcation-A-v0")
    assert Discretiser.for_env(bifurcation) == Discretiser(bend_step=bifurcation.unwrapped.bend_step)
    assert {layout.names for layout in LAYOUTS.values()} == {
        tuple(bifurcation.unwrapped.task.observation_names),
        TREE_OBSERVATION_NAMES,
    }
    with pytest.raises(ValueError, match="observation='nope'"):
        Discretiser(observation="nope")
    with pytest.raises(ValueError, match="none of the tables"):
        layout_of(gym.make("CartPole-v1"))


def test_the_bifurcation_state_is_the_papers():
    """The layout table reproduces the Bifurcation discretiser's own formula on random observations."""
    env = gym.make("mjlumen/Bifurcation-A-v0")
    space, discretiser = env.observation_space, Discretiser(bend_step=env.unwrapped.bend_step)
    rng = np.random.default_rng(1)
    for _ in range(500):
        o = rng.uniform(space.low, space.high).astype(np.float32)
        segment = int(np.argmax(o[[INDEX["in_trunk"], INDEX["in_target"], INDEX["in_other"]]]))
        scaled = o[INDEX["carina_distance"]] / max(float(o[INDEX["target_diameter"]]), 1e-6)
        bend = min(max(round(float(o[INDEX["bend"]]) / discretiser.bend_step), -6), 6) + 6
        expected = (
            segment,
            int(np.searchsorted(discretiser.carina_edges, scaled, side="right")),
            int(np.searchsorted(discretiser.lateral_edges, o[INDEX["lateral_offset"]], side="right")),
            int(np.searchsorted(discretiser.heading_edges, o[INDEX["heading_error"]], side="right")),
            bend,
            int(o[INDEX["target_side"]] > 0),
        )
        assert discretiser.indices(o) == expected


def test_tree_bins(tree_env):
    discretiser = Discretiser.for_env(tree_env)
    space = tree_env.observation_space
    assert discretiser.n_states == 3 * 11 * 5 * 5 * 13 * 2
    rng = np.random.default_rng(0)
    samples = [space.low, space.high, *(rng.uniform(space.low, space.high) for _ in range(2000))]
    states = [discretiser(np.asarray(s, dtype=np.float32)) for s in samples]
    assert all(0 <= s < discretiser.n_states for s in states)
    # Segment: path, target, stub.
    for k, name in enumerate(("on_path", "on_target", "off_path")):
        obs = _observation(**{"on_path": 0.0, name: 1.0})
        assert discretiser.indices(obs)[0] == k
    # The carina distance is in local diameters already: binned as it is, open-ended at both ends.
    edges = discretiser.carina_edges
    assert [discretiser.indices(_observation(carina_distance=d))[1] for d in (-20.0, -0.75, 0.1, 2.5, 20.0)] == [
        0,
        1,
        3,
        len(edges) - 1,
        len(edges),
    ]
    # Side of the next turn: left 1; right 0; none left (the target) 0.
    assert [discretiser.indices(_observation(next_turn=t))[5] for t in (1.0, -1.0, 0.0)] == [1, 0, 0]
    # Lateral offset [half-widths], heading error [rad], one bin per bend level.
    assert discretiser.indices(_observation(lateral_offset=-1.0))[2] == 0
    assert discretiser.indices(_observation(lateral_offset=1.0))[2] == 4
    assert discretiser.indices(_observation(heading_error=math.radians(20.0)))[3] == 3
    step = tree_env.unwrapped.task.bend_step
    assert {discretiser.indices(_observation(bend=level * step))[4] for level in range(-6, 7)} == set(range(13))


_READ = {"on_path", "on_target", "off_path", "carina_distance", "lateral_offset", "heading_error", "bend", "next_turn"}


@given(
    st.lists(st.floats(-1.0, 1.0), min_size=len(TREE_OBSERVATION_NAMES), max_size=len(TREE_OBSERVATION_NAMES)),
    st.lists(st.floats(-1.0, 1.0), min_size=len(TREE_OBSERVATION_NAMES), max_size=len(TREE_OBSERVATION_NAMES)),
)
def test_the_tree_state_does_not_depend_on_depth_or_position(fractions, others):
    """Only the entries relative to the next bifurcation decide the state: the bifurcations left, the positions,
    the goal, the rays and the next daughter's diameter do not (so the table is the same at every depth)."""
    discretiser = Discretiser(observation="tree")
    env_low, env_high = -5.0, 5.0
    obs = np.array([env_low + (f + 1) * (env_high - env_low) / 2 for f in fractions], dtype=np.float32)
    changed = obs.copy()
    for name, value in zip(TREE_OBSERVATION_NAMES, others, strict=True):
        if name not in _READ:
            changed[TREE_INDEX[name]] = 10.0 * value
    assert discretiser(changed) == discretiser(obs)


def test_tree_observations_of_a_rollout_map_to_their_segment_and_side(tree_env):
    discretiser = Discretiser.for_env(tree_env)
    obs, _ = tree_env.reset(seed=3)
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(60):
        segment, carina, _, _, _, side = discretiser.indices(obs)
        assert obs[TREE_INDEX[("on_path", "on_target", "off_path")[segment]]] == 1.0
        assert side == int(obs[TREE_INDEX["next_turn"]] > 0)
        assert carina == int(np.searchsorted(discretiser.carina_edges, obs[TREE_INDEX["carina_distance"]], "right"))
        seen.add(segment)
        obs, _, terminated, truncated, _ = tree_env.step(2 if rng.random() < 0.7 else int(rng.integers(2)))
        if terminated or truncated:
            obs, _ = tree_env.reset(seed=int(rng.integers(1000)))
    assert 0 in seen


def test_train_tabular_on_a_tree_and_the_refusals(tmp_path):
    out = tmp_path / "run"
    args = ["--env", TREE_ID, "--episodes", "3", "--eval-episodes", "2", "--out", str(out), "--no-progress"]
    assert tabular.main(args) == 0
    outputs = {"qtable.npz", "metrics.csv", "learning_curve.png", "eval.json", "config.json"}
    assert {p.name for p in out.iterdir()} == outputs
    assert len((out / "metrics.csv").read_text().splitlines()) == 4
    report = json.loads((out / "eval.json").read_text())
    assert report["env_id"] == TREE_ID and report["greedy"]["episodes"] == 2
    path = out / "qtable.npz"
    agent = QLearningAgent.load(path, env=gym.make(TREE_ID))
    assert agent.discretiser.observation == "tree"
    assert agent.metadata["tree"] == json.loads(json.dumps(TreeParams(depth=2, seed=0).to_dict()))
    # Another tree id, a Bifurcation env, another tree under the same id, other bend levels: refused.
    with pytest.raises(ValueError, match="trained on mjlumen/Tree-Depth2-v0, not mjlumen/Tree-Depth4-v0"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Tree-Depth4-v0"))
    with pytest.raises(ValueError, match="not mjlumen/Bifurcation-A-v0"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Bifurcation-A-v0"))
    with pytest.raises(ValueError, match="trained on tree"):
        QLearningAgent.load(path, env=gym.make(TREE_ID, tree=TreeParams(depth=2, seed=1)))
    with pytest.raises(ValueError, match="bend_step"):
        QLearningAgent.load(path, env=gym.make(TREE_ID, bend_step=0.2))
    # Without its env id, the observation table still refuses a Bifurcation env (and the reverse).
    with np.load(path) as archive:
        q, meta = archive["q"], json.loads(str(archive["metadata"]))
    assert meta["observation_names"] == list(TREE_OBSERVATION_NAMES) and meta["discretiser"]["observation"] == "tree"
    anonymous = tmp_path / "anonymous.npz"
    np.savez(anonymous, q=q, metadata=np.array(json.dumps({**meta, "env_id": None})))
    with pytest.raises(ValueError, match="reads the 'tree' observation, the env observes 'bifurcation'"):
        QLearningAgent.load(anonymous, env=gym.make("mjlumen/Bifurcation-A-v0"))
    bifurcation_meta = {**meta, "env_id": None, "tree": None, "discretiser": {**meta["discretiser"]}}
    del bifurcation_meta["discretiser"]["observation"]  # files of before the trees: the Bifurcation table
    bifurcation_meta["observation_names"] = list(LAYOUTS["bifurcation"].names)
    old = tmp_path / "old.npz"
    np.savez(old, q=q, metadata=np.array(json.dumps(bifurcation_meta)))
    assert QLearningAgent.load(old).discretiser.observation == "bifurcation"
    with pytest.raises(ValueError, match="reads the 'bifurcation' observation, the env observes 'tree'"):
        QLearningAgent.load(old, env=gym.make(TREE_ID))
    # A table whose recorded layout is not its discretiser's is refused without an env.
    mislabelled = tmp_path / "mislabelled.npz"
    mislabelled_meta = {**meta, "observation_names": bifurcation_meta["observation_names"]}
    np.savez(mislabelled, q=q, metadata=np.array(json.dumps(mislabelled_meta)))
    with pytest.raises(ValueError, match="observation layout"):
        QLearningAgent.load(mislabelled)
    # The CLI: evaluation on its own env works, on another tree it is refused with a message.
    evaluation = ["--eval-episodes", "2", "--evaluate", str(path)]
    assert tabular.main(["--env", TREE_ID, *evaluation]) == 0
    assert tabular.main(["--env", "mjlumen/Tree-Depth4-v0", *evaluation]) == 2
    # The results file of train.tabular_trees: one row of the run, its numbers and its command.
    results = tmp_path / "tabular_trees.md"
    assert tabular_trees.main([str(out), "--out", str(results)]) == 0
    text = results.read_text()
    row = next(line for line in text.splitlines() if line.startswith(f"| {TREE_ID} |"))
    assert row.split(" | ")[1:3] == ["3", f"{report['train_seconds']:.0f}"]
    assert f"| 2 | {report['greedy']['success_rate']:.0%} |" in row and "--episodes 3" in text
    with pytest.raises(SystemExit):
        tabular_trees.main([str(tmp_path), "--out", str(results)])  # not a run folder
