"""The C header form of an exported observer gain.

The header defines ``static const float {name}_L[N][P]`` (``double`` for binary64) with
the shortest decimals that round back to the exported values (suffix ``f`` for binary32),
so a correctly rounding C compiler reproduces ``L_r`` bit for bit; the macros
``{NAME}_N``, ``{NAME}_P`` and, in discrete time, ``{NAME}_DT``; an include guard
``{NAME}_H``; and a comment with the provenance, the observer equation (discrete time:
predictor form ``x_hat[k+1] = A x_hat[k] + L (y[k] - C x_hat[k])``) and the re-verification
after rounding, with the robustness radius proven for the rounded gain (rounded down,
:func:`obscert.tolerances.fmt_lower`).  A forced export whose rounded gain fails the
certificate or the data precision says so in a ``WARNING`` line.  Names and problem text
are kept from closing the comment (:func:`_comment_safe`).
"""

from __future__ import annotations

import math

from ..tolerances import fmt_lower, fmt_upper
from .json_document import provenance_record, shortest_decimal
from .rounding import ExportError, GainSource, RoundingCheck, radius_refusal

_C_TYPE = {"float32": "float", "float64": "double"}


def _num(x: float) -> str:
    return f"{x:.6g}" if math.isfinite(x) else "not proven"


def _lost(x: float) -> str:
    """The margin lost by rounding: a difference of nearly equal numbers, so one digit."""
    return f"{x:.1g}" if math.isfinite(x) else "not proven"


def _shown_rate(rate: float | None, discrete: bool) -> str:
    """The certified rate (factor) rounded in the safe direction to 6 digits: the comment
    states what is proven without the platform-dependent last digits (the JSON export
    stores the exact value)."""
    if rate is None:
        return "none"
    if discrete:
        return f"rho = {fmt_upper(rate, 6)} (|eig(A - L C)| < rho)"
    return f"a = {fmt_lower(rate, 6)} (Re eig(A - L C) < -a)"


def _comment_safe(text: str) -> str:
    return str(text).replace("*/", "* /").replace("\n", " ").replace("\r", " ")


def _radius_lines(src: GainSource, chk: RoundingCheck) -> list[str]:
    """The robustness radius in the comment (rounded down; the upper bound rounded up)."""
    dist = getattr(src.obj, "distance", None)
    upper = ("" if dist is None or not math.isfinite(dist.upper) else
             f"; no gain can exceed {fmt_upper(dist.upper)}")
    return [f" * proven robustness radius of the rounded gain: {fmt_lower(chk.radius_after)} "
            f"relative to ||[A_b; C_b]||_2{upper}",
            " *   (every system within it of the balanced (A, C) is stabilised by this L; "
            f"data precision data_rtol = {chk.data_rtol:g}: "
            + ("holds)" if chk.radius_ok else "NOT above it)")]


def gain_c_text(src: GainSource, chk: RoundingCheck, name: str, problem: str | None,
                forced: bool) -> str:
    """The C header of an exported gain: the rounded ``L``, its dimensions, provenance and radius."""
    s, dtype = src.system, chk.dtype
    if s.p == 0 or s.n == 0:
        raise ExportError(f"a C array needs n > 0 and p > 0, found n = {s.n}, p = {s.p}")
    ctype, macro = _C_TYPE[dtype], name.upper()
    suffix = "f" if dtype == "float32" else ""
    prov = provenance_record(src, problem)
    lines = [f"/* {name}: observer gain L ({s.n} x {s.p}) exported by obscert "
             f"{prov['obscert_version']}",
             f" * problem: {_comment_safe(problem or '(not given)')}",
             f" * system fingerprint (SHA-256): {prov['system_fingerprint']}",
             f" * objective: {_comment_safe(src.objective)}",
             f" * certified decay rate: {_shown_rate(src.rate, s.discrete)}"]
    if prov["bound"] is not None:
        lines.append(f" * certified bound ({'H2 cost' if src.objective == 'h2' else 'gamma'}): "
                     f"{prov['bound']!r}")
    if prov["vertex_fingerprints"]:
        lines.append(f" * one gain for {len(prov['vertex_fingerprints'])} vertex systems "
                     "(fingerprints in the JSON export)")
    if s.discrete:
        lines.append(" * observer: x_hat[k+1] = A x_hat[k] + L (y[k] - C x_hat[k]) (predictor form)")
    else:
        lines.append(" * observer: dx_hat/dt = A x_hat + L (y - C x_hat)  (continuous time)")
    lines += [f" * re-verified after rounding to {dtype} ({chk.mode}): "
              + ("OK" if chk.ok_after else "FAILED"),
              f" *   margin before {_num(chk.margin_before)}, after {_num(chk.margin_after)} "
              f"(lost {_lost(chk.margin_lost)}); residual bound / ||P|| before "
              f"{_num(chk.residual_before)}, after {_num(chk.residual_after)}",
              f" *   max relative change of L by rounding {chk.max_rel_change:.3g}"]
    lines += _radius_lines(src, chk)
    if forced and not chk.ok_after:
        lines += [" * WARNING: FORCED EXPORT. The rounded gain does NOT pass the certificate:",
                  f" *   {_comment_safe(chk.reason)}",
                  " *   The certificate stated above is not proven for these numbers."]
    if forced and not chk.radius_ok:
        lines += [" * WARNING: FORCED EXPORT. The rounded gain's proven robustness radius is NOT "
                  f"above data_rtol = {chk.data_rtol:g}:",
                  f" *   {_comment_safe(radius_refusal(chk).split(': the gain')[0])}"]
    lines += [" */", f"#ifndef {macro}_H", f"#define {macro}_H", "",
              f"#define {macro}_N {s.n}", f"#define {macro}_P {s.p}"]
    if s.dt is not None:
        lines.append(f"#define {macro}_DT {float(s.dt)!r}")
    else:
        lines.append(f"/* continuous time: no sample time ({macro}_DT is not defined) */")
    lines += ["", "/* columns (outputs): " + ", ".join(
        f"{j}: {_comment_safe(nm)}" for j, nm in enumerate(s.output_names)) + " */",
              f"static const {ctype} {name}_L[{macro}_N][{macro}_P] = {{"]
    for i, row in enumerate(chk.L_rounded):
        vals = ", ".join(shortest_decimal(float(x), dtype) + suffix for x in row)
        sep = "," if i + 1 < s.n else " "
        lines.append(f"    {{{vals}}}{sep} /* {i}: {_comment_safe(s.state_names[i])} */")
    lines += ["};", "", f"#endif /* {macro}_H */", ""]
    return "\n".join(lines)
