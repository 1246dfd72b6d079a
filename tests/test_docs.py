"""The project ships the binding model spec, so every user can read the file the docs cite."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_model_spec_is_shipped_and_identical_to_the_brief():
    shipped = ROOT / "docs" / "model.md"
    assert shipped.is_file()
    brief = ROOT.parent / "shared" / "spec" / "model.md"
    if brief.is_file():  # beside the checkout in development and CI
        assert shipped.read_bytes() == brief.read_bytes()
