"""The packages' imports, read from their source: no import circle (at module level or inside a function),
the one-way rule between the packages (ARCHITECTURE.md), and no library module importing the command line.

The modules are found by walking the package folders (so a module that is moved or added is seen without a
list to update) and parsed with `ast`; nothing is imported.  Every import statement counts wherever it
stands: at module level, inside a function or a method, under ``if TYPE_CHECKING:`` or in a ``try``.
Relative imports are resolved against the importing module, and ``from pkg import name`` is an import of the
module ``pkg.name`` where such a module exists, else of ``pkg``.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rheology", "dem", "continuum", "cohesive")

# What each package may import of ours (ARCHITECTURE.md, "Imports go one way").
ALLOWED = {
    "rheology": set(),
    "dem": {"rheology"},
    "continuum": {"rheology"},
    "cohesive": {"rheology", "dem", "continuum"},
}

# The command line: cohesive.cli and the command modules.  Only they may import one another.
COMMAND_LINE = ("cohesive.cli", "cohesive.commands")

# --- the checker -----------------------------------------------------------------------------------------

def discover_modules(root: Path, packages) -> dict[str, Path]:
    """Dotted module name -> source file, for every .py file under each package folder of `root` (a package's
    __init__.py is the package itself)."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def _is_package(name: str, modules: dict[str, Path]) -> bool:
    return name in modules and modules[name].name == "__init__.py"


