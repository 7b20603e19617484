"""Long runs under real signals: Ctrl-C, a second Ctrl-C, SIGKILL of the driver, two runs on one folder.

The benchmark and the paper protocol run as real subprocesses in a session of their own, and the signals go
to the whole process group, as a terminal's Ctrl-C does. Time limits are generous (a shared machine): what
they tell apart is seconds (the fix) from the minutes the queued jobs would take.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="the train extra (make train-deps) is not installed")
if not sys.platform.startswith("linux"):
    pytest.skip("the process checks read /proc", allow_module_level=True)

from mjlumen.experiments import benchmark, paper
from mjlumen.experiments.store import FolderLocked, ResultsWarning, locked_folder

ROOT = Path(__file__).resolve().parents[1]
PROMPT_S = 10.0
"""After Ctrl-C the driver must be gone within this; the queued jobs below take well over a minute."""
# 500 tabular cells of about 0.3 s each: the first row lands in a second or two, the whole queue takes minutes.
LONG_BENCHMARK = ["--quick", "--agents", "tabular", "--seeds", "100", "--workers", "2", "--no-progress"]


def _live_group_members(group: int) -> list[int]:
    """Pids of the processes of process group ``group`` that are still running (zombies do not count)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rpartition(")")[2].split()
        except OSError:
            continue  # ended meanwhile
        state, pgrp = fields[0], int(fields[2])
        if pgrp == group and state != "Z":
            members.append(int(entry.name))
    return members


def _wait_until(condition, timeout: float, what: str) -> float:
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout:
            raise AssertionError(f"{what}: not within {timeout} s")
        time.sleep(0.05)
    return time.monotonic() - start


def _data_lines(path: Path) -> int:
    return max(0, path.read_text().count("\n") - 1) if path.exists() else 0


def _start(module: str, args: list[str]) -> subprocess.Popen:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", module, *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: the signals below reach the driver and its workers
    )


@pytest.fixture
def running_benchmark(tmp_path):
    """A long benchmark that has written its first row and has both workers running."""
    process = _start("train.benchmark", [*LONG_BENCHMARK, "--out", str(tmp_path)])
    csv_path = tmp_path / "benchmark.csv"
    try:
        _wait_until(lambda: _data_lines(csv_path) >= 1 or process.poll() is not None, 120, "the first row")
        assert process.poll() is None, process.communicate()
        _wait_until(lambda: len(_live_group_members(process.pid)) >= 3, 30, "the driver and two workers")
        yield process, csv_path
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def test_ctrl_c_stops_the_benchmark_at_once_keeps_the_rows_and_says_how_to_resume(running_benchmark):
    process, csv_path = running_benchmark
    rows_before = _data_lines(csv_path)
    start = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    elapsed = time.monotonic() - start
    assert elapsed < PROMPT_S, f"exited {elapsed:.1f} s after Ctrl-C"
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    resume = [line for line in stderr.splitlines() if "to resume, run again:" in line]
    assert len(resume) == 1 and f"python -m train.benchmark {' '.join(LONG_BENCHMARK)}" in resume[0], stderr
    rows = benchmark.read_rows(csv_path)  # every row whole: no warning, no error
    assert len(rows) >= rows_before >= 1 and f"{len(rows)} of 500 cells are done" in resume[0]
    _wait_until(lambda: not _live_group_members(process.pid), 15, "the workers' end")  # generous: a loaded machine
    # the next run resumes from exactly these rows (compared by repr: a cell without success has NaN steps)
    assert repr(benchmark.open_results(csv_path)) == repr(rows)


def test_ctrl_c_stops_the_serial_backend_too_and_keeps_its_rows(tmp_path):
    args = [*LONG_BENCHMARK, "--backend", "serial", "--out", str(tmp_path)]
    process = _start("train.benchmark", args)
    csv_path = tmp_path / "benchmark.csv"
    try:
        _wait_until(lambda: _data_lines(csv_path) >= 1 or process.poll() is not None, 120, "the first row")
        assert _live_group_members(process.pid) == [process.pid], "no worker processes: the cells run in the driver"
        start = time.monotonic()
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert time.monotonic() - start < PROMPT_S and process.returncode == 130, stderr
    assert "Traceback" not in stderr and "to resume, run again:" in stderr, stderr
    assert len(benchmark.read_rows(csv_path)) >= 1  # every row whole


def test_a_second_ctrl_c_exits_at_once(running_benchmark):
    process, _ = running_benchmark
    start = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)
    time.sleep(0.02)  # the second one lands during the first one's clean-up (or just after it)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert time.monotonic() - start < PROMPT_S
    assert process.returncode in (130, -signal.SIGINT), stderr
    assert "Traceback" not in stderr, stderr
    _wait_until(lambda: not _live_group_members(process.pid), 15, "the workers' end")  # generous: a loaded machine


def test_the_workers_die_with_a_killed_driver(running_benchmark):
    process, csv_path = running_benchmark
    os.kill(process.pid, signal.SIGKILL)  # the driver only: nothing tells the workers
    process.wait()
    took = _wait_until(lambda: not _live_group_members(process.pid), 10, "the orphaned workers' end")
    assert took < 10
    benchmark.open_results(csv_path)  # what the kill left is readable (a torn row would be cut)
    # The dead run's lock file does not block the next one. The kernel may release a dead process's flock a
    # moment after the process is gone (closing its files can be deferred), so allow a short wait.
    _wait_until(lambda: _lock_is_free(csv_path.parent), 5, "the dead run's lock released")


