"""``python -m benchmarks.peers``: runs :func:`.cli.main` (the worker subprocesses are started the same way)."""

import sys

from .cli import main

sys.exit(main())
