"""The project ships the binding model spec, so every user can read the file the docs cite."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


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
