"""Tabular Q-learning: update rule, exploration, discretiser, persistence, learning, and the scripts."""

from __future__ import annotations

import ast
import json
import math
import pickle
import re
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import mjlumen
from mjlumen.agents.tabular import Discretiser, QLearningAgent, QLearningConfig
from mjlumen.experiments import paper, tabular
from mjlumen.observation import INDEX, OBSERVATION_NAMES


def _agent(**config) -> QLearningAgent:
    return QLearningAgent(Discretiser(), 3, QLearningConfig(**config), seed=0)


def test_update_rule_matches_a_hand_computed_example():
    agent = _agent(alpha=0.5, gamma=0.9)
    agent.q[7] = [1.0, 3.0, 2.0]
    error = agent.update(state=4, action=1, reward=1.0, next_state=7, terminated=False)
    # target = 1 + 0.9 * max(1, 3, 2) = 3.7; Q(4, 1) = 0 + 0.5 * (3.7 - 0) = 1.85
    assert error == pytest.approx(3.7)
    assert agent.q[4, 1] == pytest.approx(1.85)
    agent.update(state=4, action=1, reward=1.0, next_state=7, terminated=False)
    assert agent.q[4, 1] == pytest.approx(1.85 + 0.5 * (3.7 - 1.85))


def test_no_bootstrap_on_termination():
    agent = _agent(alpha=0.5, gamma=0.9)
    agent.q[7] = [1.0, 3.0, 2.0]
    agent.update(state=4, action=0, reward=-10.0, next_state=7, terminated=True)
    assert agent.q[4, 0] == pytest.approx(-5.0)


class _TruncatingEnv(gym.Env):
    """Two steps in a fixed state, then the time limit: truncated, not terminated."""

    def __init__(self, observation: np.ndarray) -> None:
        self.observation = observation
        self.action_space = gym.spaces.Discrete(3)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, observation.shape, np.float32)
        self.steps = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.steps = 0
        return self.observation, {}

    def step(self, action):
        self.steps += 1
        info = {"is_success": False, "peak_wall_force": 0.0, "segment": "trunk"}
        return self.observation, 0.0, False, self.steps >= 2, info


def test_truncation_bootstraps():
    obs = np.zeros(len(OBSERVATION_NAMES), dtype=np.float32)
    obs[INDEX["in_trunk"]] = 1.0
    agent = _agent(alpha=0.5, gamma=0.9)
    state = agent.discretiser(obs)
    agent.q[state] = [2.0, 0.0, 0.0]  # the greedy action is 0, and max Q(s', ·) = 2
    tabular.run_episode(_TruncatingEnv(obs), agent, seed=0, epsilon=0.0, learn=True)
    # Two updates of Q(s, 0) with r = 0, bootstrapping γ·max Q(s', ·) each time (s' = s):
    first = 2.0 + 0.5 * (0.9 * 2.0 - 2.0)
    second = first + 0.5 * (0.9 * first - first)
    assert agent.q[state, 0] == pytest.approx(second)


def test_ties_are_broken_at_random_but_seeded():
    first, second = _agent(), _agent()
    actions = [first.greedy(0) for _ in range(60)]
    assert set(actions) == {0, 1, 2}, "all-equal Q-values: every action gets picked"
    assert actions == [second.greedy(0) for _ in range(60)]
    first.q[0, 2] = 1e-9
    assert {first.greedy(0) for _ in range(20)} == {2}


def test_epsilon_schedule():
    assert QLearningConfig().for_episodes(1000).decay_episodes == 800
    with pytest.raises(ValueError, match="for_episodes"):
        QLearningConfig().epsilon(0)
    config = QLearningConfig(epsilon_start=1.0, epsilon_end=0.01, decay_episodes=100)
    assert config.epsilon(0) == 1.0
    assert config.epsilon(50) == pytest.approx(0.1)
    assert config.epsilon(100) == pytest.approx(0.01) and config.epsilon(5000) == pytest.approx(0.01)
    assert all(config.epsilon(k) >= config.epsilon(k + 1) for k in range(200))


