"""The command lines: every bad argument refused before any work (exit 2, the option, its value and what is
allowed), help naming the command that was typed, the rendering backend checked before MuJoCo loads it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from mjlumen import _gl

ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str], **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, env={**os.environ, **env}, timeout=300
    )


# -- MUJOCO_GL -------------------------------------------------------------------------------------------
def test_backend_problems_name_the_variable_and_the_backends():
    missing = _gl.backend_problem({"MUJOCO_GL": "osmesa"}, system="Linux", loadable=lambda name: False)
    assert "MUJOCO_GL='osmesa' needs libOSMesa" in missing and "egl (" in missing and "glfw (" in missing
    assert "Pick one by setting MUJOCO_GL" in missing
    unknown = _gl.backend_problem({"MUJOCO_GL": "vulkan"}, system="Linux", loadable=lambda name: True)
    assert "MUJOCO_GL='vulkan' is not a backend" in unknown
    for fine in ("egl", "osmesa", "glfw", "off", ""):
        assert _gl.backend_problem({"MUJOCO_GL": fine}, system="Linux", loadable=lambda name: True) is None
    # Libraries are probed only where MuJoCo loads them (Linux); cgl is macOS's.
    assert _gl.backend_problem({"MUJOCO_GL": "cgl"}, system="Darwin", loadable=lambda name: False) is None
    assert _gl.backend_problem({"MUJOCO_GL": "cgl"}, system="Linux", loadable=lambda name: True) is not None


@pytest.mark.skipif(_gl._loadable("OSMesa"), reason="libOSMesa is installed here")
def test_osmesa_without_libosmesa_is_a_clear_error():
    result = _run(["-c", "import mjlumen"], MUJOCO_GL="osmesa")
    assert result.returncode != 0
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("mjlumen._gl.GLBackendError: MUJOCO_GL='osmesa' needs libOSMesa"), result.stderr
    assert "AttributeError" not in result.stderr
