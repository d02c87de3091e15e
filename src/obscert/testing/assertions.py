"""Assertions for test suites: ``assert_detectable``, ``assert_observable``, ``assert_verdict``.

Each helper takes a model as the public entry points do (a :class:`~obscert.LinearSystem`,
a python-control ``StateSpace`` or an ``(A, C)`` pair, :mod:`obscert.entry`), runs the
project's own decision procedure (:func:`obscert.observability`,
:func:`obscert.certify_detectability`) and raises :class:`AssertionError` with a readable
explanation -- the verdict, the reason, the rank, the named unobservable states and
directions and the unobservable eigenvalues -- so that a failing pytest test says *why* a
model is not what the test expected.  The helpers' own frames are hidden from pytest's
traceback (``__tracebackhide__``): a failure shows the test's line and the explanation.
On success the report or certificate is returned for further checks::

    from obscert.testing import assert_detectable

    def test_filter_converges():
        cert = assert_detectable(my_error_model(), min_decay_rate=1e-3)
        assert cert.verify()
"""

from __future__ import annotations

import math
from typing import Any

from ..entry import entry_point
from ..problems import VERDICTS
from ..system import LinearSystem
from ..tolerances import ROUNDING_LEVEL, fmt_lower, fmt_small, fmt_upper

__all__ = ["assert_detectable", "assert_observable", "assert_verdict"]


@entry_point()
def assert_detectable(sys: LinearSystem, min_decay_rate: float | None = None, **kw: Any) -> Any:
    """Assert that ``sys`` is certified detectable (at a decay rate, when given).

    Parameters
    ----------
    sys : LinearSystem
    min_decay_rate : float, optional
        Continuous time: the rate ``a`` that the certificate must prove, every observer
        error decaying like ``exp(-a t)``.  Discrete time: a rate per unit time, certified
        as the factor ``rho = exp(-a dt)``.  It is passed to the certification as the
        requested rate, so the certificate proves it whenever it is achievable.
    **kw
        Passed to :func:`obscert.certify_detectability` (``method``, ``exact``, ``tol``...).

    Returns
    -------
    DetectabilityCertificate
        The verified certificate.

    Raises
    ------
    AssertionError
        Verdict other than ``"detectable"``, or a certified rate below ``min_decay_rate``.
    TypeError
        ``decay_rate`` given together with ``min_decay_rate``.
    """
    __tracebackhide__ = True  # pytest shows the caller's line, not this helper's source
    if min_decay_rate is not None:
        if "decay_rate" in kw:
            raise TypeError("give either min_decay_rate= or decay_rate=, not both")
        rate = float(min_decay_rate)
        kw["decay_rate"] = rate if sys.dt is None else math.exp(-rate * sys.dt)
    cert = _certify(sys, **kw)
    if str(cert.verdict) != "detectable":
        at = "" if min_decay_rate is None else f" at decay rate {min_decay_rate:g}"
        raise AssertionError(_explain(f"expected a system detectable{at}", cert))
    if min_decay_rate is not None:
        rate = cert.best_decay_rate
        per_time = -math.log(rate) / sys.dt if sys.dt is not None and rate > 0 else rate
        if per_time < min_decay_rate:
            raise AssertionError(_explain(
                f"expected a certified decay rate >= {min_decay_rate:g}, certified {per_time:g}", cert))
    return cert


@entry_point()
def assert_observable(sys: LinearSystem, **kw: Any) -> Any:
    """Assert that ``sys`` is observable (rank n); return the observability report.

    ``kw`` goes to :func:`obscert.structure.observability` (``tol``, ``balance``).
    """
    __tracebackhide__ = True
    from ..structure import observability

    rep = observability(sys, **kw)
    if not rep.observable:
        raise AssertionError("\n".join([f"expected an observable system, rank is {rep.rank} of {rep.n}",
                                        *_structure_lines(rep)]))
    return rep


@entry_point()
def assert_verdict(sys: LinearSystem, verdict: str, **kw: Any) -> Any:
    """Assert the certified verdict of ``sys`` (one of ``"detectable"``,
    ``"not_detectable"``, ``"inconclusive"``); return the certificate.

    ``kw`` goes to :func:`obscert.certify_detectability`.

    Raises
    ------
    ValueError
        ``verdict`` is not one of the three verdict words.
    AssertionError
        The certified verdict differs.
    """
    __tracebackhide__ = True
    if str(verdict) not in VERDICTS:
        raise ValueError(f"verdict must be one of {list(VERDICTS)}, found {verdict!r}")
    cert = _certify(sys, **kw)
    if str(cert.verdict) != str(verdict):
        raise AssertionError(_explain(f"expected verdict {str(verdict)!r}", cert))
    return cert


def _certify(sys: LinearSystem, **kw: Any) -> Any:
    from ..certify.pipeline import certify_detectability

    return certify_detectability(sys, **kw)


def _explain(headline: str, cert: Any) -> str:
    lines = [f"{headline}, got verdict {str(cert.verdict)!r}"]
    if cert.reason:
        lines.append(f"  reason: {cert.reason}")
    if cert.structure is not None:
        lines.extend(_structure_lines(cert.structure))
    if cert.witness is not None:
        w = cert.witness
        lines.append(f"  witness: unobservable eigenvalue {_fmt(w.eigenvalue)} "
                     f"({'exact' if w.exact else f'backward error {fmt_small(w.backward_error)}'})")
    if cert.decay_rate is not None:
        discrete = getattr(cert.system, "dt", None) is not None
        lines.append("  certified decay " + (f"factor: at most {fmt_upper(cert.decay_rate)}" if discrete
                                             else f"rate: at least {fmt_lower(cert.decay_rate)}"))
    return "\n".join(lines)


def _structure_lines(rep: Any) -> list[str]:
    lines = [f"  rank: {rep.rank} of {rep.n}"]
    if not rep.observable:
        lines.append("  unobservable states: " + (", ".join(rep.unobservable_states) or "(none)"))
        lines.extend(f"  unobservable direction: [{', '.join(f'{k}: {v:.6g}' for k, v in c.coefficients)}]"
                     f" (reads {c})" for c in rep.combinations)
        scale = max(float(rep.rank_evidence.scale), 1.0)
        lines.append("  unobservable eigenvalues: "
                     + ", ".join(_fmt(z, scale) for z in rep.unobservable_eigenvalues))
    return lines


def _fmt(z: complex, scale: float = 0.0) -> str:
    """6 significant digits; a part at rounding level relative to ``scale`` is ``~0``."""
    z = complex(z)

    def part(x: float, sign: str = "") -> str:
        if x != 0.0 and abs(x) <= ROUNDING_LEVEL * scale:
            return (sign and "+") + "~0"
        return f"{x:{sign}.6g}"

    return part(z.real) if z.imag == 0 else part(z.real) + part(z.imag, "+") + "j"
