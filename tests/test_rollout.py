"""The one rollout and the one policy adapter: the numbers of every experiment that runs through them.

The expected values below were produced by the code before the rollout was shared (five loops, three
adapters): the same seeds must still give the same episodes, so every result of ``results/`` stays valid.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from mjlumen.experiments import benchmark, paper, tabular
from mjlumen.experiments.backend import BACKENDS, as_finished, make_executor
from mjlumen.experiments.policy_spec import make_policy
from mjlumen.policies import Heuristic
from mjlumen.render import rollout_frames
from mjlumen.rollout import as_policy, rollout

NAN = float("nan")


def _same(actual, expected, where: str = "") -> None:
    """Equal, floats to 1e-12 relative (nan equal to nan), recursing into dicts and lists."""
    if isinstance(expected, dict):
        assert set(actual) == set(expected), where
        for key in expected:
            _same(actual[key], expected[key], f"{where}.{key}")
    elif isinstance(expected, list):
        assert len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            _same(a, e, f"{where}[{i}]")
    elif isinstance(expected, float) and math.isnan(expected):
        assert isinstance(actual, float) and math.isnan(actual), f"{where}: {actual!r}, expected nan"
    elif isinstance(expected, float):
        assert actual == pytest.approx(expected, rel=1e-12, abs=0.0), where
    else:
        assert actual == expected and type(actual) is type(expected), f"{where}: {actual!r}, expected {expected!r}"


def test_tabular_training_and_both_evaluations_are_unchanged():
    summary = tabular.train(tabular.TabularConfig(episodes=6, seed=3, eval_episodes=3), None, progress=False)
    expected = {
        "greedy": {
            "episodes": 3,
            "epsilon": 0.0,
            "success_rate": 1.0,
            "successes": [1, 1, 1],
            "mean_steps_to_goal": 38.333333333333336,
            "mean_peak_wall_force": 0.00038035208615969703,
            "peak_wall_force": 0.006532819204444458,
        },
        "epsilon_greedy": {
            "episodes": 3,
            "epsilon": 0.05,
            "success_rate": 1.0,
            "successes": [1, 1, 1],
            "mean_steps_to_goal": 44.333333333333336,
            "mean_peak_wall_force": 0.00039128259099177745,
            "peak_wall_force": 0.006315932157423576,
        },
        "training_successes": [0, 1, 1, 1, 0, 1],
        "episodes_to_first_success": 2,
    }
    _same({k: summary[k] for k in expected}, expected)


BENCHMARK_CELLS = {
    ("tabular", "setup_A", 0): {
        "success_rate": 1.0,
        "mean_steps_to_goal": 34.333333333333336,
        "mean_wall_force_N": 0.0004345908015445534,
        "p95_wall_force_N": 0.003382705334865764,
        "steps_to_80pct": 300,
        "curve": "[[150, 0.0], [300, 1.0]]",
    },
    ("heuristic", "generalisation", 0): {
        "success_rate": 1.0,
        "mean_steps_to_goal": 30.666666666666668,
        "mean_wall_force_N": 0.0017382909571563659,
        "p95_wall_force_N": 0.011131126965241784,
        "steps_to_80pct": 0,
        "curve": "[[0, 1.0], [300, 1.0]]",
    },
    ("random", "setup_B", 1): {
        "success_rate": 0.3333333333333333,
        "mean_steps_to_goal": 111.0,
        "mean_wall_force_N": 0.03512310602321171,
        "p95_wall_force_N": 0.18164430356941386,
        "steps_to_80pct": "",
        "curve": "[[0, 0.3333333333333333], [300, 0.3333333333333333]]",
    },
    ("dqn", "setup_C", 0): {
        "success_rate": 0.0,
        "mean_steps_to_goal": NAN,
        "mean_wall_force_N": 0.14982052369452467,
        "p95_wall_force_N": 0.2841484390914585,
        "steps_to_80pct": "",
        "curve": "[[150, 0.0], [300, 0.0]]",
    },
}


@pytest.mark.parametrize("cell", list(BENCHMARK_CELLS), ids=lambda cell: "-".join(map(str, cell)))
def test_benchmark_cells_are_unchanged(cell):
    if cell[0] == "dqn":
        pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")
    row = benchmark.run_cell(*cell, benchmark.BenchmarkConfig.quick())
    assert row.pop("wall_clock_s") > 0
    agent, task, seed = cell
    _same(row, {"agent": agent, "task": task, "seed": seed, "budget_steps": 300, **BENCHMARK_CELLS[cell]})


def test_paper_baselines_are_unchanged():
    _same(
        paper._baseline(("A", "random", 3)),
        {
            "setup": "A",
            "policy": "random",
            "episodes": 3,
            "epsilon": 0.0,
            "success_rate": 0.6666666666666666,
            "successes": [1, 1, 0],
            "mean_steps_to_goal": 86.0,
            "mean_peak_wall_force": 0.020880049543413992,
            "peak_wall_force": 0.3515346272965053,
        },
    )
    _same(
        paper._baseline(("C", "heuristic", 3)),
        {
            "setup": "C",
            "policy": "heuristic",
            "episodes": 3,
            "epsilon": 0.0,
            "success_rate": 1.0,
            "successes": [1, 1, 1],
            "mean_steps_to_goal": 31.0,
            "mean_peak_wall_force": 0.003538637226702093,
            "peak_wall_force": 0.011371936413080297,
        },
    )


def test_a_rendered_rollout_is_unchanged():
    env = gym.make("mjlumen/Bifurcation-B-v0", render_mode="rgb_array", width=32, height=32)
    result = rollout_frames(env, Heuristic(env), seed=5)
    assert (result["success"], result["steps"], len(result["frames"])) == (True, 33, 34)


def test_a_recorded_video_of_several_episodes_is_unchanged(tmp_path):
    """The first episode seeded, the next ones continuing the env's random stream."""
    from mjlumen.policies import RandomPolicy
    from mjlumen.render import record_rollout

    env = gym.make("mjlumen/Bifurcation-B-v0", render_mode="rgb_array", width=32, height=32)
    result = record_rollout(env, RandomPolicy(env, seed=2), tmp_path / "r.mp4", seed=5, episodes=3)
    assert (result["success"], result["steps"], result["frames"]) == ([False, True, False], [90, 111, 73], 277)


