"""The benchmark harness: quick mode end to end, resuming, and the aggregate statistics."""

from __future__ import annotations

import csv
import hashlib
from concurrent.futures import Future

import pytest

pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")

from mjlumen.experiments import benchmark


def test_quick_benchmark_writes_every_output(tmp_path):
    code = benchmark.main(
        [
            "--quick",
            "--seeds",
            "1",
            "--agents",
            "tabular,dqn,ppo,heuristic,random",
            "--tasks",
            "setup_A,generalisation",
            "--workers",
            "2",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 0
    assert {"benchmark.csv", "benchmark.md", "benchmark_curves.png", "benchmark_safety.png"} <= {
        p.name for p in tmp_path.iterdir()
    }
    rows = benchmark.read_rows(tmp_path / "benchmark.csv")
    assert {(r["agent"], r["task"]) for r in rows} == {
        (a, t) for a in benchmark.AGENTS for t in ("setup_A", "generalisation")
    }
    assert all(0.0 <= r["success_rate"] <= 1.0 and r["budget_steps"] == 300 for r in rows)
    heuristic = [r for r in rows if r["agent"] == "heuristic"]
    assert all(r["success_rate"] == 1.0 for r in heuristic)
    text = (tmp_path / "benchmark.md").read_text()
    assert "## per-setup (A-D)" in text and "## generalisation" in text and "| ppo |" in text


def _row(agent: str, task: str, seed: int, **values) -> dict:
    """One benchmark.csv row with canned metrics; ``values`` override them."""
    row = {
        "agent": agent,
        "task": task,
        "seed": seed,
        "budget_steps": 1,
        "success_rate": 1.0,
        "mean_steps_to_goal": 30.0,
        "mean_wall_force_N": 0.001,
        "p95_wall_force_N": 0.002,
        "steps_to_80pct": 1,
        "wall_clock_s": 0.1,
        "curve": "[[0, 1.0], [1, 1.0]]",
    }
    return row | values


class _Recorder:
    """An executor that records the cells it is given and answers with canned results."""

    def __init__(self) -> None:
        self.cells = []

    def submit(self, fn, job):
        agent, task, seed, _ = job
        self.cells.append((agent, task, seed))
        future = Future()
        future.set_result(_row(agent, task, seed))
        return future


def test_resume_skips_finished_cells(tmp_path):
    path = tmp_path / "benchmark.csv"
    cells = [("random", "setup_A", s) for s in range(3)] + [("heuristic", "setup_B", 0)]
    config = benchmark.BenchmarkConfig.quick()
    first = _Recorder()
    benchmark.run_cells(cells, config, path, first, progress=False)
    assert first.cells == cells
    again = _Recorder()
    benchmark.run_cells(cells, config, path, again, progress=False)
    assert again.cells == [], "everything was finished"
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    with open(path, "w", newline="") as file:  # an interrupted run: the last cell never landed
        writer = csv.DictWriter(file, fieldnames=benchmark.FIELDS)
        writer.writeheader()
        writer.writerows(r for r in rows if (r["agent"], r["task"]) != ("heuristic", "setup_B"))
    resumed = _Recorder()
    benchmark.run_cells(cells, config, path, resumed, progress=False)
    assert resumed.cells == [cells[-1]]
    assert len(benchmark.read_rows(path)) == 4


def test_aggregates_match_a_hand_computed_example():
    # sorted: 0, .2, .5, .6, .7, .9, 1, 1; the IQM drops two at each end: (.5 + .6 + .7 + .9) / 4 = .675
    assert benchmark.iqm([0.0, 0.5, 0.6, 0.7, 1.0, 1.0, 0.2, 0.9]) == pytest.approx(0.675)
    assert benchmark.iqm([0.4] * 5) == pytest.approx(0.4)
    low, high = benchmark.stratified_ci([[0.0, 1.0, 1.0], [0.5, 0.5, 1.0]])
    assert 0.3 < low < 2 / 3 < high <= 1.0  # the mean of all six values is 4/6
    assert benchmark.stratified_ci([[1.0, 1.0], [1.0, 1.0]]) == (1.0, 1.0)
    rows = [
        {
            "agent": "random",
            "task": t,
            "seed": s,
            "success_rate": v,
            "mean_steps_to_goal": 40.0,
            "mean_wall_force_N": 0.002,
            "p95_wall_force_N": 0.004,
            "steps_to_80pct": "",
            "wall_clock_s": 1.0,
        }
        for (t, s, v) in [("setup_A", 0, 0.2), ("setup_A", 1, 0.4), ("setup_B", 0, 0.6), ("setup_B", 1, 0.8)]
    ]
    (summary,) = benchmark.summarise(rows)
    assert summary["mean"] == pytest.approx(0.5) and summary["cells"] == 4
    assert summary["iqm"] == pytest.approx(0.5) and summary["steps_to_80"] == float("inf")


def test_bad_arguments(tmp_path):
    with pytest.raises(SystemExit):
        benchmark.main(["--agents", "sac", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        benchmark.main(["--tasks", "setup_E", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="agent"):
        benchmark.run_cell("sac", "setup_A", 0, benchmark.BenchmarkConfig.quick())


def _fake_rows(success: float) -> list[dict]:
    return [_row("random", "setup_A", s, success_rate=success, steps_to_80pct="") for s in range(2)]


def _write_csv(path, rows) -> None:
    with open(path, "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=benchmark.FIELDS)
        writer.writeheader()
        writer.writerows(rows)


def test_hand_written_reading_is_kept_and_flagged_when_the_results_change(tmp_path):
    config, report = benchmark.BenchmarkConfig.quick(), tmp_path / "benchmark.md"
    _write_csv(tmp_path / "benchmark.csv", rows := _fake_rows(0.5))
    benchmark.write_report(rows, tmp_path, config, "cmd")
    text = report.read_text()
    digest = hashlib.sha256((tmp_path / "benchmark.csv").read_bytes()).hexdigest()[:16]
    header = benchmark.READING_START.format(digest=digest)
    assert f"No reading yet: write one between `{header}`" in text
    report.write_text(f"{text}\n{header}\nRandom wins.\n{benchmark.READING_END}\n")

    benchmark.write_report(rows, tmp_path, config, "cmd")  # same results: kept as written
    text = report.read_text()
    assert "Random wins." in text and "Stale" not in text and "No reading yet" not in text

    _write_csv(tmp_path / "benchmark.csv", rows := _fake_rows(0.9))
    benchmark.write_report(rows, tmp_path, config, "cmd")  # new results: kept, flagged once
    text = report.read_text()
    assert "Random wins." in text and text.count("**Stale:**") == 1
    benchmark.write_report(rows, tmp_path, config, "cmd")
    assert report.read_text().count("**Stale:**") == 1


def test_mjlumen_bench_command_is_the_benchmark(capsys):
    from mjlumen.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "--help"])
    assert exit_info.value.code == 0 and "--quick" in capsys.readouterr().out


class _FailingRecorder(_Recorder):
    """Cells of seed 1 raise, as a cell whose simulation went unstable would."""

    def submit(self, fn, job):
        if job[2] == 1:
            self.cells.append(job[:3])
            future = Future()
            future.set_exception(RuntimeError("simulation unstable"))
            return future
        return super().submit(fn, job)


def test_a_failing_cell_does_not_stop_the_others_and_is_retried(tmp_path, capsys):
    path = tmp_path / "benchmark.csv"
    cells = [("random", "setup_A", s) for s in range(3)]
    config = benchmark.BenchmarkConfig.quick()
    failures = benchmark.run_cells(cells, config, path, _FailingRecorder(), progress=False)
    assert failures == [(("random", "setup_A", 1), "RuntimeError: simulation unstable")]
    assert "failed" in capsys.readouterr().err
    assert sorted(r["seed"] for r in benchmark.read_rows(path)) == [0, 2]
    retry = _Recorder()
    assert benchmark.run_cells(cells, config, path, retry, progress=False) == []
    assert retry.cells == [("random", "setup_A", 1)]
