"""Planted random systems: a known unobservable subspace and spectrum, hidden by a random
orthogonal change of basis and a random diagonal ill-scaling.

Used by the test suite (property tests) and the benchmark.  Construction:

    A_b = [[A11, 0], [A21, A22]],  C_b = [C1, 0]     (A11, C1) random, generically observable
    A   = S^{-1} Q A_b Q' S,       C = C_b Q' S      Q random orthogonal, S = diag(10^u)

so the unobservable subspace is ``S^{-1} Q [0; I]`` and the unobservable eigenvalues are
those planted in ``A22``.

:func:`exact_block_system` keeps the structure *exact* in binary64: dyadic entries with
few bits, the same block form, hidden only by a permutation of the states (no rounding
takes place), so the exact procedures and the tolerance-based ones must agree on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem

__all__ = ["PlantedSystem", "planted_system", "random_orthogonal", "exact_block_system",
           "detectable_family", "integer_block_system"]


@dataclass(frozen=True, eq=False)
class PlantedSystem:
    """A planted system and its truth.

    Attributes
    ----------
    system : LinearSystem
    rank : int
        Planted observable dimension.
    unobservable_eigenvalues : ndarray
        Planted spectrum of A22.
    unobservable_basis : ndarray (n, n - rank)
        A basis (not orthonormal) of the planted unobservable subspace.
    detectable : bool
        Whether every planted unobservable eigenvalue is strictly stable.
    """

    system: LinearSystem
    rank: int
    unobservable_eigenvalues: NDArray[np.complex128]
    unobservable_basis: NDArray[np.float64]
    detectable: bool


def random_orthogonal(n: int, rng: np.random.Generator) -> NDArray:
    """Haar-distributed orthogonal matrix (QR of a Gaussian matrix with sign fix)."""
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))[None, :]


def _real_block(eigs: NDArray) -> NDArray:
    """Real block-diagonal matrix with the given spectrum (complex values in conjugate pairs)."""
    k = eigs.size
    M = np.zeros((k, k))
    i = 0
    vals = list(eigs)
    while i < k:
        z = complex(vals[i])
        if abs(z.imag) > 0:
            if i + 1 >= k or not np.isclose(complex(vals[i + 1]), z.conjugate()):
                raise ModelError("planted complex eigenvalues must come in adjacent conjugate pairs")
            M[i:i + 2, i:i + 2] = [[z.real, z.imag], [-z.imag, z.real]]
            i += 2
        else:
            M[i, i] = z.real
            i += 1
    return M


def planted_system(
    n: int,
    unobservable_eigenvalues: NDArray | list[complex],
    *,
    p: int | None = None,
    spread: float = 1.0,
    dt: float | None = None,
    rng: np.random.Generator | None = None,
    observable_scale: float = 1.0,
) -> PlantedSystem:
    """Build a planted system.

    Parameters
    ----------
    n
        State dimension.
    unobservable_eigenvalues
        Spectrum of the unobservable block (its length is ``n - rank``; complex values in
        adjacent conjugate pairs).
    p
        Number of outputs; default ``max(1, n // 4)``.
    spread
        Ratio between the largest and smallest diagonal scale factor (1: no ill-scaling).
    dt
        ``None`` for continuous time, else a sample time (the eigenvalues are then read
        as discrete-time ones).
    rng
        Random generator (seed it).
    observable_scale
        Scale of the random entries of ``A11``.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    eigs = np.asarray(unobservable_eigenvalues, dtype=complex).ravel()
    k = eigs.size
    r = n - k
    if r < 0:
        raise ModelError(f"planted_system: {k} unobservable eigenvalues do not fit n = {n}")
    p = max(1, n // 4) if p is None else p
    if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or p < 1:
        raise ModelError(f"planted_system: p must be an integer >= 1, found {p!r}")
    if not (isinstance(spread, (int, float, np.integer, np.floating)) and 1.0 <= spread < np.inf):
        raise ModelError(f"planted_system: spread must be a finite number >= 1 (1: no "
                         f"ill-scaling), found {spread!r}")
    A11 = observable_scale * rng.standard_normal((r, r)) / np.sqrt(max(r, 1))
    if dt is not None:
        A11 = 0.9 * A11 / max(1.0, float(np.max(np.abs(np.linalg.eigvals(A11)), initial=0.0)))
    C1 = rng.standard_normal((p, r))
    # a well-conditioned similarity keeps the planted block non-normal but tame
    W = np.eye(k) + 0.3 * rng.standard_normal((k, k)) / np.sqrt(max(k, 1))
    A22 = W @ _real_block(eigs) @ np.linalg.inv(W) if k else np.zeros((0, 0))
    A21 = rng.standard_normal((k, r)) / np.sqrt(max(r, 1))
    Ab = np.block([[A11, np.zeros((r, k))], [A21, A22]])
    Cb = np.hstack([C1, np.zeros((p, k))])
    Q = random_orthogonal(n, rng)
    s = 10.0 ** rng.uniform(0.0, np.log10(spread), size=n) if spread > 1 else np.ones(n)
    A = (Q @ Ab @ Q.T) * s[None, :] / s[:, None]
    C = (Cb @ Q.T) * s[None, :]
    basis = (Q[:, r:]) / s[:, None]
    if dt is None:
        detectable = bool(np.all(eigs.real < 0))
    else:
        detectable = bool(np.all(np.abs(eigs) < 1))
    return PlantedSystem(LinearSystem(A, C, dt=dt), r, frozen(eigs), frozen(basis), detectable)


def exact_block_system(
    n: int,
    unobservable_eigenvalues: NDArray | list[float],
    *,
    p: int | None = None,
    dt: float | None = None,
    rng: np.random.Generator | None = None,
) -> PlantedSystem:
    """Exactly structured system: dyadic block model with exact zeros, states permuted.

    ``A0 = [[A11, 0], [A21, A22]]``, ``C0 = [C1, 0]`` with ``A11`` (entries ``i / 8``,
    ``|i| <= 4``, scaled by ``1/2`` in discrete time), ``C1`` (integers in ``[-2, 2]``) and
    ``A21`` (``i / 4``) random, and ``A22`` upper triangular with the given (dyadic)
    eigenvalues on its diagonal and entries ``i / 16`` above it.  Then ``A = Pi A0 Pi'``,
    ``C = C0 Pi'`` for a random permutation ``Pi``: every entry is exactly representable and
    no arithmetic touches it, so the unobservable subspace is exactly ``Pi [0; I]`` and the
    unobservable eigenvalues are exactly the diagonal of ``A22`` whenever ``(A11, C1)`` is
    observable (generically so; the observable part is not checked here).

    Raises
    ------
    ModelError
        If an eigenvalue is not a dyadic binary64 number with at most 20 fraction bits, the
        eigenvalues do not fit ``n``, or ``p`` is not a positive integer.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    eigs = np.asarray(unobservable_eigenvalues, dtype=float).ravel()
    k = eigs.size
    r = n - k
    if r < 1:
        raise ModelError(f"exact_block_system: {k} unobservable eigenvalues leave no observable "
                         f"state in n = {n}")
    if not np.all(np.isfinite(eigs)) or np.any(eigs * 2.0**20 != np.round(eigs * 2.0**20)):
        raise ModelError("exact_block_system: eigenvalues must be finite multiples of 2**-20, "
                         f"found {eigs.tolist()}")
    p = max(1, n // 3) if p is None else p
    if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or p < 1:
        raise ModelError(f"exact_block_system: p must be an integer >= 1, found {p!r}")
    A0 = np.zeros((n, n))
    A0[:r, :r] = rng.integers(-4, 5, (r, r)) / (8.0 if dt is None else 16.0 * max(1.0, r**0.5))
    A0[r:, :r] = rng.integers(-2, 3, (k, r)) / 4.0
    A0[r:, r:] = np.triu(rng.integers(-2, 3, (k, k)) / 16.0, 1) + np.diag(eigs)
    C0 = np.zeros((p, n))
    C0[:, :r] = rng.integers(-2, 3, (p, r))
    perm = rng.permutation(n)   # state j of the block form becomes state perm[j]
    A, C, basis = np.empty((n, n)), np.empty((p, n)), np.zeros((n, k))
    A[np.ix_(perm, perm)] = A0
    C[:, perm] = C0
    basis[perm[r:], np.arange(k)] = 1.0
    detectable = bool(np.all(np.abs(eigs) < 1)) if dt is not None else bool(np.all(eigs < 0))
    return PlantedSystem(LinearSystem(A, C, dt=dt), r, frozen(eigs.astype(complex)),
                         frozen(basis), detectable)


def detectable_family(dt: float | None, seed: int, count: int, *, max_modes: int = 3,
                      min_states: int = 4) -> list[LinearSystem]:
    """``count`` detectable planted systems from ``seed``: n in [min_states, 40],
    1..max_modes (at most n - 1) stable unobservable modes at least 0.05 inside the stable
    region (Re <= -0.05, or |lambda| <= 0.95 in discrete time), 1..n/4 outputs, diagonal
    ill-scaling up to 1e6.

    The family behind the distance-bracket benchmark (:mod:`obscert.bench.brackets`) and
    the robust tests."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(min_states, 41))
        m = min(int(rng.integers(1, max_modes + 1)), n - 1)
        eigs = -rng.uniform(0.05, 1.0, m) if dt is None else rng.uniform(-0.95, 0.95, m)
        p = int(rng.integers(1, max(2, n // 4) + 1))
        out.append(planted_system(n, eigs, p=p, spread=10.0 ** rng.uniform(0, 6), dt=dt,
                                  rng=rng).system)
    return out


def integer_block_system(n: int, p: int, k: int, seed: int) -> LinearSystem:
    """Random integer blocks with ``k`` exactly unobservable stable modes, states permuted.

    ``A = [[A11, 0], [A21, A22]]`` with ``A11`` of entries in ``[-3, 3]`` minus ``8 I``
    (its spectrum fills a disc of radius about ``2 sqrt(n)`` around ``-8``: from a few tens
    of states on, many observable modes in the right half plane), ``A22`` upper triangular with
    diagonal in ``{-1, -2, -3}``, and ``C = [C1, 0]`` with ``p`` rows of entries in
    ``[-2, 2]``: detectable, and with few outputs numerically close to unobservable
    modes on the unstable side.  The hard case of the robust route's global bound.
    """
    rng = np.random.default_rng(seed)
    r = n - k
    A11 = rng.integers(-3, 4, (r, r)).astype(float) - 8.0 * np.eye(r)
    A21 = rng.integers(-2, 3, (k, r)).astype(float)
    A22 = np.triu(rng.integers(-1, 2, (k, k)).astype(float), 1) - np.diag(
        rng.integers(1, 4, k).astype(float))
    A = np.block([[A11, np.zeros((r, k))], [A21, A22]])
    C = np.hstack([rng.integers(-2, 3, (p, r)).astype(float), np.zeros((p, k))])
    perm = rng.permutation(n)
    return LinearSystem(A[np.ix_(perm, perm)], C[:, perm])
