"""IPOPT's own option list, to check an ``ipopt`` table before any work.

CasADi passes each entry of a method's ``ipopt`` option to IPOPT by its Python type
and fails deep inside (``is_int()``, "Invalid_Option") without the option's name.
Neither CasADi nor IPOPT's Python-free interface exposes the list of IPOPT's
options, but IPOPT prints it (``print_options_documentation``); :func:`documented`
reads that print-out of the IPOPT that CasADi links, and ``ipopt_options.json`` beside
this module is its result, shipped as data (``python -m methods.ipopt_options``
writes it again; tests/test_reliability.py checks that it is still IPOPT's list).
"""

from __future__ import annotations

import difflib
import functools
import json
import math
import re
import subprocess
import sys
from numbers import Integral, Real
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Mapping

__all__ = ["TABLE_FILE", "table", "documented", "check"]

#: The shipped table: option name -> ``{"type": "real" | "integer" | "string", "values": [...] | null}``.
TABLE_FILE = Path(__file__).with_name("ipopt_options.json")

#: Options IPOPT accepts that its documentation does not list: ``sb`` ("suppress
#: banner", a string "yes"/"no") is read before the option list is printed.
UNDOCUMENTED = {"sb": {"type": "string", "values": ["yes", "no"]}}


@functools.cache
def table() -> dict:
    """IPOPT's options (the shipped table and :data:`UNDOCUMENTED`)."""
    return {**json.loads(TABLE_FILE.read_text()), **UNDOCUMENTED}


#: A tiny solve that makes IPOPT print its option list (run in a child process, whose
#: output is all flushed when it exits: IPOPT writes through C++ streams).
_PRINT_OPTIONS = """
import casadi as ca
x = ca.SX.sym("x")
ca.nlpsol("options_doc", "ipopt", {"x": x, "f": x ** 2},
          {"print_time": False, "ipopt": {"print_options_documentation": "yes", "print_options_mode": "doxygen",
                                          "print_advanced_options": "yes", "max_iter": 0}})(x0=1.0)
"""


def documented() -> dict:
    """IPOPT's option list as the linked IPOPT prints it (``print_options_documentation``)."""
    text = subprocess.run([sys.executable, "-c", _PRINT_OPTIONS], capture_output=True, text=True, check=True).stdout
    found = {}
    for block in text.split("\\anchor OPT_")[1:]:
        name = re.search(r"<strong>([^<]+)</strong>", block).group(1)
        kind = re.search(r"this (real|integer|string) option", block).group(1)
        listed = re.search(r"Possible values:(.*?)</blockquote>", block, flags=re.S)
        values = None
        if listed:
            inline = listed.group(1).strip().splitlines()[0] if listed.group(1).strip() else ""
            values = (
                [v.strip() for v in inline.split(",")]
                if not inline.startswith("- ")
                else re.findall(r"^ - ([^:\s]+):", listed.group(1), flags=re.M)
            )
            if "*" in values:  # "*: any string" (a file name, say)
                values = None
        found[name] = {"type": kind, "values": values}
    return found


def _kind_ok(kind: str, value) -> bool:
    if isinstance(value, bool):
        return False
    if kind == "integer":
        return isinstance(value, Integral)
    if kind == "real":
        return isinstance(value, Real) and not math.isnan(float(value))
    return isinstance(value, str)


def check(ipopt: Mapping[str, object] | None) -> bool:
    """True for a valid ``ipopt`` table (or None); else a ValueError naming the option.

    Each name must be one of IPOPT's options, each value of the option's type (an
    integer for an integer option, a number for a real one, a string for a string
    one) and, where IPOPT lists the values a string option takes, one of them.
    """
    if ipopt is None:
        return True
    known = table()
    expect = {"real": "a number", "integer": "an integer", "string": "a string"}
    for name, value in ipopt.items():
        spec = known.get(name)
        if spec is None:
            near = difflib.get_close_matches(str(name), known, n=3)
            raise ValueError(
                f"option `ipopt`: {name!r} is not an IPOPT option"
                + (f" (did you mean {', '.join(map(repr, near))}?)" if near else "")
            )
        if not _kind_ok(spec["type"], value):
            raise ValueError(
                f"option `ipopt`: IPOPT's `{name}` is {expect[spec['type']].split()[0]} "
                f"{spec['type']} option, so it must be {expect[spec['type']]}, got {value!r}"
            )
        if spec["values"] and value not in spec["values"]:
            raise ValueError(f"option `ipopt`: IPOPT's `{name}` must be one of {spec['values']}, got {value!r}")
    return True


if __name__ == "__main__":
    found = documented()
    TABLE_FILE.write_text(
        "{\n" + ",\n".join(f"{json.dumps(k)}: {json.dumps(found[k])}" for k in sorted(found)) + "\n}\n"
    )
    print(f"wrote {TABLE_FILE}")
