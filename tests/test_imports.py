"""Imports that work: no import cycle, every module importable on its own, the rollout free of mjlumen.

The layers themselves are checked in tests/test_layering.py. The env imports the renderer's scene callback
and the renderer's recorders run the rollout, so the rollout must not import the env (nor anything that
does): it steps envs and policies by duck typing, and lazy imports inside functions count here too.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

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
    else:  # ``from mjlumen import observation`` imports the module mjlumen.observation, not the package's names
        submodules = [f"{node.module}.{alias.name}" for alias in node.names if f"{node.module}.{alias.name}" in MODULES]
        names = submodules if len(submodules) == len(node.names) else [node.module or "", *submodules]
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


def test_the_rollout_imports_nothing_of_mjlumen():
    assert not _imports("mjlumen.rollout", top_level_only=False)


def test_importing_mjlumen_imports_no_dm_control():
    """dm_control, dm_env and shimmy load only with mjlumen.suite (an extra), which loads on first use."""
    script = """
import sys
import mjlumen
deepmind = sorted(m for m in sys.modules if m.split(".")[0] in ("dm_control", "dm_env", "shimmy", "mjlumen.suite"))
assert not deepmind and "mjlumen.suite" not in sys.modules, deepmind
assert mjlumen.suite.ALL_TASKS and "dm_control" in sys.modules
"""
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
