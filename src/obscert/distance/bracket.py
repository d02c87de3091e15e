r"""The distance bracket: its value type, which proof gave its lower end, and the one driver that measures it.

**The bracket.**  :class:`DistanceBracket` holds the proven bounds; :class:`LowerBoundMethod`
names the proof of its lower end:

* ``BOUNDED_REAL``: one gain's bounded-real certificate, radius ``r(L) <= d``
  (:mod:`obscert.distance.bounded_real`);
* ``LEVEL_SET``: the continuous-time level-set bound (:mod:`obscert.distance.level_set`);
* ``COVERING``: the Lipschitz covering (:mod:`obscert.distance.covering`);
* ``PLAIN_RADIUS``: the ``robust=False`` certificate's own robustness radius;
* ``NONE``: no lower bound above 0 was proven (or none was computed).

**What is bracketed.**  For the balanced pair ``(A_b, C_b)``
(:func:`obscert.structure.balance.balance_pair`) the
distance to the nearest pair that is not detectable, under complex perturbations measured
by ``||[dA; dC]||_2``, is

.. math:: d = \min_{\lambda\in\Omega}\sigma_{\min}\begin{bmatrix}A_b-\lambda I\\ C_b\end{bmatrix},
          \qquad \Omega = \{\mathrm{Re}\,\lambda\ge 0\}\ \text{or}\ \{|\lambda|\ge 1\}

(Eising 1984; see :mod:`obscert.distance.witness_bound`).  :func:`distance_to_non_detectability`
returns ``lower <= d / nu <= upper`` with ``nu = ||[A_b; C_b]||_2``, both proven in
floating point with rigorous rounding-error bounds:

* ``upper``: a witness perturbation making an eigenpair in ``Omega`` exactly unobservable
  (:func:`~obscert.distance.witness_bound.witness_upper_bound`), its size bounded above and ``nu``
  below;
* ``lower``: the largest of the radius of a verified robust certificate (bounded-real
  inequality, :mod:`obscert.distance.bounded_real`, candidate from
  :func:`~obscert.distance.gamma_iteration.robust_certificate`) and, unless ``refine=False``, the
  global bounds: in continuous time the level-set bound of :mod:`obscert.distance.level_set`
  (Hamiltonian level sets on vertical lines, converging to ``d``), and, where that does not
  reach its target, the covering bound of :mod:`obscert.distance.covering` (Lipschitz branch
  and bound over the unstable region), each divided by an upper bound of ``nu``; 0 when
  none was proven (then ``lower_method`` says why).  In continuous time one gain's radius
  ``r(L)`` is often well below ``d``; the global bounds are not limited by that.
  ``lower_kind`` names the proof (:class:`~obscert.distance.bracket.LowerBoundMethod`).

The global bounds also improve ``upper``: their best evaluated points in ``Omega`` start a
local search whose verified witness replaces the first one when it is smaller (a global
search).

``lower <= upper`` is a theorem (``r(L) <= d`` for every gain; the covering bounds ``d``
from below); a violation would mean a flaw in one of the proofs and raises
``RuntimeError``.

**The driver.**  :func:`measure_bracket` measures the bracket of a robust certificate
(:func:`~obscert.certify.certify_detectability`) and its stored evidence, within one
:class:`BracketBudget` of evaluations.  With ``data_rtol`` the relative precision of the data
(:class:`~obscert.tolerances.Tolerances`)
and ``[lower, upper]`` the proven bracket of the relative distance ``d / ||[A_b; C_b]||_2``
of the balanced (at a requested rate: shifted, :func:`~obscert.distance.pair.shifted_matrix`)
pair, the steps stop as soon as the verdict is decided:

1. the witness search (:func:`~obscert.distance.witness_bound.witness_upper_bound`): when
   ``upper <= data_rtol`` the pair is not detectable within the data's precision (a marginal
   mode, ``lambda = 0`` or ``1`` up to rounding, lands here);
2. the robust certificate (:func:`~obscert.distance.gamma_iteration.robust_certificate`: Riccati
   gamma-iteration, bounded-real inequality verified rigorously): when its proven radius
   exceeds ``data_rtol`` the pair is detectable, and every pair within that radius too;
3. continuous time: the level-set bound (:func:`~obscert.distance.level_set.level_set_lower_bound`,
   converging to ``d``), whose best points also restart the witness search, whenever the
   bracket is looser than ``LEVEL_SET_TARGET`` (one gain's radius ``r(L)`` can be far below
   ``d``), with a budget of evaluations (eigenvalue solves and SVDs), up to
   ``LEVEL_SET_MAX_STATES`` states;
4. the global covering (:func:`~obscert.distance.covering.covering_lower_bound`), whose best
   centres also restart the witness search, where the level sets did not reach their
   target (and always in discrete time): with the budget ``covering_evaluations`` when
   nothing decided (converted to the centres of the same work at the pair's size by
   :func:`~obscert.distance.covering.centres_within_budget`, never fewer than
   ``refine_evaluations`` nor more than ``covering_evaluations``), and, after a decided
   verdict whose bracket is loose (``lower < REFINE_RATIO upper``), with the small
   ``refine_evaluations`` that only sharpens the bracket.

The rounding of the shift is subtracted from ``lower`` and added to ``upper``
(:func:`~obscert.distance.pair.shift_error_bound`), so the bracket is one of the
exact shifted pair, relative to the norm of the computed one.  The driver's steps are typed
(:class:`MeasureStep`), their text the certificate's attempts.

:func:`distance_to_non_detectability` is the public bracket of the plain pair with its own,
documented arguments (a target ratio and the budgets of the covering and of the level sets);
:func:`plain_bracket` is the cheap bracket of a ``robust=False`` certificate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, json_safe, matrix_from_json, matrix_to_json
from ..entry import announce_phase, entry_point
from ..errors import ModelError
from ..structure.balance import Balancing
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, ROUNDING_LEVEL, Tolerances, fmt_lower, fmt_small, fmt_upper
from ..verify.floating import down, up
from ..verify.norms import norm2_upper, spectral_norm
from .covering import CoveringBound, centres_within_budget, covering_lower_bound
from .evidence import (
    CoveringRun,
    EvidenceKind,
    Perturbation,
    RobustEvidence,
    check_perturbation,
    check_robust_evidence,
    claimed_lower,
)
from .gamma_iteration import RobustCertificate, bounded_real_candidate, robust_certificate
from .level_set import LevelSetBound, LevelSetStop, level_set_lower_bound, lines_lower_bound
from .pair import ScaledPair, plain_rate, scaled_pair, shift_error_bound, shifted_matrix
from .witness_bound import WitnessBound, witness_from_starts, witness_upper_bound

__all__ = [
    "LowerBoundMethod", "lower_method_from_text", "DistanceBracket", "distance_to_non_detectability",
    "bracket_from_parts", "witness_after_covering", "witness_after_level_set", "pair_scales",
    "steady_level_set_lower", "RobustOutcome", "measure_bracket", "BracketBudget", "Measurement",
    "MeasureStep", "plain_bracket", "plain_kind", "point_perturbation", "COVERING_TARGET", "REFINE_RATIO",
    "CERT_FLOOR", "DECIDE_TARGET_MAX", "DECIDE_MARGIN", "LEVEL_SET_TARGET", "LEVEL_SET_TARGET_MAX",
    "LEVEL_SET_MAX_STATES", "STORED_LEVEL_SHRINK",
]


class LowerBoundMethod(StrEnum):
    """The proof of a bracket's lower end (module docstring)."""

    NONE = "none"
    BOUNDED_REAL = "bounded-real"
    LEVEL_SET = "level-set"
    COVERING = "covering"
    PLAIN_RADIUS = "plain-radius"


