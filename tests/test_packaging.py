"""Packaging: the files a wheel must carry, Gymnasium's ``module:id`` form, and (slow) a wheel installed into a
fresh venv and run from outside the source tree."""

from __future__ import annotations

import csv
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from fnmatch import fnmatch
from pathlib import Path

import pytest

import mjlumen

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = Path(mjlumen.__file__).resolve().parent


def test_hyperparameters_are_package_data_with_one_copy():
    pytest.importorskip("yaml")
    tomllib = pytest.importorskip("tomllib")
    from mjlumen.experiments import deep

    folder = Path(str(deep.HYPERPARAMS))
    assert folder.is_relative_to(PACKAGE) and {"dqn.yml", "ppo.yml"} <= {p.name for p in folder.iterdir()}
    # train/hyperparams (the path issue 12 names) is a link to the packaged folder: a second copy would drift
    link = ROOT / "train" / "hyperparams"
    assert link.is_symlink() and link.resolve() == folder.resolve(), "train/hyperparams must link, not copy"
    # Every data file inside the package is matched by a package-data glob, so the wheel carries it.
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["mjlumen"]
    data = [p.relative_to(PACKAGE) for p in PACKAGE.rglob("*") if p.is_file() and p.suffix not in (".py", ".pyc")]
    assert data and all(any(fnmatch(str(d), g) for g in globs) for d in data), (data, globs)


def test_gym_make_with_the_module_prefix_needs_no_import(tmp_path):
    """``gym.make("mjlumen:mjlumen/Bifurcation-A-v0")`` imports mjlumen itself (Gymnasium has no plugin hook)."""
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'mjlumen' not in sys.modules\n"
        "env = gym.make('mjlumen:mjlumen/Bifurcation-A-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "assert env.observation_space.contains(obs) and 'mjlumen' in sys.modules\n"
        "print(env.spec.id)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env()
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "mjlumen/Bifurcation-A-v0"


def _env(**extra: str) -> dict[str, str]:
    return {**os.environ, "MUJOCO_GL": "egl", **extra}


def _torch_spec() -> str:
    """The Makefile's TORCH_SPEC (a local CPU wheel here; a plain `torch` would pull several GB of CUDA)."""
    if "TORCH_SPEC" in os.environ:
        return os.environ["TORCH_SPEC"]
    match = re.search(r"^TORCH_SPEC \?= (.+)$", (ROOT / "Makefile").read_text(), re.MULTILINE)
    assert match, "the Makefile sets TORCH_SPEC"
    return match.group(1).strip()


def _check(args: list[str], cwd: Path, env: dict[str, str], timeout: float) -> str:
    result = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, f"{shlex.join(args)} exited {result.returncode}:\n{result.stderr[-3000:]}"
    return result.stdout


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_runs_from_outside_the_source_tree(tmp_path):
    """Build the wheel from a clean copy of the sources, install it with the train extra into a new venv, and
    run the command where no source tree can be imported: help, a render and a quick tabular + DQN benchmark."""
    start = time.perf_counter()
    source = tmp_path / "source"  # a copy: no build/ or egg-info left behind here, no stale files taken in
    ignore = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", "runs", ".*_cache")
    shutil.copytree(ROOT, source, ignore=ignore)
    env = {k: v for k, v in _env().items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    _check(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"), str(source)],
        tmp_path,
        env,
        600,
    )
    (wheel,) = (tmp_path / "dist").glob("mjlumen-*.whl")
    venv = tmp_path / "venv"
    _check([sys.executable, "-m", "venv", str(venv)], tmp_path, env, 300)
    python, bin_dir = venv / "bin" / "python", venv / "bin"
    _check([str(python), "-m", "pip", "install", "-q", *shlex.split(_torch_spec())], tmp_path, env, 1200)
    _check([str(python), "-m", "pip", "install", "-q", f"{wheel}[train]"], tmp_path, env, 1200)
    installed = time.perf_counter() - start

    outside = tmp_path / "outside"
    outside.mkdir()
    env = {**env, "PATH": f"{bin_dir}{os.pathsep}{env['PATH']}"}
    where = _check([str(python), "-c", "import mjlumen; print(mjlumen.__file__)"], outside, env, 120)
    assert Path(where.strip()).is_relative_to(venv), where  # the wheel's copy, not the source tree
    mjlumen_command = str(bin_dir / "mjlumen")
    assert "render" in _check([mjlumen_command, "--help"], outside, env, 60)
    assert _check([mjlumen_command, "tabular", "--help"], outside, env, 60).startswith("usage: mjlumen tabular ")
    _check(
        [mjlumen_command, "render", "--out", "video/rollout.mp4", "--snapshots", "video/strip.png", "--size", "96"],
        outside,
        env,
        300,
    )
    assert (outside / "video" / "rollout.mp4").stat().st_size > 1000
    assert (outside / "video" / "strip.png").stat().st_size > 1000
    bench = ["bench", "--quick", "--agents", "tabular,dqn", "--tasks", "setup_A", "--seeds", "1", "--workers", "1"]
    _check([mjlumen_command, *bench, "--out", "bench", "--no-progress"], outside, env, 900)
    with open(outside / "bench" / "benchmark.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert {(r["agent"], r["task"]) for r in rows} == {("tabular", "setup_A"), ("dqn", "setup_A")}, rows
    print(f"wheel test: install {installed:.0f} s, total {time.perf_counter() - start:.0f} s")
