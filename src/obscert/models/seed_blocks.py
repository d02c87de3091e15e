"""The building blocks of the seed paper's 16-state SINS model (eq. 2): rotations, quaternions.

Direction cosines ``M_n1`` (body to navigation) from roll, pitch and heading in any order
of elementary rotations and with either vertical axis (:func:`direction_cosines`); the
error quaternion and the quaternion-product matrices; the blocks ``A_ll``, ``A_l_omega``
(three sign patterns, :data:`QUATERNION_PRODUCTS`), ``A_Vl`` and ``A_VR`` that
:func:`obscert.models.seed.sins16` assembles.  Source: V.I. Kortunov, G.A. Proskura,
"Observability and detectability of instrument errors of strapdown inertial navigation
systems", National Aerospace University "KhAI", 2006; the equation numbers are the paper's.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import as_real_matrix
from .parameters import choice_value, positive_value, real_value, triple_value, vector_value

__all__ = [
    "QUATERNION_PRODUCTS", "ROTATION_SEQUENCES", "VERTICAL_AXES",
    "axis_rotation", "direction_cosines", "error_quaternion", "quaternion_left_matrix",
    "quaternion_right_matrix", "quaternion_rate_block", "quaternion_drift_block",
    "specific_force_block", "vertical_gravity_block",
]

QUATERNION_PRODUCTS = ("printed", "hamilton", "jpl")
"""Sign patterns of the quaternion-product blocks (see :func:`quaternion_drift_block`)."""

ROTATION_SEQUENCES = tuple("-".join(p) for p in itertools.permutations(("heading", "pitch", "roll")))
"""Orders of the elementary rotations of :func:`direction_cosines`, navigation to body."""

VERTICAL_AXES = ("y", "z")
"""Which navigation axis heading turns about (see :func:`direction_cosines`)."""
_ANGLE_AXES = {"y": {"heading": "y", "pitch": "z", "roll": "x"},
               "z": {"heading": "z", "pitch": "y", "roll": "x"}}
#: The three body or navigation axes, in order.
AXES = ("x", "y", "z")


# --------------------------------------------------------------------------- rotations
def axis_rotation(axis: str, angle: float) -> NDArray[np.float64]:
    """Elementary rotation by ``angle`` (rad, right-hand rule) about ``axis`` in {x, y, z}.

    ``R_x(a) = [[1, 0, 0], [0, c, -s], [0, s, c]]``, and cyclically for y and z: the
    columns are the rotated frame's axes in the original frame, so ``R`` maps coordinates
    in the rotated frame to the original one.
    """
    axis = choice_value("axis", axis, AXES)
    a = real_value("angle", angle)
    c, s = math.cos(a), math.sin(a)
    i = AXES.index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    r = np.eye(3)
    r[j, j], r[j, k], r[k, j], r[k, k] = c, -s, s, c
    return frozen(r)


def direction_cosines(
    roll: float,
    pitch: float,
    heading: float,
    sequence: str = "heading-pitch-roll",
    vertical_axis: str = "y",
) -> NDArray[np.float64]:
    """The body-to-navigation matrix ``M_n1`` of the seed's eq. 2 (``x_n = M_n1 x_body``).

    The navigation frame is turned into the body frame by three right-handed elementary
    rotations taken in the order ``sequence`` (each about the axis of the frame produced
    by the previous ones), so ``M_n1 = R(first) R(second) R(third)`` with
    :func:`axis_rotation`.

    Parameters
    ----------
    roll, pitch, heading
        Angles in radians, positive by the right-hand rule about their axes.
    sequence
        One of :data:`ROTATION_SEQUENCES`; the default ``"heading-pitch-roll"`` is the
        aerospace 3-2-1 ("Z-Y-X" in a z-vertical frame) order.
    vertical_axis
        ``"y"`` (default, the paper's frame): heading turns about the vertical y axis,
        pitch about the lateral z axis, roll about the longitudinal x axis, i.e. the
        "Z-Y-X" sequence becomes Y-Z-X in the paper's axis letters.  With this choice a
        right-handed heading about Up is *counter-clockwise* seen from above: a
        clockwise-positive heading psi enters as ``heading=-psi``.  ``"z"``: the aerospace
        letters taken literally on the paper's axes (heading about z, pitch about y,
        roll about x), which treats the paper's z axis as vertical although the rest of
        eq. 2 has y vertical; offered to show the effect of that reading.
    """
    order = choice_value("sequence", sequence, ROTATION_SEQUENCES).split("-")
    axes = _ANGLE_AXES[choice_value("vertical_axis", vertical_axis, VERTICAL_AXES)]
    angles = {"roll": real_value("roll", roll), "pitch": real_value("pitch", pitch),
              "heading": real_value("heading", heading)}
    m = np.eye(3)
    for name in order:
        m = m @ axis_rotation(axes[name], angles[name])
    return frozen(m)


# --------------------------------------------------------------------------- quaternions
def error_quaternion(quaternion_error: ArrayLike) -> NDArray[np.float64]:
    """The unit error quaternion ``(l1, l2, l3, l4)`` from ``(l2, l3, l4)`` (seed data item 6).

    ``l1 = sqrt(1 - (l2^2 + l3^2 + l4^2))`` (scalar part first).  Raises
    :class:`ModelError` if the vector part has norm above 1.
    """
    v = triple_value("quaternion_error", quaternion_error)
    rest = 1.0 - float(v @ v)
    if rest < 0.0:
        raise ModelError(
            f"parameter quaternion_error (l2, l3, l4) must have l2^2 + l3^2 + l4^2 <= 1 so that "
            f"l1 = sqrt(1 - ...) is real, found sum {float(v @ v)!r}"
        )
    return frozen(np.concatenate([[math.sqrt(rest)], v]))


def quaternion_left_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """``L(q)`` with ``q o p = L(q) p`` for the Hamilton product (scalar part first).

    ``q o p = (q0 p0 - qv.pv, q0 pv + p0 qv + qv x pv)`` (Hamilton convention; Sola,
    "Quaternion kinematics for the error-state Kalman filter", 2017, eq. 18).
    """
    q0, q1, q2, q3 = vector_value("q", q, 4)
    return frozen([[q0, -q1, -q2, -q3], [q1, q0, -q3, q2], [q2, q3, q0, -q1], [q3, -q2, q1, q0]])


def quaternion_right_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """``R(q)`` with ``p o q = R(q) p`` for the Hamilton product (scalar part first)."""
    q0, q1, q2, q3 = vector_value("q", q, 4)
    return frozen([[q0, -q1, -q2, -q3], [q1, q0, q3, -q2], [q2, -q3, q0, q1], [q3, q2, -q1, q0]])


def quaternion_rate_block(gyro_error: ArrayLike, product: str = "printed") -> NDArray[np.float64]:
    """``A_ll`` (4x4) of eq. 2: how the error quaternion rate depends on the error quaternion.

    As printed: ``A_ll = -1/2 [[0, -wx, -wy, -wz], [wx, 0, wz, -wy], [wy, -wz, 0, wx],
    [wz, wy, -wx, 0]]`` with ``w = gyro_error`` (the paper's d_omega_hat).  This is
    ``-1/2 R((0, w))``, the linearisation in ``dl`` of ``-1/2 dl o w`` (Hamilton).

    Parameters
    ----------
    product
        ``"printed"`` and ``"hamilton"`` give the printed block; ``"jpl"`` gives
        ``-1/2 L((0, w))``, the linearisation of the product with the opposite handedness
        (Trawny & Roumeliotis, "Indirect Kalman filter for 3D attitude estimation", 2005),
        i.e. the Hamilton product in the reversed order ``-1/2 w o dl``.
    """
    w = triple_value("gyro_error", gyro_error)
    pure = np.concatenate([[0.0], w])
    if choice_value("quaternion_product", product, QUATERNION_PRODUCTS) == "jpl":
        return frozen(-0.5 * quaternion_left_matrix(pure))
    return frozen(-0.5 * quaternion_right_matrix(pure))


def quaternion_drift_block(
    quaternion: ArrayLike, m_n1: ArrayLike, product: str = "printed"
) -> NDArray[np.float64]:
    """``A_l_omega`` (4x3) of eq. 2: how the gyro drift drives the error quaternion.

    ``A_l_omega = -1/2 P(l) M_n1`` with ``l = (l1, l2, l3, l4)`` and the pattern ``P``:

    * ``"printed"``: ``[[-l2, -l3, -l4], [l1, -l4, l3], [l4, l1, -l2], [l3, l2, l1]]``,
      exactly as printed;
    * ``"hamilton"``: the last three columns of ``L(l)``, i.e. the linearisation in ``w``
      of ``-1/2 l o w``: ``[[-l2, -l3, -l4], [l1, -l4, l3], [l4, l1, -l2], [-l3, l2, l1]]``.
      It differs from the printed pattern only in entry (4, 1), and it is the pattern
      consistent with the printed ``A_ll`` (both are derivatives of one product);
    * ``"jpl"``: the last three columns of ``R(l)`` (the reversed-order product, consistent
      with ``quaternion_rate_block(..., "jpl")``):
      ``[[-l2, -l3, -l4], [l1, l4, -l3], [-l4, l1, l2], [l3, -l2, l1]]``.

    At ``l = (1, 0, 0, 0)`` all three give ``-1/2 [0; I3] M_n1``.
    """
    l1, l2, l3, l4 = vector_value("quaternion", quaternion, 4)
    m = as_real_matrix("m_n1", m_n1, (3, 3))
    kind = choice_value("quaternion_product", product, QUATERNION_PRODUCTS)
    if kind == "printed":
        pattern = np.array([[-l2, -l3, -l4], [l1, -l4, l3], [l4, l1, -l2], [l3, l2, l1]])
    elif kind == "hamilton":
        pattern = quaternion_left_matrix([l1, l2, l3, l4])[:, 1:]
    else:
        pattern = quaternion_right_matrix([l1, l2, l3, l4])[:, 1:]
    return frozen(-0.5 * pattern @ m)


def specific_force_block(specific_force: ArrayLike) -> NDArray[np.float64]:
    """``A_Vl`` (3x4) of eq. 2: ``2 [[0, 0, -wz, wy], [0, wz, 0, -wx], [0, -wy, wx, 0]]``.

    ``w = specific_force`` is the apparent acceleration in the navigation frame.  The last
    three columns are ``2 [w x]``: the velocity error rate is ``2 w x (l2, l3, l4)``.
    """
    wx, wy, wz = triple_value("specific_force", specific_force)
    return frozen(2.0 * np.array([[0.0, 0.0, -wz, wy], [0.0, wz, 0.0, -wx], [0.0, -wy, wx, 0.0]]))


def vertical_gravity_block(g: float, earth_radius: float) -> NDArray[np.float64]:
    """``A_VR`` (3x3) of eq. 2 as printed: ``diag(0, g/R_3, 0)`` (y is vertical).

    Note that the free-air gravity gradient gives ``2 g / R`` (the standard vertical-channel
    term, see :mod:`obscert.models.ned15`); the paper prints ``g / R_3``, kept here.
    """
    g = positive_value("g", g)
    radius = positive_value("earth_radius", earth_radius)
    return frozen(np.diag([0.0, g / radius, 0.0]))
