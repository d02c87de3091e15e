"""The report section "Where the claims hold": exact parameter sets from the parametric route.

For the paper's claims that depend on parameter values (C2, C3, C6, C7) and for the ned15
stationary and accelerating cases, :func:`parametric_md` states the generic rank, the
rank-drop components (exact equations, rank and unobservable modes there) and the
parameter set on which the claim holds, from :func:`obscert.parametric_observability`
(every component cross-checked against :func:`obscert.observability` at random points).
Long numbers are rounded for display (:func:`obscert.parametric.text_rendering.shown_equation`).
The analyses are computed once per process (:func:`parametric_results`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from ..parametric import Component, Detectability, ParametricObservability, parametric_observability
from ..parametric.text_rendering import shown_equation
from .text import md_table

__all__ = ["ParametricCase", "PARAMETRIC_CASES", "parametric_results", "parametric_md", "holds_on"]

NED15_LATITUDE = 0.7853981633974483
"""Latitude (rad, 45 deg) of the ned15 cases of this section."""


@dataclass(frozen=True)
class ParametricCase:
    """A claim, its model and symbolic parameters, and what it states (rank, detectable)."""

    claim: str
    builder: str
    params: tuple[str, ...]
    fixed: tuple[tuple[str, Any], ...]
    rank: int | None
    detectable: bool
    text: str


PARAMETRIC_CASES: tuple[ParametricCase, ...] = (
    ParametricCase("C2", "single_channel_augmented", ("alpha_gyro", "alpha_accel", "g"), (), 4, True,
                   "single channel, both Markov models"),
    ParametricCase("C3", "single_channel_augmented", ("alpha_gyro", "g"),
                   (("alpha_accel", None), ("include", ("gyro",))), None, True,
                   "single channel, gyro model only"),
    ParametricCase("C3", "single_channel_augmented", ("alpha_accel", "g"),
                   (("alpha_gyro", None), ("include", ("accel",))), None, True,
                   "single channel, accelerometer model only"),
    ParametricCase("C6", "sins16", ("alpha_gyro", "alpha_accel"), (), 14, True,
                   "16 states, one gyro and one accelerometer rate for all axes (C6: both 0)"),
    ParametricCase("C7", "sins16", ("alpha_gyro[0]", "alpha_gyro[1]", "alpha_gyro[2]"),
                   (("include", ("gyro",)),), None, True, "16 states, gyro group only, rates per axis"),
    ParametricCase("C7", "sins16", ("alpha_accel[0]", "alpha_accel[1]", "alpha_accel[2]"),
                   (("include", ("accel",)),), None, True,
                   "16 states, accelerometer group only, rates per axis"),
)
"""The claims' parametric families (``rank`` None: the claim is "observable")."""


@functools.lru_cache(maxsize=1)
def parametric_results() -> tuple[tuple[ParametricCase, ParametricObservability], ...]:
    """Every case of :data:`PARAMETRIC_CASES` analysed (computed once)."""
    out = []
    for case in PARAMETRIC_CASES:
        fixed = {k: (list(v) if isinstance(v, tuple) else v) for k, v in case.fixed}
        out.append((case, parametric_observability(case.builder, list(case.params), fixed)))
    return tuple(out)


@functools.lru_cache(maxsize=1)
def ned15_result() -> ParametricObservability:
    """ned15 level at 45 deg, position aiding, the horizontal specific force symbolic."""
    return parametric_observability(
        "ned15", ["specific_force_body[0]", "specific_force_body[1]"],
        {"latitude": NED15_LATITUDE, "measure": ["position"], "specific_force_body": [0.0, 0.0, -9.81]})


def _modes(c: Component) -> str:
    if c.modes.verdict is Detectability.CONDITIONAL:
        return "detectable iff " + " and ".join(c.modes.conditions)
    return c.modes.verdict.value.replace("_", " ")


def _where(c: Component) -> str:
    text = f"`{shown_equation(c.substitution, c.condition)}`"
    return text + ("" if c.real_points else " (complex points only)")


