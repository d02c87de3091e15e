r"""A proven bracket of the distance to non-detectability.

For the balanced pair ``(A_b, C_b)`` (:func:`obscert.structure.balance.balance_pair`) the
distance to the nearest pair that is not detectable, under complex perturbations measured
by ``||[dA; dC]||_2``, is

.. math:: d = \min_{\lambda\in\Omega}\sigma_{\min}\begin{bmatrix}A_b-\lambda I\\ C_b\end{bmatrix},
          \qquad \Omega = \{\mathrm{Re}\,\lambda\ge 0\}\ \text{or}\ \{|\lambda|\ge 1\}

(Eising 1984; see :mod:`obscert.verify.witness_bound`).  :func:`distance_to_non_detectability`
returns ``lower <= d / nu <= upper`` with ``nu = ||[A_b; C_b]||_2``, both proven in
floating point with rigorous rounding-error bounds:

* ``upper``: a witness perturbation making an eigenpair in ``Omega`` exactly unobservable
  (:func:`~obscert.verify.witness_bound.witness_upper_bound`), its size bounded above and ``nu``
  below;
* ``lower``: the largest of the radius of a verified robust certificate (bounded-real
  inequality, :mod:`obscert.verify.bounded_real`, candidate from
  :func:`~obscert.certify.robust.robust_certificate`) and, unless ``refine=False``, the
  global bounds: in continuous time the level-set bound of :mod:`obscert.verify.level_set`
  (Hamiltonian level sets on vertical lines, converging to ``d``), and, where that does not
  reach its target, the covering bound of :mod:`obscert.verify.covering` (Lipschitz branch
  and bound over the unstable region), each divided by an upper bound of ``nu``; 0 when
  none was proven (then ``lower_method`` says why).  In continuous time one gain's radius
  ``r(L)`` is often well below ``d``; the global bounds are not limited by that.
  ``lower_kind`` names the proof (:class:`~obscert.certify.lower_method.LowerBoundMethod`).

The global bounds also improve ``upper``: their best evaluated points in ``Omega`` start a
local search whose verified witness replaces the first one when it is smaller (a global
search).

``lower <= upper`` is a theorem (``r(L) <= d`` for every gain; the covering bounds ``d``
from below); a violation would mean a flaw in one of the proofs and raises
``RuntimeError``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen, json_safe, matrix_from_json, matrix_to_json
from ..entry import announce_phase, entry_point
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import Tolerances
from ..verify.covering import CoveringBound, covering_lower_bound
from ..verify.level_set import LevelSetBound, LevelSetStop, level_set_lower_bound
from ..verify.scaled_pair import ScaledPair
from ..verify.witness_bound import WitnessBound, witness_from_starts, witness_upper_bound
from .balanced_pair import plain_rate, scaled_pair, shifted_matrix
from .lower_method import LowerBoundMethod, lower_method_from_text
from .robust import RobustCertificate, robust_certificate

__all__ = ["DistanceBracket", "distance_to_non_detectability", "bracket_from_parts",
           "witness_after_covering", "witness_after_level_set", "pair_scales",
           "steady_level_set_lower"]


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
        (:mod:`obscert.verify.scaled_pair`).  Relative distances are the same for both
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
        """JSON-safe dictionary (``scaling`` bit-exact, see :func:`obscert._arrays.matrix_to_json`)."""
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
        bound (:func:`~obscert.verify.level_set.level_set_lower_bound`), then, unless that
        reached its target, the covering (:func:`~obscert.verify.covering.covering_lower_bound`);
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
    (:func:`~obscert.verify.witness_bound.witness_from_starts`, proven like any witness)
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
