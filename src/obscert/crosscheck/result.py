"""Cross-check results: :class:`CheckItem`, :class:`Disagreement`, :class:`CrossCheck`.

:func:`obscert.crosscheck.cross_check` runs independent detectability tests on one system
(LMI and Lyapunov certificates, Kalman decomposition, PBH, Riccati, exact rational
structure, H2 observer against Kalman filter).  Each test is a :class:`CheckItem` (a verdict
``"detectable"`` / ``"not_detectable"`` / ``"inconclusive"``, or a relative difference with
its limit); verdicts that contradict each other are a :class:`Disagreement` with its likely
cause; a difference with a documented reason (rounding removed exact structure) is listed in
``CrossCheck.explained`` and does not make the check inconsistent.  Every result is
JSON-ready (:meth:`CrossCheck.to_dict`; complex numbers as ``[re, im]``) and prints as a
table (:meth:`CrossCheck.__str__`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from ..system import LinearSystem
from .sdp_plan import SdpPlan

__all__ = ["CheckItem", "Disagreement", "CrossCheck", "Question", "Relation"]


class Question(Enum):
    """Which question an item of the cross-check answers."""

    DATA_PRECISION = "every pair within data_rtol"
    """The default verdict (:func:`obscert.certify_detectability` as called without options):
    a statement about every pair within ``data_rtol`` of the balanced data."""
    AS_STORED = "the binary64 numbers as given"
    """The numbers as stored: the exact structure, and the floating-point tests (fast-route
    certificates, decomposition, PBH, Riccati) with their rank and stability thresholds."""
    COMPARISON = "a numeric comparison"
    """H2 observer against Kalman filter: a relative difference and its limit."""


class Relation(Enum):
    """How an item's verdict stands to the default verdict (the headline)."""

    HEADLINE = "the headline"
    AGREES = "agrees"
    CONTRADICTS = "CONTRADICTS"
    """Impossible together: the default ``detectable`` holds for every pair within
    ``data_rtol``, the stored numbers among them, so a stored ``not_detectable`` (or the
    other way round on the same question) contradicts it."""
    OTHER_QUESTION = "other question"
    """Both can hold: e.g. ``detectable`` as stored, ``not_detectable`` at ``data_rtol``
    (a pair that close is not detectable), or a definite stored verdict beside an
    inconclusive bracket."""
    NO_VERDICT = "no verdict"
    """The item is inconclusive, a comparison, or there is no definite headline to compare."""
    NOT_RUN = "not run"
    """The item was skipped: an SDP whose size-based estimate is far above that of the
    other tests (:class:`~obscert.crosscheck.sdp_plan.SdpPlan`); it has no verdict."""


@dataclass(frozen=True, eq=False)
class CheckItem:
    """One test of the cross-check.

    Attributes
    ----------
    name : str
        ``"lmi"``, ``"lyapunov"``, ``"decomposition"``, ``"pbh"``, ``"riccati"``,
        ``"exact"``, ``"h2_gain"``, ``"h2_bound"``.
    verdict : str or None
        ``"detectable"``, ``"not_detectable"`` or ``"inconclusive"``; ``None`` for a numeric
        comparison and for a skipped SDP item.
    value : float or None
        The key number: certified rate (certificates), rank (decomposition, exact), PBH
        distance, closed-loop margin (Riccati), relative difference (comparisons).
    detail : str
        What was found, or why it is inconclusive.
    limit : float or None
        Comparisons: the largest relative difference accepted.
    question : Question
        What the item is about (the default verdict: every pair within ``data_rtol``; the
        others: the binary64 numbers as given, or a numeric comparison).
    relation : Relation
        How its verdict stands to the default verdict, set by :func:`cross_check`.
    sdp : SdpPlan or None
        An SDP item (``"lmi"``): the size-based estimate of its cost and whether it ran; a
        skipped item has ``verdict`` ``None`` and relation :attr:`Relation.NOT_RUN`.
    """

    name: str
    verdict: str | None
    value: float | None
    detail: str
    limit: float | None = None
    question: Question = Question.AS_STORED
    relation: Relation = Relation.NO_VERDICT
    sdp: SdpPlan | None = None

    @property
    def skipped(self) -> bool:
        """An SDP item that was not run (:attr:`sdp` says why)."""
        return self.sdp is not None and not self.sdp.run

    def relation_text(self, headline: str | None) -> str:
        """The table's column: the relation to the default verdict ``headline``, and for
        another question what each says (``"detectable as stored; not at data_rtol"``)."""
        if self.relation is Relation.OTHER_QUESTION:
            there = "not at data_rtol" if headline == "not_detectable" else (
                "undecided at data_rtol" if headline == "inconclusive" else f"{headline} at data_rtol")
            return f"{self.verdict} as stored; {there}"
        return self.relation.value

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "verdict": self.verdict, "value": _plain(self.value),
                "detail": self.detail, "limit": self.limit, "question": self.question.value,
                "relation": self.relation.value,
                "sdp": None if self.sdp is None else self.sdp.to_dict()}


