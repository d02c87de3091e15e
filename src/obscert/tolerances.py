"""Every numerical threshold a user may set, and the rules for shown numbers, in one place.

Two decisions are kept strictly apart:

* **Rank** (is a singular value zero?): relative to the norm of the balanced data,
  ``sigma <= rank_rtol * max(||A||_2, ||C||_2)`` means zero.  Scale-invariant: multiplying
  ``A`` and ``C`` by a common factor or applying a diagonal state scaling (undone by the
  balancing step) does not change the decision.
* **Stability** (is an eigenvalue safely inside the stable region?): an eigenvalue whose
  distance to the boundary is below the stability margin gives ``"inconclusive"``.
  Continuous time: ``|Re(lambda)| <= max(stability_atol, stability_rtol * ||A||_2)``;
  discrete time: ``||lambda| - 1| <= max(stability_atol, stability_rtol)``.

* **Data precision** (``data_rtol``: how precise are the numbers?): the relative precision of
  the data, measured in the balanced coordinates that the rank decision uses
  (``A_b = D^-1 A D``, ``C_b = E^-1 C D``): every pair ``(A_b + dA, C_b + dC)`` with
  ``||[dA; dC]||_2 <= data_rtol * ||[A_b; C_b]||_2`` stands for the same physical system.
  Verdicts are statements about all of them (docs/guide/verdicts.md, the rules): "detectable" needs
  a proven lower bound of the relative distance to non-detectability above ``data_rtol``,
  "not_detectable" a verified witness perturbation of relative size at most ``data_rtol``;
  a bracket that straddles it is "inconclusive".  Default: equal to ``rank_rtol`` (the
  relative size the rank decision already treats as zero); ``None`` at construction means
  that default, and :meth:`Tolerances.with_` keeps it tied to ``rank_rtol`` unless
  ``data_rtol`` is changed too.

Verification of certificates uses no tolerance from here: it derives a rigorous bound on
the rounding error of each evaluation (see :mod:`obscert.verify.lyapunov`) and demands a margin
above it.

* **Display** (what shown output may contain): a computed quantity whose exact value is
  zero comes out of floating point as a number of the size of the rounding error, about
  ``n * eps * scale`` (Higham 2002, ch. 2-3), whose digits change with the BLAS build and
  the CPU.  Shown output (CLI text, reports, assertion messages, the README and docs) therefore
  writes a value ``|x| <= ROUNDING_LEVEL * scale`` as ``"below 1e-12"`` (times its scale),
  never its digits, and writes proven bounds rounded in the safe direction
  (:func:`fmt_small`, :func:`fmt_lower`, :func:`fmt_upper`).  ``ROUNDING_LEVEL = 1e-12``
  is about ``4500 eps``: far above the rounding error of the dimensions obscert handles,
  far below every rank threshold (``rank_rtol = 1e-9``).  A certified decay rate
  ``a <= SMALL_RATE * ||A||`` (``SMALL_RATE = 1e-8``, about ``sqrt(eps)``) barely beats
  zero: the (P, L) that proves it comes from a Riccati solve whose rounding (``eps * cond(P)``,
  often ``1e-10 .. 1e-8`` relative) moves its leading digits, so it is shown with one
  significant digit (:func:`fmt_rate`).

Fixed constants that are not a user's choice (budgets of iterations and samples, slack on
the rounding of a comparison, floors that keep a relative test defined at zero) are named
at the top of the module that uses them, each with its reason; no threshold is a bare
number inside a function (``tests/test_tolerances.py`` checks the small ones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal

import numpy as np

from .errors import ModelError

__all__ = ["Tolerances", "DEFAULT_TOLERANCES", "ROUNDING_LEVEL", "SMALL_RATE", "fmt_small",
           "fmt_lower", "fmt_upper", "fmt_rate", "fmt_bound", "fmt_bracket", "margin_texts"]


@dataclass(frozen=True)
class Tolerances:
    """Numerical thresholds.

    Parameters
    ----------
    rank_rtol
        Relative rank tolerance (see module docstring).  Default ``1e-9``: far above the
        ``~n * eps`` rounding level of the orthogonal staircase on balanced data, far below
        the smallest physical coupling of the INS models after balancing (``g / R ~ 1.5e-6``
        before balancing becomes O(1e-3) or larger after it).
    gap_warn
        A rank decision whose gap ``sigma_r / sigma_(r+1)`` is below this ratio is flagged
        as weak evidence in the report (``ObservabilityReport.rank_evidence.weak``); one
        whose deciding ratio (smallest kept singular value over the threshold, or the
        threshold over the largest dropped one) is below it is flagged as fragile
        (``rank_evidence.fragile``, with the rank of the neighbouring decision).
    stability_rtol
        Relative stability margin (fraction of ``||A||_2`` in continuous time; absolute
        distance to the unit circle in discrete time).
    stability_atol
        Absolute stability margin (1/time units in continuous time).
    data_rtol
        Relative precision of the data in the balanced coordinates (module docstring);
        ``None`` (default) means ``rank_rtol``.  Must be < 1.
    covering_evaluations
        Budget of the covering lower bound (:mod:`obscert.distance.covering`) when the robust
        certificate alone does not decide: evaluated cell centres (a stacked SVD or a
        Cholesky threshold test each) of a pair with up to 256 states; a larger pair's
        centres cost ``O(n^3)`` each and count ``(n / 256)^3`` (never fewer than
        ``refine_evaluations`` centres, nor more than the budget:
        :func:`~obscert.distance.covering.centres_within_budget`).  Default ``200_000``
        (seconds at ``n = 100`` on one core; 3,355 centres at ``n = 1000``; a decided
        bracket is usually reached after a few thousand).  A positive integer.
    refine_evaluations
        Budget of the covering that sharpens an already decided bracket whose lower end is
        below a tenth of the upper (``REFINE_RATIO`` of :mod:`obscert.distance.bracket`).
        Default ``2000``.  A positive integer.
    level_set_evaluations, level_set_refine_evaluations
        Budgets of the continuous-time level-set lower bound (:mod:`obscert.distance.level_set`;
        eigenvalue solves plus SVDs) when nothing decided yet (default ``4000``) and when a
        decided bracket is sharpened (default ``600``; planted n <= 40 need 20 to 400).

    Notes
    -----
    Budgets count evaluations, never seconds: the same input gives the same verdict and
    the same bits on every machine, at any load.
    """

    rank_rtol: float = 1e-9
    gap_warn: float = 1e3
    stability_rtol: float = 1e-8
    stability_atol: float = 0.0
    data_rtol: float = None  # type: ignore[assignment]  # None: equal to rank_rtol
    covering_evaluations: int = 200_000
    refine_evaluations: int = 2000
    level_set_evaluations: int = 4000
    level_set_refine_evaluations: int = 600
    _data_follows_rank: bool = field(default=False, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.data_rtol is None:
            object.__setattr__(self, "_data_follows_rank", True)
            object.__setattr__(self, "data_rtol", self.rank_rtol)
        for name in ("rank_rtol", "gap_warn", "stability_rtol", "stability_atol", "data_rtol"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.integer, np.floating)) or isinstance(
                    value, (bool, np.bool_)):
                raise ModelError(f"tolerance {name} must be a real number, found {value!r}")
            value = float(value)
            object.__setattr__(self, name, value)
            if not (value >= 0.0) or value == float("inf"):
                raise ModelError(f"tolerance {name} must be finite and >= 0, found {value!r}")
        for name in ("covering_evaluations", "refine_evaluations", "level_set_evaluations",
                     "level_set_refine_evaluations"):
            value = getattr(self, name)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
                    or value < 1:
                raise ModelError(f"tolerance {name} must be a positive integer (a count of "
                                 f"evaluations), found {value!r}")
            object.__setattr__(self, name, int(value))
        for name in ("rank_rtol", "data_rtol"):
            if getattr(self, name) >= 1.0:
                raise ModelError(f"tolerance {name} must be < 1, found {getattr(self, name)!r}")

    def stability_margin(self, norm_a: float, discrete: bool) -> float:
        """Absolute width of the inconclusive band around the stability boundary."""
        if discrete:
            return max(self.stability_atol, self.stability_rtol)
        return max(self.stability_atol, self.stability_rtol * norm_a)

    def with_(self, **changes: float | int) -> Tolerances:
        """Return a copy with some thresholds changed (``data_rtol`` follows a changed
        ``rank_rtol`` when it was left at its default)."""
        updates: dict[str, float | int | None] = dict(changes)
        if self._data_follows_rank and "data_rtol" not in updates:
            updates["data_rtol"] = None
        return replace(self, **updates)  # type: ignore[arg-type]


DEFAULT_TOLERANCES = Tolerances()


#: Relative size at and below which a computed number is shown as rounding noise.
ROUNDING_LEVEL = 1e-12


def fmt_small(x: float, scale: float = 1.0, digits: int = 2, scale_name: str = "") -> str:
    """A computed magnitude as shown text: its digits, or ``"below 1e-12"`` at rounding level.

    Parameters
    ----------
    x : float
        The value (a residual, a distance, a backward error, a dropped singular value).
    scale : float, optional
        What ``x`` is relative to (``||A||``, a norm of the data); default 1.
    digits : int, optional
        Significant digits of a value above rounding level.
    scale_name : str, optional
        How the text names the scale (``"||A||"``); the scale's digits are never shown.

    Returns
    -------
    str
        ``f"{x:.{digits}g}"`` when ``|x| > ROUNDING_LEVEL * scale``; otherwise
        ``"below 1e-12"`` or ``"below 1e-12 * <scale_name>"``, the same text for every value
        at rounding level.  ``0.0`` is ``"0"`` (an exact zero).
    """
    x, scale = float(x), abs(float(scale))
    if x == 0.0:
        return "0"
    if not math.isfinite(x) or abs(x) > ROUNDING_LEVEL * scale:
        return f"{x:.{digits}g}"
    bound = f"{ROUNDING_LEVEL:g}"
    return f"below {bound} * {scale_name}" if scale_name else f"below {bound}"


def _directed(x: float, digits: int, rounding: str) -> str:
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return f"{x:.{digits}g}"
    if float(f"{x:.{digits}g}") == x:  # x is that short decimal (to binary64): no direction
        return f"{x:.{digits}g}"
    d = Decimal(x)  # exact
    q = d.quantize(Decimal(1).scaleb(d.adjusted() - digits + 1), rounding=rounding)
    return f"{float(q):.{digits}g}"


def fmt_lower(x: float, digits: int = 3) -> str:
    """A proven lower bound as text: ``x`` rounded *down* to ``digits`` significant digits.

    A bound shown rounded to nearest can claim more than is proven (``a >= 2.78e-06`` for a
    certified ``2.7754e-06``); rounded down it stays true.  Few digits keep the text stable
    when the last digits of ``x`` move with the platform.

    Parameters
    ----------
    x : float
    digits : int, optional

    Returns
    -------
    str
    """
    return _directed(x, digits, ROUND_FLOOR)


def fmt_upper(x: float, digits: int = 3) -> str:
    """A proven upper bound as text: ``x`` rounded *up* to ``digits`` significant digits.

    Parameters
    ----------
    x : float
    digits : int, optional

    Returns
    -------
    str
    """
    return _directed(x, digits, ROUND_CEILING)


#: Relative size (to ``||A||``) of a certified decay rate shown with one significant digit only.
SMALL_RATE = 1e-8


def fmt_rate(rate: float, scale: float, discrete: bool = False) -> str:
    """A certified decay rate (factor) as a proven bound: ``"a >= 0.308"``, ``"rho <= 0.95"``.

    Parameters
    ----------
    rate : float
        The certified rate ``a`` (continuous time) or factor ``rho`` (discrete time).
    scale : float
        ``||A||_2``.
    discrete : bool, optional

    Returns
    -------
    str
        Continuous time: ``a`` rounded down to 3 significant digits, or to 1 when
        ``a <= SMALL_RATE * scale`` (see the module notes).  Discrete time: ``rho`` rounded up
        to 3 significant digits, or to 6 when ``1 - rho <= SMALL_RATE`` would show ``1``.
    """
    if discrete:
        shown = fmt_upper(rate, 3)
        return f"rho <= {fmt_upper(rate, 6) if float(shown) >= 1.0 > rate else shown}"
    return f"a >= {fmt_lower(rate, 3 if rate > SMALL_RATE * abs(scale) else 1)}"


def fmt_bound(x: float, scale: float = 1.0, scale_name: str = "") -> str:
    """A proven lower bound on a margin as text: ``">= 2e-09"``, or ``"below 1e-12 * ||A||"``
    when the bound itself is at rounding level relative to ``scale`` (its digits are noise).

    Parameters
    ----------
    x : float
    scale : float, optional
    scale_name : str, optional
        As in :func:`fmt_small`.

    Returns
    -------
    str
        One significant digit, rounded down.
    """
    if abs(float(x)) <= ROUNDING_LEVEL * abs(float(scale)):
        return fmt_small(x, scale, scale_name=scale_name)
    return f">= {fmt_lower(x, 1)}"


def fmt_bracket(lower: float, upper: float, digits: int = 2) -> str:
    """A proven bracket ``lower <= d <= upper`` of a relative distance as text, ``"[1.5e-05,
    8e-05]"``: ``lower`` rounded down and ``upper`` up to ``digits`` significant digits.

    A bound at rounding level (``<= ROUNDING_LEVEL``, relative) is replaced by a weaker one
    without platform-dependent digits: ``lower`` by ``0``, ``upper`` by ``1e-12``; the text
    stays a true bracket.  A non-finite ``upper`` is ``"not proven"``.

    Parameters
    ----------
    lower, upper : float
        Proven relative bounds.
    digits : int, optional

    Returns
    -------
    str
    """
    low = "0" if not float(lower) > ROUNDING_LEVEL else fmt_lower(lower, digits)
    if not math.isfinite(float(upper)):
        high = "not proven"
    elif float(upper) <= ROUNDING_LEVEL:
        high = f"{ROUNDING_LEVEL:g}" if upper > 0 else "0"
    else:
        high = fmt_upper(upper, digits)
    return f"[{low}, {high}]"


def margin_texts(margins: dict[str, float], norm_A: float, norm_P: float) -> dict[str, str]:
    """The shown form of a certificate's margins, each against its own scale.

    ``margin`` and ``p_lower_bound`` are relative to ``||P||`` (so scale 1 and ``||P||``),
    ``residual_lower_bound`` to ``||P|| ||A||`` (the size of the Lyapunov residual),
    ``robustness_radius`` to ``||A||``; ``cond_P`` is an estimate, one digit rounded up.
    The pair of a bounded-real certificate (``gain_radius_relative`` present) shows its
    proven radius only, relative to ``||[A_b; C_b]||`` (it is the bracket's lower end): its
    Lyapunov matrix is one of many, picked by the certificate's search, so its margins can
    move between data that differ at rounding level; they stay in the certificate's JSON.

    Parameters
    ----------
    margins : dict
        ``DetectabilityCertificate.margins``.
    norm_A, norm_P : float
        ``||A||_2`` and ``||P||_2``.

    Returns
    -------
    dict
        Key -> text, for the keys present, in the order above.
    """
    if "gain_radius_relative" in margins:
        return {"gain_radius": f">= {fmt_lower(margins['gain_radius_relative'], 2)} relative "
                               f"(A - L C stays stable for every [dA_b; dC_b] that small)"}
    scales = {"margin": (1.0, ""), "p_lower_bound": (norm_P, "||P||"),
              "residual_lower_bound": (norm_P * norm_A, "||P|| ||A||"),
              "robustness_radius": (norm_A, "||A||")}
    out = {k: fmt_bound(margins[k], *scales[k]) for k in scales if k in margins}
    if "cond_P" in margins:
        out["cond_P"] = f"~ {fmt_upper(margins['cond_P'], 1)}"
    return out
