"""Zero-order-hold discretisation with a proven bound on its error (Arb ball arithmetic).

With the input held over a sample time ``dt`` the exact discrete model is

.. math:: \\exp\\Big(\\begin{bmatrix} A & B\\\\ 0 & 0\\end{bmatrix} dt\\Big)
          = \\begin{bmatrix} \\Phi & \\Gamma\\\\ 0 & I\\end{bmatrix},

and white process noise of intensity ``W = G Q G'`` accumulates over one step to the
covariance ``Q_d = int_0^dt e^{A s} W e^{A' s} ds``, which is Van Loan's

.. math:: \\exp\\Big(\\begin{bmatrix} -A & W\\\\ 0 & A'\\end{bmatrix} dt\\Big)
          = \\begin{bmatrix} F_{11} & F_{12}\\\\ 0 & F_{22}\\end{bmatrix},\\qquad
          Q_d = F_{22}' F_{12}

(C.F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23(3),
1978, Theorem 1).  Both exponentials are enclosed here in Arb ball arithmetic
(F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius interval arithmetic",
IEEE Trans. Computers 66(8), 2017; ``arb_mat_exp``: scaling and squaring of a Taylor
polynomial with a rigorous bound of its remainder), starting from the binary64 numbers of
``A``, ``B``, ``G``, ``Q`` and ``dt`` held exactly.  Each entry of the result is the
binary64 number nearest the ball's midpoint, and its error bound is the proven upper bound
of ``|ball - value|``: every exact entry lies within it.  Unlike a floating-point
exponential, the bound stays valid when ``||A|| dt`` is large (the balls then widen, and
the bound says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem

__all__ = ["ZohModel", "zoh_enclosure", "ZOH_PRECISION"]

Array = NDArray[np.float64]

ZOH_PRECISION = 96
"""Working precision (bits) of the ball arithmetic: enough that the enclosure is far below
binary64 rounding for well-conditioned exponentials, cheap for n in the tens."""


@dataclass(frozen=True, eq=False)
class ZohModel:
    """The zero-order-hold model of a continuous-time system and its proven error bounds.

    Attributes
    ----------
    system : LinearSystem
        ``(Phi, Gamma, C, D)`` with sample time ``dt`` and the names of the continuous
        system.
    Phi_error, Gamma_error : ndarray
        Entrywise upper bounds of ``|Phi - e^{A dt}|`` and ``|Gamma - int_0^dt e^{A s} ds B|``
        (exact values for the binary64 ``A``, ``B``, ``dt``).
    Q_d, Q_d_error : ndarray or None
        The discrete process-noise covariance (exactly symmetric) and the entrywise bound of
        its error; ``None`` without a noise model.
    """

    system: LinearSystem
    Phi_error: Array
    Gamma_error: Array
    Q_d: Array | None
    Q_d_error: Array | None

    @property
    def max_relative_error(self) -> float:
        """``max |Phi - e^{A dt}| / max |Phi|``: the size of the discretisation's rounding."""
        top = float(np.max(np.abs(self.system.A))) if self.system.n else 0.0
        return 0.0 if top == 0.0 else float(np.max(self.Phi_error)) / top


def _arb_matrix(M: Array) -> object:
    import flint

    return flint.arb_mat(M.shape[0], M.shape[1], [float(x) for x in M.ravel()])


def _split(E: object, rows: slice, cols: slice, size: tuple[int, int]) -> tuple[Array, Array]:
    """Nearest binary64 values of the balls of ``E[rows, cols]`` and proven error bounds."""
    import flint

    vals = np.empty(size)
    errs = np.empty(size)
    r0, c0 = rows.start, cols.start
    with flint.ctx.workprec(ZOH_PRECISION):
        for i in range(size[0]):
            for j in range(size[1]):
                ball = E[r0 + i, c0 + j]  # type: ignore[index]
                v = float(ball.mid())
                vals[i, j] = v
                err = float((ball - flint.arb(v)).abs_upper())
                errs[i, j] = math.nextafter(err, math.inf) if err > 0 else 0.0
    return vals, errs


def _exp(Z: Array, dt: float) -> object:
    import flint

    with flint.ctx.workprec(ZOH_PRECISION):
        E = (_arb_matrix(Z) * flint.arb(dt)).exp()  # type: ignore[operator]
    return E


def _check(values: Array, what: str) -> None:
    if not np.all(np.isfinite(values)):
        raise ModelError(f"the exponential for the {what} over one sample overflows or cannot be "
                         "enclosed: choose a smaller dt or rescale the model's time unit")


def zoh_enclosure(sys: LinearSystem, dt: float, W: Array | None = None) -> ZohModel:
    """Zero-order-hold model of ``sys`` over ``dt`` and, given ``W = G Q G'``, Van Loan's
    ``Q_d``, each entry with a proven error bound (module docstring).

    Parameters
    ----------
    sys : LinearSystem
        A continuous-time system.
    dt : float
        Sample time (finite, positive).
    W : ndarray, shape (n, n), optional
        Process-noise intensity (symmetric positive semidefinite, checked by the caller).

    Returns
    -------
    ZohModel

    Raises
    ------
    ModelError
        For a discrete-time system, a bad ``dt``, or an exponential that overflows.
    """
    import flint

    if sys.discrete:
        raise ModelError(f"zoh_enclosure expects a continuous-time system, found dt={sys.dt:g}")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
            math.isfinite(float(dt)) and float(dt) > 0.0):
        raise ModelError(f"dt must be a finite positive number, found {dt!r}")
    h = float(dt)
    n, m = sys.n, sys.m
    Z = np.zeros((n + m, n + m))
    Z[:n, :n] = sys.A
    if m:
        Z[:n, n:] = sys.B
    E = _exp(Z, h)
    Phi, Phi_err = _split(E, slice(0, n), slice(0, n), (n, n))
    Gam, Gam_err = _split(E, slice(0, n), slice(n, n + m), (n, m))
    _check(np.concatenate([Phi_err.ravel(), Gam_err.ravel()]), "state transition")
    Qd = Qd_err = None
    if W is not None:
        V = np.zeros((2 * n, 2 * n))
        V[:n, :n], V[:n, n:], V[n:, n:] = -sys.A, W, sys.A.T
        F = _exp(V, h)
        with flint.ctx.workprec(ZOH_PRECISION):
            F22 = flint.arb_mat([[F[n + i, n + j] for j in range(n)]  # type: ignore[index]
                                 for i in range(n)])
            F12 = flint.arb_mat([[F[i, n + j] for j in range(n)]  # type: ignore[index]
                                 for i in range(n)])
            QB = F22.transpose() * F12
        q, qe = _split(QB, slice(0, n), slice(0, n), (n, n))
        # exactly symmetric: the upper triangle, mirrored (the exact Q_d is symmetric)
        Qd, Qd_err = np.triu(q) + np.triu(q, 1).T, np.triu(qe) + np.triu(qe, 1).T
        _check(Qd_err, "process noise")
    sys_d = LinearSystem(Phi, sys.C, B=Gam if m else None, D=sys.D if m else None, dt=h,
                         state_names=sys.state_names, output_names=sys.output_names,
                         input_names=sys.input_names if m else None)
    return ZohModel(sys_d, frozen(Phi_err), frozen(Gam_err), None if Qd is None else frozen(Qd),
                    None if Qd_err is None else frozen(Qd_err))
