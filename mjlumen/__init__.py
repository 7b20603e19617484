"""mjlumen: autonomous navigation through endoluminal channels as a MuJoCo benchmark.

Importing mjlumen registers the Gymnasium environments ``mjlumen/Bifurcation-v0`` (a new random lumen
every reset) and ``mjlumen/Bifurcation-A-v0`` … ``-D-v0`` (the four fixed setups of :data:`SETUPS`), and the
same five as ``-v1`` (``observation_units="diameters"``: lengths observed in target diameters), and the
airway-tree envs ``mjlumen/Tree-v0``, ``mjlumen/Tree-Depth{2,4,6,8}-v0`` and their ``-v1`` (:data:`TREE_V1_KWARGS`).
The Bifurcation tasks for dm_control are :mod:`mjlumen.suite` (``mjlumen.suite.load("bifurcation",
"setup_a")``), imported on first use.
"""

import os
import warnings

# Headless rendering by default; MuJoCo reads MUJOCO_GL when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from mjlumen import _gl

# Before MuJoCo loads the backend: a missing libOSMesa would otherwise surface as PyOpenGL's AttributeError.
_gl.check_backend()

import gymnasium  # noqa: E402 (after the backend check)

from mjlumen.env import LumenEnv  # noqa: E402 (after the backend check)
from mjlumen.lumen import SETUPS, Lumen, LumenParams  # noqa: E402 (after the backend check)
from mjlumen.model import build_model  # noqa: E402 (after the backend check)
from mjlumen.observation import VERSION_UNITS  # noqa: E402 (after the backend check)
from mjlumen.robot import RobotParams  # noqa: E402 (after the backend check)

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 150
"""Step limit of every registered id (the default path needs about 40 advances and a few bends)."""

VECTOR_ENTRY_POINT = "mjlumen.vector:LumenVectorEnv"
"""``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``: the batched env (imported
only then, so that importing mjlumen stays light)."""

# VERSION_UNITS: the ``observation_units`` of each version of the Bifurcation ids (v0: SI; v1: lengths in target
# diameters; the same physics, rewards, terminations and SI ``info``).

def env_ids(version: str) -> tuple[str, ...]:
    """The Bifurcation ids of ``version`` (a key of :data:`VERSION_UNITS`): the random lumen, then setups A–D."""
    if version not in VERSION_UNITS:
        raise ValueError(f"version={version!r}: must be one of {list(VERSION_UNITS)}")
    return (f"mjlumen/Bifurcation-{version}", *(f"mjlumen/Bifurcation-{name}-{version}" for name in sorted(SETUPS)))


ENV_IDS = tuple(env_id for version in VERSION_UNITS for env_id in env_ids(version))
"""Every registered id: the v0 ids, then the v1 ids."""

TREE_DEPTHS = (2, 4, 6, 8)
"""Depths of the fixed trees, each with its id ``mjlumen/Tree-Depth<d>-v0`` (:data:`mjlumen.tree_env.FIXED_TREES`)."""

TREE_VERSIONS = ("v0", "v1")
"""Versions of the tree ids: v0 the first release, v1 with :data:`TREE_V1_KWARGS`."""

TREE_V1_KWARGS = {"wall_force_weight": 1.0, "bifurcations_cap": 2}
"""What the v1 tree ids change (``TreeEnv`` Version history; results/study_deep_trees.md): a wall-force weight
[1/N] at which reaching the depth-8 goal is worth more than stopping short, and ``bifurcations_left`` observed as
0, 1, or 2 and more (the same reading at every depth)."""


def tree_env_ids(version: str) -> tuple[str, ...]:
    """The tree ids of ``version`` (one of :data:`TREE_VERSIONS`): the random trees, then the fixed trees."""
    if version not in TREE_VERSIONS:
        raise ValueError(f"version={version!r}: must be one of {list(TREE_VERSIONS)}")
    return (f"mjlumen/Tree-{version}", *(f"mjlumen/Tree-Depth{depth}-{version}" for depth in TREE_DEPTHS))


TREE_ENV_IDS = tree_env_ids("v0")
"""The airway-tree envs (:class:`mjlumen.tree_env.TreeEnv`) of v0: a new random tree every reset, and the fixed
trees (the ids the pinned ``tree`` traj digest covers)."""

TREE_V1_ENV_IDS = tree_env_ids("v1")
"""The same trees with :data:`TREE_V1_KWARGS`."""

ALL_ENV_IDS = (*ENV_IDS, *TREE_ENV_IDS, *TREE_V1_ENV_IDS)
"""Every registered id: the Bifurcation ids, then the tree ids (v0, then v1)."""


def _register() -> None:
    for version, units in VERSION_UNITS.items():
        for env_id, lumen in zip(env_ids(version), (None, *sorted(SETUPS)), strict=True):
            kwargs = {"lumen": lumen} if version == "v0" else {"lumen": lumen, "observation_units": units}
            gymnasium.register(
                id=env_id,
                entry_point="mjlumen.env:LumenEnv",
                vector_entry_point=VECTOR_ENTRY_POINT,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs=kwargs,
            )
    # The tree envs truncate themselves (the limit scales with the path length): no max_episode_steps.
    from mjlumen.tree_env import FIXED_TREES

    for version in TREE_VERSIONS:
        extra = TREE_V1_KWARGS if version == "v1" else {}
        trees = (None, *(FIXED_TREES[depth] for depth in TREE_DEPTHS))
        for env_id, tree in zip(tree_env_ids(version), trees, strict=True):
            gymnasium.register(id=env_id, entry_point="mjlumen.tree_env:TreeEnv", kwargs={"tree": tree, **extra})


if "mjlumen/Bifurcation-v0" not in gymnasium.registry:
    _register()

# Gymnasium calls every id with a higher version registered "out of date". The v0 ids are not: they are the
# benchmark's default and keep their behaviour (Bifurcation v1 differs only in the observation's units, Tree v1 in
# TREE_V1_KWARGS).
warnings.filterwarnings(
    "ignore", message=r".*environment mjlumen/(Bifurcation|Tree)-\S*v0 is out of date", category=DeprecationWarning
)


def __getattr__(name: str) -> object:
    """``mjlumen.suite`` (the dm_control suite) on first use: importing mjlumen does not import dm_control."""
    if name == "suite":
        import importlib

        return importlib.import_module("mjlumen.suite")
    raise AttributeError(f"module 'mjlumen' has no attribute {name!r}")

__all__ = [
    "ALL_ENV_IDS",
    "ENV_IDS",
    "SETUPS",
    "TREE_ENV_IDS",
    "TREE_V1_ENV_IDS",
    "TREE_V1_KWARGS",
    "TREE_VERSIONS",
    "VERSION_UNITS",
    "Lumen",
    "LumenEnv",
    "LumenParams",
    "RobotParams",
    "__version__",
    "build_model",
    "env_ids",
    "tree_env_ids",
]
