"""The rows of the claim analysis: what obscert finds, how it is certified, why it differs.

:func:`compare` assembles the sentence "why they differ" from the numbers: the rank
against the claim and the bound ``rank O <= rank [A; C]``, the unobservable directions and
their eigenvalues against the stability boundary (Hautus: detectable iff every
unobservable mode is strictly stable) and the parameters of the file; :func:`finds` and
:func:`certified_by` are the cells of what obscert finds and how; :func:`with_row` puts
them into the :class:`~obscert.report.claims.ReportRow` of a case.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..tolerances import fmt_small
from .claims import Case, ReportRow
from .facts import (
    PARAMETER_ATOL,
    PARAMETER_RTOL,
    certified_rate_text,
    directions,
    mode_cause,
    rank_AC,
    resolved_params,
    stable_text,
    x5_check,
)
from .text import display_path, fmt_eig, fmt_eigs, params_text

if TYPE_CHECKING:
    from ..certify.certificate import DetectabilityCertificate
    from ..structure import ObservabilityReport

__all__ = ["compare", "finds", "certified_by", "with_row"]

DIRECTION_MISMATCH = 1e-8
"""Largest relative distance of the paper's ``x5`` to ``ker O`` at which the direction is ``x5``."""


def _rank_part(case: Case, siblings: Sequence[Case]) -> tuple[list[str], list[str]]:
    """What agrees and what differs about rank and observability."""
    ref, prob, rep = case.ref, case.problem, case.outcome.report
    if ref.rank is None and ref.observable is None:
        return [], []
    want = ref.rank if ref.rank is not None else (rep.n if ref.observable else None)
    same = rep.rank == want if want is not None else not rep.observable
    if same:
        return [f"rank {rep.rank}" if ref.rank is not None else
                ("observable" if rep.observable else "not observable")], []
    head = (f"rank {rep.rank}, not {want}" if ref.rank is not None else
            f"not observable (rank {rep.rank} of {rep.n})" if not rep.observable else
            f"observable (rank {rep.n})")
    if want is None or rep.rank < want:
        head += f": {directions(rep)} unobservable with {params_text(prob)}"
        r_ac = rank_AC(rep)
        if want is not None and r_ac < want:
            k = rep.n - r_ac
            head += (f"; rank [A; C] = {r_ac} caps it: {k} direction{'s have' if k > 1 else ' has'} "
                     f"A v = 0, C v = 0")
    else:
        head += f": {'no' if rep.observable else 'fewer'} unobservable directions with {params_text(prob)}"
    if want is not None and len(siblings) > 1:
        ranks: dict[int, int] = {}
        for s in siblings:
            ranks[s.outcome.report.rank] = ranks.get(s.outcome.report.rank, 0) + 1
        summary = ", ".join(f"{r} in {c}" for r, c in sorted(ranks.items(), reverse=True))
        if want not in ranks:
            head += f" (no convention offered gives {want}: rank {summary} of {len(siblings)} readings)"
    return [], [head]


def compare(case: Case, siblings: Sequence[Case]) -> tuple[bool | None, str]:
    """Whether obscert's findings agree with the reference, and the sentence saying why (not).

    Parameters
    ----------
    case : Case
    siblings : sequence of Case
        The readings of the same model under other conventions (``[case]`` when none).

    Returns
    -------
    agrees : bool or None
        ``None`` when the reference claims nothing that can be compared.
    why : str
        ``"Agrees: ..."`` or ``"Differs: ... As claimed: ..."``.
    """
    ref, prob = case.ref, case.problem
    rep, cert = case.outcome.report, case.outcome.certificate
    ok, bad = _rank_part(case, siblings)
    x5 = x5_check(prob, rep)
    if x5 is not None and x5[0] < DIRECTION_MISMATCH:
        aw = float(resolved_params(prob)["alpha_accel"])
        same = abs(x5[1] - aw) <= PARAMETER_ATOL + PARAMETER_RTOL * abs(aw)
        ok.append("the unobservable direction is the paper's x5 (times -g)"
                  + (" with eigenvalue alpha_w" if same else ""))
    if ref.states:
        missing = [s for s in ref.states if s not in rep.unobservable_states]
        if missing:
            bad.append(f"the unobservable part does not touch {', '.join(missing)}")
        else:
            ok.append(f"the unobservable part contains {', '.join(ref.states)}")
    verdict = str(cert.verdict)
    if verdict == "inconclusive":
        bad.append("inconclusive: " + cert.reason.split(";")[0])
    elif ref.detectable is True and verdict == "not_detectable":
        bad.append("not detectable: " + mode_cause(prob, rep, cert))
    elif ref.detectable is False and verdict == "detectable":
        bad.append("detectable: " + stable_text(rep))
    elif verdict == "detectable":
        ok.append(stable_text(rep) if ref.detectable is None else "detectable: " + stable_text(rep))
    elif ref.detectable is False:
        ok.append("not detectable: " + mode_cause(prob, rep, cert))
    else:
        bad.append("not detectable: " + mode_cause(prob, rep, cert))
    if not ok and not bad:
        return None, "nothing to compare"
    as_ = "As claimed" if case.claim else "As expected"
    if not bad:
        return True, f"Agrees: {'; '.join(ok)}."
    return False, f"Differs: {'; '.join(bad)}." + (f" {as_}: {'; '.join(ok)}." if ok else "")


