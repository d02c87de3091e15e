"""Plain-text rendering of a :class:`~obscert.parametric.analysis_result.ParametricObservability`.

Long exact numbers (the 17-digit decimals of computed model entries such as ``tan L``)
are shown rounded to :data:`SHOWN_DIGITS` significant digits and marked ``~``; the exact
equations are in ``to_dict()``.  Everything else is shown as computed.
"""

from __future__ import annotations

import re
from fractions import Fraction

from .analysis_result import Component, ParametricObservability

__all__ = ["SHOWN_DIGITS", "shown_equation", "render"]

SHOWN_DIGITS = 4
"""Significant digits of a long number in shown output."""
_LONG = 12
_NUMBER = re.compile(r"\d+(?:/\d+)?")


def _round(match: re.Match[str]) -> str:
    text = match.group()
    if len(text) <= _LONG:
        return text
    q = Fraction(text)
    exponent = len(str(q.numerator)) - len(str(q.denominator))  # within one of log10 |q|
    scale = Fraction(10) ** (exponent - SHOWN_DIGITS)
    mantissa = round(q / scale)
    if abs(exponent) > 300:  # beyond the range of a float
        return f"~{mantissa}e{exponent - SHOWN_DIGITS}"
    return f"~{float(q):.{SHOWN_DIGITS}g}"


def shown_equation(substitution: tuple[tuple[str, str], ...], condition: tuple[str, ...]) -> str:
    """``"alpha_accel = 0"``, ``"f[0] = ~11.64, f[1] = 0"``: the substitution when its
    numbers are short, else the condition with long numbers rounded."""
    parts = [f"{k} = {v}" for k, v in substitution] or list(condition)
    return ", ".join(_NUMBER.sub(_round, p) for p in parts)


def _component_lines(c: Component, depth: int) -> list[str]:
    pad = "  " * depth
    head = f"{pad}- {shown_equation(c.substitution, c.condition)}: rank {c.rank}"
    if not c.real_points:
        head += " (no real points: complex parameter values only)"
    lines = [head]
    if c.unobservable_states:
        lines.append(f"{pad}  unobservable states: {', '.join(c.unobservable_states)}")
    verdict = c.modes.verdict.value
    if c.modes.conditions:
        verdict += " (detectable iff " + " and ".join(c.modes.conditions) + ")"
    lines.append(f"{pad}  unobservable modes: {verdict}")
    if c.cross_check:
        ok = sum(p.agrees for p in c.cross_check)
        lines.append(f"{pad}  cross-check: {ok} of {len(c.cross_check)} random points agree")
    for sub in c.components:
        lines.extend(_component_lines(sub, depth + 1))
    return lines


def render(result: ParametricObservability) -> str:
    """The result as indented text (one component per item, sub-components below)."""
    lines = [f"parameters: {', '.join(result.params)}",
             f"generic rank: {result.generic_rank} of {result.n}"
             + (" (generically observable)" if result.generically_observable else "")]
    if result.unobservable_states:
        lines.append(f"unobservable states (generic): {', '.join(result.unobservable_states)}")
    if result.undefined:
        lines.append(f"undefined where: {result.undefined}")
    if result.components:
        lines.append("rank drops on:")
        for c in result.components:
            lines.extend(_component_lines(c, 1))
    else:
        lines.append("the rank does not drop anywhere")
    for u in result.no_real_points:
        lines.append(f"no real points off the components above (complex points not decided): "
                     f"{_NUMBER.sub(_round, u)}")
    for u in result.unresolved:
        lines.append(f"unresolved (may hold further rank drops): {_NUMBER.sub(_round, u)}")
    if result.cross_check:
        ok = sum(p.agrees for p in result.cross_check)
        lines.append(f"cross-check at generic points: {ok} of {len(result.cross_check)} agree")
    return "\n".join(lines)