def holds_on(case: ParametricCase, res: ParametricObservability) -> str:
    """Where the claim of ``case`` holds in its family, in words with exact conditions."""
    want = res.n if case.rank is None else case.rank
    parts = []
    if res.generic_rank == want:
        off = " off the sets listed" if res.components else ""
        verdict = res.modes.verdict
        if verdict is Detectability.DETECTABLE or not case.detectable:
            parts.append(f"every parameter value{off}")
        elif verdict is Detectability.CONDITIONAL:
            parts.append(f"generic values{off} with " + " and ".join(res.modes.conditions))
    for c in res.components:
        if c.rank != want or not c.real_points:
            continue
        if not case.detectable or c.modes.verdict is Detectability.DETECTABLE:
            parts.append(f"on {_where(c)}")
        elif c.modes.verdict is Detectability.CONDITIONAL:
            parts.append(f"on {_where(c)} with " + " and ".join(c.modes.conditions))
        else:
            parts.append(f"rank only, on {_where(c)} (there the unobservable modes are "
                         f"{_modes(c)})")
    text = "; ".join(parts) if parts else f"nowhere in this family (rank {want} does not occur)"
    if res.unresolved and parts:
        text += f" (not decided on {len(res.unresolved)} unresolved set(s))"
    return text


def _drops(res: ParametricObservability) -> str:
    items = [f"{_where(c)}: rank {c.rank}, {_modes(c)}" for c in res.components]
    if res.no_real_points:
        items.append(f"{len(res.no_real_points)} set(s) with no real points (proven)")
    if res.unresolved:
        items.append(f"{len(res.unresolved)} unresolved set(s) (equations not decided)")
    return "; ".join(items) if items else "nowhere"


def parametric_md() -> list[str]:
    """The section's Markdown lines."""
    rows = []
    for case, res in parametric_results():
        fixed = ", ".join(f"{k} = {list(v) if isinstance(v, tuple) else v}" for k, v in case.fixed
                          if v is not None)
        model = f"{case.text}: `{case.builder}`, symbolic {', '.join(f'`{p}`' for p in case.params)}"
        model += f" ({fixed})" if fixed else ""
        rows.append((case.claim, model, f"{res.generic_rank} of {res.n}", _drops(res),
                     holds_on(case, res)))
    out = ["## Where the claims hold: exact parameter sets", "",
           "The claims that depend on parameter values, answered for whole families at once by "
           "`obscert.parametric_observability` (exact, in rational arithmetic over the "
           "parameters; the paper's other data fixed as written). Each component is a set of "
           "polynomial equations; its rank and unobservable modes are those of its generic "
           "points, and each was matched by `observability()` at random points on it and off "
           "every component.", ""]
    out += md_table(("claim", "model and symbolic parameters", "generic rank", "rank drops on",
                     "the claim holds"), rows)
    ned = ned15_result()
    involved = ", ".join(ned.unobservable_states)
    real = "; ".join(f"{_where(c)}: rank {c.rank}" for c in ned.components if c.real_points)
    complex_only = sum(not c.real_points for c in ned.components)
    out += ["### ned15: stationary and accelerating", "",
            f"Level at 45 deg latitude with position aiding and constant biases, the horizontal "
            f"specific force `f_x`, `f_y` (body = NED at zero attitude) symbolic: the generic rank "
            f"is {ned.generic_rank} of {ned.n} for every constant horizontal specific force, the "
            f"stationary value `f_x = f_y = 0` included (a time-invariant model gains no rank "
            f"from a constant acceleration; changes of it do, see the flights). The unobservable "
            f"directions turn with the force (their coefficients are polynomials in it) and "
            f"involve {involved}. Among real values the rank drops further only on "
            f"{real or 'no set'}, a specific force along the Earth's rotation axis "
            f"(`f_N = g / tan L`, `f_E = 0`)"
            + (f"; {complex_only} further component(s) have complex points only." if complex_only
               else "."), ""]
    return out
