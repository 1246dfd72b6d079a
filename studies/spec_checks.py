"""Checking a study file's values, one key at a time.

:class:`StudyFileError`, and the checks of numbers, scenarios, sweep grids and method
entries that raise it naming the file, the key and what was expected."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["StudyFileError"]


class StudyFileError(ValueError):
    """A malformed study file; the message names the file, the key and what was expected."""


def _err(path, key, expected, got=None):
    got_text = "" if got is None else f", got {got!r}"
    return StudyFileError(f"{path}: `{key}`: expected {expected}{got_text}")


def _number(path, key, v, *, positive=False, allow_inf=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(path, key, "a number", v)
    v = float(v)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise _err(path, key, "a finite number", v)
    if positive and not v > 0:
        raise _err(path, key, "a number > 0", v)
    return v


def _exact_method(path, key, v) -> str | None:
    """A window's ``exact_method``: true (the default method), false (none) or a direct
    method with an adaptive mesh."""
    from .feasibility import EXACT_METHOD, exact_options

    if v is True:
        return EXACT_METHOD
    if v is False:
        return None
    if not isinstance(v, str):
        raise _err(path, key, "true, false or a method name", v)
    try:
        exact_options(v, {})
    except ValueError as exc:
        raise _err(path, key, f"a direct method with an adaptive mesh ({exc})", v) from None
    return v


def _scenario_value(path, key, field, v):
    """Convert a TOML value for a Scenario field (``T = "free"`` means None)."""
    if field == "T" and v == "free":
        return None
    if field in ("x0_deg", "xT_deg", "T_bounds"):
        n = 2 if field == "T_bounds" else 3
        if not isinstance(v, list) or len(v) != n:
            raise _err(path, key, f"a list of {n} numbers", v)
        return tuple(_number(path, f"{key}[{i}]", x) for i, x in enumerate(v))
    if field == "toe_clearance":
        if not isinstance(v, bool):
            raise _err(path, key, "true or false", v)
        return v
    return _number(path, key, v, allow_inf=(field == "u_max"))


def _scenario(path, key, table, base_scenario=None):
    import hopmodel

    if not isinstance(table, dict):
        raise _err(path, key, "a table of Scenario fields", table)
    if base_scenario is None:
        base = table.get("base", "seed")
        if base not in hopmodel.paper_scenarios():
            raise _err(path, f"{key}.base", f"one of {hopmodel.paper_scenarios()}", base)
        base_scenario = hopmodel.paper_scenario(base)
    fields = [f for f in hopmodel.Scenario.fields()]
    changes = {}
    for k, v in table.items():
        if k == "base" and key.startswith("scenarios."):
            continue
        if k == "params":
            if not isinstance(v, dict):
                raise _err(path, f"{key}.params", "a table of HopperParams fields", v)
            bad = sorted(set(v) - set(hopmodel.HopperParams.fields()))
            if bad:
                raise _err(path, f"{key}.params.{bad[0]}", f"one of {list(hopmodel.HopperParams.fields())}")
            try:
                changes["params"] = base_scenario.params.replace(
                    **{pk: _number(path, f"{key}.params.{pk}", pv) for pk, pv in v.items()}
                )
            except ValueError as exc:
                if isinstance(exc, StudyFileError):
                    raise
                raise StudyFileError(f"{path}: `{key}.params`: {exc}") from None
            continue
        if k not in fields:
            raise _err(path, f"{key}.{k}", f"a Scenario field {[f for f in fields]}")
        changes[k] = _scenario_value(path, f"{key}.{k}", k, v)
    try:
        return base_scenario.replace(**changes)
    except ValueError as exc:
        raise StudyFileError(f"{path}: `{key}`: {exc}") from None


def _grid(path, key, spec, max_cases):
    if isinstance(spec, list):
        if not spec:
            raise _err(path, key, "a non-empty list of values (empty grid)")
        return list(spec)
    if isinstance(spec, dict):
        bad = sorted(set(spec) - {"start", "stop", "num"})
        if bad or set(spec) != {"start", "stop", "num"}:
            raise _err(path, key, "a list of values or a table {start, stop, num}", spec)
        start = _number(path, f"{key}.start", spec["start"])
        stop = _number(path, f"{key}.stop", spec["stop"])
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise _err(path, f"{key}.num", "an integer >= 1 (empty grid otherwise)", num)
        if num > max_cases:
            raise _err(
                path, f"{key}.num", f"at most {max_cases} points (the case limit; raise it with --max-cases)", num
            )
        return [float(v) for v in np.linspace(start, stop, num)]
    raise _err(path, key, "a list of values or a table {start, stop, num}", spec)


def _method_entry(path, key, entry, verify_tol):
    from methods import get_method

    if not isinstance(entry, dict) or "method" not in entry:
        raise _err(path, key, 'a table with `method` and its options, e.g. { method = "lgl", nodes = 40 }', entry)
    name = entry["method"]
    try:
        cls = get_method(name)
    except ValueError as exc:
        raise StudyFileError(f"{path}: `{key}.method`: {exc}") from None
    options = {k: v for k, v in entry.items() if k != "method"}
    if verify_tol is not None and "verify_tol" in cls.options:
        options.setdefault("verify_tol", verify_tol)
    try:
        cls(**options)  # validates names and values
    except ValueError as exc:
        raise StudyFileError(f"{path}: `{key}`: {exc}") from None
    return name, options
