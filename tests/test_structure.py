"""One job per module (issue 24): every module of methods/, studies/ and reports/ is at
most 500 lines and opens with a docstring whose first line says its job."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODULES = sorted(p for layer in ("methods", "studies", "reports") for p in (ROOT / layer).rglob("*.py"))
MAX_LINES = 500


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_a_module_is_short_and_its_docstring_opens_with_its_job(path):
    text = path.read_text()
    assert len(text.splitlines()) <= MAX_LINES
    doc = ast.get_docstring(ast.parse(text))
    assert doc, "no module docstring"
    first = doc.split("\n\n")[0].splitlines()
    # One line, a whole sentence (or a heading ending in a colon before its list).
    assert len(first) == 1 and first[0].rstrip().endswith((".", ":")), first