@dataclass(frozen=True, eq=False)
class Disagreement:
    """Two tests that contradict each other.

    Attributes
    ----------
    what : str
        Which results disagree.
    values : dict
        The verdicts or numbers per test, and the diagnostic numbers behind the cause.
    likely_cause : str
        The explanation found from the structure (or that none was found).
    """

    what: str
    values: dict[str, Any]
    likely_cause: str

    def to_dict(self) -> dict[str, Any]:
        return {"what": self.what, "values": _plain(self.values), "likely_cause": self.likely_cause}


@dataclass(frozen=True, eq=False)
class CrossCheck:
    """Outcome of :func:`cross_check`.

    Attributes
    ----------
    consistent : bool
        No item contradicts another on the same question, nor the default verdict
        (explained differences do not count).
    items : tuple of CheckItem
        The first is ``"default"``: the verdict of :func:`obscert.certify_detectability`
        with the same tolerances (every pair within ``data_rtol``), the headline.
    disagreements : tuple of Disagreement
    notes : tuple of str
        Inconclusive results with their reasons, skipped tests, evidence worth a look.
    system : LinearSystem
    seconds : float
    explained : tuple of Disagreement
        Verdicts that differ for a documented reason, with the numbers behind it: the exact
        structure of the binary64 data against floating-point verdicts when rounding removed
        exact structure (the exact rank exceeds the tolerance-based rank).
    """

    consistent: bool
    items: tuple[CheckItem, ...]
    disagreements: tuple[Disagreement, ...]
    notes: tuple[str, ...]
    system: LinearSystem = field(repr=False)
    seconds: float = 0.0
    explained: tuple[Disagreement, ...] = ()

    @property
    def verdict(self) -> str | None:
        """The headline: the default verdict (at data precision)."""
        for it in self.items:
            if it.question is Question.DATA_PRECISION:
                return it.verdict
        return None

    def item(self, name: str) -> CheckItem:
        """The item called ``name`` (KeyError if it was not run)."""
        for it in self.items:
            if it.name == name:
                return it
        raise KeyError(f"no cross-check item {name!r}; items: {[i.name for i in self.items]}")

    @property
    def verdicts(self) -> dict[str, str]:
        """``name -> verdict`` of the verdict items."""
        return {i.name: i.verdict for i in self.items if i.verdict is not None}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        s = self.system
        return {"verdict": self.verdict, "consistent": self.consistent,
                "system_fingerprint": s.fingerprint(),
                "n": s.n, "p": s.p, "dt": s.dt, "items": [i.to_dict() for i in self.items],
                "disagreements": [d.to_dict() for d in self.disagreements],
                "explained": [d.to_dict() for d in self.explained],
                "notes": list(self.notes), "seconds": self.seconds}

    def __str__(self) -> str:
        s = self.system
        dom = f"discrete time, dt = {s.dt!r}" if s.discrete else "continuous time"
        head = (f"cross-check of system {s.fingerprint()[:12]} (n = {s.n}, p = {s.p}, {dom}): "
                f"{self.verdict} at data precision (the default verdict); "
                + ("consistent" if self.consistent else
                   f"{len(self.disagreements)} disagreement(s)"))
        rows = [f"  {'test':<14}{'verdict':<16}{'vs default':<40}{'value':<13}detail"]
        for it in self.items:
            value = "-" if it.value is None else f"{it.value:.4g}"
            verdict = it.verdict if it.verdict is not None else "skipped" if it.skipped else (
                "-" if it.limit is None or it.value is None else
                ("agrees" if it.value <= it.limit else "DIFFERS"))
            detail = it.detail if len(it.detail) <= 100 else it.detail[:97] + "..."
            rows.append(f"  {it.name:<14}{verdict:<16}{it.relation_text(self.verdict):<40}"
                        f"{value:<13}{detail}")
        out = [head, *rows]
        if self.disagreements:
            out.append("disagreements:")
            for d in self.disagreements:
                vals = ", ".join(f"{k} = {v}" for k, v in _plain(d.values).items())
                out += [f"  - {d.what}: {vals}", f"    likely cause: {d.likely_cause}"]
        if self.explained:
            out.append("explained differences (not inconsistencies):")
            for d in self.explained:
                vals = ", ".join(f"{k} = {v}" for k, v in _plain(d.values).items())
                out += [f"  - {d.what}: {vals}", f"    cause: {d.likely_cause}"]
        if self.notes:
            out.append("notes:")
            out += [f"  - {n}" for n in self.notes]
        return "\n".join(out)


def _plain(x: Any) -> Any:
    """JSON-safe copy: complex as [re, im], numpy scalars as Python numbers."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x)]
    if isinstance(x, (complex, np.complexfloating)):
        z = complex(x)
        return [z.real, z.imag]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x