def lower_method_from_text(lower: float, text: str) -> LowerBoundMethod:
    """The method of a stored bracket without the typed entry (files written before it),
    from its ``lower_method`` description."""
    if not lower > 0:
        return LowerBoundMethod.NONE
    for prefix, method in (("certificate", LowerBoundMethod.BOUNDED_REAL),
                           ("covering", LowerBoundMethod.COVERING),
                           ("level set", LowerBoundMethod.LEVEL_SET),
                           ("robust=False", LowerBoundMethod.PLAIN_RADIUS)):
        if text.startswith(prefix):
            return method
    return LowerBoundMethod.NONE


@dataclass(frozen=True, eq=False)
class DistanceBracket:
    r"""Proven bounds of the relative distance to non-detectability.

    Attributes
    ----------
    lower, upper : float
        ``lower <= d / nu <= upper`` (relative to ``nu``).
    norm : float
        ``nu = ||[A_b; C_b]||_2`` (floating-point value; the bounds use rigorous bounds of
        it).
    scaling : ndarray, shape (n,)
        The state scale vector, the diagonal of ``D``.
    minimiser : complex
        ``lambda`` of the witness that proves ``upper`` (in the units of ``A``).
    lower_method, upper_method : str
        How each bound was proven (or, for ``lower = 0``, why none was).  ``lower_method``
        starts with ``"certificate"`` or ``"covering"``: the bound that gave ``lower``.
    certificate_lower, covering_lower : float
        The two lower bounds (relative; 0 when not proven, ``covering_lower`` also when
        the covering was not run).
    covering_stopped : str
        What ended the covering (``"target"``, ``"evaluations"``, ``"resolution"``), or
        ``"not run"``.
    output_scale : ndarray, shape (p,), or None
        The output scale vector, the diagonal of ``E``; ``None`` only in brackets read from
        files written before it was stored.
    time_scale : float
        ``tau``: the robust computations ran on ``(A_b, C_b) / tau``
        (:mod:`obscert.distance.pair`).  Relative distances are the same for both
        pairs, so ``lower``, ``upper`` and ``norm`` refer to ``(A_b, C_b)`` itself.
    rate : float or None
        The decay rate whose shifted matrix ``S`` the bracket is about: ``S = A + a I``
        (continuous, ``rate = a``) or ``S = A / rho`` (discrete, ``rate = rho``); ``None``
        (or the plain rate 0, resp. 1) means ``S = A``.

    lower_kind : LowerBoundMethod
        The proof of ``lower``.
    level_set_lower : float
        The level-set bound (relative; 0 when not proven or not run).

    Notes
    -----
    The bracket is about the pair

    .. math:: A_b = D^{-1} S D, \qquad C_b = E^{-1} C D,

    with ``D = diag(scaling)`` and ``E = diag(output_scale)`` (powers of two, so the pair is
    exact); :meth:`balanced_pair` rebuilds it from the original system.
    """

    lower: float
    upper: float
    norm: float
    scaling: NDArray[np.float64]
    minimiser: complex
    lower_method: str
    upper_method: str
    certificate_lower: float = 0.0
    covering_lower: float = 0.0
    covering_stopped: str = "not run"
    output_scale: NDArray[np.float64] | None = None
    time_scale: float = 1.0
    rate: float | None = None
    lower_kind: LowerBoundMethod = LowerBoundMethod.NONE
    level_set_lower: float = 0.0

    def balanced_pair(self, sys: LinearSystem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The pair ``(A_b, C_b)`` this bracket is about (class Notes), from ``sys``.

        Parameters
        ----------
        sys : LinearSystem
            The system the bracket was computed for (original coordinates).

        Returns
        -------
        A_b, C_b : ndarray
            ``D^-1 S D`` and ``E^-1 C D``, computed exactly (power-of-two scales).

        Raises
        ------
        ModelError
            If ``sys`` is not a LinearSystem of the bracket's dimensions, or the bracket
            carries no output scale (read from an older file).
        """
        if not isinstance(sys, LinearSystem):
            raise ModelError(f"sys must be an obscert LinearSystem, found {type(sys).__name__}")
        d = np.asarray(self.scaling, dtype=float)
        if self.output_scale is None:
            raise ModelError("distance bracket: no output_scale stored (a file written before "
                             "it was); certify the system again to get the whole pair")
        e = np.asarray(self.output_scale, dtype=float)
        if d.shape != (sys.n,) or e.shape != (sys.p,):
            raise ModelError(f"distance bracket: scales for n = {d.size}, p = {e.size}, but the "
                             f"system has n = {sys.n}, p = {sys.p}")
        S = np.array(sys.A, dtype=float)
        if self.rate is not None and not plain_rate(self.rate, sys.discrete):
            S = shifted_matrix(S, self.rate, sys.discrete)
        A_b = (S * d[None, :]) / d[:, None]
        C_b = (np.asarray(sys.C, dtype=float) * d[None, :]) / e[:, None]
        return A_b, C_b

    @property
    def ratio(self) -> float:
        """``lower / upper`` (1 for an exact bracket; 0 when no lower bound was proven)."""
        return self.lower / self.upper if self.upper > 0 else (1.0 if self.lower == 0 else 0.0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (``scaling`` bit-exact, see :func:`obscert.arrays.matrix_to_json`)."""
        return json_safe({
            "lower": self.lower,
            "upper": self.upper,
            "norm": self.norm,
            "scaling": matrix_to_json(self.scaling),
            "minimiser": [self.minimiser.real, self.minimiser.imag],
            "lower_method": self.lower_method,
            "upper_method": self.upper_method,
            "certificate_lower": self.certificate_lower,
            "covering_lower": self.covering_lower,
            "covering_stopped": self.covering_stopped,
            "output_scale": None if self.output_scale is None else matrix_to_json(self.output_scale),
            "time_scale": self.time_scale,
            "rate": self.rate,
            "lower_kind": self.lower_kind.value,
            "level_set_lower": self.level_set_lower,
        })

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DistanceBracket:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        ModelError
            If a key is missing or has the wrong type.
        """
        keys = ("lower", "upper", "norm", "scaling", "minimiser", "lower_method", "upper_method")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ModelError(f"distance bracket: missing key(s) {', '.join(missing)}")
        try:
            lower, upper, norm = (_number(data[k]) for k in ("lower", "upper", "norm"))
            re, im = (_number(x) for x in data["minimiser"])
            scaling = matrix_from_json(data["scaling"])
            cert_low = _number(data.get("certificate_lower", 0.0))
            cov_low = _number(data.get("covering_lower", 0.0))
            out_scale = (None if data.get("output_scale") is None
                         else matrix_from_json(data["output_scale"]))
            time_scale = _number(data.get("time_scale", 1.0))
            rate = None if data.get("rate") is None else _number(data["rate"])
            ls_low = _number(data.get("level_set_lower", 0.0))
            kind = (LowerBoundMethod(data["lower_kind"]) if "lower_kind" in data else
                    lower_method_from_text(lower, str(data["lower_method"])))
        except (TypeError, ValueError, KeyError) as exc:
            raise ModelError(f"distance bracket: malformed entry ({exc})") from None
        if scaling is None or scaling.ndim != 1:
            raise ModelError("distance bracket: scaling must be a vector")
        if out_scale is not None and out_scale.ndim != 1:
            raise ModelError("distance bracket: output_scale must be a vector")
        return cls(lower, upper, norm, frozen(scaling), complex(re, im),
                   str(data["lower_method"]), str(data["upper_method"]), cert_low, cov_low,
                   str(data.get("covering_stopped", "not run")),
                   None if out_scale is None else frozen(out_scale), time_scale, rate, kind,
                   ls_low)


def _number(x: Any) -> float:
    if isinstance(x, str) and x in ("inf", "-inf", "nan"):
        return float(x)
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"expected a number, found {x!r}")
    return float(x)


def bracket_from_parts(witness: WitnessBound, certificate: RobustCertificate,
                       covering: CoveringBound | None = None,
                       level_set: LevelSetBound | None = None) -> DistanceBracket:
    """The bracket proven by a witness, a robust certificate and optionally the global
    bounds (covering, level set) of the same scaled pair: ``lower`` is the largest.

    Raises
    ------
    RuntimeError
        If a proven lower bound exceeds the proven upper bound (impossible unless a proof
        is flawed).
    """
    pair = certificate.pair
    if certificate.ok and certificate.check is not None:
        chk = certificate.check
        cert_lower = chk.delta_rel
        gamma = ("" if not math.isfinite(certificate.gamma) else
                 f"gamma = {certificate.gamma:.6g} for the scaled pair, ")
        cert_method = (f"certificate: {certificate.method}: bounded-real inequality verified in "
                       f"rigorous floating point ({gamma}{certificate.riccati_solves} Riccati "
                       f"solves, {chk.checks} rigorous check(s))")
    else:
        cert_lower = 0.0
        cert_method = f"no robust certificate: {certificate.reason}"
    upper = witness.upper
    cov_lower = covering.lower if covering is not None else 0.0
    ls_lower = level_set.lower if level_set is not None else 0.0
    stopped = covering.stopped if covering is not None else "not run"
    kind = LowerBoundMethod.BOUNDED_REAL if cert_lower > 0 else LowerBoundMethod.NONE
    lower, lower_method = cert_lower, cert_method
    if covering is not None and cov_lower > lower:
        kind, lower = LowerBoundMethod.COVERING, cov_lower
        lower_method = f"covering: {covering.method}"
    if level_set is not None and ls_lower > lower:
        kind, lower = LowerBoundMethod.LEVEL_SET, ls_lower
        lower_method = f"level set: {level_set.method}"
    if kind is not LowerBoundMethod.BOUNDED_REAL:
        sep = ", " if cert_lower > 0 else "; "
        lower_method += f" (certificate radius {cert_lower:.3e}{sep}{cert_method})"
    if kind is not LowerBoundMethod.COVERING and covering is not None:
        lower_method += f" (covering bound {cov_lower:.3e}, stopped by {stopped})"
    if kind is not LowerBoundMethod.LEVEL_SET and level_set is not None:
        lower_method += (f" (level-set bound {ls_lower:.3e}, stopped by "
                         f"{level_set.stopped.value})")
    if lower > upper:
        raise RuntimeError(f"internal error: proven lower bound {lower!r} exceeds proven upper "
                           f"bound {upper!r} of the distance to non-detectability")
    return DistanceBracket(float(lower), float(upper), pair.norm, frozen(pair.state_scale),
                           complex(witness.eigenvalue), lower_method, witness.method,
                           float(cert_lower), float(cov_lower), stopped,
                           lower_kind=kind, level_set_lower=float(ls_lower),
                           **pair_scales(pair))


def pair_scales(pair: ScaledPair) -> dict[str, Any]:
    """The ``output_scale`` and ``time_scale`` fields of a bracket about ``pair``."""
    return {"output_scale": frozen(pair.output_scale), "time_scale": float(pair.time_scale)}


@entry_point()
def distance_to_non_detectability(sys: LinearSystem, tolerances: Tolerances | None = None, *,
                                  refine: bool = True, target_ratio: float = 0.9,
                                  max_evaluations: int = 100_000,
                                  level_set_evaluations: int = 4000) -> DistanceBracket:
    """Proven bracket of the relative distance of ``sys`` to non-detectability.

    Parameters
    ----------
    sys : LinearSystem
        Continuous or discrete time (``sys.dt``).
    tolerances : Tolerances, optional
        Accepted for the common signature of obscert's analyses; the bracket itself uses no
        threshold (both bounds are proven, see the module docstring).
    refine : bool
        Run the global bounds after the certificate: in continuous time the level-set
        bound (:func:`~obscert.distance.level_set.level_set_lower_bound`), then, unless that
        reached its target, the covering (:func:`~obscert.distance.covering.covering_lower_bound`);
        ``False`` is the fast certificate-only path.
    target_ratio : float
        The global bounds stop when ``lower >= target_ratio * upper``; in ``(0, 1)``.
    max_evaluations : int
        Budget of the covering (evaluated cell centres: stacked SVDs or Cholesky threshold
        tests); the bracket says in ``covering_stopped`` what ended it.
    level_set_evaluations : int
        Budget of the level sets (eigenvalue solves and SVDs).  No wall-clock budget
        exists: the bracket depends on the data and these arguments only.

    Returns
    -------
    DistanceBracket

    Raises
    ------
    ModelError
        If ``sys`` is not a :class:`~obscert.system.LinearSystem` (or has no state),
        ``tolerances`` is not a :class:`~obscert.tolerances.Tolerances`, or a covering
        parameter is out of range.
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"sys must be an obscert LinearSystem, found {type(sys).__name__}")
    if tolerances is not None and not isinstance(tolerances, Tolerances):
        raise ModelError(f"tolerances must be a Tolerances, found {type(tolerances).__name__}")
    if not isinstance(refine, bool):
        raise ModelError(f"refine must be True or False, found {refine!r}")
    if sys.n == 0:
        raise ModelError("matrix A must have at least one state for a distance bracket")
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    witness = witness_upper_bound(pair)
    hint = witness.upper_abs / pair.time_scale
    certificate = robust_certificate(sys.A, sys.C, dt=sys.dt, pair=pair,
                                     distance_hint=hint if math.isfinite(hint) else None)
    covering = level_set = None
    if refine and math.isfinite(witness.upper_abs):
        cert_rel = certificate.check.delta_rel if certificate.ok and certificate.check else 0.0
        if not cert_rel >= target_ratio * witness.upper and not sys.discrete:
            level_set = level_set_lower_bound(
                pair, witness.upper_abs, target_ratio=target_ratio,
                max_evaluations=level_set_evaluations,
                starts=[witness.eigenvalue / pair.time_scale])
            witness = witness_after_level_set(pair, witness, level_set)
            level_set = replace(level_set, lower=steady_level_set_lower(
                level_set.lower, target_ratio, witness.upper))
        if not cert_rel >= target_ratio * witness.upper and (
                level_set is None or level_set.stopped is not LevelSetStop.TARGET):
            covering = covering_lower_bound(pair, witness.upper_abs, target_ratio=target_ratio,
                                            max_evaluations=max_evaluations)
            witness = witness_after_covering(pair, witness, covering)
    return bracket_from_parts(witness, certificate, covering, level_set)


