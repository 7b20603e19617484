"""The benchmark's DQN and PPO cells train as ``train.dqn|ppo`` and the tuner do: one ``learn`` over the budget."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")

import torch
from stable_baselines3.common.callbacks import BaseCallback

from mjlumen.experiments import deep
from mjlumen.experiments.benchmark import BenchmarkConfig
from mjlumen.experiments.benchmark.config import task_env_id
from mjlumen.experiments.benchmark.runner import _train_deep, checkpoint_steps

BUDGET = 800
CONFIG = BenchmarkConfig(setup_steps=BUDGET, tree_steps=BUDGET, checkpoints=8, checkpoint_episodes=1, heldout_trees=1)
STEPS = [100, 200, 300, 400, 500, 600, 700, 800]


class _At(BaseCallback):
    """Records the model's exploration rate when num_timesteps reaches each of ``steps``."""

    def __init__(self, steps: list[int]) -> None:
        super().__init__()
        self.steps, self.epsilons = steps, []

    def _on_step(self) -> bool:
        if self.num_timesteps in self.steps:
            self.epsilons.append(self.model.exploration_rate)
        return True


SMALL = {"dqn": {"learning_starts": 200, "batch_size": 32}, "ppo": {"n_steps": 64, "n_envs": 2, "batch_size": 64}}
"""Hyperparameters small enough that both algorithms learn within the 800-step budget."""


@pytest.fixture
def small_hyperparams(monkeypatch):
    """``deep.load_hyperparams`` with :data:`SMALL` over each algorithm's own (also in fork-started pool workers)."""
    load = deep.load_hyperparams
    monkeypatch.setattr(deep, "load_hyperparams", lambda algo, *args: {**load(algo, *args), **SMALL[algo]})


@pytest.fixture
def one_thread():
    threads = torch.get_num_threads()  # _train_deep trains on one thread: the reference does too
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _cell(algo: str, task: str) -> tuple[list[tuple[int, int, float | None]], object]:
    seen = []

    def checkpoint(steps, model):
        seen.append((steps, model.num_timesteps, getattr(model, "exploration_rate", None)))

    model = _train_deep(algo, task, 0, BUDGET, checkpoint, CONFIG)
    return seen, model


def _reference(algo: str, task: str, callback=None):
    env_id = task_env_id(task)
    model = deep.make_model(algo, env_id, 0, deep.load_hyperparams(algo, env_id), None)
    return model.learn(total_timesteps=BUDGET, callback=callback)


def test_checkpoint_steps_are_the_chunk_boundaries_and_the_budget():
    assert checkpoint_steps(800, 8) == STEPS
    assert checkpoint_steps(100_000, 8)[:2] == [12_500, 25_000] and len(checkpoint_steps(100_000, 8)) == 8
    assert checkpoint_steps(300, 2) == [150, 300]  # the quick config
    assert checkpoint_steps(100, 8) == [12, 24, 36, 48, 60, 72, 84, 96, 100]  # as the chunked loop recorded them
    assert checkpoint_steps(3, 8) == [1, 2, 3]


def test_dqn_epsilon_decays_over_the_whole_budget_not_per_checkpoint(one_thread):
    """setup_A's DQN: ε decays over 0.3 × 800 = 240 steps to 0.02. Eight ``learn`` calls of 100 steps had it at
    its floor by step 30 of each, so at the first checkpoint ε was 0.02; one call has it at 1 − 0.98 × 99/240."""
    seen, _ = _cell("dqn", "setup_A")
    assert [s for s, _, _ in seen] == STEPS  # recorded where the chunked loop recorded them
    assert [n for _, n, _ in seen] == STEPS  # one env: taken exactly there
    reference = _At(STEPS)
    _reference("dqn", "setup_A", reference)
    assert [e for _, _, e in seen] == reference.epsilons
    assert seen[0][2] == pytest.approx(1 - 0.98 * 99 / 240)  # ε is updated after the step's callback
    assert seen[-1][2] == pytest.approx(0.02)


@pytest.mark.parametrize(("algo", "task"), [("dqn", "setup_A"), ("ppo", "tree_generalisation")])
def test_checkpoint_evaluations_leave_the_training_as_one_learn_call(algo, task, small_hyperparams, one_thread):
    """Trained weights bit for bit those of one ``learn(BUDGET)`` without the checkpoints: the evaluations touch
    neither the training envs nor a generator. Small hyperparameters so that both learn within 800 steps; PPO's
    2 envs × 64 steps make rollouts of 128, so ``learn`` runs to 896 and the checkpoints fall mid-rollout."""
    seen, model = _cell(algo, task)
    reference = _reference(algo, task)
    assert [s for s, _, _ in seen] == STEPS
    assert model.num_timesteps == reference.num_timesteps == (896 if algo == "ppo" else BUDGET)
    assert seen[-1][1] == model.num_timesteps  # the last checkpoint after learn, once
    weights, expected = model.policy.state_dict(), reference.policy.state_dict()
    assert weights.keys() == expected.keys()
    assert all(torch.equal(weights[k], expected[k]) for k in weights)
    assert any(not torch.equal(weights[k], _reference_untrained(algo, task)[k]) for k in weights)  # it trained


def _reference_untrained(algo: str, task: str) -> dict:
    env_id = task_env_id(task)
    return deep.make_model(algo, env_id, 0, deep.load_hyperparams(algo, env_id), None).policy.state_dict()


def _weights_digest(cells: list[tuple[str, str, int]]) -> str:
    """Train the cells one after another in this process; the SHA-256 of the last one's trained weights."""
    import hashlib

    def ignore(steps, model):
        pass

    for algo, task, seed in cells:
        model = _train_deep(algo, task, seed, BUDGET, ignore, CONFIG)
    digest = hashlib.sha256()
    for name, tensor in model.policy.state_dict().items():
        digest.update(name.encode())
        digest.update(tensor.numpy().tobytes())
    return digest.hexdigest()


def test_a_deep_cell_trains_the_same_weights_whatever_its_worker_ran_before(small_hyperparams, one_thread):
    """The benchmark's DQN and PPO cells are reproducible bit for bit, not only in distribution: a cell trained in
    a fresh pool worker, in one that trained another cell first (another algorithm, task and seed), and in
    this process give the same weights (SB3 reseeds torch, numpy and the envs from the cell's seed)."""
    from mjlumen.experiments.backend import make_executor

    cell = ("dqn", "setup_A", 0)
    history = [("ppo", "setup_B", 1)]
    with make_executor("process", 1) as pool:  # fork: the workers see the patched hyperparameters
        fresh = pool.submit(_weights_digest, [cell]).result()
    with make_executor("process", 1) as pool:
        after_another = pool.submit(_weights_digest, [*history, cell]).result()
    here = _weights_digest([cell])
    assert fresh == after_another == here
    assert _weights_digest([("dqn", "setup_A", 1)]) != here  # the digest sees the seed: the test can fail
