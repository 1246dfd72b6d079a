"""Every public signature in ``methods`` is annotated (issue 24; ``methods`` ships ``py.typed``).

A public function is a module-level function or a method of a class (at any depth of
classes) whose name has no leading underscore; every parameter but a method's
``self``/``cls`` and the return carry an annotation. Functions defined inside a
function body are the enclosing function's implementation and are not checked (those a
method hands out, such as a solution's interpolants, are annotated anyway).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "methods"


def _is_staticmethod(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in node.decorator_list)


def _missing(node: ast.FunctionDef | ast.AsyncFunctionDef, in_class: bool) -> list[str]:
    """The parameters (and ``return``) of ``node`` without an annotation."""
    a = node.args
    positional = a.posonlyargs + a.args
    if in_class and not _is_staticmethod(node) and positional and positional[0].arg in ("self", "cls"):
        positional = positional[1:]
    params = positional + a.kwonlyargs
    missing = [p.arg for p in params if p.annotation is None]
    missing += [f"*{v.arg}" for v in (a.vararg,) if v is not None and v.annotation is None]
    missing += [f"**{v.arg}" for v in (a.kwarg,) if v is not None and v.annotation is None]
    if node.returns is None:
        missing.append("return")
    return missing


def untyped_public_functions(path: Path) -> dict[str, list[str]]:
    """Qualified name -> missing annotations, for the public module-level functions and
    class methods of the module at ``path`` (functions inside functions left out)."""
    found: dict[str, list[str]] = {}

    def visit(body: list[ast.stmt], prefix: str, in_class: bool) -> None:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                missing = _missing(node, in_class)
                if not node.name.startswith("_") and missing:
                    found[prefix + node.name] = missing
                # A function's body is its own: what it defines is not checked.
            elif isinstance(node, ast.ClassDef):
                visit(node.body, f"{prefix}{node.name}.", True)
            else:  # if TYPE_CHECKING:, try/except, with: definitions inside still count
                for field in ("body", "orelse", "finalbody", "handlers"):
                    visit(getattr(node, field, []) or [], prefix, in_class)

    visit(ast.parse(path.read_text(), filename=str(path)).body, "", False)
    return found


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_the_checker_finds_untyped_functions_and_methods(tmp_path):
    f = tmp_path / "m.py"
    f.write_text(
        "def typed(a: int, *args: int, b: int = 0, **kw: int) -> int:\n"
        "    def closure(x):\n"
        "        return x\n"
        "    return a\n"
        "def no_return(a: int):\n    pass\n"
        "def no_param(a, /, b: int, *args, c, **kw) -> None:\n    pass\n"
        "def _private(a):\n    pass\n"
        "if True:\n"
        "    def guarded(a) -> None:\n        pass\n"
        "class C:\n"
        "    def method(self, x) -> None:\n        pass\n"
        "    @classmethod\n"
        "    def make(cls) -> 'C':\n        return cls()\n"
        "    @staticmethod\n"
        "    def static(self) -> None:\n        pass\n"
        "    def __init__(self, x):\n        pass\n"
        "    class Inner:\n"
        "        @property\n"
        "        def value(self):\n            return 1\n"
    )
    assert untyped_public_functions(f) == {
        "no_return": ["return"],
        "no_param": ["a", "c", "*args", "**kw"],
        "guarded": ["a"],
        "C.method": ["x"],
        "C.static": ["self"],
        "C.Inner.value": ["return"],
    }


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_public_signature_in_methods_is_annotated(path):
    found = untyped_public_functions(path)
    assert not found, f"{path.relative_to(ROOT)}: public functions missing annotations: {found}"
