"""Facts the report sentences are built from: parameters, Markov rates, ``rank [A; C]``,
the deciding unobservable mode, and the seed paper's x5 direction.

Every function reads an evaluated problem (its file, observability report and
certificate) and returns numbers or a phrase; none of them decides a verdict.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..tolerances import fmt_rate
from .text import compress_names, fmt, fmt_eig, fmt_eigs

if TYPE_CHECKING:
    from ..certify.certificate import DetectabilityCertificate
    from ..problems import Problem
    from ..structure import ObservabilityReport

__all__ = ["resolved_params", "rates", "rank_AC", "directions", "worst_mode", "mode_cause",
           "stable_text", "x5_check", "certified_rate_text"]

PARAMETER_ATOL = 1e-12
"""Absolute part of the test that a computed eigenvalue equals a model parameter (a Markov rate)."""
PARAMETER_RTOL = 1e-9
"""Relative part of that test: the eigenvalue is computed, the parameter given."""


def resolved_params(problem: Problem) -> dict[str, Any]:
    """The builder keywords of a problem file with the builder's defaults filled in.

    Parameters
    ----------
    problem : obscert.problems.Problem

    Returns
    -------
    dict
        Empty for explicit matrices.
    """
    if problem.builder is None:
        return {}
    from ..models import BUILDERS, builder_parameters

    if problem.builder not in BUILDERS:  # a builder of your own: the file's parameters only
        return dict(problem.params)
    sig = builder_parameters(problem.builder).parameters
    out = {k: p.default for k, p in sig.items() if p.default is not p.empty}
    out.update(problem.params)
    return out


def rates(problem: Problem) -> dict[str, list[float]]:
    """Markov rates of the included sensor groups (``alpha_*``; ``tau_*`` as ``-1/tau``).

    Parameters
    ----------
    problem : obscert.problems.Problem

    Returns
    -------
    dict
        Keyword -> its rates (one per axis); ``tau = inf`` gives rate 0.
    """
    params = resolved_params(problem)
    include = params.get("include")
    out: dict[str, list[float]] = {}
    for key, value in params.items():
        kind, _, group = key.partition("_")
        if kind not in ("alpha", "tau") or value is None or (include is not None and group not in include):
            continue
        vals = [float(x) for x in (value if isinstance(value, (list, tuple)) else [value])]
        out[key] = vals if kind == "alpha" else [0.0 if math.isinf(t) else -1.0 / t for t in vals]
    return out


def rank_AC(rep: ObservabilityReport) -> int:
    """``rank [A; C]`` on the balanced data, with the staircase's threshold.

    It bounds the observability rank: every ``v`` with ``A v = 0, C v = 0`` is unobservable.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport

    Returns
    -------
    int
    """
    M = np.vstack([np.asarray(rep.balancing.A), np.asarray(rep.balancing.C)])
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.count_nonzero(s > rep.rank_evidence.threshold))


def directions(rep: ObservabilityReport, limit: int = 70) -> str:
    """The unobservable directions as text, or their count and states when longer than ``limit``.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport
    limit : int, optional
        Longest text (characters) listed in full.

    Returns
    -------
    str
    """
    texts = [str(c) for c in rep.combinations]
    if sum(len(t) for t in texts) <= limit:
        return "; ".join(texts)
    k = len(texts)
    return f"{k} direction{'s' if k > 1 else ''} in {compress_names(rep.unobservable_states)}"


def worst_mode(rep: ObservabilityReport, cert: DetectabilityCertificate) -> complex | None:
    """The unobservable mode that decides detectability: the witness's eigenvalue if any,
    else the least stable unobservable eigenvalue.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport
    cert : obscert.certify.certificate.DetectabilityCertificate

    Returns
    -------
    complex or None
        ``None`` when every mode is observable.
    """
    if cert.witness is not None:
        return complex(cert.witness.eigenvalue)
    eigs = [complex(z) for z in rep.unobservable_eigenvalues]
    if not eigs:
        return None
    return max(eigs, key=(lambda z: abs(z)) if rep.discrete else (lambda z: z.real))


def mode_cause(problem: Problem, rep: ObservabilityReport, cert: DetectabilityCertificate) -> str:
    """Why no certificate of detectability exists: where the deciding mode lies.

    Parameters
    ----------
    problem : obscert.problems.Problem
        Its Markov rates name the cause (a positive rate, a zero rate).
    rep : obscert.structure.ObservabilityReport
    cert : obscert.certify.certificate.DetectabilityCertificate

    Returns
    -------
    str
    """
    z = worst_mode(rep, cert)
    if z is None:
        return "no unobservable mode, yet no certificate"
    margin = rep.stability_margin
    found = rates(problem)
    if rep.discrete:
        where = "on" if abs(abs(z) - 1.0) <= margin else ("outside" if abs(z) > 1.0 else "inside")
        text = f"the unobservable mode at z = {fmt_eig(z, 0.0)} lies {where} the unit circle"
        return text + ("" if where != "inside"
                       else f", not below the requested factor {fmt(cert.requested_rate)}")
    if abs(z.real) <= margin:
        zero = [k for k, v in found.items() if any(x == 0.0 for x in v)]
        what = "random constants" if len(zero) > 1 else "a random constant"
        value = "inf" if zero and zero[0].startswith("tau") else "0"
        note = f" ({' and '.join(zero)} = {value}: {what})" if zero else ""
        return f"the unobservable mode at {fmt_eig(z, margin)} is marginal, not Hurwitz{note}"
    if z.real > 0:
        same = [k for k, v in found.items()
                if any(abs(x - z.real) <= PARAMETER_RTOL * max(1.0, abs(x)) for x in v)]
        note = (f" (positive Markov rate {' = '.join(same)} = {fmt(z.real)}: the state grows)"
                if same else "")
        return f"the unobservable mode at {fmt_eig(z, margin)} is unstable{note}"
    return (f"the unobservable mode at {fmt_eig(z, margin)} is slower than the requested decay rate "
            f"{fmt(cert.requested_rate)}")


def stable_text(rep: ObservabilityReport) -> str:
    """Why the system is detectable: every mode observable, or the unobservable ones stable.

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport

    Returns
    -------
    str
        Includes the best decay rate (factor) any observer can reach when modes are unobservable.
    """
    margin = rep.stability_margin
    if rep.observable:
        unstable = [m.value.real for m in rep.modes if not rep.discrete and m.value.real > margin]
        extra = (f" although A has unstable modes (Re up to {fmt(max(unstable))})" if unstable else "")
        return "every mode is observable, so detectable" + extra
    eigs = fmt_eigs(rep.unobservable_eigenvalues, margin)
    if rep.discrete:
        best = max(abs(complex(z)) for z in rep.unobservable_eigenvalues)
        return (f"the unobservable modes ({eigs}) are inside the unit circle; "
                f"no observer beats factor {fmt(best)}")
    best = -max(complex(z).real for z in rep.unobservable_eigenvalues)
    return f"the unobservable modes ({eigs}) are strictly stable; no observer decays faster than {fmt(best)}"


def x5_check(problem: Problem, rep: ObservabilityReport) -> tuple[float, complex] | None:
    """Seed eq. (13): distance of the paper's x5 coefficient vector to ker O, and A22's eigenvalue.

    Only for the 5-state augmented single channel with one unobservable direction; x5 =
    -(1/g) alpha - (alpha_w/g) d_omega + d_w, in the state order [alpha, V, R, d_omega, d_w].

    Parameters
    ----------
    problem : obscert.problems.Problem
    rep : obscert.structure.ObservabilityReport

    Returns
    -------
    tuple of (float, complex) or None
        Relative distance and the unobservable eigenvalue; ``None`` when not applicable.
    """
    params = resolved_params(problem)
    if problem.builder != "single_channel_augmented" or rep.n != 5 or rep.rank != 4:
        return None
    g, aw = float(params["g"]), float(params["alpha_accel"])
    d = np.array([-1.0 / g, 0.0, 0.0, -aw / g, 1.0])
    V = np.asarray(rep.unobservable_basis)
    dist = float(np.linalg.norm(d - V @ (V.T @ d)) / np.linalg.norm(d))
    return dist, complex(rep.unobservable_eigenvalues[0])


def certified_rate_text(cert: DetectabilityCertificate, discrete: bool, scale: float) -> str:
    """``"decay rate a >= 0.308"`` or ``"factor rho <= 0.95"`` of a detectable certificate
    (:func:`obscert.tolerances.fmt_rate`; ``scale`` is ``||A||_2``): its best certified rate,
    followed by ``"(structure+riccati pair)"`` when the alternative pair certifies it.

    Raises
    ------
    RuntimeError
        When the certificate has no decay rate (an internal error for a detectable one).
    """
    if cert.best_decay_rate is None:
        raise RuntimeError("internal error: a detectable certificate without its decay rate")
    text = ("factor " if discrete else "decay rate ") + fmt_rate(cert.best_decay_rate, scale, discrete)
    alt = cert.alternative
    if alt is not None and alt.decay_rate == cert.best_decay_rate != cert.decay_rate:
        text += f" ({alt.route} pair)"
    return text