def test_discretiser_covers_the_observation_space():
    env = gym.make("mjlumen/Bifurcation-A-v0")
    space = env.observation_space
    discretiser = Discretiser(bend_step=env.unwrapped.bend_step)
    rng = np.random.default_rng(0)
    samples = [space.low, space.high, *(rng.uniform(space.low, space.high) for _ in range(2000))]
    states = [discretiser(np.asarray(s, dtype=np.float32)) for s in samples]
    assert all(0 <= s < discretiser.n_states for s in states)
    assert discretiser.n_states == 3 * 11 * 5 * 5 * 13 * 2 == 21_450
    # Stable under reordering: the map has no memory.
    assert [discretiser(np.asarray(s, dtype=np.float32)) for s in reversed(samples)] == states[::-1]
    # Every bend level has its own bin.
    bends = set()
    for level in range(-6, 7):
        obs = np.asarray(space.low, dtype=np.float32).copy()
        obs[INDEX["bend"]] = level * env.unwrapped.bend_step
        bends.add(discretiser.indices(obs)[4])
    assert bends == set(range(13))


def test_discretiser_rejects_bad_bins():
    with pytest.raises(ValueError, match="lateral_edges"):
        Discretiser(lateral_edges=(0.5, -0.5))
    with pytest.raises(ValueError, match="bend_step"):
        Discretiser(bend_step=0.0)
    with pytest.raises(ValueError, match="alpha"):
        QLearningConfig(alpha=0.0)
    with pytest.raises(ValueError, match="epsilon_end"):
        QLearningConfig(epsilon_start=0.1, epsilon_end=0.5)
    with pytest.raises(ValueError, match="epsilon_end"):
        QLearningConfig(epsilon_end=0.0)  # the exponential decay needs a floor above 0


def test_the_agent_imports_neither_mujoco_nor_gymnasium():
    source = Path(mjlumen.agents.tabular.__file__).read_text()
    imported = {
        alias.name.split(".")[0]
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in (node.names if isinstance(node, ast.Import) else [ast.alias(node.module or "")])
    }
    assert not imported & {"mujoco", "gymnasium", "dm_control"}


def _trained(tmp_path: Path) -> tuple[QLearningAgent, Path]:
    env = gym.make("mjlumen/Bifurcation-A-v0")
    config = tabular.TabularConfig(env_id="mjlumen/Bifurcation-A-v0", episodes=3, eval_episodes=0)
    agent = tabular.make_agent(env, config)
    agent.q[:] = np.random.default_rng(0).normal(size=agent.q.shape)
    return agent, agent.save(tmp_path / "q.npz", seed=0)


def test_save_load_round_trip(tmp_path):
    agent, path = _trained(tmp_path)
    env = gym.make("mjlumen/Bifurcation-A-v0")
    loaded = QLearningAgent.load(path, env=env)
    assert np.array_equal(loaded.q, agent.q)
    assert loaded.discretiser == agent.discretiser and loaded.config == agent.config
    assert loaded.metadata["env_id"] == "mjlumen/Bifurcation-A-v0"


