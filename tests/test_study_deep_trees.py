"""The helpers of ``python -m train.study_deep_trees`` (the measurements themselves are its report)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from mjlumen.tree_observation import TREE_INDEX
from train.study_deep_trees import (
    LEVERS,
    ClipObservation,
    StopShort,
    benchmark_rows,
    diagnose,
    discounted_return,
    end_reason,
    main,
    passed_bifurcations,
    stall_fraction,
)


def test_passed_bifurcations_counts_the_deepest_path_airway_and_ignores_stubs():
    path = (0, 1, 3, 5)
    assert passed_bifurcations([0, 0, 1, 3, 1], path) == 2
    assert passed_bifurcations([0, 2, 4], path) == 0  # stubs 2 and 4 are off the path
    assert passed_bifurcations([0, 1, 3, 5], path) == 3


def test_discounted_return():
    assert discounted_return([1.0, 1.0, 1.0], 0.5) == pytest.approx(1.75)
    assert discounted_return([], 0.98) == 0.0


def test_stall_fraction_counts_only_advances_that_barely_moved_the_tip():
    tips = [(0.0, 0.0), (0.001, 0.0), (0.00105, 0.0), (0.00105, 0.0), (0.002, 0.0)]
    actions = [2, 2, 0, 2]  # moved 1 mm, 0.05 mm (a stall), a bend, 0.95 mm
    assert stall_fraction(tips, actions, 0.001) == pytest.approx(1 / 3)
    assert math.isnan(stall_fraction(tips[:2], [0], 0.001))


def test_end_reason():
    assert end_reason({"is_success": True}, 10, 3) == "success"
    assert end_reason({"wrong_branch": True}, 10, 3) == "wrong_branch"
    assert end_reason({"escaped": True}, 10, 3) == "escaped"
    assert end_reason({}, 10, 10) == "truncated"


def test_clip_observation_clips_only_its_entries():
    env = ClipObservation(gym.make("mjlumen/Tree-Depth4-v0"), max_left=2, min_clearance=3.0)
    raw, _ = env.unwrapped.reset(seed=0)
    obs, _ = env.reset(seed=0)
    assert raw[TREE_INDEX["bifurcations_left"]] == 4.0 and obs[TREE_INDEX["bifurcations_left"]] == 2.0
    assert obs[TREE_INDEX["clearance"]] == max(3.0, raw[TREE_INDEX["clearance"]])
    others = [j for j in range(len(obs)) if j not in (TREE_INDEX["bifurcations_left"], TREE_INDEX["clearance"])]
    np.testing.assert_array_equal(obs[others], raw[others])


def test_stop_short_never_advances_past_its_stop_and_diagnose_reports_it():
    env = gym.make("mjlumen/Tree-Depth2-v0")
    episode = diagnose(env, StopShort(env, 1), [0])[0]
    assert episode.passed == 1
    assert episode.end == "truncated" and episode.steps == episode.max_steps
    assert "a" not in episode.last_actions  # it only bends once stopped
    assert sum(episode.terms.values()) < 0  # no goal bonus


def test_levers_train_on_registered_envs_and_the_cli_refuses_bad_input(capsys):
    assert {lever.env_id for lever in LEVERS.values()} <= {"mjlumen/Tree-Depth8-v0", "mjlumen/Tree-v0"}
    with pytest.raises(SystemExit):
        main(["--levers", "nope"])
    assert "--levers: unknown ['nope']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--seeds", "0"])
    assert "--seeds=0: must be at least 1" in capsys.readouterr().err


def test_benchmark_rows_read_the_learners_cells(tmp_path):
    csv = tmp_path / "benchmark.csv"
    csv.write_text(
        "agent,task,seed,success_rate\n"
        "dqn,tree_depth8,1,0.5\ndqn,tree_depth8,0,0.0\nppo,tree_heldout8,0,0.25\nheuristic,tree_depth8,0,1.0\n"
    )
    rows = benchmark_rows(csv).splitlines()
    assert len(rows) == 2
    assert "| benchmark dqn |" in rows[0] and "| 2 | 0% / 50% | 25% |" in rows[0]
    assert "held-out depth-8 | 1 | 25% | 25% |" in rows[1]
    assert "left out" in benchmark_rows(tmp_path / "none.csv")


def test_sb3_epsilon_schedule_restarts_per_learn_call_as_the_benchmark_chunks_it():
    """What the benchmark's 8 ``learn`` calls do to DQN's ε (train.study_deep_trees' docstring): SB3 decays ε over
    ``exploration_fraction`` of each call's own total, so 8 chunks reach the floor 8 times sooner than one call."""
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    class EpsilonAt(BaseCallback):
        def __init__(self, step: int) -> None:
            super().__init__()
            self.step, self.epsilon = step, None

        def _on_step(self) -> bool:
            if self.num_timesteps == self.step:
                self.epsilon = self.model.exploration_rate
            return True

    def model():
        return DQN("MlpPolicy", "CartPole-v1", learning_starts=10_000, exploration_fraction=0.5, seed=0)

    one = EpsilonAt(100)
    model().learn(total_timesteps=800, callback=one)  # ε decays over 400 steps: a quarter of the way at 100
    assert one.epsilon == pytest.approx(1.0 - 0.25 * 0.95, abs=0.01)  # (updated one step late)
    chunked = model()
    chunked.learn(total_timesteps=100)  # the first of 8 chunks of 800: ε decays over 50 steps
    assert chunked.exploration_rate == pytest.approx(0.05)  # SB3's floor already