# --- the rollout, the adapter and the backends themselves ------------------------------------------------------


class _CountingEnv(gym.Env):
    """Three steps of reward 1 per episode; counts its resets and records each reset's options."""

    def __init__(self) -> None:
        self.action_space = gym.spaces.Discrete(3)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
        self.resets, self.options, self.t = 0, [], 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.resets, self.t = self.resets + 1, 0
        self.options.append(options)
        return np.array([self.resets], dtype=np.float32), {}

    def step(self, action):
        self.t += 1
        info = {"is_success": self.t == 3 and action == 2, "peak_wall_force": 0.1 * self.t}
        return np.array([self.resets], dtype=np.float32), 1.0, self.t == 3, False, info


class _Remembering:
    """A policy with state: it must be reset after every env reset, before its first action."""

    def __init__(self, env: _CountingEnv) -> None:
        self.env, self.reset_at = env, []

    def reset(self) -> None:
        self.reset_at.append(self.env.resets)

    def __call__(self, observation) -> int:
        assert self.reset_at[-1] == int(observation[0]), "reset after the env's reset, before acting"
        return 2


def test_the_rollout_resets_the_policy_at_every_episode_and_records_each_episode():
    env = _CountingEnv()
    policy = _Remembering(env)
    steps = []
    lumens = [{"lumen": "first"}, None, {"lumen": "third"}]
    episodes = rollout(env, policy, [4, None, 6], options=lumens, keep_infos=True, on_step=lambda *t: steps.append(t))
    assert policy.reset_at == [1, 2, 3] and env.options == lumens
    assert [(e.seed, e.success, e.steps, e.episode_return) for e in episodes] == [
        (4, True, 3, 3.0),
        (None, True, 3, 3.0),
        (6, True, 3, 3.0),
    ]
    assert np.allclose(episodes[0].wall_forces, [0.1, 0.2, 0.3]) and len(episodes[0].infos) == 3
    assert episodes[0].frames is None and episodes[0].last_info == episodes[0].infos[-1]
    assert len(steps) == 9 and steps[2][1:] == (2, 1.0, steps[2][3], True)
    (short,) = rollout(env, policy, [0], max_steps=2)
    assert (short.steps, short.success, short.infos) == (2, False, None)
    with pytest.raises(ValueError, match="options: 1 given for 2 seeds"):
        rollout(env, policy, [0, 1], options=[None])
    with pytest.raises(ValueError, match="max_steps=0"):
        rollout(env, policy, [0], max_steps=0)
    with pytest.raises(ValueError, match="render_mode=None"):
        rollout(env, policy, [0], render=True)


def test_as_policy_adapts_agents_models_and_callables():
    from mjlumen.agents.tabular import Discretiser, QLearningAgent

    def agent() -> QLearningAgent:
        return QLearningAgent(Discretiser(), 3, seed=7)

    env = gym.make("mjlumen/Bifurcation-A-v0")
    obs, _ = env.reset(seed=0)
    for epsilon in (0.0, 0.5):  # the agent's own seeded generator, drawn as its policy() draws it
        adapted, direct = as_policy(agent(), epsilon=epsilon), agent().policy(epsilon)
        assert [adapted(obs) for _ in range(50)] == [direct(obs) for _ in range(50)]

    class Model:  # the part of the Stable-Baselines3 interface that is used
        policy = object()  # an SB3 model's torch module: not the agent protocol

        def predict(self, observation, deterministic=False):
            assert deterministic
            return np.array(1), None

    assert as_policy(Model())(obs) == 1 and type(as_policy(Model())(obs)) is int
    heuristic = Heuristic(env)
    assert as_policy(heuristic) is heuristic, "a callable as it is, reset() included"
    with pytest.raises(TypeError, match="make_policy"):
        as_policy("heuristic")
    with pytest.raises(TypeError, match="must be a callable"):
        as_policy(42)
    with pytest.raises(ValueError, match=r"epsilon=0\.1: only an agent"):
        as_policy(heuristic, epsilon=0.1)