def test_mismatched_and_corrupt_files_are_refused(tmp_path):
    agent, path = _trained(tmp_path)
    with pytest.raises(ValueError, match="trained on mjlumen/Bifurcation-A-v0"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Bifurcation-B-v0"))
    with pytest.raises(ValueError, match="actions"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Bifurcation-A-v0", actions="extended"))
    with pytest.raises(ValueError, match="bend_step"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Bifurcation-A-v0", bend_step=0.2))
    with pytest.raises(ValueError, match="target"):
        QLearningAgent.load(path, env=gym.make("mjlumen/Bifurcation-A-v0", target="main"))
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"not a table" * 10)
    with pytest.raises(ValueError, match="not a readable"):
        QLearningAgent.load(corrupt)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="not a readable"):
        QLearningAgent.load(truncated)
    with pytest.raises(FileNotFoundError):
        QLearningAgent.load(tmp_path / "missing.npz")
    for key, value, message in [
        ("format_version", 99, "format_version"),
        ("shape", [5, 3], "shape"),
        ("observation_names", ["tip_x"], "observation layout"),
        ("discretiser", None, "invalid metadata"),
        ("config", {"alpha": 0.1, "colour": 1}, "invalid metadata"),
        (None, None, "not a mapping"),
    ]:
        with np.load(path) as archive:
            meta = json.loads(str(archive["metadata"]))
            q = archive["q"]
        if key is None:
            meta = [meta]
        elif value is None:
            del meta[key]
        else:
            meta[key] = value
        bad = tmp_path / f"bad_{key}.npz"
        np.savez(bad, q=q, metadata=np.array(json.dumps(meta)))
        with pytest.raises(ValueError, match=message):
            QLearningAgent.load(bad)


def _rewrite(path: Path, out: Path, q=None, meta=None, **members) -> Path:
    """A copy of a saved table with its table, metadata or members replaced."""
    with np.load(path) as archive:
        saved_q, saved_meta = archive["q"], json.loads(str(archive["metadata"]))
    arrays = {"q": saved_q if q is None else q, "metadata": np.array(json.dumps(saved_meta if meta is None else meta))}
    np.savez(out, **{**arrays, **members})
    return out


def _png() -> bytes:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    plt.imsave(buffer, np.zeros((4, 4)), format="png")
    return buffer.getvalue()


def test_unreadable_files_are_refused_without_suggesting_to_unpickle(tmp_path):
    agent, path = _trained(tmp_path)
    files = {
        "text.npz": b"epsilon: 0.1\nalpha: 0.2\n",
        "image.npz": _png(),
        "random.npz": np.random.default_rng(0).bytes(4096),
        "pickled.npz": pickle.dumps({"q": agent.q}),
    }
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    np.save(tmp_path / "array.npy", agent.q)
    (tmp_path / "array.npy").rename(tmp_path / "array.npz")  # a .npy, not an archive
    with zipfile.ZipFile(tmp_path / "other.npz", "w") as archive:
        archive.writestr("readme.txt", "not a table")
    np.savez(tmp_path / "objects.npz", q=np.array([{"a": 1}], dtype=object), metadata=np.array("{}"))
    for name in (*files, "array.npz", "other.npz", "objects.npz"):
        with pytest.raises(ValueError) as error:
            QLearningAgent.load(tmp_path / name)
        message = str(error.value)
        assert message.startswith(f"Q-table {tmp_path / name}: not a readable mjlumen Q-table"), message
        assert "allow_pickle" not in message, message
    with pytest.raises(ValueError, match="not a readable"):
        QLearningAgent.load(tmp_path)  # a directory


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("nan", "NaN or infinite"),
        ("inf", "NaN or infinite"),
        ("int", "int64 array of shape .* not a float matrix"),
        ("flat", "not a float matrix"),
        ("strings", "not a float matrix"),
    ],
)
def test_tables_that_are_not_finite_float_matrices_are_refused(tmp_path, table, message):
    agent, path = _trained(tmp_path)
    q = agent.q.copy()
    if table in ("nan", "inf"):
        q[17, 1] = math.nan if table == "nan" else -math.inf
    elif table == "int":
        q = q.astype(np.int64)
    elif table == "flat":
        q = q.ravel()
    else:
        q = q.astype(str)
    bad = _rewrite(path, tmp_path / f"{table}.npz", q=q)
    with pytest.raises(ValueError, match=f"^Q-table {re.escape(str(bad))}: .*{message}"):
        QLearningAgent.load(bad)


