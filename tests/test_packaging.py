"""The built wheel carries everything the installed package reads at run time.

The tests import the checkout, so a data file missing from the package data would
pass them all and fail only after ``pip install .`` (it happened once: the report
template). This builds the wheel and checks its contents against the checkout.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("hopmodel", "methods", "studies", "reports", "hopstudy")


def test_wheel_ships_every_module_and_data_file(tmp_path):
    # Built from a copy of the tracked files: a stale build/ in the checkout would
    # otherwise supply what the configuration forgets.
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
    src = tmp_path / "src"
    for f in tracked:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = tmp_path.glob("hopstudy-*.whl")
    shipped = set(zipfile.ZipFile(wheel).namelist())
    tracked = [f for f in tracked if f.split("/")[0] in PACKAGES]
    missing = sorted(f for f in tracked if f not in shipped)
    assert not missing, f"files of the packages missing from the wheel: {missing}"
    entry_points = next(n for n in shipped if n.endswith("entry_points.txt"))
    assert "hopstudy = hopstudy.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()
