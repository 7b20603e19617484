"""Packaging: the files a wheel must carry, Gymnasium's ``module:id`` form, and (slow) a wheel installed into a
fresh venv and run from outside the source tree."""

from __future__ import annotations

import os
import subprocess
import sys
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
    assert not (ROOT / "train" / "hyperparams").exists(), "a second copy would drift from the packaged one"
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
