"""Build the exactly scaled pair of :mod:`obscert.verify.scaled_pair` from a model.

Balancing (:func:`obscert.structure.balance.balance_pair`) lives in ``structure/``, above
``verify/``; this module joins the two: it balances, chooses the time scale and hands the
exact rescaling to :func:`obscert.verify.scaled_pair.rescale`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import frozen
from ..errors import ModelError
from ..structure.balance import balance_pair, nearest_power_of_two
from ..system import as_real_matrix
from ..verify.definiteness import norm2_lower, norm2_upper
from ..verify.scaled_pair import ScaledPair, rescale

__all__ = ["scaled_pair"]

def scaled_pair(A: ArrayLike, C: ArrayLike, *, discrete: bool, balance: bool = True
                ) -> ScaledPair:
    """Balance ``(A, C)`` and, in continuous time, scale time by the power of two nearest
    ``||[A_b; C_b]||_2``; see the module docstring.

    Parameters
    ----------
    A, C : array_like
    discrete : bool
        Discrete time keeps ``tau = 1``.
    balance : bool
        ``False`` uses ``D = I``, ``E = I`` (comparison and tests).
    """
    a = as_real_matrix("A", A)
    if a.shape[0] != a.shape[1]:
        raise ModelError(f"matrix A must be square, found shape {a.shape}")
    c = as_real_matrix("C", C, (None, a.shape[0]))
    bal = balance_pair(a, c, enabled=balance)
    nu_b = float(np.linalg.norm(np.vstack([bal.A, bal.C]), 2)) if a.size else 0.0
    tau = 1.0 if discrete else nearest_power_of_two(nu_b)
    a_s, c_s = rescale(a, c, bal.state_scale, bal.output_scale, tau)
    stacked = np.vstack([a_s, c_s])
    return ScaledPair(frozen(a_s), frozen(c_s), frozen(bal.state_scale),
                      frozen(bal.output_scale), tau, bool(discrete), norm2_lower(stacked),
                      norm2_upper(stacked))
