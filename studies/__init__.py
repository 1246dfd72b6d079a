"""Studies: declarative study files, the runner, feasibility analyses and the results store.

>>> from studies import run
>>> res = run("paper")                  # doctest: +SKIP
>>> res.table[["case", "verified", "cost"]]   # doctest: +SKIP
"""

from .feasibility import flight_time_window, min_control_bound
from .result import StudyResult
from .runner import run
from .spec import load_study
from .spec_checks import StudyFileError
from .store import Store
from .study import Study

__all__ = [
    "run",
    "StudyResult",
    "load_study",
    "Study",
    "StudyFileError",
    "Store",
    "min_control_bound",
    "flight_time_window",
]
