"""The batched env's measurement scripts (train.bench_vec, train.probe_vec_bounds): what they time and compare is
the work they claim (no timing is asserted)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from train import bench_vec, probe_vec_bounds

ENV_ID = "mjlumen/Bifurcation-A-v0"


def test_the_wall_phases_split_the_calling_threads_time():
    """Every timed phase is one of the table's, each non-negative, all within the step's wall time; the batch and
    its relax threads were waited for (two threads), and the wrapped functions are restored afterwards."""
    import mjlumen.vector

    def wrapped() -> tuple[object, ...]:
        return mjlumen.vector.wait, mjlumen.vector.speeds_at_rest_rows, mjlumen.vector.LumenVectorEnv._measure

    originals = wrapped()
    actions = bench_vec._actions(8, 64, 3, 0)
    wall, cpu, seconds = bench_vec._batched_wall_phases(ENV_ID, actions, 0, 2)
    names = {phase for phase, _ in bench_vec.WALL_PHASES}
    assert set(seconds) <= names
    assert {"physics in the batch", "copy back", "settle checks", "measurement", "infos"} <= set(seconds)
    assert all(value >= 0.0 for value in seconds.values())
    assert sum(seconds.values()) <= wall
    assert cpu > 0.0
    assert wrapped() == originals


def test_the_two_halves_are_the_full_envs_copies():
    """The probe's halves (copies 0..N/2-1 seeded s.., copies N/2.. seeded s+N/2..) step the same trajectories as
    one batched env of N copies seeded s: the split measures the same work."""
    n, half, seed = 6, 3, 4
    actions = bench_vec._actions(n, 60, 3, seed)
    full = probe_vec_bounds._make(ENV_ID, n, seed)
    first, second = probe_vec_bounds._make(ENV_ID, half, seed), probe_vec_bounds._make(ENV_ID, n - half, seed + half)
    for t, row in enumerate(actions):
        whole = full.step(row)
        parts = first.step(row[:half]), second.step(row[half:])
        for k, name in enumerate(("obs", "reward", "terminated", "truncated")):
            joined = np.concatenate([parts[0][k], parts[1][k]])
            assert data_equivalence(whole[k], joined, exact=True), f"step {t} {name}"
        assert np.array_equal(whole[4]["substeps"], np.concatenate([p[4]["substeps"] for p in parts]))
    for env in (full, first, second):
        env.close()


@pytest.mark.parametrize("rate_of", ["threads", "processes"])
def test_the_split_configurations_run(rate_of):
    """Both split configurations step every action (a worker thread, or a worker process over a pipe) and end
    cleanly, the switch interval restored."""
    import sys

    before = sys.getswitchinterval()
    actions = bench_vec._actions(4, 8, 3, 1)
    if rate_of == "threads":
        rate = probe_vec_bounds._threads_rate(ENV_ID, actions, 1, 0.0002)
    else:
        rate = probe_vec_bounds._processes_rate(ENV_ID, actions, 1)
    assert rate > 0.0
    assert sys.getswitchinterval() == before
