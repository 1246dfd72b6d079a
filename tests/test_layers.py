"""No module imports from a layer above its own.

The layers, bottom to top: ``methods`` (OCP, transcriptions), ``hopmodel`` (the hopper,
built on ``methods.ocp``), ``problems`` (the benchmark problems with known optima, beside
the hopper at the model layer; it builds the hopper's), ``studies`` (runner, store, analyses), ``reports`` (rendering
stored results), ``hopstudy`` (the command line and "run, then render"). Every import
counts, also one inside a function (a lazy import is still a dependency).

Within ``reports`` the modules import each other without a circle, and what one module
takes from another has a public name: an underscored helper stays its module's own.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("methods", "hopmodel", "problems", "studies", "reports", "hopstudy")


def _modules():
    return sorted(p for layer in LAYERS for p in (ROOT / layer).rglob("*.py"))


def imported_packages(path: Path, root: Path = ROOT) -> set[str]:
    """Top-level package names a module imports, relative imports resolved against the
    module's package under ``root``."""
    package = list(path.relative_to(root).parent.parts)
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from . / from .. : the package that many levels up
                base = package[: len(package) - (node.level - 1)]
                names.add(base[0] if base else "")
            else:
                names.add(node.module.split(".")[0])
    return names


def test_the_checker_finds_nested_and_relative_imports(tmp_path):
    # A module written for the checker: an import inside a function, a relative import
    # two levels up and one in its own package are all found.
    sub = tmp_path / "reports" / "sub"
    sub.mkdir(parents=True)
    f = sub / "m.py"
    f.write_text("import os\n\ndef g():\n    import hopstudy.cli\n\nfrom .. import build\nfrom .x import y\n")
    assert imported_packages(f, root=tmp_path) == {"os", "hopstudy", "reports"}


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_imports_a_layer_above_its_own(path):
    own = LAYERS.index(path.relative_to(ROOT).parts[0])
    above = sorted(n for n in imported_packages(path) if n in LAYERS and LAYERS.index(n) > own)
    assert not above, f"{path.relative_to(ROOT)} imports from {above}, above {LAYERS[own]}"


def test_importing_methods_stays_light():
    """``from methods import solve`` loads neither pandas nor matplotlib, Jinja2 or
    WeasyPrint: a solve in a script pays for CasADi and SciPy only."""
    import subprocess
    import sys

    heavy = ("pandas", "matplotlib", "jinja2", "weasyprint")
    code = f"import sys; from methods import solve; print(' '.join(m for m in {heavy!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert out.stdout.strip() == ""


# ------------------------------------------------------------------ within reports/


def _module_name(path: Path, root: Path) -> str:
    """``reports/paper/data.py`` -> ``reports.paper.data``; a package's ``__init__.py`` is the package."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, root: Path):
    """``(module, name, alias)`` per imported name of a module, relative imports resolved
    (``name`` None for ``import module``), from anywhere in the module."""
    package = list(path.relative_to(root).parent.parts)
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None, alias.asname
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            for alias in node.names:
                yield module, alias.name, alias.asname


def package_graph(package: str, root: Path = ROOT) -> dict[str, set[str]]:
    """The modules of ``package`` (``reports``) and, for each, the modules of the package it
    imports: ``from X import name`` counts as an import of ``X.name`` where that is a module."""
    paths = {_module_name(p, root): p for p in (root / package).rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        targets = set()
        for module, imported, _ in _imports(path, root):
            target = f"{module}.{imported}" if imported and f"{module}.{imported}" in paths else module
            if target in paths and target != name:
                targets.add(target)
        graph[name] = targets
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``, each once, as the modules along it (first repeated last)."""
    found, done = [], set()

    def visit(node, path):
        if node in path:
            found.append(path[path.index(node) :] + [node])
            return
        if node in done:
            return
        for target in sorted(graph.get(node, ())):
            visit(target, path + [node])
        done.add(node)

    for node in sorted(graph):
        visit(node, [])
    return found


def private_imports(package: str, root: Path = ROOT) -> list[str]:
    """Underscored names a module of ``package`` takes from another module of it: imported
    by name (``from .data import _num``) or read off an imported module (``cmp._exp``)."""
    paths = {_module_name(p, root): p for p in (root / package).rglob("*.py")}
    out = []
    for name, path in sorted(paths.items()):
        modules = {}  # alias -> module, for modules of the package imported whole
        for module, imported, alias in _imports(path, root):
            full = f"{module}.{imported}" if imported else module
            if full in paths:
                modules[alias or (imported or module.split(".")[0])] = full
            elif module in paths and imported.startswith("_") and not imported.startswith("__"):
                out.append(f"{name} imports {imported} from {module}")
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in modules
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                out.append(f"{name} reads {node.attr} of {modules[node.value.id]}")
    return out


def test_the_checkers_find_a_circle_and_a_private_import(tmp_path):
    # Three modules written for the checkers: a imports b by name, b imports c as a module
    # and reads its underscored helper, c imports a lazily (a circle a -> b -> c -> a).
    pkg = tmp_path / "reports"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub.b import run, _helper\n")
    (pkg / "sub" / "b.py").write_text("from .. import c as cc\n\ndef run():\n    return cc._hidden()\n")
    (pkg / "c.py").write_text("def _hidden():\n    from reports import a\n")
    graph = package_graph("reports", root=tmp_path)
    assert graph["reports.a"] == {"reports.sub.b"} and graph["reports.sub.b"] == {"reports.c"}
    assert cycles(graph) == [["reports.a", "reports.sub.b", "reports.c", "reports.a"]]
    assert private_imports("reports", root=tmp_path) == [
        "reports.a imports _helper from reports.sub.b",
        "reports.sub.b reads _hidden of reports.c",
    ]


def test_no_import_circle_within_reports():
    """A report module never imports, however indirectly, a module that imports it back:
    each one's job is told by what it imports."""
    assert cycles(package_graph("reports")) == []


def test_no_reports_module_imports_an_underscored_name_of_another():
    """What the report modules share has a public name (and a docstring): an underscored
    helper is its module's own."""
    assert private_imports("reports") == []
