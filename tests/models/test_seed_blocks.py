"""Tests of the seed paper's rotations, quaternions and blocks of eq. 2 (Kortunov & Proskura 2006).

Every expected block is typed here from the printed equations (notes/seed-notes.md), not
taken from the implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.models.seed import SEED_DATA
from obscert.models.seed_blocks import (
    QUATERNION_PRODUCTS,
    ROTATION_SEQUENCES,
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

RNG_SEED = 20060524  # the paper's submission date


def hamilton(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p o q, scalar first: (p0 q0 - pv.qv, p0 qv + q0 pv + pv x qv)."""
    return np.concatenate([[p[0] * q[0] - p[1:] @ q[1:]],
                           p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])])


# --------------------------------------------------------------------------- rotations
def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_axis_rotation_matches_textbook_matrices():
    rng = np.random.default_rng(RNG_SEED)
    for a in rng.uniform(-math.pi, math.pi, 5):
        np.testing.assert_allclose(axis_rotation("x", a), _rx(a), atol=1e-15)
        np.testing.assert_allclose(axis_rotation("y", a), _ry(a), atol=1e-15)
        np.testing.assert_allclose(axis_rotation("z", a), _rz(a), atol=1e-15)
    # right-hand rule: +90 deg about z takes x to y
    np.testing.assert_allclose(axis_rotation("z", math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_direction_cosines_default_is_heading_about_vertical_y():
    roll, pitch, heading = 0.1, 0.2, 0.1
    m = direction_cosines(roll, pitch, heading)
    np.testing.assert_allclose(m, _ry(heading) @ _rz(pitch) @ _rx(roll), atol=1e-15)
    # the body's up axis stays vertical under a pure heading change
    np.testing.assert_allclose(direction_cosines(0, 0, 0.7) @ [0, 1, 0], [0, 1, 0], atol=1e-15)


def test_direction_cosines_literal_z_letters():
    roll, pitch, heading = 0.1, 0.2, 0.1
    m = direction_cosines(roll, pitch, heading, vertical_axis="z")
    np.testing.assert_allclose(m, _rz(heading) @ _ry(pitch) @ _rx(roll), atol=1e-15)


@pytest.mark.parametrize("sequence", ROTATION_SEQUENCES)
@pytest.mark.parametrize("vertical", ["y", "z"])
def test_direction_cosines_every_sequence(sequence, vertical):
    angles = {"roll": 0.3, "pitch": -0.4, "heading": 1.1}
    axis_of = {"y": {"heading": _ry, "pitch": _rz, "roll": _rx},
               "z": {"heading": _rz, "pitch": _ry, "roll": _rx}}[vertical]
    expected = np.eye(3)
    for name in sequence.split("-"):
        expected = expected @ axis_of[name](angles[name])
    m = direction_cosines(angles["roll"], angles["pitch"], angles["heading"], sequence, vertical)
    np.testing.assert_allclose(m, expected, atol=1e-15)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-14)
    assert not m.flags.writeable


def test_sequences_differ_off_zero():
    a = direction_cosines(0.1, 0.2, 0.1, "heading-pitch-roll")
    b = direction_cosines(0.1, 0.2, 0.1, "roll-pitch-heading")
    assert np.abs(a - b).max() > 1e-3


@pytest.mark.parametrize("kwargs, message", [
    ({"sequence": "yaw-pitch-roll"}, "sequence"),
    ({"sequence": "zyx"}, "sequence"),
    ({"vertical_axis": "x"}, "vertical_axis"),
    ({"roll": math.nan}, "roll"),
])
def test_direction_cosines_rejects(kwargs, message):
    args = {"roll": 0.1, "pitch": 0.2, "heading": 0.1}
    args.update(kwargs)
    with pytest.raises(ModelError, match=message):
        direction_cosines(**args)


# --------------------------------------------------------------------------- quaternions
def test_error_quaternion_derives_l1():
    lq = error_quaternion(SEED_DATA["quaternion_error"])
    np.testing.assert_allclose(lq, [math.sqrt(1 - 0.03), 0.1, -0.1, 0.1], rtol=0, atol=1e-16)
    assert lq @ lq == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ModelError, match="quaternion_error"):
        error_quaternion([0.8, 0.6, 0.1])
    with pytest.raises(ModelError, match="quaternion_error"):
        error_quaternion([0.1, 0.1])


def test_left_right_matrices_are_hamilton_products():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        p, q = rng.standard_normal(4), rng.standard_normal(4)
        np.testing.assert_allclose(quaternion_left_matrix(p) @ q, hamilton(p, q), atol=1e-14)
        np.testing.assert_allclose(quaternion_right_matrix(q) @ p, hamilton(p, q), atol=1e-14)


