"""What the solvers print during a case, kept in its record instead of on the screen.

IPOPT, CasADi and SUNDIALS (CVODES, IDAS) write from compiled code to the process's
file descriptors 1 and 2, past ``sys.stdout``; so a case runs with both descriptors
pointed at a temporary file (:func:`captured`), and Python's warnings are recorded
meanwhile. The text goes into the case's record (``solver_output``) and the messages
are counted by kind (``solver_messages``, JSON text of ``{kind: count}``,
:func:`message_kinds`): a run prints one line per kind with its count
(:func:`summary_lines`), and ``--verbose`` the text.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import re
import sys
import tempfile
import warnings

__all__ = ["captured", "message_kinds", "summary_lines", "MAX_OUTPUT_CHARS"]

#: Characters of a case's solver output kept in its record: its head and its tail,
#: half each (IPOPT's iteration log of a verbose case can run to megabytes).
MAX_OUTPUT_CHARS = 20_000

#: Solver messages counted by kind: (kind, pattern of a line). A line matching none of
#: them is no message (an iteration log, a banner); the first match names its kind.
_KINDS = (
    ("CVODES/IDAS: too much work (CV_TOO_MUCH_WORK)", re.compile(r"TOO_MUCH_WORK")),
    ("CVODES/IDAS: convergence failure", re.compile(r"CV_CONV_FAILURE|CV_ERR_FAILURE|IDA_CONV_FAIL")),
    ("CVODES/IDAS: other error", re.compile(r"\[(CVODES|CVODE|IDAS|IDA)[^\]]*\] Error|CV_[A-Z_]+FAIL")),
    ("CasADi: NaN detected", re.compile(r"NaN detected")),
    ("CasADi: interrupted solve (KeyboardInterruptException)", re.compile(r"KeyboardInterrupt")),
    ("CasADi: evaluation error", re.compile(r"Error in Function::|Evaluation failed|evaluation failed")),
    ("CasADi: warning", re.compile(r"CasADi - .*WARNING|casadi.*[Ww]arning")),
    ("IPOPT: restoration failed", re.compile(r"Restoration [Ff]ailed|restoration phase failed")),
)


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers (``fflush(NULL)``), where IPOPT's and CasADi's text waits."""
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


class Captured:
    """What :func:`captured` collected: ``text`` (the descriptors' output, cut to
    :data:`MAX_OUTPUT_CHARS`) and ``warnings`` (``"Category: message"`` each)."""

    def __init__(self):
        self.text = ""
        self.warnings: list[str] = []

    @property
    def messages(self) -> str:
        """The output's and the warnings' messages counted by kind, as JSON text of
        ``{kind: count}`` (:func:`message_kinds`): text, so every table format holds it."""
        return json.dumps(dict(message_kinds(self.text, self.warnings)))


@contextlib.contextmanager
def captured():
    """Send file descriptors 1 and 2 and Python's warnings into a :class:`Captured`.

    Yields
    ------
    Captured
        Filled when the block ends (also by an exception, which passes on).
    """
    out = Captured()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    _flush_c_stdio()
    saved = [os.dup(1), os.dup(2)]
    sink = tempfile.TemporaryFile()
    try:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                yield out
            finally:
                out.warnings = [
                    f"{w.category.__name__}: {str(w.message).splitlines()[0] if str(w.message) else ''}" for w in caught
                ]
    finally:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        _flush_c_stdio()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)
        sink.seek(0)
        out.text = _cut(sink.read().decode("utf-8", errors="replace"))
        sink.close()


def _cut(text: str) -> str:
    if len(text) <= MAX_OUTPUT_CHARS:
        return text
    half = MAX_OUTPUT_CHARS // 2
    return f"{text[:half]}\n[... {len(text) - 2 * half} characters cut ...]\n{text[-half:]}"


def message_kinds(text: str, warning_lines=()) -> list[list]:
    """The solver messages of ``text`` and the Python warnings, counted by kind.

    Parameters
    ----------
    text : str
        A case's solver output.
    warning_lines : sequence of str
        Its warnings, ``"Category: message"`` each; the kind of a warning is its line
        with the numbers replaced by ``#`` (so one warning at many values is one kind).

    Returns
    -------
    list of [str, int]
        ``[kind, count]``, in order of first appearance.
    """
    counts: dict[str, int] = {}
    for line in text.splitlines():
        kind = next((k for k, pattern in _KINDS if pattern.search(line)), None)
        if kind is not None:
            counts[kind] = counts.get(kind, 0) + 1
    for w in warning_lines:
        kind = "warning " + re.sub(r"[-+]?\d[\d.eE+-]*", "#", w)[:160]
        counts[kind] = counts.get(kind, 0) + 1
    return [[k, n] for k, n in counts.items()]


def _kinds(stored) -> dict:
    """A row's ``solver_messages`` (JSON text of ``{kind: count}``) as a dict; {} for none."""
    if not isinstance(stored, str) or not stored:
        return {}
    try:
        value = json.loads(stored)
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def summary_lines(rows) -> list[str]:
    """One line per kind of solver message over a run's cases: the kind, how often, in
    how many cases (rows with ``solver_messages``, JSON text of ``{kind: count}``; other
    rows count for nothing).

    Returns
    -------
    list of str
        E.g. ``"CasADi: NaN detected: 31 times in 4 cases"``, most frequent first.
    """
    times: dict[str, int] = {}
    cases: dict[str, int] = {}
    for row in rows:
        for kind, n in _kinds(row.get("solver_messages")).items():
            times[kind] = times.get(kind, 0) + int(n)
            cases[kind] = cases.get(kind, 0) + 1
    return [
        f"{k}: {times[k]} time{'s' if times[k] != 1 else ''} in {cases[k]} case{'s' if cases[k] != 1 else ''}"
        for k in sorted(times, key=lambda k: (-times[k], k))
    ]
