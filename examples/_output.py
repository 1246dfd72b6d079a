"""Where an example writes: the folder given as its first argument, else
$HOPSTUDY_EXAMPLES_OUT, else a new temporary folder."""

import os
import sys
import tempfile
from pathlib import Path

STUDY = Path(__file__).with_name("sweep.toml")


def output_dir() -> Path:
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("HOPSTUDY_EXAMPLES_OUT")
    out = Path(given) if given else Path(tempfile.mkdtemp(prefix="hopstudy-example-"))
    out.mkdir(parents=True, exist_ok=True)
    return out
