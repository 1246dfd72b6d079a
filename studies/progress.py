"""Progress of a study run (or a report build), wherever it runs.

- On a terminal: a tqdm bar with the counts and an ETA. A terminal that reports 0
  columns or rows (some ptys, ``docker exec`` without a size) gets an 80-column bar,
  not an empty or hidden one.
- In a Jupyter notebook: ``tqdm.auto``'s widget.
- Elsewhere (output piped to a file, a batch system): a line through :mod:`logging`
  at least every :data:`LINE_INTERVAL_S` seconds, at the end of each group and at the
  end, such as ``[paper] 48/214 cases, 2 errors, 3 infeasible, 41 verified, ETA 1m10s``.

Everything goes through the logger ``hopstudy.studies`` (``hopstudy.reports`` for the
reports), children of ``hopstudy``: ``logging.getLogger("hopstudy").setLevel(logging.WARNING)``
silences the bar and the lines, and a handler of one's own redirects the lines. When no
handler would receive them, the first run gives ``hopstudy`` one that writes the bare
message to stderr (and the level INFO, if none is set), so that progress shows without
any logging setup; the command line sets up that handler itself.

Infeasible and unverified cases are verdicts on the problem, counted apart from errors
and timeouts (:func:`studies.records.outcome`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time

from .records import OUTCOMES

__all__ = ["Progress", "step", "LOGGER", "LINE_INTERVAL_S", "CASE_SECONDS", "configure"]

LOGGER = logging.getLogger("hopstudy.studies")

#: Longest silence (s) of the progress lines off a terminal.
LINE_INTERVAL_S = 10.0

#: Measured mean wall time of a case of each kind, s: ``hopstudy run paper --quiet`` (the
#: first 86 cases of a cold run, 2026-12-18, 2 cores at load average 10-13; the analyses
#: run first). Only the ratios matter: the ETA scales them by the pace of the cases done
#: (:meth:`Progress.line`), so a loaded or a fast machine changes the pace, not the ratios.
CASE_SECONDS = {"solve": 7.0, "min_control_bound": 20.0, "flight_time_window": 83.0}

#: Size given to a terminal that reports none.
_FALLBACK_COLUMNS, _FALLBACK_ROWS = 80, 24


class _Stderr(logging.StreamHandler):
    """A handler writing to whatever ``sys.stderr`` is when a message comes (a test's
    capture, a redirected stream), not the one it was created with."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def configure(stream=None, level: int = logging.INFO) -> logging.Handler:
    """Send hopstudy's messages (bare) to ``stream`` (default: stderr) at ``level``.

    The command line's setup, and the default when logging has no handler for them.
    Calling it again replaces the handler it installed, so messages never double.
    """
    root = logging.getLogger("hopstudy")
    for h in [h for h in root.handlers if getattr(h, "_hopstudy", False)]:
        root.removeHandler(h)
    handler = _Stderr() if stream is None else logging.StreamHandler(stream)
    handler.setFormatter(logging.Formatter("%(message)s"))
    handler._hopstudy = True
    root.addHandler(handler)
    root.setLevel(level)
    return handler


def _default_setup() -> None:
    root = logging.getLogger("hopstudy")
    if not root.hasHandlers():
        configure(level=root.level or logging.INFO)
    elif root.level == logging.NOTSET:
        root.setLevel(logging.INFO)


def _in_notebook() -> bool:
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def _terminal_size(stream):
    """``(columns, rows)`` of the terminal ``stream`` writes to, or None when it is none."""
    try:
        if not stream.isatty():
            return None
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        return None
    return size.columns, size.lines