def _lock_is_free(folder: Path) -> bool:
    try:
        with locked_folder(folder, "benchmark"):
            return True
    except FolderLocked:
        return False


def test_a_second_run_on_the_same_folder_is_refused_at_once(running_benchmark, capsys):
    process, csv_path = running_benchmark
    start = time.monotonic()
    with pytest.raises(SystemExit) as exit_info:
        benchmark.main([*LONG_BENCHMARK, "--out", str(csv_path.parent)])
    assert exit_info.value.code == 2 and time.monotonic() - start < 1.0
    error = capsys.readouterr().err
    assert f"{csv_path.parent} is in use by another benchmark run (process {process.pid}" in error


def test_the_folder_lock_names_its_holder_and_is_removed_on_release(tmp_path):
    with locked_folder(tmp_path, "benchmark") as lock:
        assert lock.read_text().strip() == str(os.getpid())
        refused = pytest.raises(FolderLocked, match=f"in use by another benchmark run \\(process {os.getpid()}")
        with refused, locked_folder(tmp_path, "benchmark"):
            pass
        with locked_folder(tmp_path, "paper"):  # another tool's outputs in the same folder
            pass
    assert not lock.exists()
    with locked_folder(tmp_path, "benchmark"):  # free again
        pass


PAPER = ["--runs", "8", "--episodes", "40", "--eval-episodes", "2", "--baseline-episodes", "2", "--workers", "2"]


def test_the_paper_protocol_stops_at_ctrl_c_and_resumes(tmp_path):
    out, runs_dir = tmp_path / "res", tmp_path / "runs"
    args = [*PAPER, "--out", str(out), "--runs-dir", str(runs_dir), "--no-progress"]
    process = _start("train.paper", args)
    progress = out / paper.PROGRESS_FILE
    try:
        _wait_until(lambda: _data_lines(progress) >= 1 or process.poll() is not None, 120, "the first run")
        start = time.monotonic()
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert time.monotonic() - start < PROMPT_S and process.returncode == 130, stderr
    assert "Traceback" not in stderr and stderr.count("to resume, run again: python -m train.paper") == 1, stderr
    kept = _data_lines(progress)
    assert 1 <= kept < 8 + 8, "some jobs were kept, not all were done"
    _wait_until(lambda: not _live_group_members(process.pid), 15, "the workers' end")  # generous: a loaded machine

    assert paper.main(args) == 0  # the same command resumes
    text = (out / "paper.md").read_text()
    assert "| all | 8 |" in text and "came from an interrupted earlier one" in text
    assert {p.name for p in out.iterdir()} == {"paper.csv", "paper.md", "paper_curves.png", "paper_baselines.csv"}
    with open(out / "paper.csv", newline="") as file:
        assert [int(r["run"]) for r in csv.DictReader(file)] == list(range(8))


def _progress_lines(tmp_path, config: paper.PaperConfig) -> Path:
    """A progress file as an interrupted protocol leaves it: header and one finished baseline."""
    path = tmp_path / paper.PROGRESS_FILE
    paper._open_progress(path, config)
    baseline = {"setup": "A", "policy": "random", "episodes": 2, "success_rate": 0.5, "mean_steps_to_goal": 40.0}
    path.write_text(path.read_text() + paper.json.dumps({"baseline": baseline}) + "\n")
    return path


def test_the_paper_progress_file_drops_a_torn_line_and_refuses_damage_or_another_configuration(tmp_path):
    config = paper.PaperConfig(runs=2, episodes=3)
    path = _progress_lines(tmp_path, config)
    whole = path.read_text()
    path.write_text(whole + '{"run": {"run": 0, "setup": "A", "summ')  # killed while writing
    with pytest.warns(ResultsWarning, match="incomplete last line"):
        runs, baselines = paper._open_progress(path, config)
    assert runs == {} and list(baselines) == [("A", "random")] and path.read_text() == whole
    assert paper._open_progress(path, paper.PaperConfig(runs=9, episodes=3))[1]  # more runs extend it

    with pytest.raises(paper.ResultsError, match="another configuration"):
        paper._open_progress(path, paper.PaperConfig(runs=2, episodes=4))
    for damaged in (whole.replace('"baseline"', '"basel').encode(), whole.encode().replace(b"random", b"\xff\xfe")):
        path.write_bytes(damaged)
        with pytest.raises(paper.ResultsError, match="line 2: unreadable"):
            paper._open_progress(path, config)
        assert path.read_bytes() == damaged


def test_a_swallowed_ctrl_c_still_stops_the_run_at_the_next_job():
    """Python drops a KeyboardInterrupt raised inside a __del__ or a callback; the remembered Ctrl-C then
    stops the run before the next job (seen once: a serial run that went on after its Ctrl-C)."""
    from mjlumen.experiments.backend import as_finished, make_executor

    ran = []
    with make_executor("serial", 1) as executor:

        def job(i: int) -> int:
            ran.append(i)
            if i == 1:
                executor.interrupted += 1  # as the SIGINT handler does, its KeyboardInterrupt then lost
            return i

        with pytest.raises(KeyboardInterrupt):
            for _ in as_finished(executor, job, range(5)):
                pass
    assert ran == [0, 1]
