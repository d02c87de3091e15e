"""First-order Gauss-Markov augmentation of input channels, and the builders' parameter checks.

A sensor error that is not white is commonly modelled as a first-order Gauss-Markov
(exponentially correlated) process driven by white noise,

    dz/dt = alpha * z + xi,        alpha = -1/tau,

(Maybeck, *Stochastic Models, Estimation and Control*, vol. 1, 1979, sect. 4.11; Gelb,
*Applied Optimal Estimation*, 1974, table 3.8-1).  ``alpha < 0`` is a stable process with
correlation time ``tau``; ``alpha = 0`` (``tau = inf``) is a random constant (a random walk
when driven); the seed paper prints positive ``alpha`` values, which are unstable.

:func:`gauss_markov_augment` replaces chosen input channels ``u_j`` of a system by such
states: this is the operation that turns the seed paper's single-channel model (its eq. 12)
into its augmented 5-state model (Kortunov & Proskura 2006, section 3).

The small validators at the end (``real_value``, ``vector_value``, ``selection_value``...) are shared by
the builders in :mod:`obscert.models.seed` and :mod:`obscert.models.ned15`; they raise
:class:`~obscert.errors.ModelError` naming the parameter and what was expected.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import LinearSystem
from .parameters import vector_value

__all__ = ["gauss_markov_augment", "rates_from_taus"]


def rates_from_taus(name: str, taus: Any, size: int) -> NDArray[np.float64]:
    """Convert correlation times to Gauss-Markov rates ``alpha = -1/tau``.

    Parameters
    ----------
    name
        Parameter name for error messages (``"tau_gyro"``).
    taus
        A positive number (used for every channel) or a sequence of ``size`` positive
        numbers; ``math.inf`` gives ``alpha = 0`` (a random constant).
    size
        Number of channels.

    Returns
    -------
    ndarray, shape (size,)
        The rates ``-1/tau`` (``0.0`` where ``tau`` is infinite).

    Raises
    ------
    ModelError
        If a ``tau`` is not a positive number (zero, negative, NaN) or the length is wrong.
    """
    values = vector_value(name, taus, size, allow_inf=True)
    for i, tau in enumerate(values):
        if not tau > 0.0:
            raise ModelError(
                f"parameter {name}[{i}] must be a positive correlation time (inf for a random "
                f"constant), found {tau!r}"
            )
    return np.where(np.isinf(values), 0.0, -1.0 / values)


def gauss_markov_augment(
    sys: LinearSystem,
    inputs: Sequence[str | int],
    *,
    alphas: ArrayLike | None = None,
    taus: ArrayLike | None = None,
    state_names: Sequence[str] | None = None,
    noise_names: Sequence[str] | None = None,
) -> LinearSystem:
    """Drive chosen input channels of ``sys`` by first-order Gauss-Markov states.

    With the inputs split as ``u = (u_keep, u_sel)`` and ``u_sel = z``, where
    ``dz/dt = diag(alpha) z + xi`` (``xi`` white), the augmented continuous-time system is

        d/dt [x; z] = [[A, B_sel], [0, diag(alpha)]] [x; z] + [[B_keep, 0], [0, I]] [u_keep; xi]
        y           = [C, D_sel] [x; z] + [D_keep, 0] [u_keep; xi].

    For a discrete-time system (``dt`` set) the rates are read as continuous-time rates and
    the Markov states follow the exactly discretised process
    ``z[k+1] = diag(exp(alpha dt)) z[k] + xi[k]``.

    Parameters
    ----------
    sys
        The system whose inputs are modelled.
    inputs
        The input channels to replace, by name (``sys.input_names``) or column index.
        An empty selection returns an equivalent copy.
    alphas, taus
        Exactly one must be given: the rates ``alpha`` (any real numbers; the seed paper
        uses positive ones) or the correlation times ``tau > 0`` (``alpha = -1/tau``,
        ``inf`` gives ``alpha = 0``).  A scalar applies to every selected channel.
    state_names
        Names of the new states; default: the names of the replaced inputs.
    noise_names
        Names of the new white-noise inputs; default ``"xi_" + input name``.

    Returns
    -------
    LinearSystem
        States ``[x, z]``; inputs ``[u_keep (original order), xi (selection order)]``.
        ``B`` therefore means: the inputs that were not modelled, then the white noises
        driving the Markov states.

    Raises
    ------
    ModelError
        For an unknown or repeated input, both or neither of ``alphas``/``taus``, rates or
        times of the wrong length or value, or names that clash with existing states.
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"gauss_markov_augment expects a LinearSystem, found {type(sys).__name__}")
    columns = _input_columns(sys, inputs)
    k = len(columns)
    if (alphas is None) == (taus is None):
        raise ModelError("gauss_markov_augment needs exactly one of alphas= or taus=")
    rates = vector_value("alphas", alphas, k) if taus is None else rates_from_taus("taus", taus, k)
    selected = [sys.input_names[j] for j in columns]
    new_states = list(selected) if state_names is None else list(state_names)
    new_noises = [f"xi_{nm}" for nm in selected] if noise_names is None else list(noise_names)
    for label, names in (("state_names", new_states), ("noise_names", new_noises)):
        if len(names) != k:
            raise ModelError(f"parameter {label} must have {k} entries (one per selected input), "
                             f"found {len(names)}")
    clash = sorted(set(new_states) & set(sys.state_names))
    if clash:
        raise ModelError(
            f"new Markov state names {clash} already name states of the system; pass state_names="
        )

    keep = [j for j in range(sys.m) if j not in columns]
    n = sys.n
    a = np.zeros((n + k, n + k))
    a[:n, :n] = sys.A
    a[:n, n:] = sys.B[:, columns]
    a[n:, n:] = np.diag(rates if sys.dt is None else np.exp(rates * sys.dt))
    b = np.zeros((n + k, len(keep) + k))
    b[:n, : len(keep)] = sys.B[:, keep]
    b[n:, len(keep):] = np.eye(k)
    c = np.hstack([sys.C, sys.D[:, columns]])
    d = np.hstack([sys.D[:, keep], np.zeros((sys.p, k))])
    has_inputs = b.shape[1] > 0
    return LinearSystem(
        a, c,
        B=b if has_inputs else None,
        D=d if has_inputs else None,
        dt=sys.dt,
        state_names=list(sys.state_names) + new_states,
        output_names=sys.output_names,
        input_names=[sys.input_names[j] for j in keep] + new_noises if has_inputs else None,
    )


def _input_columns(sys: LinearSystem, inputs: Sequence[str | int]) -> list[int]:
    if isinstance(inputs, (str, bytes)) or not isinstance(inputs, Sequence):
        raise ModelError(
            f"parameter inputs must be a sequence of input names or column indices, found {inputs!r}"
        )
    columns: list[int] = []
    for item in inputs:
        if isinstance(item, str):
            if item not in sys.input_names:
                raise ModelError(f"input {item!r} is not an input of the system; "
                                 f"inputs are {list(sys.input_names)}")
            j = sys.input_names.index(item)
        elif isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            j = int(item)
            if not 0 <= j < sys.m:
                raise ModelError(f"input index {j} is out of range for a system with {sys.m} inputs")
        else:
            raise ModelError(f"inputs must be names or column indices, found {item!r}")
        if j in columns:
            raise ModelError(f"input {sys.input_names[j]!r} is selected more than once")
        columns.append(j)
    return columns