def witness_after_covering(pair: ScaledPair, witness: WitnessBound,
                           covering: CoveringBound) -> WitnessBound:
    """The smaller of ``witness`` and a witness searched from the covering's best centres.

    The covering evaluates ``sigma_min(M(lambda))`` on a grid of the whole region; when one
    of its centres is below the first search's estimate, local searches from those centres
    (:func:`~obscert.distance.witness_bound.witness_from_starts`, proven like any witness)
    may find a smaller perturbation.  Returns ``witness`` itself when nothing is smaller.
    """
    return _smaller_witness(pair, witness, covering.candidates, covering.best_value,
                            "the best centres of the global covering")


def witness_after_level_set(pair: ScaledPair, witness: WitnessBound,
                            level_set: LevelSetBound) -> WitnessBound:
    """The smaller of ``witness`` and a witness searched from the best points of the level
    sets (their lines' smallest computed values), as :func:`witness_after_covering`."""
    return _smaller_witness(pair, witness, level_set.candidates, level_set.best_value,
                            "the best points of the level-set lines")


def _smaller_witness(pair: ScaledPair, witness: WitnessBound, starts: tuple[complex, ...],
                     best_value: float, where: str) -> WitnessBound:
    """``witness``, or the witness of local searches from ``starts`` when one of them is
    below its estimate and the new one is smaller (proven like any witness)."""
    if not (starts and best_value < witness.estimate):
        return witness
    announce_phase(f"witness search from {where}")
    tau = pair.time_scale  # the witness's lambda is the balanced pair's, tau times the scaled
    better = witness_from_starts(
        pair, list(starts),
        method=(f"witness perturbation -r v^H/||v||^2 after a local search (L-BFGS-B) "
                f"from {where}, residual bounded rigorously"),
        known=[complex(witness.eigenvalue.real / tau, witness.eigenvalue.imag / tau)])
    return better if better.upper < witness.upper else witness


