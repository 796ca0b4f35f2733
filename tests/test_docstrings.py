"""Every public function, method and class of `dem` and `cohesive` documents itself in numpydoc sections
(../shared/STYLE.md): a summary line, a ``Parameters`` section naming each parameter it takes, and a
``Returns`` (or ``Yields``) section when it returns a value.  Read from the source with `ast`, nothing imported.

Public: a name without a leading underscore, in a module without one, at module level or in a public class.
A class documents its constructor's parameters (its fields, for a dataclass) under ``Parameters`` or
``Attributes``.  Properties, overloads of dunder methods and the command modules' argparse hooks
(``register``, ``run``: their options are their documentation, in ``--help`` and the CLI reference) are
left out."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("dem", "cohesive")
SECTION = re.compile(r"^\s*(Parameters|Returns|Yields|Attributes|Raises|Notes|Examples|See Also)\n\s*-{3,}\s*$",
                     re.M)


def _sections(doc: str) -> set[str]:
    return set(SECTION.findall(doc or ""))


def _documented_names(doc: str) -> set[str]:
    """Names listed in the Parameters/Attributes sections: lines 'name : type' or 'name' at the section's indent."""
    names = set()
    for block in re.split(r"\n\s*\n(?=\s*\w[\w ]*\n\s*-{3,})", doc or ""):
        header = re.match(r"\s*(Parameters|Attributes|Other Parameters)\n\s*-{3,}\n", block)
        if header:
            for line in block[header.end():].splitlines():
                m = re.match(r"^\s{0,4}(\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", line)
                if m and not line.startswith("        "):
                    names |= {n.strip().lstrip("*") for n in m.group(1).split(",")}
    return names


def _parameters(node: ast.FunctionDef) -> list[str]:
    a = node.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    return [n for n in names if n not in ("self", "cls")]


def _returns_value(node: ast.FunctionDef) -> bool:
    if node.returns is not None and not (isinstance(node.returns, ast.Constant) and node.returns.value is None):
        return True
    for child in ast.walk(node):
        if child is not node and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(child, ast.Return) and child.value is not None and not (
                isinstance(child.value, ast.Constant) and child.value.value is None):
            return True
    return False


def _is_generator(node) -> bool:
    return any(isinstance(c, (ast.Yield, ast.YieldFrom)) for c in ast.walk(node))


def _decorators(node) -> set[str]:
    out = set()
    for d in node.decorator_list:
        d = d.func if isinstance(d, ast.Call) else d
        out.add(d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", ""))
    return out


def _is_command_module(path: Path) -> bool:
    return path.parent.name == "commands"


def problems_of(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    where = path.relative_to(ROOT)
    found = []

    def check_function(node, owner=""):
        name = f"{owner}{node.name}"
        if node.name.startswith("_") or {"property", "setter", "overload"} & _decorators(node):
            return
        if _is_command_module(path) and not owner and node.name in ("register", "run"):
            return
        doc = ast.get_docstring(node)
        if not doc:
            found.append(f"{where}:{node.lineno} {name}: no docstring")
            return
        sections = _sections(doc)
        params = _parameters(node)
        if params:
            if "Parameters" not in sections:
                found.append(f"{where}:{node.lineno} {name}: no Parameters section")
            else:
                missing = [p for p in params if p not in _documented_names(doc)]
                if missing:
                    found.append(f"{where}:{node.lineno} {name}: Parameters does not name {', '.join(missing)}")
        if _is_generator(node):
            if "Yields" not in sections:
                found.append(f"{where}:{node.lineno} {name}: a generator with no Yields section")
        elif _returns_value(node) and "Returns" not in sections:
            found.append(f"{where}:{node.lineno} {name}: returns a value, no Returns section")

    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            check_function(node)
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            doc = ast.get_docstring(node)
            if not doc:
                found.append(f"{where}:{node.lineno} {node.name}: no docstring")
            fields = [s.target.id for s in node.body if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)
                      and not s.target.id.startswith("_")]
            init = next((s for s in node.body if isinstance(s, ast.FunctionDef) and s.name == "__init__"), None)
            needed = _parameters(init) if init is not None else fields
            if doc and needed and not ({"Parameters", "Attributes"} & _sections(doc)):
                found.append(f"{where}:{node.lineno} {node.name}: no Parameters or Attributes section")
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    check_function(item, owner=f"{node.name}.")
    return found


def modules():
    return [p for package in PACKAGES for p in sorted((ROOT / package).rglob("*.py"))
            if not any(part.startswith("_") and part != "__init__.py" for part in p.relative_to(ROOT).parts)]


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_function_of_the_package_has_numpydoc_sections(package):
    found = [line for p in modules() if p.relative_to(ROOT).parts[0] == package for line in problems_of(p)]
    assert not found, f"{len(found)} public functions or classes without numpydoc sections:\n" + "\n".join(found)


def test_the_checker_finds_a_missing_parameter_and_a_missing_returns(tmp_path, monkeypatch):
    source = tmp_path / "dem" / "sample.py"
    source.parent.mkdir()
    source.write_text('''
def good(a, b=1):
    """Sum.

    Parameters
    ----------
    a, b : float
        The terms.

    Returns
    -------
    float
    """
    return a + b


def bad(a, c):
    """Sum.

    Parameters
    ----------
    a : float
        A term.
    """
    return a + c
''')
    monkeypatch.setattr(__import__(__name__), "ROOT", tmp_path)
    found = problems_of(source)
    assert any("bad: Parameters does not name c" in f for f in found)
    assert any("bad: returns a value, no Returns section" in f for f in found)
    assert not any(" good:" in f for f in found)
