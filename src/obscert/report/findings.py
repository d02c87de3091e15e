"""The paper-specific sections of a reproduction report: "What a careful reading finds" and "Units".

Each finding is stated only when the evaluated problem files support it: the C2 parameter
rule, the refuted detectability claims (positive or zero Markov rates), the C6 rank bound
``rank O <= rank [A; C]``, the redundant error quaternion, and the unstated units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..tolerances import fmt_rate
from .claims import Case
from .facts import PARAMETER_ATOL, PARAMETER_RTOL, rank_AC, rates, resolved_params, worst_mode
from .text import compress_names, fmt, fmt_value

__all__ = ["findings_md", "units_md", "case_names"]

EARTH_RADIUS = 6.371e6
"""Earth radius in metres, the default of :func:`obscert.models.sins16`."""


def case_names(cases: Sequence[Case]) -> str:
    """Problem names as inline code, comma-separated (``"none"`` for no case).

    Parameters
    ----------
    cases : sequence of Case

    Returns
    -------
    str
    """
    return ", ".join(f"`{c.problem.name}`" for c in cases) or "none"


def _rate_of(case: Case) -> list[float]:
    return [x for v in rates(case.problem).values() for x in v]


def _row_decay_rate(case: Case) -> float:
    """The certified decay rate of a case's detectable row (a sort key)."""
    rate = None if case.row is None else case.row.decay_rate
    if rate is None:
        raise RuntimeError(f"internal error: {case.problem.name}: a detectable row without its "
                           "decay rate")
    return rate


def _c2_finding(cases: Sequence[Case]) -> list[str]:
    c2 = [c for c in cases if c.problem.builder == "single_channel_augmented" and c.problem.system.n == 5]
    if not c2:
        return []
    pairs = [(c, float(resolved_params(c.problem)["alpha_gyro"]),
              float(resolved_params(c.problem)["alpha_accel"])) for c in c2]
    rule = all((c.outcome.report.rank == 4) == (ag == aw or aw == 0.0) for c, ag, aw in pairs)
    eig = all(abs(complex(c.outcome.report.unobservable_eigenvalues[0]) - aw)
              <= PARAMETER_ATOL + PARAMETER_RTOL * abs(aw)
              for c, ag, aw in pairs if c.outcome.report.rank == 4)
    listing = "; ".join(f"`{c.problem.name}` ({fmt(ag)}, {fmt(aw)}): rank {c.outcome.report.rank}"
                        for c, ag, aw in pairs)
    return ["- **C2 holds only on special parameter sets.** (alpha_omega, alpha_w) and the rank "
            f"found: {listing}."
            + (" In every reading rank 4 occurs exactly when alpha_omega = alpha_w or "
               "alpha_w = 0" if rule else "")
            + (", and the unobservable eigenvalue is then alpha_w itself" if eig else "") + "."]


def _detectability_finding(cases: Sequence[Case]) -> list[str]:
    claimed = [c for c in cases if c.ref.detectable is True and c.claim]
    if not claimed:
        return []
    good = [c for c in claimed if c.row is not None and c.row.verdict == "detectable"]
    refuted = [c for c in claimed if c.row is not None and c.row.verdict == "not_detectable"]
    pos = [c for c in refuted if (worst_mode(c.outcome.report, c.outcome.certificate) or 0).real
           > c.outcome.report.stability_margin]
    zero = [c for c in refuted if c not in pos]
    neg = [c for c in good if not c.outcome.report.observable]
    obs = [c for c in good if c.outcome.report.observable]
    text = (f"- **Detectability needs strictly stable unobservable modes** (Hautus: every "
            f"unobservable eigenvalue in the open left half plane). The paper says "
            f"\"detectable\" in {len(claimed)} readings. Verified witnesses refute it in "
            f"{len(refuted)}:")
    if pos:
        text += (f" an unobservable eigenvalue is positive in {case_names(pos)} (the printed "
                 f"positive rates make the Markov states grow);")
    if zero:
        text += (f" it is 0 in {case_names(zero)} (zero rates make the sensor errors random "
                 f"constants: a marginal mode, not Hurwitz);")
    text = text.rstrip(";:") + "."
    if neg:
        text += (f" It is certified where the unobservable modes are strictly stable, "
                 f"{case_names(neg)} (rates read as alpha = -1/tau < 0)")
        text += f", and where the model is observable, {case_names(obs)}." if obs else "."
    elif obs:
        text += f" It is certified where the model is observable: {case_names(obs)}."
    return [text]


def _c6_finding(cases: Sequence[Case]) -> list[str]:
    c6 = [c for c in cases if c.claim == "C6" and c.ref.rank is not None and _rate_of(c)
          and all(x == 0.0 for x in _rate_of(c))]
    if not c6:
        return []
    want = c6[0].ref.rank
    ranks: dict[int, list[Case]] = {}
    for c in c6:
        ranks.setdefault(c.outcome.report.rank, []).append(c)
    caps = [rank_AC(c.outcome.report) for c in c6]
    capped = all(r == c.outcome.report.rank for r, c in zip(caps, c6))
    found = "; ".join(f"rank {r} in {len(v)} ({case_names(v)})"
                      for r, v in sorted(ranks.items(), reverse=True))
    claimed_states = c6[0].ref.states
    common = [s for s in c6[0].problem.system.state_names
              if all(s in c.outcome.report.unobservable_states for c in c6)]
    text = (f"- **C6: the rank is never {want}.** Over the {len(c6)} zero-rate readings "
            f"(every convention offered, level or not): {found}.")
    if capped:
        text += (f" In each the rank equals rank [A; C], its upper bound (every v with "
                 f"A v = 0, C v = 0 is unobservable), and rank [A; C] <= {max(caps)} in every "
                 f"reading: with zero rates the six Markov rows of A vanish, so no convention "
                 f"offered can reach {want}.")
    if claimed_states and all(s in common for s in claimed_states):
        text += (f" The unobservable part does contain {', '.join(claimed_states)}, but in "
                 f"every reading it touches {compress_names(common)}.")
    return [text + " See [Conventions](#conventions-the-paper-leaves-open)."]