def steady_level_set_lower(lower: float, target: float, upper: float) -> float:
    """The level-set bound as claimed: ``min(lower, target upper (1 - 2^-20))`` rounded down.

    The search stops once its proven bound reaches ``target`` times its best upper estimate,
    somewhere in ``[target, 1]`` times it depending on which lines it happened to evaluate,
    which data differing at rounding level can change.  ``target`` times the verified
    witness's ``upper`` (a converged local minimum, continuous in the data) is below the
    proven bound whenever the search reached its target, and does not move with the path;
    a smaller claim is still proven.
    """
    if not (lower > 0 and math.isfinite(upper) and upper > 0):
        return lower
    steady = float(np.nextafter(target * upper * (1.0 - 2.0**-20), -np.inf))
    return min(lower, max(steady, 0.0))


Array = NDArray[np.float64]

CERT_FLOOR = 0.025
"""First pass of the certificate: only radii above ``0.025 upper`` (and ``data_rtol``) are
sought; the Riccati search stops there (a weaker certificate would be refined by the
covering, which then gives the bound).  Only when the covering does not decide is every
radius above ``data_rtol`` sought."""
COVERING_TARGET = 0.25
"""Covering target: ``lower >= 0.25 upper`` (or the budget) ends it; when the certificate
did not decide, raised up to ``DECIDE_TARGET_MAX`` where ``upper`` is within a factor 5 of
``data_rtol`` (deciding needs ``lower > data_rtol``, a fraction ``data_rtol / upper``)."""
DECIDE_TARGET_MAX = 0.9
DECIDE_MARGIN = 1.25
"""When the bracket is undecided, the global bounds aim at a lower end 25 % above
``data_rtol`` (a bound that reaches its target then decides with room to spare)."""

