"""Popov-Belevitch-Hautus (PBH) evidence per eigenvalue.

An eigenvalue ``lambda`` of A is unobservable iff ``[A - lambda I; C]`` has a nontrivial
kernel (Hautus, "Controllability and observability conditions of linear autonomous
systems", Indag. Math. 31, 1969).  Its smallest singular value

    sigma_min(lambda) = min_{||v|| = 1} ||[A v - lambda v; C v]||

is the size of the smallest perturbation of (A, C) that makes ``lambda`` an exactly
unobservable eigenvalue with that eigenvector: a distance, not a yes/no.

Classification of a mode combines both tests on the balanced pair, with the threshold of
the staircase (:mod:`obscert.tolerances`: ``rank_rtol`` relative to
``max(||A_bal||, ||C_bal||)``):

* the orthogonal staircase (:mod:`obscert.structure.staircase`) puts the eigenvalues of
  ``A22`` in the unobservable part.  A threshold on ``sigma_min`` at a computed eigenvalue
  cannot overrule it: for a defective eigenvalue (integrator chains of INS models) the
  computed value is off by ``eps^(1/k)`` and ``sigma_min`` there is no smaller than that;
* an eigenvalue of the observable block whose relative ``sigma_min`` is at most
  ``rank_rtol`` is unobservable too: a perturbation of that relative size makes it exactly
  unobservable, the same size the staircase treats as zero.  Exception: an eigenvalue
  that coincides with one of ``A22`` (within :func:`coincides`) shares its PBH kernel,
  which the staircase has already counted.

``Mode.structural_observable`` keeps the staircase's answer, so that a disagreement of the
two (a rank decided on a hair) can be reported.

**Many eigenvalues at once** (:func:`pbh_smallest`).  One SVD of the ``(n + p) x n`` matrix
per eigenvalue costs ``O(n^4)`` for the whole spectrum (22 s at 400 states; by ``n^4``
about 15 minutes at 1,000 and 4 hours at 2,000).
From :data:`SCHUR_MIN_STATES` states on, the complex Schur form ``A = Z T Z^H`` is computed
once; ``[A - lambda I; C]`` has the singular values of ``[T - lambda I; C Z]``, whose QR
factor ``R`` (LAPACK ``ztpqrt``: a triangular block on a rectangular one, ``O(p n^2)``) has
them too.  ``sigma_min(R)^-2`` is the largest eigenvalue of ``(R^H R)^-1``, found by
ARPACK's implicitly restarted Arnoldi method (SciPy's ``eigsh`` takes the general complex
driver for a complex operator; on a Hermitian one it is Lanczos in exact arithmetic; a fixed start
vector, relative accuracy :data:`ARNOLDI_RTOL`) from triangular solves, ``O(n^2)`` each;
the value reported is ``||R x||`` at the Ritz vector ``x`` and the vector is ``Z x``.
Every step is backward stable, as the SVD is, so the values agree with it to rounding
(within ``3e-15`` of the norm on the benchmark models at 200 and 400 states); where a
factor is not finite or the iteration does not converge, that eigenvalue takes the SVD.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.linalg.lapack import ztpqrt, ztrtrs
from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, LinearOperator, eigsh

__all__ = ["Mode", "pbh_sigma_min", "pbh_smallest", "coincides", "stability_of",
           "SCHUR_MIN_STATES", "ARNOLDI_RTOL", "ARNOLDI_RESTARTS"]

SCHUR_MIN_STATES = 200
"""From 200 states on :func:`pbh_smallest` works on one Schur form of ``A`` (module
docstring); below, one SVD per eigenvalue costs less than the Schur form."""
ARNOLDI_RTOL = 1e-13
"""Relative accuracy asked of the Arnoldi iteration for ``1 / sigma_min^2``."""
ARNOLDI_RESTARTS = 50
"""Restarts of the Arnoldi iteration (ARPACK's ``maxiter``; about 20 products each) before
the eigenvalue takes the SVD instead (the benchmark models converge in 20-30 products)."""


@dataclass(frozen=True, eq=False)
class Mode:
    """One eigenvalue of A with its PBH evidence.

    Attributes
    ----------
    value : complex
        The eigenvalue (computed on the balanced pair; similarity-invariant).
    sigma_min : float
        ``sigma_min([A - value I; C]) / max(||A||, ||C||)`` on the balanced pair.
    observable : bool
        From the orthogonal staircase: False when the eigenvalue belongs to ``A22``.
    stable : bool or None
        Strictly inside the stable region by more than the stability margin (True),
        outside by more than the margin (False), or within the margin (None).
    vector : ndarray, shape (n,)
        Unit vector in original coordinates: an eigenvector in ker C for a mode of
        ``A22``; the PBH minimising vector for one of the observable block.
    structural_observable : bool
        The staircase's answer alone: True when the eigenvalue belongs to ``A11``.
    threshold : float
        The relative PBH threshold (``rank_rtol``): ``sigma_min <= threshold`` is zero.

    Notes
    -----
    ``observable`` is False when the staircase puts the eigenvalue in ``A22``, or when
    ``sigma_min <= threshold`` and no eigenvalue of ``A22`` coincides with it (see the
    module docstring).  ``pbh_conflict`` marks the second case: the staircase kept a
    direction that the PBH test finds unobservable.
    """

    value: complex
    sigma_min: float
    observable: bool
    stable: bool | None
    vector: NDArray[np.complex128]
    structural_observable: bool
    threshold: float

    @property
    def pbh_conflict(self) -> bool:
        """The staircase calls the mode observable, the PBH test unobservable."""
        return self.structural_observable and not self.observable

    def to_dict(self) -> dict:
        """JSON-ready summary (no vector)."""
        return {
            "value": [self.value.real, self.value.imag],
            "sigma_min": self.sigma_min,
            "observable": self.observable,
            "structural_observable": self.structural_observable,
            "threshold": self.threshold,
            "stable": self.stable,
        }


def pbh_sigma_min(A: NDArray, C: NDArray, lam: complex) -> tuple[float, NDArray]:
    """Smallest singular value of ``[A - lam I; C]`` and its right singular vector."""
    n = A.shape[0]
    M = np.vstack([A - lam * np.eye(n), C.astype(complex)])
    _, s, vh = np.linalg.svd(M)
    return float(s[-1]), vh[-1].conj()


def pbh_smallest(A: NDArray, C: NDArray, lams: Sequence[complex]
                 ) -> list[tuple[float, NDArray[np.complex128]]]:
    """:func:`pbh_sigma_min` at every ``lams[k]``: from :data:`SCHUR_MIN_STATES` states on
    through one Schur form of ``A`` (module docstring), below by one SVD each."""
    A = np.asarray(A)
    n = A.shape[0]
    if n < SCHUR_MIN_STATES or not lams:
        return [pbh_sigma_min(A, C, complex(lam)) for lam in lams]
    T, Z = sla.schur(A.astype(complex), output="complex")
    B = np.asarray(C, dtype=complex) @ Z
    start = np.full(n, 1.0 / np.sqrt(n), dtype=complex)  # fixed: the same bits every run
    out = []
    for lam in lams:
        found = _schur_pbh(T, Z, B, complex(lam), start)
        out.append(found if found is not None else pbh_sigma_min(A, C, complex(lam)))
    return out


def _schur_pbh(T: NDArray, Z: NDArray, B: NDArray, lam: complex, start: NDArray
               ) -> tuple[float, NDArray[np.complex128]] | None:
    """``(sigma_min, v)`` of ``[T - lam I; B]`` mapped by ``Z``, or ``None`` (not finite, no
    convergence)."""
    n = T.shape[0]
    shifted = T.copy()
    shifted.reshape(-1)[:: n + 1] -= lam
    if B.shape[0]:
        R = ztpqrt(0, min(32, n), shifted, B.copy())[0]
    else:
        R = shifted
    R = np.triu(R)
    if not (np.isfinite(R).all() and np.all(np.diagonal(R) != 0)):
        return None

    def inverse_gram(x: NDArray) -> NDArray:
        y = ztrtrs(R, x, lower=0, trans=2)[0]
        return ztrtrs(R, y, lower=0)[0]

    op = LinearOperator((n, n), matvec=inverse_gram, dtype=complex)
    try:
        with np.errstate(all="ignore"):
            _, vecs = eigsh(op, k=1, which="LM", v0=start, tol=ARNOLDI_RTOL,
                            maxiter=ARNOLDI_RESTARTS)
    except (ArpackNoConvergence, ArpackError, np.linalg.LinAlgError):
        return None
    x = vecs[:, 0]
    norm_x = float(np.linalg.norm(x))
    if not (np.isfinite(x).all() and norm_x > 0):
        return None
    x = x / norm_x
    return float(np.linalg.norm(R @ x)), Z @ x


def coincides(lam: complex, others: Iterable[complex], scale: float) -> bool:
    """Whether ``lam`` equals one of ``others`` to the accuracy of a computed eigenvalue.

    Distance at most ``sqrt(eps) * max(scale, 1)``: the splitting of a double eigenvalue
    by rounding (a defective pair computes to ``lam +- sqrt(eps ||A||)``).
    """
    close = float(np.sqrt(np.finfo(float).eps)) * max(float(scale), 1.0)
    return any(abs(complex(lam) - complex(z)) <= close for z in others)


def stability_of(lam: complex, margin: float, discrete: bool) -> bool | None:
    """Classify one eigenvalue against the stability boundary with a margin.

    Continuous: ``Re lam < -margin`` stable, ``Re lam > margin`` unstable, else None.
    Discrete: ``|lam| < 1 - margin`` stable, ``|lam| > 1 + margin`` unstable, else None.
    """
    x = abs(lam) - 1.0 if discrete else lam.real
    if x < -margin:
        return True
    if x > margin:
        return False
    return None
