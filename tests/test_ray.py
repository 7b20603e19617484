"""The ``ray`` backend: the same rows as the process pool, a failing task reported and left out, Ctrl-C and
resume, the GPU share of the deep cells, the runtime environment of a cluster, and no ``import ray`` otherwise.

Starting Ray takes seconds: the default run keeps to a few Ray starts (about a minute in all on a loaded
machine); the whole quick benchmark compared cell by cell and the runtime-environment check are slow tests.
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
pytest.importorskip("ray", reason="the cluster extra is not installed")
if not sys.platform.startswith("linux"):
    pytest.skip("the process checks read /proc", allow_module_level=True)

import ray

from mjlumen.experiments import benchmark, paper
from mjlumen.experiments.backend import RayOptions, RemoteTraceback, default_runtime_env, make_executor
from mjlumen.experiments.benchmark.command import cell_resources
from tests.test_long_runs import LONG_BENCHMARK, PROMPT_S, _data_lines, _start, _wait_until

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["--quick", "--workers", "2", "--no-progress"]
# Tabular and both deep agents on one setup (the whole quick benchmark, 50 cells, is a slow test).
SUBSET = ["--agents", "tabular,dqn,ppo", "--tasks", "setup_B", "--seeds", "1"]


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray for the in-process tests (a pretend GPU, to see the deep cells' share of it)."""
    ray.init(num_cpus=2, num_gpus=1, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _live_session_members(session: int) -> list[int]:
    """Pids of the running processes of session ``session``: the driver, a local Ray's GCS, raylet and agents
    (its process group) and Ray's workers (each in a process group of its own)."""
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rpartition(")")[2].split()
            except OSError:
                continue  # ended meanwhile
            if int(fields[3]) == session and fields[0] != "Z":
                members.append(int(entry.name))
    return members


def _running_ray_benchmark(tmp_path: Path) -> tuple[subprocess.Popen, list[str], Path]:
    """A long benchmark on a local Ray (its own session) that has written its first row."""
    args = [*LONG_BENCHMARK, "--backend", "ray", "--out", str(tmp_path)]
    process = _start("train.benchmark", args)
    csv_path = tmp_path / "benchmark.csv"
    _wait_until(lambda: _data_lines(csv_path) >= 1 or process.poll() is not None, 120, "the first row")
    assert process.poll() is None, process.communicate()
    return process, args, csv_path


def _deterministic(csv_path: Path) -> list[str]:
    """The rows but their wall-clock, in cell order, by repr (a cell without success has NaN steps)."""
    rows = sorted(benchmark.read_rows(csv_path), key=benchmark.cell_of)
    return [repr({k: v for k, v in row.items() if k != "wall_clock_s"}) for row in rows]


def _ray_benchmark(out: Path, args: list[str]) -> None:
    """``python -m train.benchmark --backend ray`` in a subprocess: it starts (and stops) its own local Ray."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONPATH": str(ROOT)}
    env.pop("RAY_ADDRESS", None)
    command = [sys.executable, "-m", "train.benchmark", *args, "--backend", "ray", "--out", str(out)]
    result = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Traceback" not in result.stderr, result.stderr


def _same_rows_as_the_pool(tmp_path: Path, args: list[str]) -> None:
    assert benchmark.main([*args, "--out", str(tmp_path / "pool")]) == 0
    _ray_benchmark(tmp_path / "ray", args)
    pool = _deterministic(tmp_path / "pool" / "benchmark.csv")
    on_ray = _deterministic(tmp_path / "ray" / "benchmark.csv")
    assert len(pool) == len(on_ray) > 0
    assert on_ray == pool


def test_a_local_ray_gives_the_pools_rows_every_agent_included(tmp_path):
    """Seeds fixed, every column but the wall-clock equal, DQN and PPO too: a cell depends on its seed only."""
    _same_rows_as_the_pool(tmp_path, [*QUICK, *SUBSET])


@pytest.mark.slow
def test_the_whole_quick_benchmark_on_ray_gives_the_pools_rows(tmp_path):
    _same_rows_as_the_pool(tmp_path, QUICK)


def test_a_task_that_raises_is_reported_left_out_and_retried(tmp_path, local_ray, capsys):
    path = tmp_path / "benchmark.csv"
    config = benchmark.BenchmarkConfig.quick()
    cells = [("heuristic", "setup_A", 0), ("no-such-agent", "setup_A", 0), ("heuristic", "setup_A", 1)]
    with make_executor("ray", 2) as executor:
        failures = benchmark.run_cells(cells, config, path, executor, progress=False)
        error = executor.submit(benchmark.run_cell, "no-such-agent", "setup_A", 0, config).exception()
    assert failures == [(cells[1], f"ValueError: agent='no-such-agent': must be one of {benchmark.AGENTS}")]
    err = capsys.readouterr().err
    assert "cell ('no-such-agent', 'setup_A', 0) failed: ValueError: agent=" in err and "ray::" not in err, err
    # the job's own exception, with the worker's traceback as its cause, as the process pool gives it
    assert type(error) is ValueError and isinstance(error.__cause__, RemoteTraceback)
    assert "run_cell" in str(error.__cause__)
    assert sorted(benchmark.cell_of(r) for r in benchmark.read_rows(path)) == [cells[0], cells[2]]
    before = path.read_bytes()
    with make_executor("ray", 2) as executor:  # the next run retries the failed cell only: no duplicate rows
        assert benchmark.run_cells(cells, config, path, executor, progress=False) == failures
    assert path.read_bytes() == before


def test_the_deep_cells_ask_ray_for_their_gpu_share(local_ray):
    assert cell_resources(0.5)(("ppo", "setup_A", 0, None)) == {"num_gpus": 0.5}
    assert cell_resources(0.5)(("tabular", "setup_A", 0, None)) == {}
    assert cell_resources(0.0)(("dqn", "setup_A", 0, None)) == {}
    # a lambda travels by value: a task's own view of the GPUs Ray gave it
    gpu_ids = lambda job: __import__("ray").get_gpu_ids()  # noqa: E731
    with make_executor("ray", 2, ray=RayOptions(resources=cell_resources(0.5))) as executor:
        deep, tabular = (executor.submit(gpu_ids, (agent, "setup_A", 0, None)) for agent in ("dqn", "tabular"))
        assert len(deep.result(timeout=60)) == 1 and tabular.result(timeout=60) == []


def test_ctrl_c_stops_a_ray_benchmark_at_once_and_the_same_command_resumes(tmp_path):
    process, args, csv_path = _running_ray_benchmark(tmp_path)
    try:
        start = time.monotonic()
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        elapsed = time.monotonic() - start
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert elapsed < PROMPT_S and process.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    resume = [line for line in stderr.splitlines() if "to resume, run again:" in line]
    assert len(resume) == 1 and f"python -m train.benchmark {' '.join(args)}" in resume[0], stderr
    kept = benchmark.read_rows(csv_path)  # every row whole
    assert 1 <= len(kept) < 500 and f"{len(kept)} of 500 cells are done" in resume[0]
    _wait_until(lambda: not _live_session_members(process.pid), 15, "the local Ray's end")  # its workers too

    # resumed on fewer seeds, to keep it short: the kept rows stay as they are, the new cells are added once
    before, seeds = csv_path.read_bytes(), max(r["seed"] for r in kept) + 2
    tasks = ",".join(sorted({r["task"] for r in kept}))
    resumed = ["--quick", "--agents", "tabular", "--seeds", str(seeds), "--tasks", tasks, "--workers", "2"]
    assert benchmark.main([*resumed, "--no-progress", "--backend", "ray", "--out", str(tmp_path)]) == 0
    assert csv_path.read_bytes().startswith(before)
    cells = [benchmark.cell_of(r) for r in benchmark.read_rows(csv_path)]
    assert len(cells) == len(set(cells)) and {benchmark.cell_of(r) for r in kept} <= set(cells)
    assert {("tabular", t, s) for t in tasks.split(",") for s in range(seeds)} <= set(cells)


@pytest.mark.slow
def test_a_second_ctrl_c_exits_at_once_and_takes_the_local_ray_with_it(tmp_path):
    process, _, _ = _running_ray_benchmark(tmp_path)
    try:
        start = time.monotonic()
        os.killpg(process.pid, signal.SIGINT)
        time.sleep(0.02)  # the second one lands during the first one's clean-up (or just after it)
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert time.monotonic() - start < PROMPT_S and process.returncode in (130, -signal.SIGINT), stderr
    assert "Traceback" not in stderr, stderr
    _wait_until(lambda: not _live_session_members(process.pid), 15, "the local Ray's end")


def test_the_paper_protocol_on_ray_writes_the_run_folders_in_the_driver(tmp_path, local_ray):
    out, runs_dir = tmp_path / "res", tmp_path / "runs"
    args = ["--runs", "4", "--episodes", "10", "--eval-episodes", "2", "--baseline-episodes", "2", "--no-progress"]
    assert paper.main([*args, "--backend", "ray", "--out", str(out), "--runs-dir", str(runs_dir)]) == 0
    assert "as Ray tasks on the Ray cluster of 2 CPUs" in (out / "paper.md").read_text()
    assert sorted(p.name for p in runs_dir.iterdir()) == ["run_00_A", "run_01_B", "run_02_C", "run_03_D"]
    names = {"config.json", "eval.json", "learning_curve.png", "metrics.csv", "qtable.npz"}
    assert {p.name for p in (runs_dir / "run_02_C").iterdir()} == names
    serial = tmp_path / "serial"
    assert paper.main([*args, "--backend", "serial", "--out", str(serial), "--runs-dir", str(tmp_path / "s")]) == 0
    assert _csv(out / "paper.csv") == _csv(serial / "paper.csv")  # the same runs, wall-clock aside
    assert (out / "paper_baselines.csv").read_text() == (serial / "paper_baselines.csv").read_text()


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as file:
        return [{k: v for k, v in row.items() if k != "wall_clock_s"} for row in csv.DictReader(file)]


@pytest.mark.parametrize(
    ("main", "args", "message"),
    [
        (benchmark.main, ["--address", "auto"], "--address=auto: only with --backend ray (this run: --backend process"),
        (paper.main, ["--address", "auto", "--backend", "serial"], "--address=auto: only with --backend ray"),
        (benchmark.main, ["--ray-gpus-per-deep-cell", "0.5"], "--ray-gpus-per-deep-cell=0.5: only with --backend ray"),
        (benchmark.main, ["--backend", "ray", "--ray-gpus-per-deep-cell", "1.5"], "a fraction below 1 or a whole"),
        (benchmark.main, ["--backend", "ray", "--ray-gpus-per-deep-cell", "-1"], "-1 is out of range"),
        (paper.main, ["--backend", "ray", "--ray-runtime-env", "[1]"], "'[1]' is not a JSON object"),
        (benchmark.main, ["--backend", "ray", "--ray-runtime-env", "{"], "'{' is not JSON"),
        (benchmark.main, ["--backend", "cluster"], "invalid choice: 'cluster'"),
    ],
)
def test_bad_ray_options_are_refused_before_any_work(tmp_path, capsys, main, args, message):
    start = time.perf_counter()
    with pytest.raises(SystemExit) as exit_info:
        main([*args, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2 and time.perf_counter() - start < 1.0
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_default_runtime_env_ships_the_package_to_a_cluster_only(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert default_runtime_env(None) is None  # a local Ray's workers run this venv
    package = Path(benchmark.__file__).resolve().parents[2]
    assert (package / "__init__.py").exists()
    assert default_runtime_env("auto")["py_modules"] == [str(package)]
    monkeypatch.setenv("RAY_ADDRESS", "10.0.0.1:6379")
    assert default_runtime_env(None)["py_modules"] == [str(package)]


@pytest.mark.slow
def test_the_cluster_runtime_env_runs_a_cell_from_the_shipped_package(tmp_path):
    """A local Ray with the runtime env a joined cluster gets: the workers import the uploaded copy of the
    package (not the venv's), its assets and hyperparameters included, and a cell runs from it."""
    script = """
import mjlumen
from mjlumen.experiments.backend import RayExecutor, RayOptions, default_runtime_env
from mjlumen.experiments.benchmark import BenchmarkConfig, run_cell
options = RayOptions(runtime_env=default_runtime_env("auto"))
with RayExecutor(2, options) as executor:
    where = executor.submit(lambda job: __import__("mjlumen").__file__, None).result(timeout=120)
    row = executor.submit(run_cell, "ppo", "setup_A", 0, BenchmarkConfig.quick()).result(timeout=300)
print(where)
print(mjlumen.__file__)
print(row["success_rate"])
"""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    env.pop("RAY_ADDRESS", None)
    result = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, result.stdout + result.stderr
    remote, local, success = result.stdout.split()[-3:]
    assert "runtime_resources" in remote and remote != local, (remote, local)
    assert 0.0 <= float(success) <= 1.0


def test_ray_is_imported_only_when_its_backend_is_chosen():
    script = """
import sys
import mjlumen.cli, mjlumen.experiments.benchmark, mjlumen.experiments.paper
from mjlumen.experiments.backend import make_executor
with make_executor("serial", 1), make_executor("process", 1):
    pass
assert "ray" not in sys.modules, "ray imported"
make_executor("ray", 1)  # constructed, not entered: still no Ray
assert "ray" not in sys.modules, "ray imported by make_executor"
"""
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.slow
def test_a_deep_cell_does_not_depend_on_what_its_worker_ran_before():
    """A PPO cell of 6,000 env steps alone in a fresh process, and after a DQN cell in the same process (as a
    pool or Ray worker runs them): the same row, wall-clock aside."""
    script = """
import json, sys
from mjlumen.experiments.benchmark import BenchmarkConfig, run_cell
config = BenchmarkConfig(seeds=1, setup_steps=6000, checkpoints=2, checkpoint_episodes=2, eval_episodes=5)
if sys.argv[1] == "after":
    run_cell("dqn", "setup_A", 3, config)
row = run_cell("ppo", "setup_A", 0, config)
print(json.dumps({k: v for k, v in row.items() if k != "wall_clock_s"}))
"""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    rows = []
    for history in ("fresh", "after"):
        result = subprocess.run(
            [sys.executable, "-c", script, history], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
        )
        assert result.returncode == 0, result.stderr
        rows.append(result.stdout.splitlines()[-1])
    assert rows[0] == rows[1]