LEVEL_SET_TARGET = 0.95
"""Continuous time: the level sets run while ``lower < 0.95 upper``, and their lower end is
claimed at 0.95 of the verified upper one (:func:`steady_level_set_lower`)."""
LEVEL_SET_TARGET_MAX = 0.99
"""The level sets' target is never raised above ``0.99 upper`` (they converge to ``d``; a
target at ``upper`` itself could not be met)."""
LEVEL_SET_MAX_STATES = 40
"""The level sets run up to 40 states (each line is an eigenvalue problem of size 2n,
about the cost of a Riccati solve); beyond, the covering (whose Cholesky threshold tests
are cheaper per point at large n) decides and sharpens as before."""

REFINE_RATIO = 0.1

STORED_LEVEL_SHRINK = (2.0**-16, 2.0**-10, 2.0**-6, 2.0**-2)
"""The stored bounded-real radius: besides the proven one, the levels ``estimate sqrt(1 - s)``
just inside the estimate, for these ``s``, at which an explicit check passes (a check at the
proven radius itself can fail by rounding)."""
"""A decided bracket with ``lower < 0.1 upper`` is sharpened by the covering, within
``Tolerances.refine_evaluations`` (default 2000 centres, each a small SVD below 32 states
and mostly a Cholesky threshold test above: a fraction of a second for n <= 30, about a
second at n = 100, where it is seldom needed); an undecided one within
``Tolerances.covering_evaluations``."""


@dataclass(frozen=True, eq=False)
class RobustOutcome:
    """Bracket and evidence of the robust route.

    Attributes
    ----------
    bracket : DistanceBracket
        ``lower``/``upper`` are the shift-corrected proven bounds.
    evidence : RobustEvidence or None
        Proves ``bracket.lower`` (``None`` when ``lower = 0``).
    perturbation : Perturbation
        Proves ``bracket.upper``.
    P, L : ndarray or None
        A Lyapunov candidate for the *original* coordinates from the bounded-real
        certificate (``L`` for ``A``, already multiplied back by ``rho`` in discrete time);
        ``None`` when no bounded-real certificate was proven (then the Kalman gain of the
        scaled pair gives one, :func:`~obscert.certify.lyapunov_pair.kalman_candidate`).
    steps : tuple of MeasureStep
        What ran, in order (:attr:`attempts` as text).
    riccati_solves : int
    pair : ScaledPair
        The scaled (at a requested rate: shifted) pair of the computations.
    rate : float
        The requested rate.
    gain_lower : float
        The relative radius proven for the bounded-real gain ``L`` (its stored evidence's
        ``lower``; 0 without one): the bracket's lower end when that is the bounded-real
        evidence, below it when the level sets or the covering sharpen it.
    """

    bracket: DistanceBracket
    evidence: RobustEvidence | None
    perturbation: Perturbation
    P: Array | None
    L: Array | None
    steps: tuple[MeasureStep, ...]
    riccati_solves: int
    pair: ScaledPair
    rate: float
    gain_lower: float = 0.0

    @property
    def attempts(self) -> tuple[str, ...]:
        """:attr:`steps` as the text of the certificate's ``solver.attempts``."""
        return tuple(str(s) for s in self.steps)



def _shown(x: float, upper: bool) -> str:
    """A proven relative bound as attempt text: rounded in the safe direction to 2 digits,
    or ``"below 1e-12"`` at rounding level (shown output carries no rounding-level digits)."""
    if 0.0 < x <= ROUNDING_LEVEL:
        return fmt_small(x)
    return fmt_upper(x, 2) if upper else fmt_lower(x, 2)


def _perturbation(sys: LinearSystem, rate: float, w: WitnessBound, pair: ScaledPair
                  ) -> Perturbation:
    tau = pair.time_scale
    lam = complex(w.eigenvalue.real / tau, w.eigenvalue.imag / tau)  # exact: tau = 2^k
    p = Perturbation(lam, frozen(np.asarray(w.vector, dtype=complex)), pair.state_scale,
                     pair.output_scale, tau, math.inf)
    # ``p`` has the pair's scales: the check uses the pair instead of rebuilding it
    ok, why, size = check_perturbation(p, sys, rate, pair)
    if not ok:  # a flaw in the witness construction, never a verdict
        raise RuntimeError(f"internal error: the witness perturbation does not verify: {why}")
    return replace(p, size=size)


