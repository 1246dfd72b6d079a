"""``python -m hopstudy``: the same command line as the ``hopstudy`` script."""

import sys

from hopstudy.cli import main

sys.exit(main())
