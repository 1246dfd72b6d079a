"""No module imports from a layer above its own.

The layers, bottom to top: ``methods`` (OCP, transcriptions), ``hopmodel`` (the hopper,
built on ``methods.ocp``), ``problems`` (the benchmark problems with known optima, beside
the hopper at the model layer; it builds the hopper's), ``studies`` (runner, store, analyses), ``reports`` (rendering
stored results), ``hopstudy`` (the command line and "run, then render"). Every import
counts, also one inside a function (a lazy import is still a dependency).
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