def test_quaternion_rate_block_as_printed():
    wx, wy, wz = SEED_DATA["gyro_error"]
    printed = -0.5 * np.array([
        [0, -wx, -wy, -wz],
        [wx, 0, wz, -wy],
        [wy, -wz, 0, wx],
        [wz, wy, -wx, 0],
    ])
    np.testing.assert_array_equal(quaternion_rate_block(SEED_DATA["gyro_error"]), printed)
    np.testing.assert_array_equal(quaternion_rate_block(SEED_DATA["gyro_error"], "hamilton"), printed)


def test_quaternion_drift_block_patterns():
    l1, l2, l3, l4 = error_quaternion(SEED_DATA["quaternion_error"])
    rng = np.random.default_rng(RNG_SEED)
    m = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    printed = np.array([[-l2, -l3, -l4], [l1, -l4, l3], [l4, l1, -l2], [l3, l2, l1]])
    hamilton_pattern = np.array([[-l2, -l3, -l4], [l1, -l4, l3], [l4, l1, -l2], [-l3, l2, l1]])
    jpl_pattern = np.array([[-l2, -l3, -l4], [l1, l4, -l3], [-l4, l1, l2], [l3, -l2, l1]])
    lq = [l1, l2, l3, l4]
    np.testing.assert_allclose(quaternion_drift_block(lq, m), -0.5 * printed @ m, atol=1e-16)
    np.testing.assert_allclose(quaternion_drift_block(lq, m, "hamilton"), -0.5 * hamilton_pattern @ m,
                               atol=1e-16)
    np.testing.assert_allclose(quaternion_drift_block(lq, m, "jpl"), -0.5 * jpl_pattern @ m, atol=1e-16)
    # printed and Hamilton differ in entry (4, 1) of the pattern only
    diff = printed - hamilton_pattern
    assert np.count_nonzero(diff) == 1 and diff[3, 0] == 2 * l3


@pytest.mark.parametrize("product", QUATERNION_PRODUCTS)
def test_quaternion_blocks_agree_at_identity(product):
    m = direction_cosines(0.3, 0.2, -0.5)
    block = quaternion_drift_block([1, 0, 0, 0], m, product)
    np.testing.assert_allclose(block, -0.5 * np.vstack([np.zeros((1, 3)), np.eye(3)]) @ m, atol=1e-16)


@pytest.mark.parametrize("product, order", [("hamilton", "l o w"), ("jpl", "w o l")])
def test_consistent_patterns_linearise_one_product(product, order):
    """For "hamilton"/"jpl", A_ll and the A_l_omega pattern are the two partial derivatives
    of -1/2 (l o w) resp. -1/2 (w o l), checked by central differences."""
    rng = np.random.default_rng(RNG_SEED)
    l0 = rng.standard_normal(4)
    w = rng.standard_normal(3)
    def rate(lq, wv):
        pure = np.concatenate([[0.0], wv])
        return -0.5 * (hamilton(lq, pure) if order == "l o w" else hamilton(pure, lq))
    eps = 1e-6
    d_l = np.column_stack([(rate(l0 + eps * e, w) - rate(l0 - eps * e, w)) / (2 * eps) for e in np.eye(4)])
    d_w = np.column_stack([(rate(l0, w + eps * e) - rate(l0, w - eps * e)) / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(quaternion_rate_block(w, product), d_l, atol=1e-9)
    np.testing.assert_allclose(quaternion_drift_block(l0, np.eye(3), product), d_w, atol=1e-9)


def test_quaternion_blocks_reject_bad_product():
    with pytest.raises(ModelError, match="quaternion_product"):
        quaternion_rate_block([0, 0, 0], "hamilton-jpl")
    with pytest.raises(ModelError, match="m_n1"):
        quaternion_drift_block([1, 0, 0, 0], np.eye(2))


def test_specific_force_block_as_printed():
    wx, wy, wz = SEED_DATA["specific_force"]
    printed = 2 * np.array([[0, 0, -wz, wy], [0, wz, 0, -wx], [0, -wy, wx, 0]])
    block = specific_force_block(SEED_DATA["specific_force"])
    np.testing.assert_array_equal(block, printed)
    l_v = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(block[:, 1:] @ l_v, 2 * np.cross(SEED_DATA["specific_force"], l_v), atol=1e-15)


def test_vertical_gravity_block_as_printed():
    np.testing.assert_array_equal(vertical_gravity_block(9.8, 6.4e6), np.diag([0, 9.8 / 6.4e6, 0]))
    with pytest.raises(ModelError, match="earth_radius"):
        vertical_gravity_block(9.8, -1.0)
