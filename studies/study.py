"""A validated study and its cases, expanded from its groups.

:class:`Study`, :class:`Group`, :class:`Case` (with its store key), and the expansion of a
group's methods and sweep grid into cases."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from pathlib import Path

from .spec_checks import StudyFileError, _scenario_value

__all__ = ["Study", "Group", "Case"]


@dataclasses.dataclass(frozen=True)
class Case:
    """One solve (or analysis) of a study.

    Attributes
    ----------
    study, group, kind : str
    case_id : str
        Readable and unique within the study: ``group/method[options]/sweep values``.
    scenario : dict
        The scenario as plain data (``Scenario.as_dict()``).
    method : str
    options : dict
        Method options (JSON-serialisable).
    kind_args : dict
        The analysis's own arguments: ``T_cap`` or ``margin``, and ``global_search``; for a
        ``solve`` case, ``screen`` when its group screens (:mod:`studies.screen`).
    multistart, repeats : int
    chain : str
        Cases with the same chain are solved together by continuation, from both
        ends (:func:`studies.chain.run_chain`); a chain of one is a cold solve. An
        analysis case is always a chain of one.
    position : int
        Order within the chain.
    sweep : dict
        The sweep values of this case (field -> value).
    best_optimum : bool
        Whether the study re-seeds the case from its neighbours and scaled partners
        after the chains (:mod:`studies.bestopt`); not part of the key, since the pass
        rewrites the stored record it improves.
    best_optimum_starts : int
        Seeded random starts the pass adds to the case's problem (:func:`studies.bestopt.improve`);
        not part of the key either.
    """

    study: str
    group: str
    kind: str
    case_id: str
    scenario: dict
    method: str
    options: dict
    kind_args: dict
    multistart: int
    repeats: int
    chain: str
    position: int
    sweep: dict
    best_optimum: bool = False
    best_optimum_starts: int = 0

    @property
    def seed(self) -> int:
        """Seed of the case's perturbed starts, from its identity: a rerun draws the same."""
        return int(self.key("")[:8], 16)

    def key(self, version: str) -> str:
        """Store key: a hash of what determines the result, and the package version."""
        payload = json.dumps(
            [
                self.kind,
                self.scenario,
                self.method,
                self.options,
                self.kind_args,
                self.multistart,
                self.repeats,
                version,
            ],
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:20]


@dataclasses.dataclass(frozen=True)
class Group:
    id: str
    kind: str
    cases: tuple


@dataclasses.dataclass(frozen=True)
class Study:
    """A validated study: its settings and its cases."""

    name: str
    title: str
    path: Path
    case_timeout_s: float
    groups: tuple
    text: str
    report: str | None
    readings: dict = dataclasses.field(default_factory=dict)

    @property
    def cases(self) -> list[Case]:
        return [c for g in self.groups for c in g.cases]


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return ",".join(_fmt(x) for x in v)
    return str(v)


def _expand(path, study, gid, kind, base, entries, grid, kind_args, flags, max_memory_bytes):
    import hopmodel

    from .limits import check_nlp_memory

    keys = list(grid)
    scen_keys = [k for k in keys if k in hopmodel.Scenario.fields()]
    for mi, (method, options) in enumerate(entries):
        label = method + "".join(f"[{k}={_fmt(v)}]" for k, v in options.items() if k != "verify_tol")
        combos = list(itertools.product(*[grid[k] for k in keys])) or [()]
        for pos, combo in enumerate(combos):
            values = dict(zip(keys, combo))
            try:
                sc = base.replace(
                    **{k: _scenario_value(path, f"group[{gid}].sweep.{k}", k, values[k]) for k in scen_keys}
                )
            except ValueError as exc:
                if isinstance(exc, StudyFileError):
                    raise
                raise StudyFileError(f"{path}: `group[{gid}].sweep`: {exc}") from None
            opts = {**options, **{k: v for k, v in values.items() if k not in scen_keys}}
            if any(k not in scen_keys for k in values):
                from methods import get_method

                try:
                    get_method(method)(**opts)
                except ValueError as exc:
                    raise StudyFileError(f"{path}: `group[{gid}].sweep`: {exc}") from None
            if pos == 0 or any(k not in scen_keys for k in values):
                try:
                    check_nlp_memory(method, opts, max_memory_bytes)
                except ValueError as exc:
                    raise StudyFileError(f"{path}: `group[{gid}].methods[{mi}]`: {exc}") from None
            # Continuation runs along the first sweep key; the other keys start new chains.
            # An analysis searches on its own (no warm start from a neighbour), so each of
            # its cases is a chain of one and a sweep of analyses spreads over the pool.
            rest = tuple(v for k, v in values.items() if keys and k != keys[0])
            continued = flags["continuation"] and keys and kind == "solve"
            chain = f"{gid}/{mi}/{rest}" if continued else f"{gid}/{mi}/{pos}"
            sweep_label = "/".join(f"{k}={_fmt(v)}" for k, v in values.items())
            # A robustness group's samples split into `blocks` cases of their own (chains of one).
            blocks = range(kind_args["blocks"]) if kind == "robustness" else [None]
            for b in blocks:
                yield Case(
                    study=study,
                    group=gid,
                    kind=kind,
                    case_id=f"{gid}/{label}"
                    + (f"/{sweep_label}" if sweep_label else "")
                    + (f"/block={b}" if b is not None else ""),
                    scenario=sc.as_dict(),
                    method=method,
                    options=opts,
                    kind_args=dict(kind_args) if b is None else {**kind_args, "block": b},
                    multistart=flags["multistart"],
                    repeats=flags["repeats"],
                    chain=chain if b is None else f"{chain}/{b}",
                    position=pos,
                    sweep=values,
                    best_optimum=flags["best_optimum"],
                    best_optimum_starts=flags["best_optimum_starts"],
                )
