"""The package's layering (``[tool.importlinter]`` in pyproject.toml): the contracts hold, they would catch an
upward import or a cycle, no module-level import cycle exists anywhere, and benchmarks do not import tests."""

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"


def lint_imports(root: Path, src: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the package under ``src`` with the contracts of ``root``/pyproject.toml, in a fresh
    interpreter (grimp would otherwise find the ``deixis`` this process has already imported)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
    code = ("import sys; from importlinter.cli import lint_imports; "
            f"sys.exit(lint_imports(config_filename={str(root / 'pyproject.toml')!r}, no_cache=True, no_logo=True))")
    return subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True,
                          timeout=120)


def module_cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Every set of modules that import each other, directly or not (strongly connected, more than one module).
    Unlike ``acyclic_siblings`` this counts a package's ``__init__`` as a module of its own, so that an
    ``__init__`` re-exporting a submodule which imports ``from`` that package is a cycle too."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(module: str) -> None:  # Tarjan's algorithm; the package is small enough for recursion
        index[module] = low[module] = len(index)
        stack.append(module)
        for imported in graph.find_modules_directly_imported_by(module):
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            component = [stack.pop()]
            while component[-1] != module:
                component.append(stack.pop())
            if len(component) > 1:
                cycles.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return cycles


def test_the_contracts_hold():
    done = lint_imports(ROOT, SRC)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


def test_the_contracts_catch_an_upward_import_and_a_cycle(tmp_path):
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    package = tmp_path / "src" / "deixis"
    shutil.copytree(SRC / "deixis", package, ignore=shutil.ignore_patterns("__pycache__", "*.pt"))
    with open(package / "body" / "__init__.py", "a") as f:  # the bottom of the stack asking the top
        f.write("\n\ndef _upward():\n    from deixis.commands import train\n")
    with open(package / "dataset" / "refs.py", "a") as f:  # the folder imports refs; now refs imports it
        f.write("\n\ndef _cycle():\n    from deixis.dataset.folder import Dataset\n")
    done = lint_imports(tmp_path, tmp_path / "src")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "deixis.body -> deixis.commands" in done.stdout
    assert "No cycles are allowed in deixis.dataset" in done.stdout
    assert "2 broken" in done.stdout


@pytest.mark.parametrize("typing_too", [False, True], ids=["runtime", "with TYPE_CHECKING imports"])
def test_no_module_imports_itself_through_others(typing_too):
    """Not even for type hints: two modules that name each other are one module in two files."""
    assert module_cycles(grimp.build_graph("deixis", exclude_type_checking_imports=not typing_too)) == []


def test_a_package_init_importing_its_importer_is_a_cycle():
    graph = grimp.ImportGraph()
    for module in ("pkg", "pkg.a", "pkg.b"):
        graph.add_module(module)
    graph.add_import(importer="pkg", imported="pkg.a")  # __init__ re-exports a
    graph.add_import(importer="pkg.a", imported="pkg.b")
    assert module_cycles(graph) == []
    graph.add_import(importer="pkg.b", imported="pkg")  # ...and b does `from pkg import X`
    assert module_cycles(graph) == [["pkg", "pkg.a", "pkg.b"]]


def test_benchmarks_do_not_import_tests():
    test_modules = {"tests"} | {p.stem for p in (ROOT / "tests").glob("*.py")}
    for script in sorted((ROOT / "benchmarks").glob("*.py")):
        tree = ast.parse(script.read_text(), str(script))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            assert not {n.split(".")[0] for n in names} & test_modules, f"{script.name}:{node.lineno} imports tests"
        assert '"tests"' not in script.read_text(), f"{script.name} puts tests/ on the path"
