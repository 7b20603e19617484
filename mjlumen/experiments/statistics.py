"""The statistics of the experiments' tables: interquartile mean, bootstrap and exact intervals, censored medians.

The benchmark and the paper protocol take them from here wherever they report the same statistic.
"""

from __future__ import annotations

import math

import numpy as np


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50% (scipy.stats.trim_mean, 25% cut at each end)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(values, dtype=float), 0.25))


def stratified_ci(groups: list[np.ndarray], seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of the mean over all values, resampling within each group."""
    from scipy.stats import bootstrap

    groups = [np.asarray(g, dtype=float) for g in groups if len(g)]
    values = np.concatenate(groups)
    if values.size < 2 or np.all(values == values[0]):
        return float(values.mean()), float(values.mean())
    if all(g.size < 2 for g in groups):
        groups = [values]

    def statistic(*samples, axis=-1):
        return np.concatenate(samples, axis=axis).mean(axis=axis)

    result = bootstrap(
        tuple(g for g in groups if g.size >= 2) if len(groups) > 1 else (values,),
        statistic,
        n_resamples=10_000,
        confidence_level=0.95,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def hierarchical_bootstrap_ci(successes: np.ndarray, seed: int = 0, resamples: int = 10_000) -> tuple[float, float]:
    """95% percentile interval of the mean success, resampling runs, then episodes within each run.

    ``successes`` is (runs, episodes) of 0/1. Two levels because both the runs and the evaluation starts
    are samples; scipy.stats.bootstrap resamples one level only, hence this short numpy version.
    """
    successes = np.asarray(successes, dtype=float)
    runs, episodes = successes.shape
    rng = np.random.default_rng(seed)
    means = np.empty(resamples)
    for start in range(0, resamples, 1000):
        n = min(1000, resamples - start)
        picked_runs = rng.integers(runs, size=(n, runs))
        picked_episodes = rng.integers(episodes, size=(n, runs, episodes))
        means[start : start + n] = successes[picked_runs[..., None], picked_episodes].mean(axis=(1, 2))
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def exact_ci(successes: int, trials: int) -> tuple[float, float]:
    """Clopper-Pearson 95% interval of pooled episodes (scipy.stats.binomtest); not zero-width at 100%."""
    from scipy.stats import binomtest

    interval = binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="exact")
    return float(interval.low), float(interval.high)


def censored_median(values: list) -> float:
    """Median of counts where ``""`` means never (counted as infinitely many); inf when the median is never."""
    return float(np.median([float(v) if v != "" else math.inf for v in values]))