def _resolve_relative(module: str, level: int, target: str | None, modules: dict[str, Path]) -> str:
    """The absolute name of ``from {'.' * level}{target} import ...`` written in `module`."""
    base = module.split(".")
    if not _is_package(module, modules):
        base = base[:-1]  # a plain module's own package is level 1
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _ours(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of dotted `name` that is one of our modules, or None for other packages."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in modules:
            return candidate
    return None


def imports_of(module: str, modules: dict[str, Path]) -> dict[str, int]:
    """Our modules that `module` imports, each with the line of its first import (every statement counts,
    at any depth of the syntax tree)."""
    tree = ast.parse(modules[module].read_text(encoding="utf-8"), filename=str(modules[module]))
    found: dict[str, int] = {}

    def add(name: str | None, line: int):
        target = _ours(name, modules) if name else None
        if target is not None and target != module:
            found.setdefault(target, line)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            source = (_resolve_relative(module, node.level, node.module, modules) if node.level
                      else node.module)
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                add(submodule if submodule in modules else source, node.lineno)
    return found


def import_graph(root: Path, packages=PACKAGES) -> dict[str, dict[str, int]]:
    """module -> {imported module of ours: line}, for every module of `packages` under `root`."""
    modules = discover_modules(root, packages)
    return {module: imports_of(module, modules) for module in modules}


def circle_groups(graph: dict[str, dict[str, int]]) -> list[set[str]]:
    """The groups of modules that import one another round a circle (the strongly connected components of
    more than one module, Tarjan's algorithm); [] when the graph has no circle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def enter(node: str):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        work.append((node, iter(sorted(graph.get(node, ())))))

    for root in sorted(graph):
        if root in index:
            continue
        work: list = []  # iterative depth-first search, so a deep graph cannot exhaust the recursion limit
        enter(root)
        while work:
            node, successors = work[-1]
            for succ in successors:
                if succ not in index:
                    enter(succ)
                    break
                if succ in on_stack:
                    low[node] = min(low[node], index[succ])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    group = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        group.add(member)
                        if member == node:
                            break
                    if len(group) > 1:
                        groups.append(group)
    return sorted(groups, key=min)


def find_circles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """One import circle a -> b -> ... -> a through each group of :func:`circle_groups`."""
    return [_circle_in(group, graph) for group in circle_groups(graph)]


def _circle_in(group: set[str], graph) -> list[str]:
    """A shortest circle through the first module of a strongly connected `group` (breadth-first)."""
    start = min(group)
    came_from = {start: None}
    queue = [start]
    while queue:
        node = queue.pop(0)
        for succ in sorted(graph.get(node, ())):
            if succ == start:
                path = [node]
                while came_from[path[-1]] is not None:
                    path.append(came_from[path[-1]])
                return list(reversed(path)) + [start]
            if succ in group and succ not in came_from:
                came_from[succ] = node
                queue.append(succ)
    raise AssertionError(f"no circle in the strongly connected group {sorted(group)}")  # cannot happen


def describe(circle: list[str], graph) -> str:
    """'a (line 3) -> b (line 12) -> a': each arrow with the line of the import that makes it."""
    steps = [f"{a} (line {graph[a][b]})" for a, b in zip(circle, circle[1:])]
    return " -> ".join(steps + [circle[-1]])


def package_breaches(graph) -> list[str]:
    """Imports across packages that ALLOWED forbids, one line each."""
    breaches = []
    for module, targets in sorted(graph.items()):
        home = module.split(".")[0]
        for target, line in sorted(targets.items()):
            other = target.split(".")[0]
            if other != home and other not in ALLOWED.get(home, set()):
                breaches.append(f"{module} (line {line}) imports {target}: {home} may import only "
                                f"{sorted(ALLOWED.get(home, set())) or 'nothing of ours'}")
    return breaches


def _in_command_line(module: str) -> bool:
    return any(module == top or module.startswith(top + ".") for top in COMMAND_LINE)


def command_line_imports(graph) -> list[tuple[str, str]]:
    """(library module, command-line module) for each library module that imports the command line."""
    return sorted((module, target) for module, targets in graph.items() if not _in_command_line(module)
                  for target in targets if _in_command_line(target))


# --- the checker on a tiny package of known shape --------------------------------------------------------

def _write(root: Path, files: dict[str, str]):
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_checker_finds_a_circle_closed_inside_a_function(tmp_path):
    _write(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a.py": "from .b import f\n",
        "pkg/b.py": "import math\n\ndef f():\n    from pkg.sub import c\n    return c\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/c.py": "def g():\n    if True:\n        from .. import a\n",
        "pkg/d.py": "from pkg import a\n",  # imports the circle but is not on it
    })
    graph = import_graph(tmp_path, ["pkg"])
    assert graph["pkg.b"] == {"pkg.sub.c": 4}
    assert graph["pkg.sub.c"] == {"pkg.a": 3}  # `from .. import a` resolves to the module pkg.a
    assert graph["pkg.d"] == {"pkg.a": 1}
    circles = find_circles(graph)
    assert circles == [["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"]]
    assert describe(circles[0], graph) == "pkg.a (line 1) -> pkg.b (line 4) -> pkg.sub.c (line 3) -> pkg.a"


def test_the_checker_resolves_every_form_of_import(tmp_path):
    _write(tmp_path, {
        "pkg/__init__.py": "from .a import x\n",
        "pkg/a.py": "x = 1\n",
        "pkg/b.py": "import pkg.a as alias\nfrom pkg import x\nimport numpy\n",
        "pkg/c/__init__.py": "from . import d\nfrom .d import y\n",
        "pkg/c/d.py": "from ..a import x\ny = x\n",
    })
    graph = import_graph(tmp_path, ["pkg"])
    assert graph["pkg"] == {"pkg.a": 1}
    assert graph["pkg.b"] == {"pkg.a": 1, "pkg": 2}  # a name from the package's __init__ is the package
    assert graph["pkg.c"] == {"pkg.c.d": 1}  # in a package's __init__, `.` is the package itself
    assert graph["pkg.c.d"] == {"pkg.a": 1}
    assert find_circles(graph) == []


def test_the_checker_finds_a_breach_of_the_one_way_rule(tmp_path):
    _write(tmp_path, {
        "rheology/__init__.py": "", "rheology/laws.py": "def f():\n    import dem.run\n",
        "dem/__init__.py": "", "dem/run.py": "from rheology import laws\n",
        "continuum/__init__.py": "", "continuum/cell.py": "import dem\n",
        "cohesive/__init__.py": "", "cohesive/cli.py": "", "cohesive/limits.py": "from .cli import main\n",
        "cohesive/commands/__init__.py": "", "cohesive/commands/fit.py": "from ..cli import main\n",
    })
    graph = import_graph(tmp_path)
    assert [line.split(":")[0] for line in package_breaches(graph)] == [
        "continuum.cell (line 1) imports dem", "rheology.laws (line 2) imports dem.run"]
    assert command_line_imports(graph) == [("cohesive.limits", "cohesive.cli")]
    assert [set(c) for c in find_circles(graph)] == [{"dem.run", "rheology.laws"}]


# --- the project ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT)


def test_every_package_folder_is_walked(graph):
    assert {module.split(".")[0] for module in graph} == set(PACKAGES)
    assert {"rheology.fit", "dem.timestep", "continuum.steady", "cohesive.cli"} <= set(graph)


def test_no_import_circle(graph):
    new = circle_groups(graph)
    assert not new, "import circles:\n" + "\n".join(
        f"{describe(_circle_in(group, graph), graph)}  (modules on circles: {sorted(group)})" for group in new)


def test_imports_go_one_way_between_the_packages(graph):
    breaches = package_breaches(graph)
    assert not breaches, "\n".join(breaches)


def test_no_library_module_imports_the_command_line(graph):
    found = command_line_imports(graph)
    assert not found, "\n".join(f"{module} (line {graph[module][target]}) imports {target}"
                                for module, target in found)

