"""Witnesses of "not detectable" for :func:`~obscert.certify.certify_detectability`.

* :func:`float_witness`: the structure's unobservable mode on the unstable side (at the
  requested rate), verified by :func:`obscert.verify.verify_witness` (backward error
  ``||[A v - lambda v; C v]|| / ||[A; C]||`` below ``rank_rtol``; Hautus test, Hautus 1969);
* :func:`exact_witness`: the exact procedure's rational eigenpair, verified exactly;
* :func:`witness_from_perturbation`: the :class:`~obscert.certify.certificate.Witness` of a
  verified witness perturbation ``-r v^H / ||v||^2`` (Eising 1984), in the units and
  coordinates of ``A``;
* :func:`point_perturbation`: such a perturbation at one point (one SVD), for the fast route.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import verify as _verify
from ..arrays import frozen
from ..distance.evidence import Perturbation
from ..structure.observability import ObservabilityReport
from ..structure.pbh import stability_of
from ..system import LinearSystem
from ..tolerances import Tolerances
from .certificate import Witness

__all__ = ["witness_margin", "shift_eig", "float_witness", "exact_witness",
           "witness_from_perturbation"]


def witness_margin(rate: float, discrete: bool) -> float:
    """Margin of :func:`obscert.verify.verify_witness` for "no gain achieves ``rate``".

    Continuous: ``Re lambda >= -a``; discrete: ``|lambda| >= rho = 1 - (1 - rho)``.
    """
    return 1.0 - rate if discrete else rate


def shift_eig(lam: complex, rate: float, discrete: bool) -> complex:
    return lam / rate if discrete else lam + rate


# --------------------------------------------------------------------------- witnesses
def float_witness(sys: LinearSystem, rep: ObservabilityReport, rate: float,
                   tol: Tolerances) -> tuple[Witness | None, str]:
    margin = rep.stability_margin
    bad = [m for m in rep.modes if not m.observable
           and stability_of(shift_eig(m.value, rate, sys.discrete), margin, sys.discrete) is False]
    if not bad:
        return None, "no unobservable mode is clearly on the unstable side"
    worst = max(bad, key=lambda m: (abs(m.value) if sys.discrete else m.value.real))
    # the requested rate enters as the margin of the unstable side, on the unshifted data
    chk = _verify.verify_witness(sys.A, sys.C, worst.value, worst.vector, dt=sys.dt,
                                 margin=witness_margin(rate, sys.discrete), tolerances=tol)
    if not chk.ok:
        return None, f"floating-point witness failed verification: {chk.reason}"
    v = np.asarray(worst.vector, dtype=complex)
    W = np.real(np.outer(v, v.conj()))
    return Witness(worst.value, frozen(v), chk.residual_eig, chk.residual_output,
                   chk.real_backward_error, False, frozen(W)), ""


def exact_witness(sys: LinearSystem, ex: Any) -> Witness | None:
    if ex is None or ex.witness is None:
        return None
    lam, v = ex.witness
    if not _verify.verify_witness_exact(sys.A, sys.C, lam, v, dt=sys.dt):
        return None
    vf = np.array([float(x) for x in v], dtype=float)
    vf = vf / np.linalg.norm(vf)
    W = np.outer(vf, vf)
    return Witness(complex(float(lam)), frozen(vf.astype(complex)), 0.0, 0.0, 0.0, True,
                   frozen(W), (str(lam), tuple(str(x) for x in v)))


def witness_from_perturbation(sys: LinearSystem, rate: float, p: Perturbation) -> Witness:
    """The :class:`Witness` of a verified perturbation: its mode in the units and coordinates
    of ``A`` (``lambda_b - a`` resp. ``rho lambda_b``; ``v = D v_s``), the residuals of the
    unperturbed data, ``backward_error`` the proven relative size."""
    lam_b = complex(p.eigenvalue.real * p.time_scale, p.eigenvalue.imag * p.time_scale)
    lam = lam_b * rate if sys.discrete else lam_b - rate
    v = np.asarray(p.state_scale)[:, None][:, 0] * np.asarray(p.vector)
    v = v / np.linalg.norm(v)
    na = float(np.linalg.norm(sys.A, 2)) or 1.0
    nc = float(np.linalg.norm(sys.C, 2)) or 1.0
    res_eig = float(np.linalg.norm(sys.A @ v - lam * v)) / na
    res_out = float(np.linalg.norm(sys.C @ v)) / nc if sys.C.size else 0.0
    W = np.real(np.outer(v, v.conj()))
    return Witness(lam, frozen(v), res_eig, res_out, p.size, False, frozen(W), None, p)