def test_make_policy_resolves_the_command_line_names(tmp_path):
    from mjlumen.agents.tabular import QLearningAgent
    from mjlumen.policies import RandomPolicy

    env = gym.make("mjlumen/Bifurcation-A-v0")
    obs, _ = env.reset(seed=0)
    assert isinstance(make_policy("heuristic", env), Heuristic)
    random, reference = make_policy("random", env, seed=3), RandomPolicy(env, seed=3)
    assert [random(obs) for _ in range(20)] == [reference(obs) for _ in range(20)]
    agent = tabular.make_agent(env, tabular.TabularConfig(episodes=1, eval_episodes=0))
    agent.q[:] = np.random.default_rng(0).normal(size=agent.q.shape)
    path = agent.save(tmp_path / "q.npz", seed=0, episodes=1)
    loaded = QLearningAgent.load(path, env=env, seed=5).policy(0.0)
    assert make_policy(path, env, seed=5)(obs) == make_policy(str(path), env, seed=5)(obs) == loaded(obs)
    with pytest.raises(ValueError, match="must be 'heuristic', 'random' or a Q-table"):
        make_policy("greedy", env)
    with pytest.raises(ValueError, match="no such file"):
        make_policy(str(tmp_path / "missing.npz"), env)


def _square(x: int) -> int:
    if x < 0:
        raise RuntimeError(f"no square of {x}")
    return x * x


def test_the_serial_backend_runs_each_job_when_submitted_and_hands_it_over_at_once():
    handed = []

    def job(x: int) -> int:
        assert handed == list(range(x)), "the previous job was handed over before this one ran"
        return _square(x)

    with make_executor("serial", 4) as executor:
        for x, future in as_finished(executor, job, range(4)):
            handed.append(x)
            assert future.result() == x * x
        ((_, failed),) = as_finished(executor, _square, [-1])
        with pytest.raises(RuntimeError, match="no square of -1"):
            failed.result()

    def interrupted(x: int) -> int:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), make_executor("serial", 1) as executor:
        list(as_finished(executor, interrupted, [1]))
    with pytest.raises(ValueError, match="backend='ray': must be one of process, serial"):
        make_executor("ray", 2)
    with pytest.raises(ValueError, match="workers=0"):
        make_executor("process", 0)


def test_the_process_backend_gives_what_the_serial_one_gives():
    results = {}
    for backend in BACKENDS:
        with make_executor(backend, 2) as executor:
            results[backend] = sorted((x, f.result()) for x, f in as_finished(executor, _square, range(5)))
    assert results["process"] == results["serial"] == [(x, x * x) for x in range(5)]


def test_the_benchmark_on_the_serial_backend_writes_the_cells_of_the_pool(tmp_path):
    args = ["--quick", "--agents", "random", "--tasks", "setup_B", "--seeds", "2", "--no-progress"]
    assert benchmark.main([*args, "--backend", "serial", "--out", str(tmp_path)]) == 0
    (row,) = [r for r in benchmark.read_rows(tmp_path / "benchmark.csv") if r["seed"] == 1]
    expected = BENCHMARK_CELLS["random", "setup_B", 1]
    _same({k: row[k] for k in expected if k != "curve"}, {k: v for k, v in expected.items() if k != "curve"})


def test_the_paper_protocol_gives_the_same_numbers_on_either_backend(tmp_path):
    tiny = ["--runs", "2", "--episodes", "3", "--eval-episodes", "2", "--baseline-episodes", "2", "--no-progress"]
    tables = {}
    for backend in BACKENDS:
        out = tmp_path / backend
        args = [*tiny, "--backend", backend, "--out", str(out), "--runs-dir", str(tmp_path / f"runs-{backend}")]
        assert paper.main(args) == 0
        rows = (out / "paper.csv").read_text().splitlines()
        clock = rows[0].split(",").index("wall_clock_s")
        tables[backend] = (
            [[v for i, v in enumerate(r.split(",")) if i != clock] for r in rows],
            (out / "paper_baselines.csv").read_text(),
        )
    assert tables["process"] == tables["serial"]
    assert "in one process (the serial backend)" in (tmp_path / "serial" / "paper.md").read_text()
