"""The seed's 16-state model and the standard NED model agree on the physics they share.

Correspondence (stated here, tested below):

* Frames.  The seed's navigation frame is x North, y Up, z East and its body frame x
  forward, y up, z right; the NED model uses North-East-Down and forward-right-down.  Both
  maps are the proper rotation ``T = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]`` (det +1), so
  cross products are preserved: ``[T a x] = T [a x] T^T``.
* Angles.  ``direction_cosines(roll, pitch, -psi) = T dcm_body_to_ned(roll, pitch, psi) T^T``:
  roll and pitch agree, the seed's right-handed heading about Up is minus the aerospace
  heading about Down.
* Attitude error.  The seed's error quaternion (computed frame to true frame) is, to first
  order, ``(1, phi/2)`` with the NED model's phi (``C_hat = (I - [phi x]) C``):
  ``phi = +2 (l2, l3, l4)`` (in NUE axes: ``T phi_NED = 2 l_v``), a factor 2 and no sign
  change.  With it, ``2 [w^n x] l_v = [f^n x] phi`` and ``d l_v/dt = -1/2 M_n1 d_omega``
  becomes ``d phi/dt = -C b_g``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.models import ned15, sins16
from obscert.models.ned15 import (
    BA,
    BG,
    DR,
    DV,
    PHI,
    dcm_body_to_ned,
    normal_gravity,
    radii_of_curvature,
    skew,
)
from obscert.models.seed_blocks import QUATERNION_PRODUCTS, direction_cosines, quaternion_drift_block

T = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
QV = slice(1, 4)  # l2..l4 in the seed's state vector
SV, SR, SW, SA = slice(4, 7), slice(7, 10), slice(10, 13), slice(13, 16)
RNG_SEED = 2006


def quaternion_to_dcm(q):
    """Rotation matrix of a unit Hamilton quaternion (scalar first), active convention."""
    q0, v = q[0], np.asarray(q[1:])
    return (q0**2 - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * q0 * skew(v)


def paired_models(rng):
    roll, pitch, psi = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi)
    f_body = np.array([0.3, -0.2, -9.8]) + rng.standard_normal(3)
    lat = 0.7
    nav = ned15(lat, attitude=(roll, pitch, psi), specific_force_body=f_body)
    f_ned = dcm_body_to_ned(roll, pitch, psi) @ f_body
    seed = sins16(angles=(roll, pitch, -psi), specific_force=T @ f_ned, quaternion_error=(0.0, 0.0, 0.0))
    return nav, seed


def test_frame_map_is_a_proper_rotation():
    np.testing.assert_array_equal(T @ T.T, np.eye(3))
    assert np.linalg.det(T) == 1.0
    np.testing.assert_array_equal(T @ [0.0, 0.0, -9.8], [0.0, 9.8, 0.0])  # specific force at rest is +y
    rng = np.random.default_rng(RNG_SEED)
    a = rng.standard_normal(3)
    np.testing.assert_allclose(skew(T @ a), T @ skew(a) @ T.T, atol=1e-15)


def test_direction_cosines_correspond():
    rng = np.random.default_rng(RNG_SEED)
    for roll, pitch, psi in rng.uniform(-math.pi, math.pi, (6, 3)):
        np.testing.assert_allclose(
            direction_cosines(roll, pitch, -psi), T @ dcm_body_to_ned(roll, pitch, psi) @ T.T, atol=1e-14)


def test_small_rotation_quaternion_is_half_phi():
    """For q = (cos(|phi|/2), sin(|phi|/2) phi/|phi|): 2 q_v = phi + O(|phi|^3) and
    R(q) = I + [phi x] + O(|phi|^2); with C_true = R(q) C_hat this is C_hat = (I - [phi x]) C."""
    rng = np.random.default_rng(RNG_SEED)
    for scale in (1e-2, 1e-3):
        phi = scale * rng.standard_normal(3)
        th = np.linalg.norm(phi)
        q = np.concatenate([[math.cos(th / 2)], math.sin(th / 2) * phi / th])
        assert np.linalg.norm(2 * q[1:] - phi) <= th**3 / 24 * 1.01
        assert np.linalg.norm(quaternion_to_dcm(q) - (np.eye(3) + skew(phi)), 2) <= th**2
        c = dcm_body_to_ned(0.1, 0.2, 0.3)
        c_hat = quaternion_to_dcm(q).T @ c
        assert np.linalg.norm(c_hat - (np.eye(3) - skew(phi)) @ c, 2) <= th**2


def test_attitude_error_times_specific_force():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(4):
        nav, seed = paired_models(rng)
        # block identity: T^T (A_Vl vector columns) T / 2 = [f^n x]
        np.testing.assert_allclose(T.T @ seed.A[SV, QV] @ T / 2, nav.A[DV, PHI], rtol=1e-14, atol=1e-14)
        # the same physical attitude error gives the same velocity-error rate
        phi = 1e-3 * rng.standard_normal(3)
        l_v = T @ phi / 2
        np.testing.assert_allclose(T.T @ (seed.A[SV, QV] @ l_v), nav.A[DV, PHI] @ phi, rtol=1e-13, atol=1e-17)
        assert np.all(seed.A[SV, 0] == 0.0)  # the scalar part does not drive velocity


def test_accelerometer_bias_through_direction_cosines():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(4):
        nav, seed = paired_models(rng)
        np.testing.assert_allclose(T.T @ seed.A[SV, SA] @ T, nav.A[DV, BA], atol=1e-14)


@pytest.mark.parametrize("product", QUATERNION_PRODUCTS)
def test_gyro_drift_through_direction_cosines(product):
    """At l = (1, 0, 0, 0): d l_v/dt = -1/2 M_n1 d_omega, i.e. d phi/dt = -C b_g."""
    rng = np.random.default_rng(RNG_SEED)
    nav, seed = paired_models(rng)
    m_n1 = seed.A[SV, SA]
    block = quaternion_drift_block([1.0, 0.0, 0.0, 0.0], m_n1, product)
    np.testing.assert_array_equal(seed.A[0:4, SW], quaternion_drift_block([1, 0, 0, 0], m_n1, "printed"))
    np.testing.assert_allclose(T.T @ (2 * block[1:]) @ T, nav.A[PHI, BG], atol=1e-14)
    np.testing.assert_array_equal(block[0], 0.0)


def test_vertical_channel_differs_by_factor_two():
    """Known disagreement (reported, not hidden): the seed prints g/R_3 for the vertical
    channel; the free-air gradient of the NED model gives 2 g/R."""
    lat = 0.7
    nav = ned15(lat)
    g = normal_gravity(lat)
    radius = math.sqrt(math.prod(radii_of_curvature(lat)))
    seed = sins16(g=g, earth_radius=radius)
    seed_in_ned = T.T @ seed.A[SV, SR] @ T
    assert seed_in_ned[2, 2] == pytest.approx(g / radius, rel=1e-15)
    assert nav.A[DV, DR][2, 2] == pytest.approx(2 * seed_in_ned[2, 2], rel=1e-15)
