"""Markdown rendering of a report: header, claims at a glance, summary, conventions, cases.

:func:`markdown` lays out the document from evaluated cases (rows filled in by
:func:`obscert.report.comparison.with_row`).  The Markdown carries no timings and no dates,
so that it is reproducible.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..tolerances import ROUNDING_LEVEL, fmt_bracket, fmt_small, margin_texts
from .claims import COLUMNS, CONVENTIONS, PAPER_CLAIMS, PRINTED_PRECISION, Case, convention_groups
from .facts import certified_rate_text, rank_AC, x5_check
from .findings import case_names, findings_md, units_md
from .flights import FlightCase, flights_md
from .text import compress_names, fmt, fmt_eig, fmt_eigs, fmt_value, md_anchor, md_table, params_text

if TYPE_CHECKING:
    from ..certify.certificate import DetectabilityCertificate
    from ..structure import ObservabilityReport

__all__ = ["markdown", "glance_md", "conventions_md", "case_md", "certificate_detail",
           "precision_md", "distance_detail"]


def glance_md(cases: Sequence[Case]) -> list[str]:
    """The section "Claims at a glance": per paper claim, the readings where it holds and fails.

    Parameters
    ----------
    cases : sequence of Case

    Returns
    -------
    list of str
        Empty when no case reproduces a claim of :data:`~obscert.report.claims.PAPER_CLAIMS`.
    """
    rows = []
    for cid, (case, says) in PAPER_CLAIMS.items():
        mine = [c for c in cases if c.claim == cid]
        if not mine:
            continue
        hold = [c for c in mine if c.row is not None and c.row.agrees]
        fail = [c for c in mine if c.row is not None and c.row.agrees is False]
        rows.append((cid, case, says, len(mine), f"{len(hold)} of {len(mine)}: {case_names(hold)}",
                     case_names(fail)))
    if not rows:
        return []
    return ["## Claims at a glance", "",
            "Each claim of the paper is checked under every reading in the problem files; a "
            "reading *holds* when rank, observability and detectability all agree with the claim.", ""] + \
        md_table(("claim", "case", "the paper states", "readings", "holds in", "fails in"), rows)


def conventions_md(cases: Sequence[Case]) -> list[str]:
    """The section "Conventions the paper leaves open": keywords and their effect per model.

    Parameters
    ----------
    cases : sequence of Case

    Returns
    -------
    list of str
        Empty when no model is read under more than one convention.
    """
    groups = convention_groups(cases)
    if not groups:
        return []
    from ..models import builder_parameters

    out = ["## Conventions the paper leaves open", ""]
    for builder, conv in CONVENTIONS.items():
        if not any(k[0] == builder for k in groups):
            continue
        sig = builder_parameters(builder).parameters
        out.append(f"Each convention is a keyword of `{builder}`; its default is the literal "
                   "reading of the printed blocks.")
        out.append("")
        out += md_table(("keyword", "meaning", "default (literal reading)"),
                        [(f"`{k}`", text, fmt_value(sig[k].default)) for k, text in conv.items()])
    for (builder, _), members in groups.items():
        conv = CONVENTIONS[builder]
        base = [c for c in members if not any(k in c.problem.params for k in conv)]
        head = base[0] if base else members[0]
        out += [f"### Readings of `{head.problem.name}`", ""]
        rows = []
        for c in members:
            assert c.row is not None
            changed = {k: v for k, v in c.problem.params.items() if k in conv}
            rows.append((", ".join(f"{k} = {fmt_value(v)}" for k, v in changed.items()) or "literal reading",
                         f"`{c.problem.name}`", f"{c.row.rank} of {c.row.n}", c.row.verdict,
                         fmt_eigs(c.outcome.report.unobservable_eigenvalues,
                                  c.outcome.report.stability_margin) or "-"))
        out += md_table(("convention", "problem", "rank", "verdict", "unobservable eigenvalues"), rows)
        by_rank: dict[int, list[str]] = {}
        for c, r in zip(members, rows):
            by_rank.setdefault(c.outcome.report.rank, []).append(r[0])
        summary = "; ".join(f"rank {r} in {len(v)} of {len(members)} readings: {', '.join(v)}"
                            for r, v in sorted(by_rank.items(), reverse=True))
        want = head.ref.rank
        claim = ""
        if want is not None and head.claim:
            hits = len(by_rank.get(want, []))
            claim = f" The paper's rank {want} is found in {hits} of {len(members)} readings."
        out += [f"Effect: {summary}.{claim}", ""]
    return out


def _verdict_words(verdict: str) -> str:
    return verdict.replace("_", " ")


def precision_md(cases: Sequence[Case]) -> list[str]:
    """The section "Verdicts at the data's precision": per case the proven bracket of the
    relative distance to non-detectability and the verdict at :data:`PRINTED_PRECISION`.

    Parameters
    ----------
    cases : sequence of Case
        With their rows.

    Returns
    -------
    list of str
    """
    rows, kept = [], 0
    for c in cases:
        r = c.row
        assert r is not None
        bracket = ("-" if r.distance_lower is None or r.distance_upper is None else
                   fmt_bracket(r.distance_lower, r.distance_upper))
        coarse = r.coarse_verdict or "-"
        same = coarse == r.verdict
        kept += same
        how = "bracket" if r.coarse_by == "bracket" else f"certified at {PRINTED_PRECISION:g}"
        rows.append((f"[{r.problem}](#{md_anchor(r.problem)})", _verdict_words(r.verdict),
                     bracket, f"{_verdict_words(coarse)} ({how})",
                     "yes" if same else "no"))
    rtols = sorted({f"{c.row.data_rtol:g}" for c in cases if c.row is not None and
                    c.row.data_rtol is not None})
    at = " and ".join(rtols) or "the binary64 numbers"
    return ["## Verdicts at the data's precision", "",
            "A verdict is a statement about every system within the data's relative precision "
            "`data_rtol`, measured on the balanced pair (A_b = D^-1 A D, C_b = E^-1 C D): "
            "*detectable* needs a proven lower bound of the relative distance "
            "||[dA; dC]||_2 / ||[A_b; C_b]||_2 to the nearest non-detectable pair above it, "
            "*not detectable* a verified witness perturbation at most that large. The "
            f"verdicts above are decided at data_rtol = {at}. The bracket below is the proven "
            "one (rounded outward; a bound at rounding level is shown as the weaker 0 or "
            "1e-12); it is the bracket that decided the verdict, so a bound the verdict did "
            "not need may be loose. The paper prints its data with 1-3 significant digits: "
            f"at data_rtol = {PRINTED_PRECISION:g} a model whose distance is below that is "
            "indistinguishable, within its printed data, from one that is not detectable. "
            "The verdict there comes from the bracket when it already decides, else from a "
            f"certification at data_rtol = {PRINTED_PRECISION:g}.", ""] + \
        md_table(("problem", "verdict", "distance to non-detectability (relative)",
                  f"verdict at data_rtol = {PRINTED_PRECISION:g}", "survives"), rows) + \
        [f"{kept} of {len(rows)} verdicts survive data_rtol = {PRINTED_PRECISION:g}.", ""]


def distance_detail(c: Case) -> str:
    """The case bullet on the distance to non-detectability (bracket and its proofs).

    Parameters
    ----------
    c : Case
        With its row.

    Returns
    -------
    str
    """
    cert, r = c.outcome.certificate, c.row
    assert r is not None
    d = cert.distance
    if d is None:
        return "- **Distance to non-detectability:** not computed."
    at = (f"decided at data_rtol = {cert.data_rtol:g}" if cert.data_rtol is not None
          else "robust=False")
    low = ("lower end from a verified bounded-real (robust) certificate"
           if d.lower_method.startswith("certificate") else
           "lower end from the global covering bound" if d.lower_method.startswith("covering")
           else "no lower bound was needed for the verdict")
    how = "bracket" if r.coarse_by == "bracket" else f"certified at {PRINTED_PRECISION:g}"
    return (f"- **Distance to non-detectability:** {fmt_bracket(d.lower, d.upper)} relative to "
            f"||[A_b; C_b]||_2 ({at}; {low}; upper end from a verified witness "
            f"perturbation). At data_rtol = {PRINTED_PRECISION:g}: "
            f"{_verdict_words(r.coarse_verdict)} ({how}).")


def certificate_detail(rep: ObservabilityReport, cert: DetectabilityCertificate) -> str:
    """The evidence of a certificate in one sentence (margins, or the witness and its residuals).

    Parameters
    ----------
    rep : obscert.structure.ObservabilityReport
    cert : obscert.certify.certificate.DetectabilityCertificate

    Returns
    -------
    str
    """
    v = str(cert.verdict)
    if v == "detectable":
        m = cert.margins
        scale = float(np.linalg.norm(np.asarray(cert.system.A), 2))
        what = certified_rate_text(cert, rep.discrete, scale)
        norm_p = float(np.linalg.norm(np.asarray(cert.P), 2)) if cert.P is not None else 1.0
        parts = [what] + [f"{k.replace('_', ' ')} {t}" for k, t in margin_texts(m, scale, norm_p).items()
                          if k != "margin"]
        return "; ".join(parts) + "."
    if v == "not_detectable" and cert.witness is not None:
        w = cert.witness
        scale = float(np.linalg.norm(np.asarray(cert.system.A), 2))
        text = (f"witness eigenvalue {fmt_eig(complex(w.eigenvalue), 0.0)}; residuals |Av - lambda v| "
                f"{fmt_small(w.residual_eig, scale, scale_name='||A||')}, |Cv| "
                f"{fmt_small(w.residual_output, scale, scale_name='||A||')}; backward error "
                f"{fmt_small(w.backward_error)}")
        if w.exact and w.rational is not None:
            text += f"; exact rational eigenvalue {w.rational[0]}"
        return text + "."
    return f"Reason: {cert.reason}"


def case_md(c: Case, level: str = "####") -> list[str]:
    """The detailed section of one case (model, claim, rank evidence, certificate, figure).

    Parameters
    ----------
    c : Case
        With its row.
    level : str, optional
        Markdown heading marker of the section.

    Returns
    -------
    list of str
    """
    p, rep, cert, row = c.problem, c.outcome.report, c.outcome.certificate, c.row
    assert row is not None
    ev = rep.rank_evidence
    kind = "discrete time, dt = " + fmt(p.system.dt) if p.system.dt is not None else "continuous time"
    model = (f"`{p.builder}` with {params_text(p)}" if p.builder else "explicit matrices")
    out = [f"{level} {p.name}", "",
           f"File `{row.file}`; {p.source}." if p.source else f"File `{row.file}`.", ""]
    if p.description:
        out += [p.description, ""]
    # the evidence's kept and dropped values are relative to its scale already; an exact
    # zero and a value at rounding level read the same (the difference is rounding)
    if rep.rank == rep.n and ev.largest_dropped == 0:
        gap = "no singular value dropped"
    elif ev.largest_dropped <= ROUNDING_LEVEL:  # the gap would be a ratio to noise
        gap = "largest dropped below 1e-12 (rounding level)" + (" (weak)" if ev.weak else "")
    else:
        gap = f"largest dropped {ev.largest_dropped:.1e}, gap {ev.gap:.1e}" + (
            " (weak)" if ev.weak else "")
    out += [f"- **Model:** {model}; {rep.n} states, {p.system.p} outputs, {kind}.",
            f"- **{'Paper says' if c.claim else 'File expects'}:** {c.ref.text}",
            f"- **Rank:** {rep.rank} of {rep.n} (orthogonal staircase on balanced data; singular "
            f"values relative to the scale {fmt(ev.scale)}: smallest kept {ev.smallest_kept:.1e}, "
            f"{gap}; threshold {fmt(ev.threshold / ev.scale if ev.scale else 0.0)}); "
            f"rank [A; C] = {rank_AC(rep)}."
            + (f" Fragile: decided within a factor {fmt(ev.deciding_ratio, 2)} of the threshold; the "
               f"neighbouring decision gives rank {ev.alternative_rank}." if ev.fragile else "")]
    if not rep.observable:
        dirs = "; ".join(f"`{x}`" for x in rep.combinations)
        out += [f"- **Unobservable:** states {compress_names(rep.unobservable_states)}; directions {dirs}; "
                f"eigenvalues {fmt_eigs(rep.unobservable_eigenvalues, rep.stability_margin)} "
                f"(stability margin {fmt(rep.stability_margin)})."]
    x5 = x5_check(p, rep)
    if x5 is not None:
        out.append(f"- **Paper's x5** = -(1/g) alpha - (alpha_w/g) d_omega + d_w: relative distance of "
                   f"its coefficient vector to the unobservable subspace {fmt_small(x5[0])}; unobservable "
                   f"eigenvalue {fmt_eig(x5[1], 0.0)} (paper: dx5/dt = alpha_w x5).")
    out.append(f"- **Certificate:** {row.verdict} ({cert.verification}, {cert.solver.method}). "
               + certificate_detail(rep, cert))
    out.append(distance_detail(c))
    failed = [r.message for r in c.outcome.results if not r.ok]
    checked = ", ".join(r.key for r in c.outcome.results)
    out.append("- **Expectations:** " + (f"FAILED: {'; '.join(failed)}" if failed else
                                        f"{checked}: all hold" if checked else "none"))
    out.append(f"- **Comparison:** {row.why}")
    if p.expect.note:
        out.append(f"- **Note (problem file):** {' '.join(p.expect.note.split())}")
    return out + ["", f"![{p.name}: (a) staircase singular values, (b) eigenvalues, (c) unobservable "
                      f"directions]({c.figure})", ""]


def markdown(cases: Sequence[Case], title: str, command: str, versions: Mapping[str, str],
             flights: Sequence[FlightCase] = (), parametric: Sequence[str] = ()) -> str:
    """The whole Markdown report of one folder of problem files.

    Parameters
    ----------
    cases : sequence of Case
        Evaluated cases with their rows, in report order.
    title : str
        The level-1 heading.
    command : str
        The command that regenerates the report (shown in the header and at the end).
    versions : mapping of str to str
        Package versions for the section "Reproducibility".
    flights : sequence of FlightCase, optional
        ``[flight]`` problems of the folder: the section "Flights"
        (:func:`obscert.report.flights.flights_md`) before "Reproducibility".
    parametric : sequence of str, optional
        The lines of the section "Where the claims hold"
        (:func:`obscert.report.parametric_claims.parametric_md`), after "Claims at a glance".

    Returns
    -------
    str
    """
    paper = any(c.claim for c in cases)
    evidence = ("Every verdict stands on evidence re-checked without the solver and is a statement "
                "about every system within the data's precision `data_rtol` (default 1e-9), measured "
                "by the proven bracket of the relative distance of the balanced pair to a "
                "non-detectable one: \"detectable\" when a verified bounded-real certificate proves "
                "the lower end above `data_rtol`, \"not detectable\" when a verified witness "
                "perturbation of relative size at most `data_rtol` leaves an unobservable mode on the "
                "unstable side (or the exact procedure proves it), \"inconclusive\" only when the "
                "bracket straddles `data_rtol`. *exact* means "
                "checked in rational arithmetic on the binary64 data (a proof about the numbers "
                "given); *rigorous-float* means floating point with a proven bound on rounding."
                if cases else "The flights below are analysed over their intervals (section Flights).")
    out = [f"# {title}", "",
           "Generated by `obscert report` from the problem files; regenerate with "
           f"`{command}`. {evidence}", ""]
    if paper:
        out += ["Paper: V.I. Kortunov, G.A. Proskura, \"Observability and detectability of instrument "
                "errors of strapdown inertial navigation systems\", National Aerospace University "
                "KhAI, 2006 (in Russian).", ""]
        out += glance_md(cases) + list(parametric)
    out += _time_invariant_md(cases, paper) + flights_md(flights)
    out += ["## Reproducibility", "", f"Regenerate: `{command}` (Python: "
            f"`obscert.report.build_report([...], ...)`). Timings are kept out of this file; they "
            "are in the JSON next to it.", ""]
    out += md_table(("package", "version"), sorted(versions.items()))
    from ..tolerances import DEFAULT_TOLERANCES

    every = [c.problem for c in cases] + [f.problem for f in flights]
    tols = sorted({repr(p.tolerances) for p in every})
    same = all(p.tolerances == DEFAULT_TOLERANCES for p in every)
    out += [f"Tolerances: {', '.join(tols)}{' (the defaults)' if same else ''}.", ""]
    return "\n".join(out)


def _time_invariant_md(cases: Sequence[Case], paper: bool) -> list[str]:
    """Summary table, findings, conventions, units and cases (nothing without cases)."""
    if not cases:
        return []
    out: list[str] = []
    header = list(COLUMNS) if paper else ["problem"] + ["the file expects" if h == "paper says" else h
                                                          for h in COLUMNS[2:]]
    cells = [c.row.cells() if paper else c.row.cells()[1:] for c in cases if c.row is not None]
    rows = [(r[0], f"[{r[1]}](#{md_anchor(r[1])})", *r[2:]) if paper
            else (f"[{r[0]}](#{md_anchor(r[0])})", *r[1:])
            for r in cells]
    out += ["## Summary", ""] + md_table(header, rows)
    if paper:
        out += findings_md(cases)
    out += precision_md(cases)
    out += conventions_md(cases) + units_md(cases) + ["## Cases", ""]
    current = None
    for c in cases:
        if c.claim and c.claim != current:
            current = c.claim
            case = PAPER_CLAIMS.get(c.claim, ("", ""))[0]
            out += [f"### {c.claim}: {case}", ""]
        out += case_md(c, "####" if c.claim else "###")
    return out