def _storable(sys: LinearSystem, rate: float, cert: RobustCertificate, pair: ScaledPair
              ) -> RobustEvidence | None:
    """The bounded-real evidence at a radius that re-verifies as stored.

    The proven radius of :func:`~obscert.distance.bounded_real.verify_bounded_real` may extend
    beyond the level it was checked at (by the proven margin of ``R``); a check *at* that
    extended radius can fail by rounding.  The stored ``delta`` is therefore the first of the
    proven radius and the levels just inside the estimate at which an explicit check passes,
    and ``lower`` what that check proves (re-checking repeats it exactly).
    """
    chk = cert.check
    assert chk is not None and cert.Y is not None and cert.L is not None
    levels = [float(chk.delta_scaled)] + [chk.estimate * math.sqrt(1.0 - s)
                                          for s in STORED_LEVEL_SHRINK]
    for delta in levels:
        if not (delta > 0 and math.isfinite(delta)) or delta > chk.delta_scaled:
            continue
        ev = RobustEvidence(EvidenceKind.BOUNDED_REAL, cert.Y, cert.L, pair.state_scale,
                            pair.output_scale, pair.time_scale, float(delta), 0.0)
        ok, _, lower = check_robust_evidence(ev, sys, rate, pair)
        if ok and lower > 0:
            return replace(ev, lower=claimed_lower(lower))
    return None


class Measurement(StrEnum):
    """A step of :func:`measure_bracket`, as its record names it."""

    WITNESS_SEARCH = "witness-search"
    ROBUST_CERTIFICATE = "robust-certificate"
    LEVEL_SET = "level-set"
    COVERING = "covering"


@dataclass(frozen=True)
class MeasureStep:
    """One step of :func:`measure_bracket` and what it proved; ``str()`` is its record
    ``"<step>: <outcome>"`` (an entry of the certificate's ``solver.attempts``)."""

    what: Measurement
    outcome: str

    def __str__(self) -> str:
        return f"{self.what}: {self.outcome}"


@dataclass(frozen=True)
class BracketBudget:
    """The one evaluation budget of :func:`measure_bracket` (no clock is read).

    Attributes
    ----------
    covering_evaluations, refine_evaluations : int
        Evaluated centres of the covering when the certificate does not decide (centres of
        a pair with up to 256 states; a larger pair gets the centres of the same work,
        :func:`~obscert.distance.covering.centres_within_budget`, never fewer than
        ``refine_evaluations`` nor more than ``covering_evaluations``), and when it decides
        but the bracket is loose.
    level_set_evaluations, level_set_refine_evaluations : int
        Eigenvalue solves plus SVDs of the continuous-time level sets, likewise.
    """

    covering_evaluations: int = DEFAULT_TOLERANCES.covering_evaluations
    refine_evaluations: int = DEFAULT_TOLERANCES.refine_evaluations
    level_set_evaluations: int = DEFAULT_TOLERANCES.level_set_evaluations
    level_set_refine_evaluations: int = DEFAULT_TOLERANCES.level_set_refine_evaluations

    @classmethod
    def from_tolerances(cls, tol: Tolerances) -> BracketBudget:
        """The budget a :class:`~obscert.tolerances.Tolerances` states."""
        return cls(tol.covering_evaluations, tol.refine_evaluations, tol.level_set_evaluations,
                   tol.level_set_refine_evaluations)