def test_bad_metadata_members_are_refused(tmp_path):
    _, path = _trained(tmp_path)
    with np.load(path) as archive:
        q = archive["q"]
    for name, metadata, message in [
        ("numbers", np.arange(3), "'metadata' is a int64 array"),
        ("json", np.array("{not json"), "'metadata' is not JSON"),
    ]:
        np.savez(tmp_path / f"{name}.npz", q=q, metadata=metadata)
        with pytest.raises(ValueError, match=message):
            QLearningAgent.load(tmp_path / f"{name}.npz")
    np.savez(tmp_path / "no_meta.npz", q=q)
    with pytest.raises(ValueError, match="no 'metadata' array"):
        QLearningAgent.load(tmp_path / "no_meta.npz")


def test_bad_env_kwargs_are_refused_with_a_message(tmp_path, capsys):
    _, path = _trained(tmp_path)
    with np.load(path) as archive:
        meta = json.loads(str(archive["metadata"]))
    for value in ([1, 2], "wall_stiffness=5", 3):
        bad = _rewrite(path, tmp_path / "listed.npz", meta={**meta, "env_kwargs": value})
        with pytest.raises(ValueError, match=r"env_kwargs=.*must be a mapping"):
            QLearningAgent.load(bad)
    # Names the env does not know, or values it refuses: the evaluation CLI says so, no traceback.
    for env_kwargs, reason in (({"colour": 1}, "colour"), ({"wall_stiffness": "stiff"}, "wall_stiffness")):
        bad = _rewrite(path, tmp_path / "unknown.npz", meta={**meta, "env_kwargs": env_kwargs})
        code = tabular.main(["--env", "mjlumen/Bifurcation-A-v0", "--eval-episodes", "1", "--evaluate", str(bad)])
        err = capsys.readouterr().err
        assert code == 2 and f"Q-table {bad}: its env_kwargs" in err and reason in err and "Traceback" not in err


def test_short_training_clearly_beats_the_untrained_agent():
    env = gym.make("mjlumen/Bifurcation-A-v0")
    config = tabular.TabularConfig(
        env_id="mjlumen/Bifurcation-A-v0",
        episodes=150,
        agent=QLearningConfig(decay_episodes=100),
        eval_episodes=0,
    )
    seeds = [tabular.eval_seed(0, k) for k in range(30)]
    untrained = tabular.make_agent(env, config)
    before = tabular.evaluate(env, untrained, 30, 0.0, seeds)["success_rate"]
    trained = tabular.make_agent(env, config)
    for episode in range(config.episodes):
        trained.start_episode(episode)
        tabular.run_episode(env, trained, episode, None, learn=True)
    after = tabular.evaluate(env, trained, 30, 0.0, seeds)["success_rate"]
    assert after >= 0.9 and after - before >= 0.3, (before, after)


