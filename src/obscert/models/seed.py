"""Error models of the seed paper: single horizontal channel (eq. 12) and 16-state SINS (eq. 2).

Source: V.I. Kortunov, G.A. Proskura, "Observability and detectability of instrument errors
of strapdown inertial navigation systems", National Aerospace University "KhAI", 2006
(in Russian; English restatement in ``notes/seed-notes.md``).  Equation numbers below are
the paper's.

The paper's navigation frame has its **y axis vertical** (the specific force at rest is
``w^n = (0, 9.8, 0)`` and the vertical-channel term ``g/R_3`` sits in the ``y`` row).  It is
read here as the right-handed frame x North, y Up, z East, with the body frame x forward
(longitudinal), y up (normal), z right (lateral), aligned with it at zero angles.

Every choice the paper leaves open is a keyword of :func:`sins16` whose default is the
literal reading of the printed blocks:

* ``sequence`` / ``vertical_axis``: how ``M_n1`` (body to navigation) is built from roll,
  pitch and heading (:func:`direction_cosines`);
* ``quaternion_product``: the sign pattern of the quaternion-product blocks ``A_ll`` and
  ``A_l_omega`` (:func:`quaternion_rate_block`, :func:`quaternion_drift_block`);
* ``measure``: which errors are measured (the paper does not print ``C`` for eq. 2);
* ``include``: which Markov sensor-error groups are present.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import LinearSystem
from .parameters import positive_value, real_value, selection_value, triple_value, vector_value
from .seed_blocks import (  # re-exported: the blocks of sins16
    AXES,
    QUATERNION_PRODUCTS,
    ROTATION_SEQUENCES,
    VERTICAL_AXES,
    axis_rotation,
    direction_cosines,
    error_quaternion,
    quaternion_drift_block,
    quaternion_left_matrix,
    quaternion_rate_block,
    quaternion_right_matrix,
    specific_force_block,
    vertical_gravity_block,
)

__all__ = [
    "QUATERNION_PRODUCTS", "ROTATION_SEQUENCES", "VERTICAL_AXES", "SEED_DATA",
    "axis_rotation", "direction_cosines", "error_quaternion", "quaternion_left_matrix",
    "quaternion_right_matrix", "quaternion_rate_block", "quaternion_drift_block",
    "specific_force_block", "vertical_gravity_block",
    "single_channel", "single_channel_augmented", "sins16",
]

SEED_DATA: Mapping[str, tuple[float, float, float]] = MappingProxyType({
    "gyro_error": (0.1, 0.001, 0.1),
    "alpha_gyro": (0.001, 0.04, 0.025),
    "alpha_accel": (0.001, 0.04, 0.025),
    "specific_force": (0.1, 9.8, 0.05),
    "angles": (0.1, 0.2, 0.1),
    "quaternion_error": (0.1, -0.1, 0.1),
})
"""Numerical data of the paper's first 16-state case (section 4, items 1-6), as printed."""

_GROUPS = ("gyro", "accel")
_MEASURES = ("velocity", "position")


