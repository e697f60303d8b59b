"""The layout's rules, read from the source: imports point down the data flow, no circles, no
private names across modules, and modules and functions short enough to read.

scenario -> SUMO -> env -> scheme wrapper -> learners -> runner -> results (docs/layout.md).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 65
MAX_MODULE_LINES = 330


def source_modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the package (``wrappers/`` installs as sb3_tsc.wrappers)."""
    modules = {}
    for folder, package in ((ROOT / "sb3_tsc", "sb3_tsc"), (ROOT / "wrappers", "sb3_tsc.wrappers")):
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join([package, *parts])] = path
    return modules


MODULES = source_modules()


def imports_of(path: Path) -> list[tuple[str, list[str]]]:
    """(module imported, names taken from it) for every import statement, lazy ones included."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.module, [alias.name for alias in node.names]))
    return found


def internal_target(name: str, names: list[str]) -> list[str]:
    """The package modules an import statement loads (a ``from package import submodule`` loads both)."""
    targets = [name] if name in MODULES else []
    targets += [f"{name}.{n}" for n in names if f"{name}.{n}" in MODULES]
    return targets


def test_package_layout_is_what_pyproject_installs():
    import tomllib

    packages = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {m for m, p in MODULES.items() if p.name == "__init__.py"}
    assert packages == folders


FORBIDDEN = {
    "sb3_tsc.scenario": ("sb3_tsc.env", "sb3_tsc.controllers", "sb3_tsc.wrappers", "sb3_tsc.learners", "sb3_tsc.runner", "sb3_tsc.reproduce"),
    "sb3_tsc.env": ("sb3_tsc.scenario", "sb3_tsc.controllers", "sb3_tsc.wrappers", "sb3_tsc.learners", "sb3_tsc.runner", "sb3_tsc.reproduce"),
    "sb3_tsc.controllers": ("sb3_tsc.learners", "sb3_tsc.runner", "sb3_tsc.reproduce", "torch", "stable_baselines3"),
    "sb3_tsc.wrappers": ("sb3_tsc.env", "sb3_tsc.learners", "sb3_tsc.runner", "torch", "stable_baselines3", "libsumo", "traci"),
    "sb3_tsc.learners": ("sb3_tsc.env", "sb3_tsc.scenario", "sb3_tsc.wrappers", "sb3_tsc.runner", "sb3_tsc.reproduce", "libsumo", "traci"),
    "sb3_tsc.runner": ("sb3_tsc.reproduce",),
}


@pytest.mark.parametrize("room", sorted(FORBIDDEN))
def test_imports_point_down_the_data_flow(room):
    wrong = []
    for module, path in MODULES.items():
        if module != room and not module.startswith(room + "."):
            continue
        for name, _names in imports_of(path):
            if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN[room]):
                wrong.append(f"{module} imports {name}")
    assert wrong == []


SHELLS = ("sb3_tsc.cli", "sb3_tsc.benchmark")  # the outermost rooms: the command line and the benchmark


def test_nothing_inside_imports_the_shells():
    inside = [m for m in MODULES if not any(m == s or m.startswith(s + ".") for s in SHELLS)]
    wrong = [f"{m} imports {name}" for m in inside for name, _ in imports_of(MODULES[m]) if any(name == s or name.startswith(s + ".") for s in SHELLS)]
    assert wrong == []


def test_no_private_name_of_another_module_is_imported():
    wrong = []
    for module, path in [*MODULES.items(), *((f"experiments.{p.stem}", p) for p in (ROOT / "experiments").glob("*.py"))]:
        for name, names in imports_of(path):
            if name.startswith("sb3_tsc") and name != module:
                wrong += [f"{module} imports {name}.{n}" for n in names if n.startswith("_") and n != "__version__"]
    assert wrong == []


def test_no_import_circle():
    graph = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for name, names in imports_of(path):
            for target in internal_target(name, names):
                if target != module:
                    graph[module].add(target)
                    # importing a submodule runs its packages' __init__ first
                    parent = target.rpartition(".")[0]
                    while parent and parent in MODULES and not module.startswith(parent + ".") and module != parent:
                        graph[module].add(parent)
                        parent = parent.rpartition(".")[0]
    # a package may import its own submodules; a submodule importing its own package back is the circle
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, stack: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle.extend(stack[stack.index(nxt):] + [node, nxt] if nxt in stack else [node, nxt])
                return True
            if state.get(nxt) is None and visit(nxt, [*stack, node]):
                return True
        state[node] = 2
        return False

    for node in sorted(graph):
        if state.get(node) is None and visit(node, []):
            break
    assert cycle == []


def test_modules_and_functions_are_short():
    files = [*MODULES.values(), *(ROOT / "experiments").glob("*.py")]
    long_functions, long_modules = [], []
    for path in files:
        text = path.read_text()
        tree = ast.parse(text)
        if len(text.splitlines()) > MAX_MODULE_LINES:
            long_modules.append(str(path.relative_to(ROOT)))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES:
                long_functions.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}")
    assert long_modules == [] and long_functions == []