def finds(rep: ObservabilityReport, cert: DetectabilityCertificate) -> str:
    """The "obscert finds" cell: rank (and whether it is fragile), observability, verdict,
    unobservable eigenvalues.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport
    cert : obscert.certify.certificate.DetectabilityCertificate

    Returns
    -------
    str
    """
    verdict = str(cert.verdict).replace("_", " ")
    text = f"rank {rep.rank} of {rep.n}, {'observable, ' if rep.observable else ''}{verdict}"
    if rep.rank_evidence.fragile:
        text += f" (fragile rank: the neighbouring decision gives {rep.rank_evidence.alternative_rank})"
    if not rep.observable:
        text += f"; unobservable eigenvalues {fmt_eigs(rep.unobservable_eigenvalues, rep.stability_margin)}"
    return text


def certified_by(rep: ObservabilityReport, cert: DetectabilityCertificate) -> str:
    """The "how it is certified" cell: the verified evidence behind the verdict.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport
    cert : obscert.certify.certificate.DetectabilityCertificate

    Returns
    -------
    str
    """
    verdict = str(cert.verdict)
    if verdict == "detectable":
        bound = certified_rate_text(cert, rep.discrete,
                                    float(np.linalg.norm(np.asarray(cert.system.A), 2)))
        return f"{cert.verification}: P > 0 and gain L verified ({cert.solver.method}); {bound}"
    if verdict == "not_detectable" and cert.witness is not None:
        w = cert.witness
        lam = fmt_eig(complex(w.eigenvalue), 0.0)
        av = "A v = 0" if lam == "0" else f"A v = ({lam}) v"
        if w.exact:
            return f"exact: rational witness {av}, C v = 0"
        return f"{cert.verification}: witness {av}, C v = 0, backward error {fmt_small(w.backward_error)}"
    return "not certified"


def with_row(case: Case, siblings: Sequence[Case]) -> Case:
    """``case`` with its :class:`ReportRow` filled in.

    Parameters
    ----------
    case : Case
    siblings : sequence of Case
        As in :func:`compare`.

    Returns
    -------
    Case
    """
    rep, cert, prob = case.outcome.report, case.outcome.certificate, case.problem
    agrees, why = compare(case, siblings)
    w = cert.witness
    row = ReportRow(
        claim=case.claim, problem=prob.name, file=display_path(prob.path), paper_says=case.ref.text,
        finds=finds(rep, cert), certified_by=certified_by(rep, cert), why=why, agrees=agrees,
        n=rep.n, rank=rep.rank, verdict=str(cert.verdict), verification=cert.verification,
        decay_rate=cert.best_decay_rate, discrete=rep.discrete,
        unobservable_eigenvalues=tuple(complex(z) for z in rep.unobservable_eigenvalues),
        backward_error=None if w is None else float(w.backward_error),
        expectations_ok=case.outcome.passed,
        expectations=tuple(r.message for r in case.outcome.results if not r.ok),
        figure=case.figure, seconds=case.seconds,
        distance_lower=None if cert.distance is None else float(cert.distance.lower),
        distance_upper=None if cert.distance is None else float(cert.distance.upper),
        data_rtol=cert.data_rtol, coarse_verdict=case.coarse[0], coarse_by=case.coarse[1])
    return Case(case.problem, case.outcome, case.claim, case.ref, case.figure, case.seconds, row,
                case.coarse)

