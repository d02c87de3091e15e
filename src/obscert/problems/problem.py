"""The loaded problem: :class:`Problem` and its tables, and errors located in its file.

:class:`CertifyOptions`, :class:`SynthesizeOptions` and :class:`Expectation` hold the
validated ``[certify]``, ``[synthesize]`` and ``[expect]`` tables
(:mod:`obscert.problems.loading` documents the schema); :func:`problem_error` turns an error
raised while running a loaded problem into a :class:`~obscert.errors.ProblemFileError`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ProblemFileError
from ..system import LinearSystem
from ..tolerances import Tolerances
from .flight_table import FlightSpec
from .parametric_table import ParametricSpec
from .schema import SCHEMA, find_line

__all__ = ["Problem", "CertifyOptions", "SynthesizeOptions", "Expectation", "ExpectationResult",
           "problem_error"]


@dataclass(frozen=True, eq=False)
class CertifyOptions:
    """``[certify]``: arguments of :func:`obscert.certify_detectability`."""

    exact: bool = False
    decay_rate: float | None = None
    method: str = "auto"
    robust: bool = True


@dataclass(frozen=True, eq=False)
class SynthesizeOptions:
    """``[synthesize]``: arguments of the observer synthesis (read-only arrays).

    ``vertices`` holds the systems built from ``vertex_params`` (empty: a single system);
    the nominal ``[model]`` system is not repeated there.
    """

    objective: str = "decay"
    decay_rate: float | None = None
    maximize_decay: bool = False
    Q: NDArray[np.float64] | None = None
    R: NDArray[np.float64] | None = None
    G: NDArray[np.float64] | None = None
    N: NDArray[np.float64] | None = None
    weight: NDArray[np.float64] | None = None
    E: NDArray[np.float64] | None = None
    region: Mapping[str, float | tuple[float, float]] | None = None
    max_gain_norm: float | None = None
    vertex_params: tuple[Mapping[str, Any], ...] = ()
    vertices: tuple[LinearSystem, ...] = ()


@dataclass(frozen=True, eq=False)
class ExportOptions:
    """``[export]``: what ``obscert synthesize`` exports (the command-line options override).

    ``dt`` or ``form`` set: the complete discrete-time filter (:func:`obscert.export_filter`);
    else the gain (:func:`obscert.export_gain`).  ``None``: not given.
    """

    format: str | None = None
    dt: float | None = None
    form: str | None = None
    dtype: str | None = None
    output: str | None = None


@dataclass(frozen=True, eq=False)
class Expectation:
    """``[expect]``: what must hold (``None`` / absent keys are not checked)."""

    rank: int | None = None
    observable: bool | None = None
    verdict: str | None = None
    unobservable_states: frozenset[str] | None = None
    min_decay_rate: float | None = None
    interval_rank: int | None = None
    ratio_max: Mapping[str, float] | None = None
    ratio_min: Mapping[str, float] | None = None
    distance_lower_min: float | None = None
    distance_upper_max: float | None = None
    paper_claim: str = ""
    note: str = ""

    @property
    def empty(self) -> bool:
        """True when nothing is checked."""
        return all(getattr(self, k) is None for k in _CHECKED)


@dataclass(frozen=True, eq=False)
class ExpectationResult:
    """One checked ``[expect]`` key: ``message`` reads ``"rank: expected 4, found 5"``."""

    key: str
    expected: Any
    found: Any
    ok: bool
    message: str


_CHECKED = ("rank", "observable", "verdict", "unobservable_states", "min_decay_rate",
            "interval_rank", "ratio_max", "ratio_min", "distance_lower_min",
            "distance_upper_max")


@dataclass(frozen=True, eq=False)
class Problem:
    """A loaded problem file.

    Attributes
    ----------
    name, source, description : str
    path : Path or None
    system : LinearSystem
        For a ``[flight]`` problem: the system at the interval start ``t0``.
    builder : str or None
        The ``[model]`` or ``[flight]`` builder (``None`` for an explicit ``[system]``).
    params : Mapping
        The builder keywords (empty for ``[system]``).
    tolerances : Tolerances
    certify : CertifyOptions
    synthesize : SynthesizeOptions
    expect : Expectation
    raw : Mapping
        The parsed TOML document.
    flight : FlightSpec or None
        The ``[flight]`` table (:mod:`obscert.problems.flight_table`); ``None`` for a
        time-invariant ``[model]`` / ``[system]`` problem.
    export : ExportOptions
        The ``[export]`` table.
    parametric : ParametricSpec or None
        The ``[parametric]`` table (:mod:`obscert.problems.parametric_table`).
    """

    name: str
    source: str
    description: str
    path: Path | None
    system: LinearSystem
    builder: str | None
    params: Mapping[str, Any]
    tolerances: Tolerances
    certify: CertifyOptions
    synthesize: SynthesizeOptions
    expect: Expectation
    raw: Mapping[str, Any] = field(repr=False)
    flight: FlightSpec | None = None
    export: ExportOptions = field(default_factory=ExportOptions)
    parametric: ParametricSpec | None = None


def problem_error(problem: Problem, table: str, exc: Exception) -> ProblemFileError:
    """A :class:`~obscert.errors.ModelError` raised while running a loaded problem (its
    ``[certify]`` or ``[synthesize]`` settings), as a :class:`ProblemFileError` that names
    the problem's file and the key of ``table`` that the message mentions first (the table
    itself when it mentions none), with the line where found."""
    message = str(exc)
    spots = [(m.start(), key) for key in SCHEMA[table]
             if (m := re.search(rf"\b{re.escape(key)}\b", message))]
    key = f"{table}.{min(spots)[1]}" if spots else table
    line = None
    if problem.path is not None:
        try:
            line = find_line(problem.path.read_text(encoding="utf-8"), key)
        except (OSError, UnicodeDecodeError):
            line = None
    file = None if problem.path is None else str(problem.path)
    return ProblemFileError(message, file=file, key=key, line=line)