def duration(seconds: float) -> str:
    """``75`` as ``1m15s``, ``3725`` as ``1h02m``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


class Progress:
    """Counts of finished cases by outcome, shown as a bar or as log lines.

    Parameters
    ----------
    name : str
        The study's name, at the head of every line (``[paper] ...``).
    total : int
        Cases to finish.
    groups : dict, optional
        ``case_id -> group id`` of those cases: a line is written as a group's last
        case finishes.
    quiet : bool
        Show nothing.
    logger : logging.Logger
    weights : dict, optional
        ``case_id -> expected seconds`` of those cases (:data:`CASE_SECONDS` of their
        kinds): the ETA is the time so far scaled by the expected seconds left over the
        expected seconds done, so slow analyses run first do not inflate it. Without
        them every case counts the same.
    """

    def __init__(
        self,
        name: str,
        total: int,
        groups: dict | None = None,
        quiet: bool = False,
        logger: logging.Logger = LOGGER,
        weights: dict | None = None,
    ):
        self.name, self.total, self.logger = name, total, logger
        self.weights = dict(weights or {})
        self.weight_left = float(sum(self.weights.values())) if self.weights else float(total)
        self.weight_done = 0.0
        self.groups = dict(groups or {})
        self.left = {}
        for g in self.groups.values():
            self.left[g] = self.left.get(g, 0) + 1
        self.counts = dict.fromkeys(OUTCOMES, 0)
        self.done = 0
        self.t0 = self._last = time.monotonic()
        self.bar = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._ticker = None
        if quiet or not total:
            return
        _default_setup()
        if not logger.isEnabledFor(logging.INFO):
            return
        stream = sys.stderr
        size = _terminal_size(stream)
        if _in_notebook():
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, unit="case", desc=f"[{name}]")
        elif size is not None:
            from tqdm import tqdm

            known = size[0] > 0 and size[1] > 0
            self.bar = tqdm(
                total=total,
                unit="case",
                desc=f"[{name}]",
                file=stream,
                dynamic_ncols=known,
                ncols=None if known else _FALLBACK_COLUMNS,
                nrows=None if known else _FALLBACK_ROWS,
            )
        else:
            self._ticker = threading.Thread(target=self._tick, daemon=True, name="hopstudy-progress")
            self._ticker.start()

    def counts_text(self) -> str:
        """``2 errors, 3 infeasible, 41 verified``: errors always, the other outcomes where any."""
        c = self.counts
        parts = [f"{c['error']} error{'s' if c['error'] != 1 else ''}"]
        parts += [
            f"{c[k]} timed out" if k == "timeout" else f"{c[k]} {k}"
            for k in ("timeout", "infeasible", "not verified", "verified")
            if c[k]
        ]
        return ", ".join(parts)

    def line(self) -> str:
        """The progress line: ``[NAME] DONE/TOTAL cases, COUNTS, ETA ...`` (or ``done in ...``)."""
        elapsed = time.monotonic() - self.t0
        if self.done >= self.total:
            tail = f"done in {duration(elapsed)}"
        elif self.done and self.weight_done > 0:
            tail = f"ETA {duration(elapsed / self.weight_done * max(self.weight_left, 0.0))}"
        else:
            tail = f"ETA unknown, {duration(elapsed)} so far"
        return f"[{self.name}] {self.done}/{self.total} cases, {self.counts_text()}, {tail}"

    def update(self, case_id: str, outcome: str) -> None:
        """One case finished with ``outcome`` (one of :data:`studies.records.OUTCOMES`)."""
        with self._lock:
            self.done += 1
            w = self.weights.get(case_id, 1.0) if self.weights else 1.0
            self.weight_done += w
            self.weight_left -= w
            self.counts[outcome] = self.counts.get(outcome, 0) + 1
            group = self.groups.get(case_id)
            if group in self.left:
                self.left[group] -= 1
            ended = group in self.left and self.left[group] == 0
            if self.bar is not None:
                self.bar.set_postfix_str(self.counts_text(), refresh=False)
                self.bar.update(1)
            elif self._ticker is not None and (ended or self.done == self.total):
                self._emit(f" (group {group} done)" if ended else "")

    def _emit(self, suffix: str = "") -> None:
        self.logger.info(self.line() + suffix)
        self._last = time.monotonic()

    def _tick(self) -> None:
        while not self._stop.wait(max(0.1, self._last + LINE_INTERVAL_S - time.monotonic())):
            with self._lock:
                if time.monotonic() - self._last >= LINE_INTERVAL_S - 1e-3 and self.done < self.total:
                    self._emit()

    def close(self) -> None:
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join(timeout=1.0)
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def step(name: str, what: str, logger: logging.Logger = LOGGER, quiet: bool = False):
    """Log ``[NAME] WHAT ...`` on entry, ``WHAT: T so far`` every :data:`LINE_INTERVAL_S`
    seconds, and ``WHAT: done in T`` on exit (nothing when ``quiet``): for a long step
    with no count (rendering a report), on a terminal as elsewhere."""
    if quiet:
        yield
        return
    _default_setup()
    t0 = time.monotonic()
    stop = threading.Event()

    def beat():
        while not stop.wait(LINE_INTERVAL_S):
            logger.info(f"[{name}] {what}: {duration(time.monotonic() - t0)} so far")

    logger.info(f"[{name}] {what} ...")
    ticker = threading.Thread(target=beat, daemon=True, name="hopstudy-step")
    ticker.start()
    try:
        yield
    finally:
        stop.set()
        ticker.join(timeout=1.0)
    logger.info(f"[{name}] {what}: done in {duration(time.monotonic() - t0)}")