def measure_bracket(sys: LinearSystem, rate: float, data_rtol: float,
                    budget: BracketBudget = BracketBudget()) -> RobustOutcome:
    """The bracket driver: run the steps of the module docstring within ``budget``.

    Parameters
    ----------
    sys : LinearSystem
    rate : float
        Requested rate (continuous ``a >= 0``, discrete ``0 < rho <= 1``).
    data_rtol : float
        The data's relative precision: the level that decides (the steps stop once the
        bracket is on one side of it).
    budget : BracketBudget
        The evaluations the covering and the level sets may spend.
    """
    covering_evaluations, refine_evaluations = budget.covering_evaluations, budget.refine_evaluations
    level_set_evaluations = budget.level_set_evaluations
    level_set_refine_evaluations = budget.level_set_refine_evaluations
    discrete = sys.discrete
    shifted = shifted_matrix(sys.A, rate, discrete)
    pair = scaled_pair(shifted, sys.C, discrete=discrete)
    err = shift_error_bound(sys.A, shifted, rate, pair)
    nu_up = float(up(pair.time_scale * pair.norm_upper))
    err_rel = float(up(err / nu_up)) if err else 0.0
    attempts: list[MeasureStep] = []

    announce_phase("witness search (upper end of the distance bracket)")
    witness = witness_upper_bound(pair)
    pert = _perturbation(sys, rate, witness, pair)
    attempts.append(MeasureStep(Measurement.WITNESS_SEARCH, f"upper {_shown(pert.size, True)}"))
    if pert.size <= data_rtol:
        bracket = DistanceBracket(0.0, pert.size, pair.norm, frozen(pair.state_scale),
                                  complex(witness.eigenvalue), "not computed: the witness "
                                  "decides (upper <= data_rtol)", witness.method,
                                  **pair_scales(pair), rate=float(rate))
        return RobustOutcome(bracket, None, pert, None, None, tuple(attempts), 0, pair, rate)

    hint = witness.upper_abs / pair.time_scale
    hint_arg = hint if math.isfinite(hint) and hint > 0 else None
    # first pass: only a certificate within CERT_FLOOR of the witness is sought, without the
    # fixed-gain fallback (a weaker one would be replaced by the covering's bound anyway)
    floor = max(data_rtol, CERT_FLOOR * pert.size)
    announce_phase(f"robust certificate (Riccati gamma-iteration), witness upper end "
                   f"{_shown(pert.size, True)}")
    cert = robust_certificate(shifted, sys.C, dt=sys.dt, pair=pair, distance_hint=hint_arg,
                              min_radius=floor, fallback=floor <= data_rtol)
    solves = cert.riccati_solves
    evidence, cert_lower = _cert_evidence(sys, rate, cert, pair)
    attempts.append(_cert_attempt(cert_lower, evidence, floor > data_rtol))
    covering = level_set = None
    decided = cert_lower > data_rtol
    ls_lower = 0.0
    nu_s = float(pair.norm_upper)
    if not discrete and sys.n <= LEVEL_SET_MAX_STATES and cert_lower < LEVEL_SET_TARGET * pert.size:
        target = max(LEVEL_SET_TARGET, min(LEVEL_SET_TARGET_MAX, DECIDE_MARGIN * data_rtol / pert.size))
        level_set = level_set_lower_bound(
            pair, witness.upper_abs, target_ratio=target,
            max_evaluations=level_set_refine_evaluations if decided else level_set_evaluations,
            starts=[witness.eigenvalue / pair.time_scale])
        better = witness_after_level_set(pair, witness, level_set)
        if better is not witness:
            witness = better
            pert = _perturbation(sys, rate, witness, pair)
        # the claim is what a re-check computes: the proven lines over the stored witness's region
        lower_s = lines_lower_bound(pair, float(up(pert.size * nu_up)),
                                    [ln.x for ln in level_set.lines],
                                    [ln.q for ln in level_set.lines])
        ls_lower = max(float(down(float(down(lower_s / nu_s)) - err_rel)), 0.0) \
            if lower_s > 0 and nu_s > 0 else 0.0
        # the claim does not move with the search's path (data at rounding level)
        ls_lower = steady_level_set_lower(ls_lower, target, pert.size)
        level_set = replace(level_set, lower=steady_level_set_lower(level_set.lower, target,
                                                                    pert.size))
        attempts.append(MeasureStep(Measurement.LEVEL_SET, f"lower {_shown(ls_lower, False)}, "
                                    f"stopped by {level_set.stopped.value}"))
        decided = decided or ls_lower > data_rtol
    level_done = level_set is not None and level_set.stopped is LevelSetStop.TARGET
    best_lower = max(cert_lower, ls_lower)
    cov_lower = 0.0
    if not level_done and (not decided or best_lower < REFINE_RATIO * pert.size):
        target = (COVERING_TARGET if decided else
                  min(DECIDE_TARGET_MAX, max(COVERING_TARGET, DECIDE_MARGIN * data_rtol / pert.size)))
        # undecided: the covering's budget bounds its work (centres cost O(n^3) each), and is
        # never below the refining one (nor above the budget itself)
        centres = refine_evaluations if decided else max(
            centres_within_budget(covering_evaluations, sys.n),
            min(covering_evaluations, refine_evaluations))
        run = CoveringRun(float(witness.upper_abs), float(target), centres)
        announce_phase(f"covering (lower end), budget {run.max_evaluations} centres, target "
                       f"lower >= {run.target_ratio:.2g} upper")
        covering = covering_lower_bound(pair, run.upper_abs, target_ratio=run.target_ratio,
                                        max_evaluations=run.max_evaluations)
        attempts.append(MeasureStep(Measurement.COVERING, f"lower {_shown(covering.lower, False)}, "
                                    f"stopped by {covering.stopped}"))
        better = witness_after_covering(pair, witness, covering)
        if better is not witness:
            witness = better
            pert = _perturbation(sys, rate, witness, pair)
        cov_lower = max(float(down(covering.lower - err_rel)), 0.0)
    if max(cov_lower, ls_lower) <= data_rtol and cert_lower <= data_rtol and floor > data_rtol:
        # undecided: every certificate above data_rtol counts now
        announce_phase("robust certificate, every radius above data_rtol")
        deep = robust_certificate(shifted, sys.C, dt=sys.dt, pair=pair,
                                  distance_hint=hint_arg, min_radius=data_rtol)
        solves += deep.riccati_solves
        deep_ev, deep_lower = _cert_evidence(sys, rate, deep, pair)
        attempts.append(_cert_attempt(deep_lower, deep_ev, False))
        if deep_lower > cert_lower:
            cert, evidence, cert_lower = deep, deep_ev, deep_lower
    kind = LowerBoundMethod.BOUNDED_REAL if evidence is not None else LowerBoundMethod.NONE
    if covering is not None and cov_lower > cert_lower and cov_lower >= ls_lower:
        kind = LowerBoundMethod.COVERING
        evidence = RobustEvidence(EvidenceKind.COVERING, None, None, pair.state_scale,
                                  pair.output_scale, pair.time_scale, 0.0,
                                  claimed_lower(cov_lower), pert, run)
    elif level_set is not None and ls_lower > cert_lower and ls_lower > cov_lower:
        kind = LowerBoundMethod.LEVEL_SET
        evidence = RobustEvidence(EvidenceKind.LEVEL_SET, None, None, pair.state_scale,
                                  pair.output_scale, pair.time_scale, 0.0,
                                  claimed_lower(ls_lower), pert, None,
                                  frozen(np.array([ln.x for ln in level_set.lines])),
                                  frozen(np.array([ln.q for ln in level_set.lines])))
    P, L = bounded_real_candidate(cert, rate, discrete)
    bracket = bracket_from_parts(witness, cert, covering, level_set)
    lower = evidence.lower if evidence is not None else 0.0
    if lower > pert.size:
        raise RuntimeError(f"internal error: proven lower bound {lower!r} exceeds proven upper "
                           f"bound {pert.size!r} of the distance to non-detectability")
    bracket = replace(bracket, lower=lower, upper=pert.size, rate=float(rate), lower_kind=kind)
    gain_lower = cert_lower if P is not None else 0.0
    return RobustOutcome(bracket, evidence, pert, P, L, tuple(attempts), solves, pair, rate,
                         gain_lower)


def _cert_evidence(sys: LinearSystem, rate: float, cert: RobustCertificate, pair: ScaledPair
                   ) -> tuple[RobustEvidence | None, float]:
    """The storable bounded-real evidence of ``cert`` and the lower bound it proves."""
    if cert.ok and cert.check is not None and cert.Y is not None and cert.L is not None:
        ev = _storable(sys, rate, cert, pair)
        return ev, (ev.lower if ev is not None else 0.0)
    return None, 0.0


def _cert_attempt(lower: float, evidence: RobustEvidence | None, floored: bool) -> MeasureStep:
    if evidence is not None:
        return MeasureStep(Measurement.ROBUST_CERTIFICATE, f"radius {_shown(lower, False)} proven")
    return MeasureStep(Measurement.ROBUST_CERTIFICATE,
                       "none proven" + (" near the witness" if floored else "")
                       + " (the details are in distance.lower_method)")