def findings_md(cases: Sequence[Case]) -> list[str]:
    """The section "What a careful reading finds" as Markdown lines.

    Parameters
    ----------
    cases : sequence of Case
        Evaluated cases with their rows.

    Returns
    -------
    list of str
        Empty when no finding applies.
    """
    out = ["## What a careful reading finds", ""]
    out += _c2_finding(cases) + _detectability_finding(cases) + _c6_finding(cases)
    if any(c.problem.builder == "sins16" for c in cases):
        out.append(
            "- **The 4-component error quaternion is redundant.** Its unit norm (eq. 1) is not "
            "imposed by the linear model, so the 16 states carry four attitude coordinates for "
            "three attitude degrees of freedom. It is kept as "
            "printed for the paper's models; the standard 3-component (phi-angle) model is the "
            "`ned15` builder.")
        out.append("- **The units are unstated and the numbers are large;** see [Units](#units).")
    return out + [""] if len(out) > 2 else []


def units_md(cases: Sequence[Case]) -> list[str]:
    """The section "Units" (the paper's numbers read in SI units) as Markdown lines.

    Parameters
    ----------
    cases : sequence of Case

    Returns
    -------
    list of str
        Empty unless some case uses the 16-state ``sins16`` builder.
    """
    if not any(c.problem.builder == "sins16" for c in cases):
        return []
    from ..models import sins16
    from ..models.seed import SEED_DATA

    d = SEED_DATA
    gyro = np.array(d["gyro_error"])
    deg_h = gyro * 180.0 / math.pi * 3600.0
    q = np.array(d["quaternion_error"])
    angle = 2.0 * math.degrees(math.asin(float(np.linalg.norm(q))))
    A = np.asarray(sins16().A)
    nz = np.abs(A[A != 0])
    g, radius = 9.81, EARTH_RADIUS
    observable = sorted((c for c in cases if c.problem.builder == "sins16" and c.row is not None
                         and c.row.verdict == "detectable" and c.outcome.report.observable),
                        key=_row_decay_rate)
    taus = ", ".join(fmt(1.0 / a, 4) for a in d["alpha_gyro"])
    rates_line = (
        f"- Certified decay rates of the observable 16-state readings are small, from "
        f"{_rate(observable[0])} 1/s (`{observable[0].problem.name}`) to "
        f"{_rate(observable[-1])} 1/s (`{observable[-1].problem.name}`). They are "
        "what the verified (P, L) proves, not a limit: an observable pair admits any decay "
        "rate with a suitable gain." if observable else
        "- No 16-state reading here is observable and certified.")
    return ["## Units", "",
            "The paper states no units; the numbers are reproduced as printed and read in SI "
            "units (rad, s, m). What they mean then:", "",
            f"- Gyro errors {fmt_value(tuple(d['gyro_error']))} rad/s are "
            f"{fmt_value(tuple(round(float(x)) for x in deg_h))} deg/h "
            f"(the largest is {fmt(float(gyro.max()) * 180.0 / math.pi)} deg/s). Navigation-grade "
            "gyro biases are of order 0.01 deg/h and tactical-grade 1-100 deg/h (Groves 2013, "
            "ch. 4): the printed errors are very large. They enter A_ll only, as the rotation "
            "rate of the error quaternion.",
            f"- Markov parameters {fmt_value(tuple(d['alpha_gyro']))} 1/s: as printed (positive) the "
            f"processes grow with e-folding times {taus} s; read as alpha = -1/tau they are stable "
            f"with correlation times {taus} s.",
            f"- Specific force {fmt_value(tuple(d['specific_force']))} m/s^2 with the navigation y "
            "axis vertical (9.8 is the reaction to gravity).",
            f"- Error quaternion vector part {fmt_value(tuple(d['quaternion_error']))}: norm "
            f"{fmt(float(np.linalg.norm(q)))}, a rotation of {fmt(angle)} deg, not a small error.",
            f"- A_VR = g/R_3 = {fmt(g / radius)} 1/s^2 (printed g/R; the free-air gradient is 2g/R), "
            f"giving the vertical-channel eigenvalues +-sqrt(g/R_3) = +-{fmt(math.sqrt(g / radius))} 1/s.",
            f"- The nonzero entries of A span {fmt(float(nz.min()))} .. {fmt(float(nz.max()))} "
            f"(ratio {fmt(float(nz.max() / nz.min()))}): obscert balances the states by powers of "
            "two before every rank decision and verifies every certificate on the original data.",
            rates_line, ""]


def _rate(case: Any) -> str:
    """The certified rate of a case as a proven lower bound, digits as in the case section."""
    scale = float(np.linalg.norm(np.asarray(case.problem.system.A), 2))
    return fmt_rate(case.row.decay_rate, scale)[len("a >= "):]
