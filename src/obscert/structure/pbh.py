"""Popov-Belevitch-Hautus (PBH) evidence per eigenvalue.

An eigenvalue ``lambda`` of A is unobservable iff ``[A - lambda I; C]`` has a nontrivial
kernel (Hautus, "Controllability and observability conditions of linear autonomous
systems", Indag. Math. 31, 1969).  Its smallest singular value

    sigma_min(lambda) = min_{||v|| = 1} ||[A v - lambda v; C v]||

is the size of the smallest perturbation of (A, C) that makes ``lambda`` an exactly
unobservable eigenvalue with that eigenvector: a distance, not a yes/no.

The *classification* of a mode as observable or not is taken from the orthogonal staircase
(:mod:`obscert.structure.staircase`), not from a threshold on ``sigma_min`` at a computed
eigenvalue: for a defective eigenvalue (integrator chains of INS models) the computed value
is off by ``eps^(1/k)`` and ``sigma_min`` there is no smaller than that error.
``sigma_min`` is reported as evidence beside the structural answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen

__all__ = ["Mode", "pbh_sigma_min", "stability_of"]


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
        Unit vector in original coordinates: an eigenvector in ker C for an unobservable
        mode; the PBH minimising vector for an observable one.
    """

    value: complex
    sigma_min: float
    observable: bool
    stable: bool | None
    vector: NDArray[np.complex128]

    def to_dict(self) -> dict:
        """JSON-ready summary (no vector)."""
        return {
            "value": [self.value.real, self.value.imag],
            "sigma_min": self.sigma_min,
            "observable": self.observable,
            "stable": self.stable,
        }


def pbh_sigma_min(A: NDArray, C: NDArray, lam: complex) -> tuple[float, NDArray]:
    """Smallest singular value of ``[A - lam I; C]`` and its right singular vector."""
    n = A.shape[0]
    M = np.vstack([A - lam * np.eye(n), C.astype(complex)])
    _, s, vh = np.linalg.svd(M)
    return float(s[-1]), vh[-1].conj()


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