def plain_bracket(sys: LinearSystem, rate: float, radius: float,
                  mode: tuple[complex, NDArray[np.complex128]] | None, balancing: Balancing | None,
                  detectable: bool) -> DistanceBracket:
    """The bracket of a ``robust=False`` certificate (cheap bounds only).

    ``radius`` is the plain certificate's own proven robustness radius (original
    coordinates; 0 without one), ``mode`` the eigenpair ``(lambda, v)`` of a floating-point
    witness (units and coordinates of ``A``) or ``None``, ``balancing`` the structure
    step's balancing of ``(A, C)``.

    ``lower``: that radius ``r`` in balanced units: ``||[D dA_b D^-1; E dC_b D^-1]|| <=
    max(d, e) / min(d) ||[dA_b; dC_b]||``, so ``r_b = r min(d) / max(d, e)``, divided by a
    proven upper bound of ``||[A_b; C_b]||``.  ``upper``: a witness perturbation at the
    refuting mode, or at ``lambda = 0`` (``1``), verified; for a detectable verdict it is
    not computed (``inf``), which keeps the fast route fast: the balancing of the structure
    step gives the scales of ``lower`` (and, at the plain rate, of the witness's pair).
    """
    if detectable and balancing is not None:
        bal = balancing
        d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
        shifted = shifted_matrix(np.asarray(bal.A), rate, sys.discrete)
        nu_up = float(norm2_upper(np.vstack([shifted, np.asarray(bal.C)])))
        r = radius
        lower, how = 0.0, "robust=False: no lower bound proven"
        if r > 0 and nu_up > 0:
            big = max(float(np.max(d)), float(np.max(e)) if e.size else 0.0)
            lower = float(down(down(down(r * float(np.min(d))) / big) / nu_up))
            how = ("robust=False: the plain certificate's proven robustness radius (original "
                   "coordinates) mapped to the balanced ones")
        return DistanceBracket(lower, math.inf, spectral_norm(
            np.vstack([np.asarray(bal.A), np.asarray(bal.C)])), frozen(d), 0j, how,
            "robust=False: not computed (a detectable verdict needs no witness)",
            output_scale=frozen(e), rate=float(rate), lower_kind=plain_kind(lower))
    lam_s = v_s = None
    pair = None
    # the structure step balanced (A, C) itself: the shifted pair's balancing at the plain rate
    known = balancing if plain_rate(rate, sys.discrete) else None
    r = radius
    need_upper = r > 0                  # the pair's norm upper bound serves ``lower`` only
    if mode is not None:
        pair = scaled_pair(shifted_matrix(sys.A, rate, sys.discrete), sys.C,
                           discrete=sys.discrete, balancing=known, upper=need_upper)
        lam = complex(mode[0])
        lam_b = lam / rate if sys.discrete else lam + rate
        lam_s = complex(lam_b.real / pair.time_scale, lam_b.imag / pair.time_scale)
        v_s = np.asarray(mode[1]) / np.asarray(pair.state_scale)
    pert, pair = point_perturbation(sys, rate, lam_s, v_s, pair, known, upper=need_upper)
    if pert is None and lam_s is not None:
        pert, pair = point_perturbation(sys, rate, pair=pair)
    upper = pert.size if pert is not None else math.inf
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    lower, how = 0.0, "robust=False: no lower bound (not detectable or not certified)"
    nu_up = float(up(pair.time_scale * pair.norm_upper)) if need_upper else math.inf
    if r > 0 and nu_up > 0:
        big = max(float(np.max(d)), float(np.max(e)) if e.size else 0.0)
        lower = float(down(down(down(r * float(np.min(d))) / big) / nu_up))
        how = ("robust=False: the plain certificate's proven robustness radius (original "
               "coordinates) mapped to the balanced ones")
    lower = min(lower, upper)
    lam = pert.eigenvalue * pert.time_scale if pert is not None else 0j
    return DistanceBracket(lower, upper, pair.norm, frozen(pair.state_scale), complex(lam), how,
                           "robust=False: witness perturbation at one point, residual bounded "
                           "rigorously" if pert is not None else "not computed",
                           **pair_scales(pair), rate=float(rate), lower_kind=plain_kind(lower))


def plain_kind(lower: float) -> LowerBoundMethod:
    """The proof of a ``robust=False`` bracket's lower end: the plain radius, or none."""
    return LowerBoundMethod.PLAIN_RADIUS if lower > 0 else LowerBoundMethod.NONE

def point_perturbation(sys: LinearSystem, rate: float, lam_s: complex | None = None,
                        v_s: NDArray | None = None, pair: ScaledPair | None = None,
                        balancing: Any = None, upper: bool = True
                        ) -> tuple[Perturbation | None, Any]:
    """A verified perturbation at one point (cheap: one SVD), for ``robust=False``: at the
    given mode of the scaled pair, else at ``lambda = 0`` (``1`` in discrete time).

    ``pair``: the scaled pair of the shifted data
    (:func:`~obscert.distance.pair.scaled_pair` of ``shifted_matrix(sys.A, rate)``
    and ``sys.C``) when the caller has built it already; else ``balancing``, the
    :func:`~obscert.structure.balance.balance_pair` of those matrices, if known.
    ``upper=False``: the pair built here skips its proven norm upper bound (``inf``).
    """
    if pair is None:
        shifted = shifted_matrix(sys.A, rate, sys.discrete)
        pair = scaled_pair(shifted, sys.C, discrete=sys.discrete, balancing=balancing,
                           upper=upper)
    if lam_s is None or v_s is None:
        lam_s = 1.0 + 0j if sys.discrete else 0j
        M = np.vstack([np.asarray(pair.A) - lam_s * np.eye(sys.n), np.asarray(pair.C)])
        v_s = np.linalg.svd(M)[2][-1].conj()
    p = Perturbation(complex(lam_s), frozen(np.asarray(v_s, dtype=complex)), pair.state_scale,
                     pair.output_scale, pair.time_scale, math.inf)
    ok, _, size = check_perturbation(p, sys, rate, pair)
    if not ok:
        return None, pair
    return Perturbation(p.eigenvalue, p.vector, p.state_scale, p.output_scale, p.time_scale,
                        size), pair
