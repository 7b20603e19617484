"""Slow checks (``make test-slow``, kept out of the default run): the paper's targets on a smaller protocol."""

from __future__ import annotations

import numpy as np
import pytest

from mjlumen.experiments import paper


@pytest.mark.slow
def test_paper_targets_hold_on_eight_runs(tmp_path):
    """Eight runs (two per setup), the full episode budget: ≥ 90% overall and ≥ 80% in every setup."""
    config = paper.PaperConfig(runs=8, eval_episodes=30, baseline_episodes=10)
    results = paper.run_protocol(config, tmp_path, None, workers=2, command="test", progress=False)
    rates = {r["setup"]: [] for r in results}
    for r in results:
        rates[r["setup"]].append(r["summary"]["epsilon_greedy"]["success_rate"])
    assert np.mean([x for v in rates.values() for x in v]) >= 0.9
    assert all(np.mean(v) >= 0.8 for v in rates.values()), rates
