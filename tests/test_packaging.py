"""The built wheel carries everything the installed package reads at run time.

The tests import the checkout, so a data file missing from the package data would
pass them all and fail only after ``pip install .`` (it happened once: the report
template). This builds the wheel and checks its contents against the checkout, and that an
install knows the commit it was built from (``setup.py``'s build step).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("hopmodel", "problems", "methods", "studies", "reports", "hopstudy")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel built from a copy of the tracked files, made a git checkout of its
    own (one commit), and that commit."""
    tmp_path = tmp_path_factory.mktemp("wheel")
    # Built from a copy of the tracked files: a stale build/ in the checkout would
    # otherwise supply what the configuration forgets.
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    src = tmp_path / "src"
    for f in tracked:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org", "-c", "commit.gpgsign=false"]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-q", "-m", "the built sources"]):
        subprocess.run(git + args, cwd=src, check=True, capture_output=True)
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=src, capture_output=True, text=True, check=True
    ).stdout.strip()
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (path,) = tmp_path.glob("hopstudy-*.whl")
    return path, tracked, head


def test_wheel_ships_every_module_and_data_file(wheel):
    path, tracked, _ = wheel
    shipped = set(zipfile.ZipFile(path).namelist())
    tracked = [f for f in tracked if f.split("/")[0] in PACKAGES]
    missing = sorted(f for f in tracked if f not in shipped)
    assert not missing, f"files of the packages missing from the wheel: {missing}"
    assert "methods/py.typed" in shipped  # PEP 561: type checkers read methods' annotations
    entry_points = next(n for n in shipped if n.endswith("entry_points.txt"))
    assert "hopstudy = hopstudy.cli:main" in zipfile.ZipFile(path).read(entry_points).decode()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in shipped)


def test_an_install_knows_the_commit_it_was_built_from(wheel, tmp_path):
    path, _, head = wheel
    assert f"COMMIT = {head!r}" in zipfile.ZipFile(path).read("methods/_commit.py").decode()
    # Installed away from any checkout, the reproducibility record still names it.
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(path)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import methods, methods.provenance as p; print(methods.__file__); print(p.source_commit())",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.split("\n")
    assert out[0].startswith(str(target)) and out[1] == head
