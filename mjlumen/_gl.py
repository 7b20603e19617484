"""Check the OpenGL backend named by ``MUJOCO_GL`` before MuJoCo is imported.

MuJoCo loads the backend's library when it is first imported. With ``MUJOCO_GL=osmesa`` (or ``egl``) and the
library missing, PyOpenGL then fails with ``AttributeError: 'NoneType' object has no attribute 'glGetError'``,
which names neither the variable nor the fix; an unknown value gives MuJoCo's terse RuntimeError. This module
only reads the environment and probes the library with ctypes, so it runs before ``import mujoco``.
"""

from __future__ import annotations

import ctypes
import os
import platform
from collections.abc import Callable, Mapping

BACKENDS = {
    "egl": "headless on a GPU or Mesa; needs libEGL, e.g. apt install libegl1; mjlumen's default",
    "osmesa": "headless software rendering; needs libOSMesa, e.g. apt install libosmesa6",
    "glfw": "a window system; needs a display",
}
"""MuJoCo's Linux backends (macOS: cgl, glfw; Windows: wgl, glfw)."""

_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa"}
_OFF = ("disable", "disabled", "off", "false", "0")  # MuJoCo then loads no backend at all
_ANY = ("", "enable", "enabled", "on", "true", "1", "glfw")  # accepted by MuJoCo on every platform
_PLATFORM = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}


class GLBackendError(ImportError):
    """``MUJOCO_GL`` names a backend that MuJoCo cannot load here."""


def _loadable(name: str) -> bool:
    """Whether ``lib<name>.so`` loads, trying the names PyOpenGL tries (unversioned, then .9 down to .0)."""
    for filename in (f"lib{name}.so", *(f"lib{name}.so.{i}" for i in range(9, -1, -1))):
        try:
            ctypes.CDLL(filename, mode=ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        return True
    return False


def _how_to_pick() -> str:
    listed = "; ".join(f"{name} ({text})" for name, text in BACKENDS.items())
    return (
        f"MuJoCo's rendering backends on Linux: {listed}. Pick one by setting MUJOCO_GL before Python starts, "
        "e.g. `MUJOCO_GL=egl mjlumen render ...`, or leave it unset for egl"
    )


def backend_problem(
    environ: Mapping[str, str] = os.environ,
    system: str | None = None,
    loadable: Callable[[str], bool] = _loadable,
) -> str | None:
    """Why MuJoCo cannot load the backend ``MUJOCO_GL`` names, or None if it can (or rendering is off)."""
    value = environ.get("MUJOCO_GL", "")
    backend = value.lower().strip()
    system = system or platform.system()
    if backend in _OFF:
        return None
    if backend not in (*_ANY, *_PLATFORM.get(system, ())):
        return f"MUJOCO_GL={value!r} is not a backend MuJoCo knows. {_how_to_pick()}"
    if system == "Linux" and backend in _LIBRARY and not loadable(_LIBRARY[backend]):
        return f"MUJOCO_GL={value!r} needs lib{_LIBRARY[backend]}, which is not installed. {_how_to_pick()}"
    return None


def check_backend() -> None:
    """Raise :class:`GLBackendError` if MuJoCo cannot load the backend ``MUJOCO_GL`` names."""
    problem = backend_problem()
    if problem is not None:
        raise GLBackendError(problem)
