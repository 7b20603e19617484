"""The benchmark harness: quick mode end to end, resuming, and the aggregate statistics."""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import re
import subprocess
import sys
import time
import warnings
from concurrent.futures import Future
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")

from mjlumen.experiments import benchmark
from mjlumen.experiments.store import ResultsWarning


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
    """An executor that records the cells it is given and answers with canned results (a cell's rows)."""

    def __init__(self) -> None:
        self.cells = []

    def submit(self, fn, job):
        agent, task, seed, _ = job
        self.cells.append((agent, task, seed))
        future = Future()
        future.set_result([_row(agent, task, seed)])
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


# --- damaged, duplicated and mixed results; arguments checked before any work ---------------------------------


def _cells(n: int) -> list[tuple[str, str, int]]:
    return [("random", "setup_A", s) for s in range(n)]


def _finished(tmp_path, n: int = 3):
    """A benchmark.csv of ``n`` finished cells, as run_cells writes it."""
    path = tmp_path / "benchmark.csv"
    benchmark.run_cells(_cells(n), benchmark.BenchmarkConfig.quick(), path, _Recorder(), progress=False)
    return path, path.read_bytes()


@pytest.mark.parametrize(
    "cut",
    [
        pytest.param(lambda last: last[: len(last) // 3], id="mid-line"),
        pytest.param(lambda last: last[: last.index(b'"[[') + 7], id="inside-the-quoted-curve"),
        pytest.param(lambda last: last[:-1], id="between-cr-and-lf"),
    ],
)
def test_a_torn_last_row_is_dropped_with_a_warning_and_its_cell_runs_again(tmp_path, cut):
    path, whole = _finished(tmp_path)
    head, last = whole[: whole.rstrip().rfind(b"\n") + 1], whole[whole.rstrip().rfind(b"\n") + 1 :]
    path.write_bytes(head + cut(last))
    with pytest.warns(ResultsWarning, match="incomplete last row"):
        kept = benchmark.read_rows(path)  # read-only: left out, the file untouched
    assert len(kept) == 2 and path.read_bytes() == head + cut(last)
    again = _Recorder()
    with pytest.warns(ResultsWarning, match="dropped an incomplete last row"):
        benchmark.run_cells(_cells(3), benchmark.BenchmarkConfig.quick(), path, again, progress=False)
    assert again.cells == sorted(set(_cells(3)) - {benchmark.cell_of(r) for r in kept})
    assert path.read_bytes() == whole  # repaired, then the cell appended whole


@pytest.mark.parametrize(
    ("damage", "line"),
    [
        (lambda rows: [*rows[:2], rows[2].replace(b"1.0,30.0", b"x,30.0"), *rows[3:]], 3),
        (lambda rows: [*rows[:2], b"random,setup_A\r\n", *rows[2:]], 3),
        (lambda rows: [*rows[:1], b"\x00" * 12 + b"\r\n", *rows[1:]], 2),
        (lambda rows: [b"agent,task\r\n", *rows[1:]], 1),
    ],
    ids=["bad-number", "short-row", "zeroed-block", "wrong-header"],
)
def test_a_damaged_row_before_the_last_is_refused_with_its_line_number(tmp_path, damage, line):
    path, whole = _finished(tmp_path)
    path.write_bytes(b"".join(damage(whole.splitlines(keepends=True))))
    damaged = path.read_bytes()
    with pytest.raises(benchmark.ResultsError, match=f"benchmark.csv, line {line}: "):
        benchmark.run_cells(_cells(3), benchmark.BenchmarkConfig.quick(), path, _Recorder(), progress=False)
    assert path.read_bytes() == damaged, "nothing changed"


def test_the_cli_refuses_a_damaged_csv_before_any_cell(tmp_path, capsys, monkeypatch):
    path, whole = _finished(tmp_path)
    lines = whole.splitlines(keepends=True)
    path.write_bytes(b"".join([*lines[:2], re.sub(rb"^random,setup_A,\d+,", b"random,setup_A,one,", lines[2])]))
    monkeypatch.setattr(benchmark.WorkerPool, "submit", _no_work)
    with pytest.raises(SystemExit) as exit_info:
        benchmark.main(["--quick", "--agents", "random", "--tasks", "setup_A", "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "benchmark.csv, line 3: invalid literal for int() with base 10: 'one'" in capsys.readouterr().err


@pytest.mark.parametrize("content", [b"", b"agent,task,se", ",".join(benchmark.FIELDS).encode() + b"\r\n"])
def test_an_empty_csv_is_a_new_one(tmp_path, content):
    path = tmp_path / "benchmark.csv"
    path.write_bytes(content)
    recorder = _Recorder()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        benchmark.run_cells(_cells(2), benchmark.BenchmarkConfig.quick(), path, recorder, progress=False)
    torn_header = content == b"agent,task,se"  # killed while writing the header: dropped like any torn row
    assert [("incomplete last row" in str(w.message)) for w in caught] == ([True] if torn_header else [])
    assert recorder.cells == _cells(2) and len(benchmark.read_rows(path)) == 2


def test_duplicate_cells_are_counted_once_with_a_warning(tmp_path):
    path, whole = _finished(tmp_path)
    lines = whole.splitlines(keepends=True)
    path.write_bytes(whole + lines[2])  # seed 1 again, as two runs on one folder used to write it
    with pytest.warns(
        ResultsWarning, match=r"1 duplicate cells.*\('random', 'setup_A', \d\) on line 5 \(kept line 3\)"
    ):
        rows = benchmark.read_rows(path)
    assert sorted(r["seed"] for r in rows) == [0, 1, 2]
    with pytest.warns(ResultsWarning, match="duplicate rows of cells"):
        benchmark.write_report([*rows, rows[1]], tmp_path, benchmark.BenchmarkConfig.quick(), "cmd")
    assert "| random | 3 |" in (tmp_path / "benchmark.md").read_text()


def test_repeated_tasks_and_agents_run_once(tmp_path):
    args = ["--quick", "--seeds", "1", "--agents", "heuristic,heuristic", "--tasks", "setup_A,setup_A"]
    assert benchmark.main([*args, "--workers", "1", "--out", str(tmp_path), "--no-progress"]) == 0
    assert _data_rows(tmp_path / "benchmark.csv") == 1


def _data_rows(path) -> int:
    return len(path.read_text().splitlines()) - 1


def test_quick_runs_have_their_own_folder_and_never_mix_with_other_budgets(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    tiny = ["--agents", "heuristic", "--tasks", "setup_A", "--seeds", "1", "--workers", "1", "--no-progress"]
    assert benchmark.main(["--quick", *tiny]) == 0
    assert _data_rows(tmp_path / "runs" / "benchmark-quick" / "benchmark.csv") == 1
    assert not (tmp_path / "results").exists()

    monkeypatch.setattr(benchmark.WorkerPool, "submit", _no_work)
    with pytest.raises(SystemExit) as exit_info:  # full budgets onto the quick results
        benchmark.main([*tiny, "--out", "runs/benchmark-quick"])
    assert exit_info.value.code == 2
    assert "holds results of another configuration (setup_steps=300 there, 40000 here" in capsys.readouterr().err

    full = tmp_path / "full"  # results from before the configuration was saved: their rows' budgets decide
    full.mkdir()
    _write_csv(full / "benchmark.csv", [_row("heuristic", "setup_A", 0, budget_steps=40_000)])
    with pytest.raises(SystemExit):
        benchmark.main(["--quick", *tiny, "--out", str(full)])
    assert "setup_A budget_steps=40000 there, 300 here" in capsys.readouterr().err
    assert _data_rows(full / "benchmark.csv") == 1 and not (full / "benchmark.md").exists()


def _no_work(*args, **kwargs):
    raise AssertionError("a job was submitted although the arguments were refused")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--workers", "0"], "--workers: 0 is out of range (allowed: >= 1)"),
        (["--seeds", "0"], "--seeds: 0 is out of range (allowed: [1, 100])"),
        (["--seeds", "101"], "--seeds: 101 is out of range (allowed: [1, 100])"),
        (["--tasks", "setup_A,setup_E"], "--tasks: 'setup_A,setup_E': 'setup_E' not allowed"),
        (["--agents", ""], "--agents: '': '' not allowed"),
        (["--out", "{file}/sub"], "--out={file}/sub: {file} is a file, so {file}/sub cannot be a folder"),
        (["--out", "{file}"], "--out={file}: {file} exists and is not a folder"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(tmp_path, monkeypatch, capsys, args, message):
    (tmp_path / "file").write_text("")
    monkeypatch.setattr(benchmark.WorkerPool, "submit", _no_work)
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    with pytest.raises(SystemExit) as exit_info:
        benchmark.main(["--quick", *[a.format(file=tmp_path / "file") for a in args]])
    assert exit_info.value.code == 2 and time.perf_counter() - start < 1.0
    assert message.format(file=tmp_path / "file") in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--eval-episodes", "0"], "--eval-episodes: 0 is out of range (allowed: [1, 1000])"),
        (["--baseline-episodes", "0"], "--baseline-episodes: 0 is out of range (allowed: [1, 100000])"),
        (["--baseline-episodes", "-3"], "--baseline-episodes: -3 is out of range (allowed: [1, 100000])"),
        (["--workers", "0"], "--workers: 0 is out of range (allowed: >= 1)"),
        (["--runs", "0"], "--runs: 0 is out of range (allowed: [1, 18000])"),
        (["--episodes", "0"], "--episodes: 0 is out of range (allowed: [1, 100000])"),
        (["--out", "{file}/res"], "--out={file}/res: {file} is a file"),
        (["--runs-dir", "{file}/runs"], "--runs-dir={file}/runs: {file} is a file"),
    ],
)
def test_bad_paper_arguments_are_refused_before_any_run(tmp_path, monkeypatch, capsys, args, message):
    from mjlumen.experiments import paper

    (tmp_path / "file").write_text("")
    monkeypatch.setattr(paper, "run_protocol", _no_work)
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    with pytest.raises(SystemExit) as exit_info:
        paper.main([*[a.format(file=tmp_path / "file") for a in args]])
    assert exit_info.value.code == 2 and time.perf_counter() - start < 1.0
    assert message.format(file=tmp_path / "file") in capsys.readouterr().err


def test_out_under_a_file_fails_in_a_subprocess_without_a_traceback(tmp_path):
    (tmp_path / "file").write_text("")
    for module in ("train.benchmark", "train.paper"):
        result = subprocess.run(
            [sys.executable, "-m", module, "--out", str(tmp_path / "file" / "out")],
            cwd=Path(__file__).resolve().parents[1],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 2 and "is a file" in result.stderr and "Traceback" not in result.stderr


def test_env_version_picks_the_envs_and_never_mixes_with_the_other(tmp_path, monkeypatch, capsys):
    assert benchmark.task_env_id("generalisation") == "mjlumen/Bifurcation-v0"
    assert benchmark.task_env_id("generalisation", "v1") == "mjlumen/Bifurcation-v1"
    assert benchmark.task_env_id("setup_C", "v1") == "mjlumen/Bifurcation-C-v1"
    with pytest.raises(ValueError, match="version='v2'"):
        benchmark.task_env_id("setup_A", "v2")
    with pytest.raises(ValueError, match="env_version='v9'"):
        benchmark.BenchmarkConfig(env_version="v9")
    assert benchmark.BenchmarkConfig().env_version == "v0"  # the default stays v0

    # a v1 cell evaluates on the v1 env: the heuristic still succeeds, and the folder records v1
    tiny = ["--quick", "--agents", "heuristic,dqn", "--tasks", "setup_A", "--seeds", "1", "--workers", "1"]
    out = tmp_path / "v1"
    assert benchmark.main([*tiny, "--env-version", "v1", "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "benchmark_config.json").read_text())["env_version"] == "v1"
    rows = {r["agent"]: r for r in benchmark.read_rows(out / "benchmark.csv")}
    assert rows["heuristic"]["success_rate"] == 1.0 and set(rows) == {"heuristic", "dqn"}
    assert '"env_version": "v1"' in (out / "benchmark.md").read_text()
    monkeypatch.setattr(benchmark.WorkerPool, "submit", _no_work)
    with pytest.raises(SystemExit):
        benchmark.main([*tiny, "--out", str(out), "--no-progress"])  # v0 onto v1 rows
    assert "env_version='v1' there, 'v0' here" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        benchmark.main([*tiny, "--env-version", "v2", "--out", str(out)])
    assert "--env-version: invalid choice: 'v2'" in capsys.readouterr().err

    # a configuration file from before env_version existed holds v0 rows: v0 may extend them, v1 may not
    old = tmp_path / "old"
    old.mkdir()
    _write_csv(old / "benchmark.csv", [_row("heuristic", "setup_A", 0, budget_steps=300)])
    saved = {k: v for k, v in dataclasses.asdict(benchmark.BenchmarkConfig.quick()).items() if k != "seeds"}
    del saved["env_version"]
    (old / "benchmark_config.json").write_text(json.dumps(saved))
    old_rows = benchmark.read_rows(old / "benchmark.csv")
    benchmark.check_config(old / "benchmark.csv", old_rows, benchmark.BenchmarkConfig.quick())
    with pytest.raises(benchmark.ResultsError, match="env_version='v0' there, 'v1' here"):
        benchmark.check_config(
            old / "benchmark.csv",
            old_rows,
            dataclasses.replace(benchmark.BenchmarkConfig.quick(), env_version="v1"),
        )


# --- the airway-tree tasks ---------------------------------------------------------------------------------


def test_tree_tasks_write_their_cells_and_the_transfer_rows_before_their_cell(tmp_path):
    path = tmp_path / "benchmark.csv"
    config = benchmark.BenchmarkConfig.quick()
    cells = [("heuristic", "tree_depth2", 0), ("random", "tree_generalisation", 0)]
    assert benchmark.run_cells(cells, config, path, _Serial(), progress=False) == []
    rows = benchmark.read_rows(path)
    assert [(r["agent"], r["task"]) for r in rows] == [
        ("heuristic", "tree_depth2"),
        ("random", "tree_heldout6"),
        ("random", "tree_heldout8"),
        ("random", "tree_generalisation"),  # last: a kill before it leaves the whole cell to run again
    ]
    assert all(r["budget_steps"] == config.tree_steps for r in rows)
    assert rows[0]["success_rate"] == 1.0  # the heuristic reaches the fixed depth-2 tree
    assert json.loads(rows[1]["curve"]) == [[config.tree_steps, rows[1]["success_rate"]]]
    again = _Recorder()
    assert benchmark.run_cells(cells, config, path, again, progress=False) == [] and again.cells == []
    benchmark.write_report(rows, tmp_path, config, "cmd")
    text = (tmp_path / "benchmark.md").read_text()
    assert "## fixed tree, depth 2" in text and "held-out depth-8 trees" in text and "per-setup" not in text


class _Serial:
    """An executor that runs each job here and now."""

    def submit(self, fn, job):
        future = Future()
        future.set_result(fn(job))
        return future


@pytest.mark.parametrize("depth", [4, 8])
def test_held_out_trees_are_trees_the_env_would_draw(depth):
    import gymnasium as gym

    from mjlumen.tree import generate
    from mjlumen.tree_task import drawable

    task = gym.make("mjlumen/Tree-v0", depth=depth).unwrapped.task  # depth 8: from the parked scope's airway
    trees = benchmark.heldout_trees(12, task.depth, task.start_generation, task.robot)
    assert len({t.seed for t in trees}) == 12 and min(t.seed for t in trees) >= benchmark.HELDOUT_TREE_SEED
    assert all((t.depth, t.start_generation) == (task.depth, task.start_generation) for t in trees)
    assert all(drawable(generate(t), task.robot) for t in trees)
    skipped = sorted(set(range(trees[0].seed, trees[-1].seed + 1)) - {t.seed for t in trees})
    assert all(not drawable(generate(dataclasses.replace(trees[0], seed=s)), task.robot) for s in skipped)
    assert benchmark.heldout_trees(12, task.depth, task.start_generation, task.robot) == trees  # every time
    env = gym.make("mjlumen/Tree-v0", depth=depth)
    env.reset(seed=0, options={"tree": trees[0]})  # the env takes them (its catheter is long enough)


def test_tree_tasks_are_opt_in_and_transfer_rows_are_not_tasks(tmp_path, capsys):
    assert set(benchmark.TREE_TASKS).isdisjoint(benchmark.BIFURCATION_TASKS)
    assert benchmark.task_env_id("tree_depth6") == "mjlumen/Tree-Depth6-v0"
    assert benchmark.task_env_id("tree_generalisation", "v1") == "mjlumen/Tree-v1"
    with pytest.raises(SystemExit) as exit_info:
        benchmark.main(["--quick", "--tasks", "tree_heldout6", "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and "tree_heldout6" in capsys.readouterr().err


def test_a_folder_of_earlier_runs_takes_rows_of_the_new_settings(tmp_path):
    path = tmp_path / "benchmark.csv"
    config = benchmark.BenchmarkConfig.quick()
    benchmark.run_cells(_cells(1), config, path, _Recorder(), progress=False)
    saved = json.loads((tmp_path / "benchmark_config.json").read_text())
    for key in ("env_version", "tree_steps", "heldout_trees"):  # as written before those settings existed
        saved.pop(key)
    (tmp_path / "benchmark_config.json").write_text(json.dumps(saved))
    defaults = dataclasses.replace(config, tree_steps=100_000, heldout_trees=100)
    assert benchmark.run_cells(_cells(2), defaults, path, _Recorder(), progress=False) == []
    with pytest.raises(benchmark.ResultsError, match="tree_steps=100000 there, 300 here"):
        benchmark.run_cells(_cells(3), config, path, _Recorder(), progress=False)


def test_report_only_runs_nothing_and_lists_the_cells_not_run(tmp_path, monkeypatch, capsys):
    tiny = ["--quick", "--agents", "heuristic", "--tasks", "setup_A", "--seeds", "1", "--workers", "1"]
    assert benchmark.main([*tiny, "--out", str(tmp_path), "--no-progress"]) == 0
    monkeypatch.setattr(benchmark.WorkerPool, "submit", _no_work)  # a cell run would fail the test
    (tmp_path / "benchmark.md").unlink()
    more = ["--quick", "--agents", "heuristic,random", "--tasks", "setup_A", "--seeds", "2", "--out", str(tmp_path)]
    assert benchmark.main([*more, "--report-only"]) == 0
    report = (tmp_path / "benchmark.md").read_text()
    # the report names the command that runs (and resumes) the cells, without --report-only
    first = report.splitlines()[0]
    assert "--report-only" not in first and "--agents heuristic,random" in first and "| heuristic | 1 |" in report
    assert "**Not run yet: 3 of the asked cells**" in report
    assert "- heuristic, setup_A: seeds 1" in report and "- random, setup_A: seeds 0, 1" in report
    assert _data_rows(tmp_path / "benchmark.csv") == 1
    with pytest.raises(SystemExit) as exit_info:  # nothing to report
        benchmark.main([*more, "--out", str(tmp_path / "empty"), "--report-only"])
    assert exit_info.value.code == 2 and "no rows to report" in capsys.readouterr().err
