"""The layers import one way: no module of mjlumen imports one of a layer above its own."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "mjlumen"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("validation", "_gl"),
    # geometry: lumen/ (the paper's lumen: params, geometry = the depth-1 tree, queries, setups), walls (its
    # capsules under its names), tree/ (the airway-tree package, the one arc, wall and capsule code of both)
    ("lumen", "walls", "tree"),
    ("robot", "contact", "model", "tree_model"),
    ("physics", "calibration"),
    ("observation", "task", "tree_observation", "tree_task"),
    ("rollout",),  # the one episode loop: duck typing only, it imports nothing of mjlumen (tests/test_imports.py)
    ("render",),  # its scene callback is imported by the front ends; its recorders run the rollout
    ("env", "suite", "vector", "sb3", "tree_env"),  # front ends: Gymnasium, dm_control, batched vector env, SB3, trees
    ("policies",),
    ("verification", "equilibrium"),
    ("agents",),
    ("experiments",),
    ("cli",),
)
"""Layers from the bottom; a module may import its own layer's and lower ones' (by top-level name)."""

LEVEL = {name: level for level, names in enumerate(LAYERS) for name in names}

FORBIDDEN = {
    "tree_observation": {"gymnasium", "mujoco"},
    "tree_task": {"gymnasium"},
    "physics": {"gymnasium"},
    "task": {"gymnasium"},
    "observation": {"gymnasium", "mujoco"},
    "agents": {"gymnasium", "mujoco"},
    "tree": {"gymnasium", "mujoco"},
    "lumen": {"gymnasium", "mujoco"},
    "walls": {"gymnasium", "mujoco"},
}
"""Third-party packages a layer must not import (agents: numpy only; the task and physics: no Gymnasium)."""


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent != PACKAGE)


def _layer(path: Path) -> str:
    return path.relative_to(PACKAGE).parts[0].removesuffix(".py")


def _imports(path: Path) -> set[str]:
    """Top-level names imported: ``mjlumen.x`` as ``x``, third-party packages by their own name."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = (
                [f"{node.module}.{alias.name}" for alias in node.names] if node.module == "mjlumen" else [node.module]
            )
        else:
            continue
        for name in names:
            parts = name.split(".")
            found.add(parts[1] if parts[0] == "mjlumen" and len(parts) > 1 else parts[0])
    return found


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_layer_above_its_own(path):
    layer = _layer(path)
    assert layer in LEVEL, f"{layer}: place the new module in a layer of LAYERS"
    imports = _imports(path)
    above = sorted(name for name in imports if LEVEL.get(name, -1) > LEVEL[layer])
    assert not above, f"{path.name} (layer {LEVEL[layer]}) imports {above} from above"
    assert not imports & FORBIDDEN.get(layer, set()), f"{path.name} imports {imports & FORBIDDEN[layer]}"


def test_the_layer_check_sees_imports():
    """The parser finds both import forms, so the check above can fail."""
    imports = _imports(PACKAGE / "verification.py")
    assert {"contact", "env", "physics", "policies", "mujoco"} <= imports
    assert {"lumen", "observation", "physics", "robot"} <= _imports(PACKAGE / "task.py")
