"""Validation of the data handed to the verifiers (:mod:`obscert.verify.lyapunov`), and their mode.

:class:`Verification` names how a claim was checked; the verifiers accept
:attr:`~Verification.RIGOROUS_FLOAT` and :attr:`~Verification.EXACT` (:func:`verification_mode`).
Bad input raises :class:`~obscert.errors.ModelError` naming the matrix and what was expected;
nothing here decides a verdict.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix

__all__ = ["SYMMETRY_RTOL", "Verification", "verification_mode", "symmetric_matrix", "time_domain",
           "state_space", "certificate_data"]

Array = NDArray[np.float64]


class Verification(StrEnum):
    """How a claim was checked (a ``str``: compares, prints and stores as its value).

    * ``RIGOROUS_FLOAT``: binary64 with a proven bound on every rounding error
      (:mod:`obscert.verify.floating`);
    * ``EXACT``: exact rational arithmetic on the binary64 numbers as given
      (:mod:`obscert.verify.rational`);
    * ``NONE``: nothing was verified (an inconclusive verdict).
    """

    RIGOROUS_FLOAT = "rigorous-float"
    EXACT = "exact"
    NONE = "none"

    def __repr__(self) -> str:
        """As the string it stands for: results print as they did with plain strings."""
        return repr(self.value)


def verification_mode(mode: object) -> Verification:
    """``mode`` as the mode of a check: ``"rigorous-float"`` or ``"exact"``.

    Raises
    ------
    ModelError
        For any other value (also ``"none"``: a check is made in one of the two modes).
    """
    if mode == Verification.EXACT:
        return Verification.EXACT
    if mode == Verification.RIGOROUS_FLOAT:
        return Verification.RIGOROUS_FLOAT
    raise ModelError(f"mode must be 'rigorous-float' or 'exact', found {mode!r}")

SYMMETRY_RTOL = 1e-8
"""A matrix that must be symmetric (``P``, a dual ``W``) may deviate from symmetry by at
most this fraction of ``sqrt(|P_ii P_jj|)`` entrywise (invariant under diagonal scaling).
It is then replaced by ``fl((P + P') / 2)``, exactly symmetric, and that is the matrix
verified.  Larger asymmetry is a :class:`ModelError`: the input is not a certificate."""


def symmetric_matrix(name: str, value: ArrayLike, n: int) -> Array:
    """Validated ``n x n`` matrix, symmetrised when its asymmetry is at rounding level."""
    m = as_real_matrix(name, value, (n, n))
    if np.array_equal(m, m.T):
        return m
    d = np.abs(np.diag(m))
    scale = np.sqrt(np.outer(d, d))
    scale[scale == 0] = float(np.max(np.abs(m)))
    rel = np.abs(m - m.T) / scale
    i, j = (int(k) for k in np.unravel_index(int(np.argmax(rel)), rel.shape))
    if not rel[i, j] <= SYMMETRY_RTOL:
        raise ModelError(
            f"matrix {name} must be symmetric: {name}[{i}, {j}] = {m[i, j]!r} and "
            f"{name}[{j}, {i}] = {m[j, i]!r} differ by {rel[i, j]:.2e} relative to "
            f"sqrt(|{name}_ii {name}_jj|) (at most {SYMMETRY_RTOL:g} is treated as rounding)"
        )
    return 0.5 * (m + m.T)


def _is_real_number(x: object) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float, np.integer, np.floating))


def time_domain(dt: float | None, decay_rate: float | None) -> tuple[bool, float]:
    """``(discrete, rate)``: ``a >= 0`` (default 0) or ``rho`` in ``(0, 1]`` (default 1)."""
    if dt is not None and not (_is_real_number(dt) and math.isfinite(float(dt)) and float(dt) > 0):
        raise ModelError(f"dt must be None (continuous time) or a finite positive number, found {dt!r}")
    discrete = dt is not None
    if decay_rate is None:
        return discrete, 1.0 if discrete else 0.0
    if not _is_real_number(decay_rate):
        raise ModelError(f"decay_rate must be a real number, found {decay_rate!r}")
    rate = float(decay_rate)
    if discrete and not (0.0 < rate <= 1.0):
        raise ModelError("decay_rate is the contraction factor rho in discrete time and must "
                         f"satisfy 0 < rho <= 1, found {decay_rate!r}")
    if not discrete and not (math.isfinite(rate) and rate >= 0.0):
        raise ModelError("decay_rate is the rate a in continuous time and must be finite "
                         f"and >= 0, found {decay_rate!r}")
    return discrete, rate


def state_space(A: ArrayLike, C: ArrayLike) -> tuple[Array, Array]:
    """Validated ``A`` (square ``n x n``) and ``C`` (``p x n``)."""
    a = as_square_matrix("A", A)
    return a, as_real_matrix("C", C, (None, a.shape[0]))


def certificate_data(A: ArrayLike, C: ArrayLike, P: ArrayLike, L: ArrayLike
                     ) -> tuple[Array, Array, Array, Array]:
    """Validated ``(A, C, P, L)``: ``P`` symmetric ``n x n``, ``L`` of shape ``(n, p)``."""
    a, c = state_space(A, C)
    n, p = a.shape[0], c.shape[0]
    return a, c, symmetric_matrix("P", P, n), as_real_matrix("L", L, (n, p))
