r"""A proven bracket of the distance to non-detectability.

For the balanced pair ``(A_b, C_b)`` (:func:`obscert.structure.balance.balance_pair`) the
distance to the nearest pair that is not detectable, under complex perturbations measured
by ``||[dA; dC]||_2``, is

.. math:: d = \min_{\lambda\in\Omega}\sigma_{\min}\begin{bmatrix}A_b-\lambda I\\ C_b\end{bmatrix},
          \qquad \Omega = \{\mathrm{Re}\,\lambda\ge 0\}\ \text{or}\ \{|\lambda|\ge 1\}

(Eising 1984; see :mod:`obscert.robust.witness`).  :func:`distance_to_non_detectability`
returns ``lower <= d / nu <= upper`` with ``nu = ||[A_b; C_b]||_2``, both proven in
floating point with rigorous rounding-error bounds:

* ``upper``: a witness perturbation making an eigenpair in ``Omega`` exactly unobservable
  (:func:`~obscert.robust.witness.witness_upper_bound`), its size bounded above and ``nu``
  below;
* ``lower``: the radius of a verified robust certificate (bounded-real inequality,
  :mod:`obscert.robust.bounded_real`, candidate from
  :func:`~obscert.robust.synthesis.robust_certificate`), divided by an upper bound of
  ``nu``; 0 when no certificate was proven (then ``lower_method`` says why).

``lower <= upper`` is a theorem (``r(L) <= d`` for every gain); a violation would mean a
flaw in one of the proofs and raises ``RuntimeError``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen, json_safe, matrix_from_json, matrix_to_json
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import Tolerances
from .scaled_pair import scaled_pair
from .synthesis import RobustCertificate, robust_certificate
from .witness import WitnessBound, witness_upper_bound

__all__ = ["DistanceBracket", "distance_to_non_detectability", "bracket_from_parts"]


@dataclass(frozen=True, eq=False)
class DistanceBracket:
    """Proven bounds of the relative distance to non-detectability.

    Attributes
    ----------
    lower, upper : float
        ``lower <= d / nu <= upper`` (relative to ``nu``).
    norm : float
        ``nu = ||[A_b; C_b]||_2`` (floating-point value; the bounds use rigorous bounds of
        it).
    scaling : ndarray, shape (n,)
        The state scale vector, the diagonal of ``D`` (``A_b = D^-1 A D``).
    minimiser : complex
        ``lambda`` of the witness that proves ``upper`` (in the units of ``A``).
    lower_method, upper_method : str
        How each bound was proven (or, for ``lower = 0``, why none was).
    """

    lower: float
    upper: float
    norm: float
    scaling: NDArray[np.float64]
    minimiser: complex
    lower_method: str
    upper_method: str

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
        })

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "DistanceBracket":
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
        except (TypeError, ValueError, KeyError) as exc:
            raise ModelError(f"distance bracket: malformed entry ({exc})") from None
        if scaling is None or scaling.ndim != 1:
            raise ModelError("distance bracket: scaling must be a vector")
        return cls(lower, upper, norm, frozen(scaling), complex(re, im),
                   str(data["lower_method"]), str(data["upper_method"]))


def _number(x: Any) -> float:
    if isinstance(x, str) and x in ("inf", "-inf", "nan"):
        return float(x)
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"expected a number, found {x!r}")
    return float(x)


def bracket_from_parts(witness: WitnessBound, certificate: RobustCertificate) -> DistanceBracket:
    """The bracket proven by a witness and a robust certificate of the same scaled pair.

    Raises
    ------
    RuntimeError
        If the proven lower bound exceeds the proven upper bound (impossible unless a proof
        is flawed).
    """
    pair = certificate.pair
    if certificate.ok and certificate.check is not None:
        chk = certificate.check
        lower = chk.delta_rel
        lower_method = (f"{certificate.method}: bounded-real inequality verified in rigorous "
                        f"floating point (gamma = {certificate.gamma:.6g} for the scaled pair, "
                        f"{certificate.riccati_solves} Riccati solves, {chk.checks} rigorous "
                        f"check(s))")
    else:
        lower = 0.0
        lower_method = f"no robust certificate: {certificate.reason}"
    upper = witness.upper
    if lower > upper:
        raise RuntimeError(f"internal error: proven lower bound {lower!r} exceeds proven upper "
                           f"bound {upper!r} of the distance to non-detectability")
    return DistanceBracket(float(lower), float(upper), pair.norm, frozen(pair.state_scale),
                           complex(witness.eigenvalue), lower_method, witness.method)


def distance_to_non_detectability(sys: LinearSystem, tolerances: Tolerances | None = None
                                  ) -> DistanceBracket:
    """Proven bracket of the relative distance of ``sys`` to non-detectability.

    Parameters
    ----------
    sys : LinearSystem
        Continuous or discrete time (``sys.dt``).
    tolerances : Tolerances, optional
        Accepted for the common signature of obscert's analyses; the bracket itself uses no
        threshold (both bounds are proven, see the module docstring).

    Returns
    -------
    DistanceBracket

    Raises
    ------
    ModelError
        If ``sys`` is not a :class:`~obscert.system.LinearSystem` (or has no state), or
        ``tolerances`` is not a :class:`~obscert.tolerances.Tolerances`.
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"sys must be an obscert LinearSystem, found {type(sys).__name__}")
    if tolerances is not None and not isinstance(tolerances, Tolerances):
        raise ModelError(f"tolerances must be a Tolerances, found {type(tolerances).__name__}")
    if sys.n == 0:
        raise ModelError("matrix A must have at least one state for a distance bracket")
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    witness = witness_upper_bound(pair)
    hint = witness.upper_abs / pair.time_scale
    certificate = robust_certificate(sys.A, sys.C, dt=sys.dt, pair=pair,
                                     distance_hint=hint if math.isfinite(hint) else None)
    return bracket_from_parts(witness, certificate)
