"""The documentation a user reads is shipped and true: the model spec the docs cite, and
every code block of the README and of docs/ (Python blocks run, TOML blocks parse)."""

import os
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_model_spec_is_shipped_and_identical_to_the_brief():
    shipped = ROOT / "docs" / "model.md"
    assert shipped.is_file()
    brief = ROOT.parent / "shared" / "spec" / "model.md"
    if brief.is_file():  # beside the checkout in development and CI
        assert shipped.read_bytes() == brief.read_bytes()


def test_the_readme_links_the_one_page_of_measured_times():
    readme = (ROOT / "README.md").read_text()
    page = ROOT / "docs" / "performance.md"
    assert "docs/performance.md" in readme and page.is_file()
    text = page.read_text()
    # Every time there says when it was measured and under what load.
    assert "load average" in text and "2026-" in text
    # The benchmark that writes its sections exists and takes the flag the page names.
    assert "--performance" in text and "--performance" in (ROOT / "benchmarks" / "bench_paper.py").read_text()


def _python_blocks(text: str) -> list[str]:
    blocks, current = [], None
    for line in text.splitlines():
        if current is None and line.strip() == "```python":
            current = []
        elif current is not None and line.strip() == "```":
            blocks.append("\n".join(current))
            current = None
        elif current is not None:
            current.append(line)
    return blocks


def test_the_readme_first_snippet_and_its_hopper_snippet_run_and_verify(capsys):
    """The README's first Python snippet prints what its comment says (J = 12, converged,
    verified) and its hopper snippet, with the default mesh, prints a verified summary."""
    import math

    blocks = _python_blocks((ROOT / "README.md").read_text())
    first = blocks[0]
    hopper = next(b for b in blocks if "paper_scenario" in b and "summary()" in b)
    exec(compile(first, "README.md:first", "exec"), {})
    cost, success, verified = capsys.readouterr().out.splitlines()[0].split()
    assert math.isclose(float(cost), 12.0, rel_tol=1e-9) and success == "True" and verified == "True"
    exec(compile(hopper, "README.md:hopper", "exec"), {})
    assert "verified=True" in capsys.readouterr().out.replace(" ", "")


def test_the_doctests_of_every_methods_module_run():
    """Issue 24: the examples in the docstrings of ``methods`` are run, not only shown
    (the package's own example solves the minimum-energy double integrator: J = 12)."""
    import doctest
    import importlib
    import pkgutil

    import methods

    attempted = 0
    for info in pkgutil.walk_packages(methods.__path__, "methods."):
        module = importlib.import_module(info.name)
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, info.name
        attempted += result.attempted
    result = doctest.testmod(methods, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert attempted + result.attempted >= 12  # methods, methods.nodes and methods.cache have examples


def _blocks(text: str) -> list[tuple[str, str]]:
    """Every fenced block of a Markdown page as (language, code)."""
    return re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M)


def test_the_readme_is_short_and_links_a_page_for_each_topic():
    """Issue 24: the README is for users (at most 300 lines); the detail lives in docs/."""
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 300
    for page in ("model", "solving", "verification-and-meshes", "phases", "studies", "reports", "performance"):
        assert f"(docs/{page}.md)" in readme and (ROOT / "docs" / f"{page}.md").is_file()
    for link in re.findall(r"\]\(([^)#]+\.md)\)", "".join(p.read_text() for p in PAGES[1:])):
        assert (ROOT / "docs" / link).resolve().is_file(), link  # docs/ links resolve from docs/
    assert (ROOT / "docs" / "img" / "quickstart.png").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if "```" in p.read_text()], ids=lambda p: p.name)
def test_every_code_block_of_the_page_runs(page, tmp_path, monkeypatch, capsys):
    """Each page's Python blocks run in order in one namespace, as a reader would paste
    them, from a folder that has the repository's examples/ (stores and figures go
    there); its TOML blocks parse, and a block with a ``[study]`` table is a study file
    that the loader accepts."""
    from studies.spec import load_study

    blocks = _blocks(page.read_text())
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    os.symlink(ROOT / "examples", tmp_path / "examples")
    namespace: dict = {}
    for k, (lang, code) in enumerate(blocks):
        if lang == "python":
            exec(compile(code, f"{page.name}:block{k}", "exec"), namespace)
        elif lang == "toml":
            doc = tomllib.loads(code)
            if "study" in doc:
                path = tmp_path / f"block{k}.toml"
                path.write_text(code)
                assert load_study(path).name == doc["study"]["name"]