def test_train_tabular_script_writes_every_output(tmp_path):
    out = tmp_path / "run"
    code = tabular.main(
        [
            "--env",
            "mjlumen/Bifurcation-B-v0",
            "--episodes",
            "5",
            "--eval-episodes",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    assert {p.name for p in out.iterdir()} == {
        "qtable.npz",
        "metrics.csv",
        "learning_curve.png",
        "eval.json",
        "config.json",
    }
    config = json.loads((out / "config.json").read_text())
    assert config["config"]["env_id"] == "mjlumen/Bifurcation-B-v0" and "--episodes 5" in config["command"]
    lines = (out / "metrics.csv").read_text().splitlines()
    assert lines[0] == "episode,return,length,success,epsilon,peak_wall_force,wall_clock_s" and len(lines) == 6
    QLearningAgent.load(out / "qtable.npz", env=gym.make("mjlumen/Bifurcation-B-v0"))
    with pytest.raises(SystemExit):
        tabular.main(["--env", "mjlumen/Nope-v0", "--out", str(out)])
    # Evaluating the saved table: on its env it works, on another it is refused with a message.
    evaluation = tmp_path / "evaluation"
    args = ["--eval-episodes", "2", "--evaluate", str(out / "qtable.npz"), "--out", str(evaluation)]
    assert tabular.main(["--env", "mjlumen/Bifurcation-B-v0", *args]) == 0
    assert json.loads((evaluation / "eval.json").read_text())["greedy"]["episodes"] == 2
    assert tabular.main(["--env", "mjlumen/Bifurcation-C-v0", *args]) == 2
    for bad in (["--env", "mjlumen/Nope-v0", *args], ["--env", "mjlumen/Bifurcation-B-v0", *args[:1], "-1", *args[2:]]):
        with pytest.raises(SystemExit, match="2"):
            tabular.main(bad)


def test_train_paper_script_writes_every_output(tmp_path):
    code = paper.main(
        [
            "--runs",
            "4",
            "--episodes",
            "4",
            "--eval-episodes",
            "1",
            "--workers",
            "2",
            "--out",
            str(tmp_path / "res"),
            "--runs-dir",
            str(tmp_path / "runs"),
            "--no-progress",
        ]
    )
    assert code == 0
    assert {p.name for p in (tmp_path / "res").iterdir()} == {
        "paper.csv",
        "paper.md",
        "paper_curves.png",
        "paper_baselines.csv",
    }
    rows = (tmp_path / "res" / "paper.csv").read_text().splitlines()
    assert len(rows) == 5 and rows[1].split(",")[1] == "A" and rows[4].split(",")[1] == "D"
    assert "| all | 4 |" in (tmp_path / "res" / "paper.md").read_text()


def test_confidence_intervals():
    # 8 runs x 10 starts; run-level rates 0, 1, 1, 1, .5, 1, .7, 1 -> mean 0.775
    rates = [0.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.7, 1.0]
    matrix = np.array([[1] * round(10 * r) + [0] * (10 - round(10 * r)) for r in rates])
    low, high = paper.hierarchical_bootstrap_ci(matrix)
    assert matrix.mean() == pytest.approx(0.775) and 0.45 < low < 0.775 < high <= 1.0
    assert paper.hierarchical_bootstrap_ci(np.ones((5, 10))) == (1.0, 1.0)
    # Clopper-Pearson: 50 of 50 -> (0.929, 1.0); 10 of 20 -> (0.272, 0.728), the textbook values
    assert paper.exact_ci(50, 50) == pytest.approx((0.9289, 1.0), abs=1e-4)
    assert paper.exact_ci(10, 20) == pytest.approx((0.2720, 0.7280), abs=1e-4)
    assert paper._median_censored([3, "", 5], 100) == "5" and paper._median_censored(["", "", 5], 100) == "> 100"
    assert tabular.episodes_to([0, 0, 1, 1, 1, 1], 0.75, 4) == 5
    assert tabular.episodes_to([0, 1, 0, 1], 0.9, 2) is None


def test_mjlumen_command_dispatches(capsys, tmp_path):
    from mjlumen import cli

    assert cli.main(["--help"]) == 0
    assert "tabular" in capsys.readouterr().out
    assert cli.main(["nope"]) == 2
    out = tmp_path / "cli"
    assert cli.main(["tabular", "--episodes", "2", "--eval-episodes", "0", "--out", str(out), "--no-progress"]) == 0
    assert (out / "qtable.npz").exists()


def test_train_scripts_run_as_modules(tmp_path):
    """``python -m train.tabular`` (the documented command) runs in a fresh process."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    out = tmp_path / "module"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "train.tabular",
            "--episodes",
            "2",
            "--eval-episodes",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ],
        cwd=root,
        check=True,
        capture_output=True,
    )
    assert (out / "eval.json").exists()
    help_text = subprocess.run(
        [sys.executable, "-m", "train.paper", "--help"], cwd=root, check=True, capture_output=True, text=True
    ).stdout
    assert "--runs" in help_text
