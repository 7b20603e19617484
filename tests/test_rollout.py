"""The one rollout and the one policy adapter: the numbers of every experiment that runs through them.

The expected values below were produced by the code before the rollout was shared (five loops, three
adapters): the same seeds must still give the same episodes, so every result of ``results/`` stays valid.
"""

from __future__ import annotations

import math

import gymnasium as gym
import pytest

from mjlumen.experiments import benchmark, paper, tabular
from mjlumen.policies import Heuristic
from mjlumen.render import rollout_frames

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
            "mean_peak_wall_force": 0.0003811664033395354,
            "peak_wall_force": 0.006390255886676085,
        },
        "epsilon_greedy": {
            "episodes": 3,
            "epsilon": 0.05,
            "success_rate": 1.0,
            "successes": [1, 1, 1],
            "mean_steps_to_goal": 44.333333333333336,
            "mean_peak_wall_force": 0.0003953806282529896,
            "peak_wall_force": 0.006593141575936087,
        },
        "training_successes": [0, 1, 1, 1, 0, 1],
        "episodes_to_first_success": 2,
    }
    _same({k: summary[k] for k in expected}, expected)


BENCHMARK_CELLS = {
    ("tabular", "setup_A", 0): {
        "success_rate": 0.0,
        "mean_steps_to_goal": NAN,
        "mean_wall_force_N": 0.0065722652680438665,
        "p95_wall_force_N": 0.018288736490625283,
        "steps_to_80pct": 300,
        "curve": "[[150, 0.0], [300, 1.0]]",
    },
    ("heuristic", "generalisation", 0): {
        "success_rate": 1.0,
        "mean_steps_to_goal": 30.666666666666668,
        "mean_wall_force_N": 0.00168027124292484,
        "p95_wall_force_N": 0.010309954369142022,
        "steps_to_80pct": 0,
        "curve": "[[0, 1.0], [300, 1.0]]",
    },
    ("random", "setup_B", 1): {
        "success_rate": 0.3333333333333333,
        "mean_steps_to_goal": 111.0,
        "mean_wall_force_N": 0.03329445777560814,
        "p95_wall_force_N": 0.1817164667866431,
        "steps_to_80pct": "",
        "curve": "[[0, 0.3333333333333333], [300, 0.3333333333333333]]",
    },
    ("dqn", "setup_C", 0): {
        "success_rate": 0.0,
        "mean_steps_to_goal": NAN,
        "mean_wall_force_N": 0.14940345838416771,
        "p95_wall_force_N": 0.2832393779300091,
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
            "mean_peak_wall_force": 0.02085744808032886,
            "peak_wall_force": 0.3492024078057176,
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
            "mean_peak_wall_force": 0.0035463248080201703,
            "peak_wall_force": 0.011395720198364118,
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
