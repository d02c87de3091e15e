"""Unobservable states and combinations in the names of the model (seed eq. 6-7).

Seed paper, section 2: coordinate ``i`` is unobservable iff some initial state ``x0`` in
the unobservable subspace ``ker O`` has ``x0_i != 0``, i.e. iff row ``i`` of a basis of
``ker O`` is nonzero.  The zero pattern of the rows is unchanged by a diagonal scaling, so
it is read in balanced coordinates where it is numerically clearest.

The subspace itself is described by a reduced basis: the reduced row echelon form of the
transposed basis (one direction per row, a pivot state with coefficient 1), entries below a
relative threshold dropped and the largest dropped entry reported, so that a direction
such as ``alpha + a d_omega - g d_w`` reads as the physics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen

__all__ = ["Combination", "coordinate_presence", "reduced_directions", "format_combination"]

UNIT_RTOL = 1e-12
"""A coefficient this close to one (relatively) is shown as the bare state name."""
PIVOT_RTOL = 1e-12
"""Entries below this fraction of the largest are zero in the row reduction of the directions."""


@dataclass(frozen=True, eq=False)
class Combination:
    """One unobservable direction in named states.

    Attributes
    ----------
    pivot : str
        The state whose coefficient is normalised to 1.
    coefficients : tuple of (str, float)
        Nonzero coefficients (pivot first), original units.
    dropped : float
        Largest coefficient magnitude dropped as negligible (relative to the largest kept).
    """

    pivot: str
    coefficients: tuple[tuple[str, float], ...]
    dropped: float

    def __str__(self) -> str:
        return format_combination(self.coefficients)

    def to_dict(self) -> dict:
        return {"pivot": self.pivot, "coefficients": [list(c) for c in self.coefficients],
                "dropped": self.dropped, "text": str(self)}


def format_combination(coefficients: tuple[tuple[str, float], ...]) -> str:
    """Readable text of a direction, e.g. ``"alpha + 0.001*d_omega - 9.81*d_w"``."""
    parts: list[str] = []
    for k, (name, c) in enumerate(coefficients):
        mag = abs(c)
        term = name if np.isclose(mag, 1.0, rtol=UNIT_RTOL, atol=0.0) else f"{mag:.6g}*{name}"
        if k == 0:
            parts.append(("-" if c < 0 else "") + term)
        else:
            parts.append(("- " if c < 0 else "+ ") + term)
    return " ".join(parts) if parts else "0"


def coordinate_presence(basis_balanced: NDArray) -> NDArray[np.float64]:
    """Row norms of an orthonormal basis of ``ker O`` in balanced coordinates.

    Entry ``i`` is ``||P e_i||`` with ``P`` the orthogonal projector onto the unobservable
    subspace (balanced coordinates): 0 for a state that no unobservable direction touches,
    1 for a state that is itself an unobservable direction.
    """
    if basis_balanced.shape[1] == 0:
        return frozen(np.zeros(basis_balanced.shape[0]))
    return frozen(np.linalg.norm(basis_balanced, axis=1))


def _rref(M: NDArray, tol: float) -> tuple[NDArray, list[int]]:
    """Reduced row echelon form with partial pivoting; columns with max |entry| <= tol skip."""
    R = np.array(M, dtype=float, copy=True)
    rows, cols = R.shape
    pivots: list[int] = []
    r = 0
    for c in range(cols):
        if r == rows:
            break
        k = r + int(np.argmax(np.abs(R[r:, c])))
        if abs(R[k, c]) <= tol:
            continue
        R[[r, k]] = R[[k, r]]
        R[r] /= R[r, c]
        for i in range(rows):
            if i != r:
                R[i] -= R[i, c] * R[r]
        pivots.append(c)
        r += 1
    return R[:r], pivots


def reduced_directions(
    basis_original: NDArray, names: tuple[str, ...], *, drop_rtol: float = 1e-9
) -> tuple[Combination, ...]:
    """Describe the unobservable subspace by a sparse reduced basis in named states.

    Parameters
    ----------
    basis_original : ndarray, shape (n, k)
        Columns span ker O, original coordinates.
    names
        State names.
    drop_rtol
        Entries below ``drop_rtol`` times the largest magnitude of their row are dropped
        (and the largest dropped reported).  A physical coefficient such as ``1/R ~ 1.6e-7``
        relative to 1 is kept; rounding debris at ``1e-15`` is dropped.

    Notes
    -----
    The pivot order follows the state order, so the first states of the model become
    pivots (seed section 3 names the accelerometer bias last, the attitude error first).
    """
    k = basis_original.shape[1]
    if k == 0:
        return ()
    Vt = basis_original.T
    # normalise each column's scale so pivoting is not driven by units alone
    tol = PIVOT_RTOL * float(np.max(np.abs(Vt)))
    R, pivots = _rref(Vt, tol)
    out: list[Combination] = []
    for row, piv in zip(R, pivots):
        big = float(np.max(np.abs(row)))
        keep = np.abs(row) > drop_rtol * big
        dropped = float(np.max(np.abs(row[~keep]), initial=0.0)) / big
        order = [piv] + [j for j in range(row.size) if keep[j] and j != piv]
        coeffs = tuple((names[j], float(row[j])) for j in order)
        out.append(Combination(names[piv], coeffs, dropped))
    return tuple(out)
