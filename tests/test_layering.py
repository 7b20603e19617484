"""The one-way layering: no import cycle, every module importable on its own, and the rules the layers rely on.

Geometry → physics → task → front ends (env) → rendering recorders, reference policies, the rollout →
agents → experiments → cli. The env imports the renderer's scene callback, so the renderer and the rollout
must not import the env (nor anything that does); the rollout steps envs and policies by duck typing.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "mjlumen"


def _modules() -> dict[str, Path]:
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


MODULES = _modules()


def _imported(node: ast.Import | ast.ImportFrom) -> list[str]:
    """The mjlumen modules an import statement names (``from a import b`` names a.b when that is a module)."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        names = [node.module or ""]
        names += [f"{node.module}.{alias.name}" for alias in node.names if f"{node.module}.{alias.name}" in MODULES]
    return [name for name in names if name in MODULES]


def _imports(module: str, top_level_only: bool) -> set[str]:
    """What ``module`` imports of mjlumen: at import time only (not inside functions), or anywhere."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if top_level_only and isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                continue
            if isinstance(child, ast.Import | ast.ImportFrom):
                found.update(_imported(child))
            visit(child)

    visit(ast.parse(MODULES[module].read_text()))
    found.discard(module)
    return found


def test_no_import_cycle():
    graph = {module: _imports(module, top_level_only=True) for module in MODULES}
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            raise AssertionError(f"import cycle: {' -> '.join([*path[path.index(module) :], module])}")
        if module in done:
            return
        for imported in sorted(graph[module]):
            visit(imported, [*path, module])
        done.add(module)

    for module in MODULES:
        visit(module, [])


def test_every_module_imports_on_its_own_in_a_fresh_interpreter():
    """Each module first, with no mjlumen module loaded before it (the third-party ones stay loaded: speed)."""
    script = f"""
import importlib, sys
for name in {sorted(MODULES)!r}:
    for loaded in [m for m in sys.modules if m == "mjlumen" or m.startswith("mjlumen.")]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except Exception as error:
        print(f"{{name}}: {{type(error).__name__}}: {{error}}")
"""
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0 and not result.stdout, result.stdout + result.stderr


def _above(module: str, forbidden: tuple[str, ...]) -> set[str]:
    return {m for m in _imports(module, top_level_only=False) if m.startswith(forbidden)}


@pytest.mark.parametrize(
    ("module", "forbidden"),
    [
        ("mjlumen.rollout", ("mjlumen.",)),  # duck typing only: it sits below the recorders and the agents
        ("mjlumen.render", ("mjlumen.env", "mjlumen.policies", "mjlumen.agents", "mjlumen.experiments")),
        ("mjlumen.agents.tabular", ("mjlumen.env", "mjlumen.rollout", "mjlumen.render", "mjlumen.experiments")),
    ],
)
def test_lower_layers_import_nothing_above_them(module, forbidden):
    assert not _above(module, forbidden), f"{module} imports {_above(module, forbidden)}"


def test_only_experiments_and_the_cli_import_experiments():
    for module in MODULES:
        if not module.startswith(("mjlumen.experiments", "mjlumen.cli")):
            assert not _above(module, ("mjlumen.experiments", "mjlumen.cli")), module
