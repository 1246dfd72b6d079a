"""Declaring a suite study: its file format (below) and :func:`load_suite`.

:func:`load_suite` reads a suite study file into its cases.

The suite study: every benchmark problem (:mod:`problems`) with every method that can
express it, on a coarse, a fine and an adaptive mesh, from several initial guesses.

A suite study file is TOML with a ``[suite]`` table instead of scenarios and groups::

    [study]
    name = "suite"                  # str, required: the results folder's name
    title = "..."                   # str, default ""
    case_timeout_s = 60.0           # float s > 0, default 120: a case using more CPU time is a timeout
    report = "suite"                # the report kind (reports.REPORT_KINDS)

    [suite]
    problems = ["bryson-denham", "mypkg.mod:make"]   # registry names or "module:function"
    guesses = 3                     # int >= 1: the problem's own start (its `guess`, else the
                                    # straight line), then guesses - 1 perturbed ones
    seed = 0                        # int: seeds the perturbed guesses (studies.starts)
    amplitude = 0.2                 # float > 0: their bump size, in the states' units
    solved_gap = 1e-6               # float > 0: "solved" = verified and within this relative
                                    # gap of J* (or the problem's tolerance, if larger)
    perturbed_meshes = ["fine"]     # mesh modes that also run the perturbed guesses (default all)
    quick = { problems = [...], guesses = 1, methods = [...] }   # the quick mode's subset (CI)

    [methods.lgr]                   # one table per method: mesh mode -> its options
    coarse = { nodes = 10, segments = 2 }
    fine = { nodes = 10, segments = 8 }
    adaptive = { nodes = 10, segments = 4, mesh = "adaptive" }

Cases are problems x methods x mesh modes x guesses; each is solved once, verified by
:func:`methods.solve`'s own verification (no problem-specific check) and stored in a
:class:`studies.Store` under a key of its inputs and the hopstudy version, so a rerun
solves only what is missing. A method that cannot express a problem raises
``ValueError`` before any work (python-control and a free final time, the indirect
method and a state bound); its row records outcome ``"not expressible"`` and the reason.
Running a suite study: :mod:`studies.suite_runner`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from pathlib import Path

from .spec import builtin_study_path
from .spec_checks import StudyFileError

__all__ = ["SuiteStudy", "SuiteCase", "is_suite", "load_suite"]

MESHES = ("coarse", "fine", "adaptive")


@dataclasses.dataclass(frozen=True)
class SuiteCase:
    """One solve: a problem, a method with one mesh mode's options, a guess index."""

    study: str
    problem: str
    method: str
    mesh: str
    options: dict
    guess: int
    seed: int
    amplitude: float
    solved_gap: float

    @property
    def case_id(self) -> str:
        return f"{self.problem}/{self.method}/{self.mesh}/g{self.guess}"

    def key(self, version: str) -> str:
        ident = json.dumps(
            {
                "p": self.problem,
                "m": self.method,
                "o": self.options,
                "g": self.guess,
                "s": self.seed,
                "a": self.amplitude,
                "gap": self.solved_gap,
                "v": version,
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(ident.encode()).hexdigest()[:24]


@dataclasses.dataclass(frozen=True)
class SuiteStudy:
    """A validated suite study file (see the module docstring)."""

    name: str
    title: str
    path: Path
    case_timeout_s: float
    report: str
    problems: tuple
    methods: dict
    guesses: int
    seed: int
    amplitude: float
    solved_gap: float
    quick: dict
    text: str
    perturbed_meshes: tuple = MESHES

    def cases(self, quick: bool = False) -> list[SuiteCase]:
        """Every case, or with ``quick`` the quick mode's problems and guesses."""
        names = self.quick.get("problems", self.problems) if quick else self.problems
        guesses = self.quick.get("guesses", 1) if quick else self.guesses
        chosen = self.quick.get("methods", list(self.methods)) if quick else list(self.methods)
        return [
            SuiteCase(self.name, p, m, mesh, opts, g, self.seed, self.amplitude, self.solved_gap)
            for p in names
            for m in chosen
            for mesh, opts in self.methods[m].items()
            for g in range(guesses if mesh in self.perturbed_meshes else 1)
        ]


def _path(name_or_path) -> Path:
    p = Path(name_or_path)
    if p.suffix != ".toml" and not p.is_file():
        p = builtin_study_path(str(name_or_path))
    return p


def is_suite(name_or_path: str | Path) -> bool:
    """Whether a study name or file is a suite study (a TOML file with a ``[suite]`` table)."""
    p = _path(name_or_path)
    try:
        return "suite" in tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, RecursionError, tomllib.TOMLDecodeError):
        return False  # not a suite; the study loader says what is wrong with the file


def _err(path, key, expected, got=None):
    return StudyFileError(f"{path}: `{key}`: expected {expected}" + ("" if got is None else f", got {got!r}"))


def load_suite(name_or_path: str | Path) -> SuiteStudy:
    """Read and validate a suite study file, every problem and method option checked
    before anything runs.

    Raises
    ------
    studies.StudyFileError
        Naming the file and the key: an unknown problem or method, an option the
        method lacks, a bad number.
    """
    import problems as problem_registry
    from methods import get_method

    path = _path(name_or_path)
    if not path.exists():
        raise StudyFileError(f"{path}: no such study file")
    text = path.read_text()
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{path}: not valid TOML: {exc}") from None
    st, su, me = doc.get("study", {}), doc.get("suite"), doc.get("methods", {})
    if not isinstance(st.get("name"), str) or not st["name"]:
        raise _err(path, "study.name", "a non-empty string", st.get("name"))
    if not isinstance(su, dict):
        raise _err(path, "suite", "a table")
    timeout = st.get("case_timeout_s", 120.0)
    if not isinstance(timeout, (int, float)) or isinstance(timeout, bool) or not timeout > 0:
        raise _err(path, "study.case_timeout_s", "a number of s > 0", timeout)
    names = su.get("problems")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise _err(path, "suite.problems", "a non-empty list of problem names or 'module:function'", names)
    for n in names:
        try:
            problem_registry.get(n)
        except ValueError as exc:
            raise _err(path, "suite.problems", f"known problems ({exc})", n) from None
    ints = {}
    for key, default, lo in (("guesses", 1, 1), ("seed", 0, 0)):
        v = su.get(key, default)
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            raise _err(path, f"suite.{key}", f"an integer >= {lo}", v)
        ints[key] = v
    floats = {}
    for key, default in (("amplitude", 0.2), ("solved_gap", 1e-6)):
        v = su.get(key, default)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not (v > 0 and math.isfinite(v)):
            raise _err(path, f"suite.{key}", "a finite number > 0", v)
        floats[key] = float(v)
    perturbed = su.get("perturbed_meshes", list(MESHES))
    if not isinstance(perturbed, list) or not set(perturbed) <= set(MESHES):
        raise _err(path, "suite.perturbed_meshes", f"a list of mesh modes among {list(MESHES)}", perturbed)
    quick = su.get("quick", {})
    if not isinstance(quick, dict) or not set(quick) <= {"problems", "guesses", "methods"}:
        raise _err(path, "suite.quick", "a table with keys problems, guesses, methods", quick)
    if not set(quick.get("problems", [])) <= set(names):
        raise _err(path, "suite.quick.problems", "a subset of suite.problems", quick.get("problems"))
    if not set(quick.get("methods", [])) <= set(me):
        raise _err(path, "suite.quick.methods", "a subset of the [methods] tables", quick.get("methods"))
    if not isinstance(me, dict) or not me:
        raise _err(path, "methods", "one table per method, e.g. [methods.lgr]")
    methods = {}
    for m, meshes in me.items():
        try:
            cls = get_method(m)
        except ValueError as exc:
            raise _err(path, f"methods.{m}", "a registered method", str(exc)) from None
        if not isinstance(meshes, dict) or not meshes or not set(meshes) <= set(MESHES):
            raise _err(path, f"methods.{m}", f"a table with keys among {list(MESHES)}", meshes)
        valid = set(cls.options)
        for mesh, opts in meshes.items():
            bad = sorted(set(opts) - valid) if isinstance(opts, dict) else opts
            if not isinstance(opts, dict) or bad:
                raise _err(path, f"methods.{m}.{mesh}", f"options among {sorted(valid)}", bad)
        methods[m] = {mesh: dict(meshes[mesh]) for mesh in MESHES if mesh in meshes}
    return SuiteStudy(
        name=st["name"],
        title=st.get("title", ""),
        path=path,
        case_timeout_s=float(timeout),
        report=st.get("report", "suite"),
        problems=tuple(names),
        methods=methods,
        guesses=ints["guesses"],
        seed=ints["seed"],
        amplitude=floats["amplitude"],
        solved_gap=floats["solved_gap"],
        quick=dict(quick),
        text=text,
        perturbed_meshes=tuple(perturbed),
    )
