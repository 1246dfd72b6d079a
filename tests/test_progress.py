"""Progress output (studies.progress): log lines in the documented format when the output
is piped, a bar on a terminal even when it reports 0 columns, infeasible verdicts counted
apart from errors, and everything silenced or redirected through the "hopstudy" logger."""

import io
import logging
import os
import pty
import re
import subprocess
import sys
import textwrap
import time

import pytest

from studies import progress, run
from studies.progress import Progress

STUDY = """
[study]
name = "tiny"
case_timeout_s = 120

[scenarios.s15]
base = "seed-umax15"

[scenarios.seed]
base = "seed"

[[group]]
id = "s15"
scenario = "s15"
methods = [{ method = "lgl", nodes = 12 }]

[[group]]
id = "seed"
scenario = "seed"
methods = [{ method = "lgl", nodes = 12 }]
"""

#: ``[NAME] DONE/TOTAL cases, N errors[, counts], ETA ...|done in ...[ (group G done)]``
LINE = re.compile(
    r"^\[(?P<name>[\w-]+)\] (?P<done>\d+)/(?P<total>\d+) cases, (?P<errors>\d+) errors?"
    r"(?P<counts>(, \d+ [a-z ]+?)*), (ETA \S+( so far)?|ETA unknown, \S+ so far|done in \S+)"
    r"( \(group (?P<group>\S+) done\))?$"
)


def _study(tmp_path, name="tiny"):
    p = tmp_path / f"{name}.toml"
    p.write_text(textwrap.dedent(STUDY).replace('name = "tiny"', f'name = "{name}"'))
    return p


def test_a_piped_run_prints_progress_lines(tmp_path):
    p = _study(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "hopstudy", "run", str(p), "--workers", "1", "--store", str(tmp_path / "store")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": os.getcwd()},
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    lines = [m for m in map(LINE.match, proc.stderr.splitlines()) if m]
    assert lines, proc.stderr
    assert all(m["name"] == "tiny" and m["total"] == "2" for m in lines)
    # A line at each group's end, the last one when every case is done.
    assert {m["group"] for m in lines if m["group"]} == {"s15", "seed"}
    last = lines[-1]
    assert last["done"] == "2" and "done in" in last.group(0)
    # The seed at 6 rad/s is infeasible: counted as such, not as an error.
    # (At 12 nodes the saturated u_max = 15 case converges but does not verify: another verdict.)
    assert last["errors"] == "0" and last["counts"] == ", 1 infeasible, 1 not verified"
    assert "[tiny]" not in proc.stdout  # progress goes to stderr, results to stdout


def test_logging_silences_and_redirects_progress(tmp_path, capsys):
    p = _study(tmp_path, "quiet")
    logger = logging.getLogger("hopstudy")
    old = logger.level
    try:
        logger.setLevel(logging.WARNING)
        run(p, workers=1)
        assert "[quiet]" not in capsys.readouterr().err
        logger.setLevel(logging.INFO)
        buf = io.StringIO()
        handler = logging.StreamHandler(buf)
        logger.addHandler(handler)
        try:
            run(p, workers=1, force=True)
        finally:
            logger.removeHandler(handler)
    finally:
        logger.setLevel(old)
    lines = [m for m in map(LINE.match, buf.getvalue().splitlines()) if m]
    assert lines and lines[-1]["done"] == lines[-1]["total"] == "2"


def _lines(monkeypatch, interval=None):
    buf = io.StringIO()
    logger = logging.getLogger("hopstudy.test-progress")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    for h in list(logger.handlers):
        logger.removeHandler(h)
    logger.addHandler(logging.StreamHandler(buf))
    if interval is not None:
        monkeypatch.setattr(progress, "LINE_INTERVAL_S", interval)
    return buf, logger


def test_lines_at_group_ends_and_while_nothing_finishes(monkeypatch):
    buf, logger = _lines(monkeypatch, interval=0.05)
    pr = Progress("p", 3, {"a/1": "a", "a/2": "a", "b/1": "b"}, logger=logger)
    deadline = time.monotonic() + 10.0
    while "0/3 cases" not in buf.getvalue() and time.monotonic() < deadline:
        time.sleep(0.02)  # no case finishes: the line comes from the interval alone
    assert LINE.match(buf.getvalue().splitlines()[0])["done"] == "0"
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 1e6)
    time.sleep(0.1)
    buf.truncate(0), buf.seek(0)
    pr.update("a/1", "verified")
    pr.update("a/2", "error")
    pr.update("b/1", "infeasible")
    pr.close()
    got = [LINE.match(x) for x in buf.getvalue().splitlines() if "(group" in x or "done in" in x]
    assert [m["group"] for m in got] == ["a", "b"]
    assert got[0]["errors"] == "1" and got[-1]["counts"] == ", 1 infeasible, 1 verified"


def test_quiet_shows_nothing(monkeypatch):
    buf, logger = _lines(monkeypatch, interval=0.01)
    pr = Progress("p", 2, logger=logger, quiet=True)
    pr.update("x", "verified")
    time.sleep(0.05)
    pr.close()
    assert buf.getvalue() == ""


@pytest.mark.skipif(not hasattr(pty, "openpty"), reason="needs a pty")
def test_a_terminal_with_zero_columns_still_gets_a_bar():
    import fcntl
    import struct
    import termios

    code = (
        "from studies.progress import Progress\n"
        "p = Progress('pty', 3)\n"
        "for k in range(3): p.update(f'c{k}', 'infeasible' if k else 'verified')\n"
        "p.close()\n"
    )
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 0, 0, 0, 0))  # 0 rows, 0 columns
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=slave,
        stdout=slave,
        stderr=slave,
        env={**os.environ, "PYTHONPATH": os.getcwd()},
    )
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the pty
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    assert proc.wait(timeout=60) == 0
    text = out.decode(errors="replace")
    assert "3/3" in text and "2 infeasible" in text, text


def test_eta_weighs_the_cases_left_by_their_kind(monkeypatch):
    # One slow analysis (10 s expected) done after 100 s, two solves (1 s each) left: the
    # pace is 10 s of expected work per 100 s, so 2 s of it left take 20 s; a count
    # would have said 200 s.
    buf, logger = _lines(monkeypatch, interval=1e6)
    pr = Progress("p", 3, logger=logger, weights={"w": 10.0, "s1": 1.0, "s2": 1.0})
    pr.t0 -= 100.0
    pr.update("w", "verified")
    assert pr.line().endswith("ETA 20s")
    pr.close()