def single_channel(g: float = 9.81) -> LinearSystem:
    """Single horizontal channel of the seed paper, its eq. 12 (section 3).

    States ``[alpha, V, R]`` (attitude, velocity, position error), inputs
    ``[d_omega, d_w]`` (gyro and accelerometer errors):

        d alpha/dt = d_omega,   dV/dt = g alpha + d_w,   dR/dt = V,

    ``A0 = [[0, 0, 0], [g, 0, 0], [0, 1, 0]]``, ``B0 = [[1, 0], [0, 1], [0, 0]]``,
    ``C0 = [[0, 1, 0], [0, 0, 1]]`` (velocity and position errors measured), ``D0 = 0``.
    The paper's claim C1: rank 3, observable.
    """
    g = positive_value("g", g)
    return LinearSystem(
        [[0.0, 0.0, 0.0], [g, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        B=[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]],
        state_names=["alpha", "V", "R"], output_names=["y_V", "y_R"], input_names=["d_omega", "d_w"],
    )


def single_channel_augmented(
    alpha_gyro: float | None,
    alpha_accel: float | None,
    g: float = 9.81,
    include: Sequence[str] = ("gyro", "accel"),
) -> LinearSystem:
    """Seed eq. 12 with first-order Markov models of the sensor errors (section 3).

    ``d(d_omega)/dt = alpha_gyro d_omega + xi_omega`` and
    ``d(d_w)/dt = alpha_accel d_w + xi_w`` replace the inputs of eq. 12 by states; with both
    models the states are ``[alpha, V, R, d_omega, d_w]`` (claim C2: rank 4 < 5), with one
    model only (claim C3: observable) the other sensor error stays an input of eq. 12.

    Parameters
    ----------
    alpha_gyro, alpha_accel
        Markov rates (1/s), any real number (``alpha = -1/tau`` for a stable process);
        ``None`` is accepted only for a model not in ``include``.
    g
        Gravity (m/s^2), positive.
    include
        Which models are present: a selection from ``("gyro", "accel")``.

    Returns
    -------
    LinearSystem
        ``B``: first the sensor errors of eq. 12 that are *not* modelled (``d_w`` or
        ``d_omega``), then the white noises ``xi_omega``, ``xi_w`` of the included models.
        The same system as ``gauss_markov_augment(single_channel(g), ...)``.
    """
    g = positive_value("g", g)
    groups = selection_value("include", include, _GROUPS, allow_empty=True)
    given = {"gyro": alpha_gyro, "accel": alpha_accel}
    rates = {grp: real_value(f"alpha_{grp}", value) for grp, value in given.items()
             if grp in groups or value is not None}
    modelled = [grp for grp in _GROUPS if grp in groups]
    raw = [grp for grp in _GROUPS if grp not in groups]
    drive = {"gyro": 0, "accel": 1}  # the row of eq. 12 each sensor error enters
    n = 3 + len(modelled)
    a = np.zeros((n, n))
    a[1, 0], a[2, 1] = g, 1.0
    b = np.zeros((n, len(raw) + len(modelled)))
    for col, grp in enumerate(raw):
        b[drive[grp], col] = 1.0
    for k, grp in enumerate(modelled):
        a[drive[grp], 3 + k] = 1.0
        a[3 + k, 3 + k] = rates[grp]
        b[3 + k, len(raw) + k] = 1.0
    state = {"gyro": "d_omega", "accel": "d_w"}
    noise = {"gyro": "xi_omega", "accel": "xi_w"}
    c = np.zeros((2, n))
    c[0, 1] = c[1, 2] = 1.0
    return LinearSystem(
        a, c, B=b,
        state_names=["alpha", "V", "R"] + [state[grp] for grp in modelled],
        output_names=["y_V", "y_R"],
        input_names=[state[grp] for grp in raw] + [noise[grp] for grp in modelled],
    )


def _dcm(value: ArrayLike) -> NDArray[np.float64]:
    """``dcm=`` as a 3 x 3 matrix (given as 3 x 3 or as 9 entries row by row)."""
    shape = np.shape(value)
    if shape not in ((3, 3), (9,)):
        raise ModelError(f"parameter dcm must be a 3 x 3 matrix or 9 numbers row by row, found shape {shape}")
    return vector_value("dcm", list(np.ravel(np.asarray(value, dtype=object))), 9).reshape(3, 3)


def sins16(
    *,
    gyro_error: ArrayLike = SEED_DATA["gyro_error"],
    alpha_gyro: ArrayLike = SEED_DATA["alpha_gyro"],
    alpha_accel: ArrayLike = SEED_DATA["alpha_accel"],
    specific_force: ArrayLike = SEED_DATA["specific_force"],
    angles: ArrayLike = SEED_DATA["angles"],
    quaternion_error: ArrayLike = SEED_DATA["quaternion_error"],
    g: float = 9.81,
    earth_radius: float = 6.371e6,
    sequence: str = "heading-pitch-roll",
    vertical_axis: str = "y",
    quaternion_product: str = "printed",
    measure: Sequence[str] = ("velocity", "position"),
    include: Sequence[str] = ("gyro", "accel"),
    dcm: ArrayLike | None = None,
) -> LinearSystem:
    """The 16-state SINS instrument-error model of the seed paper, its eq. 2 (section 1).

    States ``[dl1..dl4, dV_x, dV_y, dV_z, dR_x, dR_y, dR_z, domega_x.., dw_x..]``: error
    quaternion, velocity and position errors (navigation frame, y vertical), gyro drift and
    accelerometer bias models.  Nonzero blocks, all others zero as printed:

        A_ll = quaternion_rate_block(gyro_error)          A_l_omega = quaternion_drift_block(l, M_n1)
        A_Vl = specific_force_block(specific_force)       A_VR = diag(0, g/R_3, 0)
        A_RV = I3                                         A_Vw = M_n1
        A_omega_omega = diag(alpha_gyro)                  A_ww = diag(alpha_accel)

    (the paper prints "A_V_omega = M_n1" twice; the second, nonzero one is read as the
    accelerometer block ``A_Vw``).  Defaults are the paper's data (:data:`SEED_DATA`).

    Parameters
    ----------
    gyro_error
        ``d_omega_hat`` (3), entering ``A_ll``.
    alpha_gyro, alpha_accel
        Markov rates (3 each, or one number for all axes); zero keeps the states with zero
        dynamics (the paper's third case).
    specific_force
        ``w^n`` (3), apparent acceleration in the navigation frame.
    angles
        ``(roll, pitch, heading)`` in radians for ``M_n1`` (:func:`direction_cosines`).
    quaternion_error
        ``(l2, l3, l4)``; ``l1`` is derived (:func:`error_quaternion`).
    g, earth_radius
        Gravity (m/s^2) and the Earth radius ``R_3`` (m; default the mean radius) of ``A_VR``.
    sequence, vertical_axis
        Construction of ``M_n1`` (:func:`direction_cosines`).
    quaternion_product
        Sign pattern of ``A_ll`` and ``A_l_omega``, one of :data:`QUATERNION_PRODUCTS`.
    measure
        Measured errors, in output order: a selection from ``("velocity", "position")``;
        default both, ``C = [0 I3 0 0 0; 0 0 I3 0 0]``.
    include
        Markov groups present, a selection from ``("gyro", "accel")``; an excluded group's
        three states are removed (that sensor is then error-free).
    dcm
        ``M_n1`` given directly (3 x 3, or its 9 entries row by row) instead of from
        ``angles``, ``sequence`` and ``vertical_axis`` (then unused).  Its entries are
        taken as given: orthogonality is not checked, so that each entry can be varied
        on its own (the symbolic route, :func:`obscert.parametric_observability`, treats
        entries named ``"dcm[k]"`` as independent parameters).

    Returns
    -------
    LinearSystem
        ``B = G``, the white-noise input matrix: ``xi_omega_*`` and ``xi_w_*`` drive the
        Markov states one to one (``d(domega)/dt = A_omega_omega domega + xi_omega``).  The
        paper's own input matrix of eq. 2 is printed in a garbled form and is not used.
    """
    groups = selection_value("include", include, _GROUPS, allow_empty=True)
    outputs = selection_value("measure", measure, _MEASURES, allow_empty=False)
    roll, pitch, heading = triple_value("angles", angles)
    m_n1 = direction_cosines(roll, pitch, heading, sequence, vertical_axis) if dcm is None else _dcm(dcm)
    lq = error_quaternion(quaternion_error)
    rates = {"gyro": vector_value("alpha_gyro", alpha_gyro, 3),
             "accel": vector_value("alpha_accel", alpha_accel, 3)}
    present = [grp for grp in _GROUPS if grp in groups]  # canonical order: gyro, accel
    markov = {grp: slice(10 + 3 * k, 13 + 3 * k) for k, grp in enumerate(present)}
    n = 10 + 3 * len(present)
    ql, vel, pos = slice(0, 4), slice(4, 7), slice(7, 10)
    a = np.zeros((n, n))
    a[ql, ql] = quaternion_rate_block(gyro_error, quaternion_product)
    a[vel, ql] = specific_force_block(specific_force)
    a[vel, pos] = vertical_gravity_block(g, earth_radius)
    a[pos, vel] = np.eye(3)
    if "gyro" in markov:
        a[ql, markov["gyro"]] = quaternion_drift_block(lq, m_n1, quaternion_product)
    if "accel" in markov:
        a[vel, markov["accel"]] = m_n1
    for grp, blk in markov.items():
        a[blk, blk] = np.diag(rates[grp])
    b = np.vstack([np.zeros((10, n - 10)), np.eye(n - 10)])
    rows = {"velocity": vel, "position": pos}
    c = np.vstack([np.eye(n)[rows[kind]] for kind in outputs])

    sensor = {"gyro": "omega", "accel": "w"}
    names = ["dl1", "dl2", "dl3", "dl4"] + [f"d{q}_{ax}" for q in "VR" for ax in AXES]
    names += [f"d{sensor[grp]}_{ax}" for grp in present for ax in AXES]
    noise = [f"xi_{sensor[grp]}_{ax}" for grp in present for ax in AXES]
    out_names = [f"y_{names[i]}" for kind in outputs for i in range(10)[rows[kind]]]
    return LinearSystem(a, c, B=b if noise else None, state_names=names,
                        output_names=out_names, input_names=noise or None)
