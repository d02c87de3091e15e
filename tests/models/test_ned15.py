"""Tests of the 15-state phi-angle NED error model (notes/ned15-model.md).

The moving-case linearisation is checked against central differences of a nonlinear NED
mechanisation written here from first principles (Groves 2013, ch. 5 and 14; Titterton &
Weston 2004, ch. 3): curvilinear position rates, the velocity equation with Coriolis and
transport rate, and the attitude equation ``dC/dt = C [w_ib x] - [w_in x] C``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from obscert.errors import ModelError
from obscert.models import ned15
from obscert.models.ned15 import (
    BA,
    BG,
    DR,
    DV,
    EARTH_RATE,
    N_STATES,
    PHI,
    STATE_NAMES,
    WGS84_A,
    WGS84_E2,
    dcm_body_to_ned,
    earth_rate_ned,
    normal_gravity,
    radii_of_curvature,
    skew,
    transport_rate_ned,
)

RNG_SEED = 1992  # Goshen-Meskin & Bar-Itzhack


def cross_matrix(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


# --------------------------------------------------------------------------- constants
def test_radii_known_values():
    """WGS-84: R_N(0) = a, R_M(0) = a (1 - e^2) = 6335439.327 m (NIMA TR8350.2)."""
    r_m, r_n = radii_of_curvature(0.0)
    assert r_n == WGS84_A
    assert r_m == pytest.approx(6335439.327, abs=1e-3)
    lat = 0.8
    w = 1 - WGS84_E2 * math.sin(lat) ** 2
    expected = (WGS84_A * (1 - WGS84_E2) / w**1.5, WGS84_A / math.sqrt(w))
    assert radii_of_curvature(lat) == pytest.approx(expected, rel=1e-15)


def test_normal_gravity_known_values():
    """WGS-84 normal gravity: 9.7803253359 at the equator, 9.8321849378 at the poles
    (NIMA TR8350.2)."""
    assert normal_gravity(0.0) == pytest.approx(9.7803253359, abs=1e-10)
    assert normal_gravity(math.pi / 2 - 1e-9) == pytest.approx(9.8321849378, abs=2e-7)
    # inverse-square height model: d g / d h = -2 g / (R0 + h)
    lat, h, dh = 0.7, 1000.0, 1.0
    r0 = math.sqrt(math.prod(radii_of_curvature(lat)))
    slope = (normal_gravity(lat, h + dh) - normal_gravity(lat, h - dh)) / (2 * dh)
    assert slope == pytest.approx(-2 * normal_gravity(lat, h) / (r0 + h), rel=1e-6)


def test_rates_and_dcm():
    lat = -0.4
    np.testing.assert_allclose(earth_rate_ned(lat), EARTH_RATE * np.array([math.cos(lat), 0, -math.sin(lat)]),
                               rtol=1e-15)
    r_m, r_n = radii_of_curvature(lat)
    np.testing.assert_allclose(transport_rate_ned(lat, 50.0, [10.0, 20.0, 1.0]),
                               [20.0 / (r_n + 50), -10.0 / (r_m + 50), -20.0 * math.tan(lat) / (r_n + 50)],
                               rtol=1e-15)
    c = dcm_body_to_ned(0.0, 0.0, math.pi / 2)  # heading East: body forward axis points East
    np.testing.assert_allclose(c @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    c = dcm_body_to_ned(0.0, 0.3, 0.0)  # nose up: forward axis gains a negative Down component
    assert (c @ [1, 0, 0])[2] < 0
    rng = np.random.default_rng(RNG_SEED)
    v, u = rng.standard_normal(3), rng.standard_normal(3)
    np.testing.assert_allclose(skew(v) @ u, np.cross(v, u), atol=1e-15)


# --------------------------------------------------------------------------- stationary blocks
@pytest.mark.parametrize("lat", [0.0, 0.7, -1.2])
def test_stationary_blocks_as_in_note(lat):
    h = 120.0
    sys = ned15(lat, height=h)
    a = np.array(sys.A)
    r_m, r_n = radii_of_curvature(lat)
    r_m, r_n, radius = r_m + h, r_n + h, math.sqrt(r_m * r_n) + h
    g = normal_gravity(lat, h)
    om = EARTH_RATE * np.array([math.cos(lat), 0.0, -math.sin(lat)])
    t = np.array([[0, 1 / r_n, 0], [-1 / r_m, 0, 0], [0, -math.tan(lat) / r_n, 0]])
    expected = [
        ((DR, DV), np.eye(3)),
        ((DV, DR), np.diag([0, 0, 2 * g / radius])),
        ((DV, DV), -cross_matrix(2 * om)),
        ((DV, PHI), cross_matrix([0, 0, -g])),
        ((DV, BA), np.eye(3)),
        ((PHI, DR), cross_matrix(om) @ t),
        ((PHI, DV), t),
        ((PHI, PHI), -cross_matrix(om)),
        ((PHI, BG), -np.eye(3)),
    ]
    for (rows, cols), block in expected:
        np.testing.assert_allclose(a[rows, cols], block, rtol=1e-14, atol=1e-14 * np.abs(block).max())
        a[rows, cols] = 0.0
    np.testing.assert_array_equal(a, 0.0)  # F_rr = 0 and random-constant biases


def test_state_names_indices_and_measurements():
    sys = ned15(0.5, measure=("position", "velocity"))
    assert sys.state_names == STATE_NAMES == (
        "dr_N", "dr_E", "dr_D", "dv_N", "dv_E", "dv_D", "phi_N", "phi_E", "phi_D",
        "bg_x", "bg_y", "bg_z", "ba_x", "ba_y", "ba_z")
    assert [STATE_NAMES[s][0].split("_")[0] for s in (DR, DV, PHI, BG, BA)] == ["dr", "dv", "phi", "bg", "ba"]
    np.testing.assert_array_equal(sys.C, np.eye(N_STATES)[:6])
    assert sys.output_names == tuple(f"y_{nm}" for nm in STATE_NAMES[:6])
    only_v = ned15(0.5, measure=("velocity",))
    np.testing.assert_array_equal(only_v.C, np.eye(N_STATES)[DV])
    np.testing.assert_array_equal(ned15(0.5).C, np.eye(N_STATES)[DR])


def test_noise_input_matrix():
    att = (0.1, -0.2, 2.5)
    sys = ned15(0.5, attitude=att, tau_gyro=100.0)
    c = dcm_body_to_ned(*att)
    g = np.zeros((15, 12))
    g[3:6, 0:3] = c
    g[6:9, 3:6] = -c
    g[9:12, 6:9] = np.eye(3)
    g[12:15, 9:12] = np.eye(3)
    np.testing.assert_allclose(sys.B, g, atol=1e-16)
    assert sys.input_names[0] == "w_a_x" and sys.input_names[-1] == "w_ba_z"


def test_taus_per_axis():
    sys = ned15(0.5, tau_gyro=(100.0, 200.0, math.inf), tau_accel=50.0)
    np.testing.assert_allclose(np.diag(sys.A[BG, BG]), [-1 / 100, -1 / 200, 0.0], rtol=1e-15)
    np.testing.assert_allclose(np.diag(sys.A[BA, BA]), [-1 / 50] * 3, rtol=1e-15)
    ev = np.linalg.eigvals(sys.A)
    for rate in (-1 / 100, -1 / 200, -1 / 50):  # block-triangular: bias rates are eigenvalues
        assert np.min(np.abs(ev - rate)) < 1e-12


# --------------------------------------------------------------------------- physics
@pytest.mark.parametrize("lat", [0.0, 0.7, -1.2])
def test_spectrum_schuler_vertical_earth_rate(lat):
    """Stationary spectrum (Titterton & Weston 2004, sect. 12.3; Britting 1971):
    Earth-rate pair +/- j Omega, Foucault-split Schuler pairs +/- j (w_s -/+ Omega |sin L|)
    with w_s = sqrt(g/R) ~ 1.24e-3 rad/s, vertical channel +/- sqrt(2 g/R), and 7 zeros
    (longitude error and the six random-constant biases).

    The spherical-Earth formulas are approximations of this model: R_M != R_N shifts the
    Schuler frequencies by O(e^2/2) ~ 3.3e-3 relative, and the Coriolis coupling of the
    vertical channel shifts it by O((2 Omega)^2 / (2 w_v^2)) ~ 3.5e-3; hence 5e-3.
    """
    sys = ned15(lat)
    ev = np.linalg.eigvals(sys.A)
    r_m, r_n = radii_of_curvature(lat)
    g, radius = normal_gravity(lat), math.sqrt(r_m * r_n)
    w_s, w_v = math.sqrt(g / radius), math.sqrt(2 * g / radius)
    assert 1.23e-3 < w_s < 1.25e-3
    assert np.min(np.abs(ev - 1j * EARTH_RATE)) < 1e-12 * EARTH_RATE
    upper = np.sort(ev.imag[ev.imag > 1e-7])
    assert len(upper) == 3
    assert upper[0] == pytest.approx(EARTH_RATE, rel=1e-9)
    foucault = EARTH_RATE * abs(math.sin(lat))
    assert upper[1] == pytest.approx(w_s - foucault, rel=5e-3)
    assert upper[2] == pytest.approx(w_s + foucault, rel=5e-3)
    real = np.sort(ev.real[np.abs(ev.imag) < 1e-12])
    assert real[-1] == pytest.approx(w_v, rel=5e-3) and real[0] == pytest.approx(-w_v, rel=5e-3)
    assert np.sum(np.abs(ev) < 1e-9) == 7


def test_consistent_sign_flip_is_similarity():
    """Groves (2013) writes the attitude error as psi = -phi (C_hat = (I + [psi x]) C).
    The flip S = diag(I, I, -I, I, I) must turn this model into Groves' sign pattern and
    keep the spectrum and the observability rank."""
    lat, att, v = 0.6, (0.1, 0.05, 1.0), (30.0, -10.0, 0.5)
    sys = ned15(lat, velocity=v, attitude=att, measure=("position", "velocity"))
    s = np.diag([1.0] * 6 + [-1.0] * 3 + [1.0] * 6)
    groves = s @ sys.A @ s
    r_m, r_n = (r for r in radii_of_curvature(lat))
    f_n = np.array([0.0, 0.0, -normal_gravity(lat)])
    c = dcm_body_to_ned(*att)
    # Groves 2013, eqs. 14.64-14.65 pattern: dpsi/dt = ... - F12 dv ... + C b_g ; dv/dt = -[f x] psi + ...
    np.testing.assert_allclose(groves[DV, PHI], -cross_matrix(f_n), atol=1e-15)
    np.testing.assert_allclose(groves[PHI, BG], c, atol=1e-15)
    np.testing.assert_allclose(groves[PHI, DV], -np.array(
        [[0, 1 / r_n, 0], [-1 / r_m, 0, 0], [0, -math.tan(lat) / r_n, 0]]), rtol=1e-15)
    np.testing.assert_allclose(groves[PHI, PHI], sys.A[PHI, PHI], atol=0)
    ev_a, ev_g = np.sort_complex(np.linalg.eigvals(sys.A)), np.sort_complex(np.linalg.eigvals(groves))
    np.testing.assert_allclose(ev_a, ev_g, atol=1e-12)


def test_mixed_sign_convention_is_not_similar():
    """Flipping the attitude-error sign in one equation only (velocity equation in Groves'
    sign, attitude equation in the phi sign) turns the Schuler oscillation into a real
    unstable mode: such a model is simply wrong, not an equivalent convention."""
    sys = ned15(0.7)
    mixed = np.array(sys.A)
    mixed[DV, PHI] *= -1
    r_m, r_n = radii_of_curvature(0.7)
    w_s = math.sqrt(normal_gravity(0.7) / math.sqrt(r_m * r_n))
    def unstable(a):
        return int(np.sum(np.linalg.eigvals(a).real > 0.5 * w_s))
    assert unstable(sys.A) == 1  # the vertical channel only
    assert unstable(mixed) == 3  # vertical plus two former Schuler modes: spectra differ


# --------------------------------------------------------------------------- moving case
class Mechanisation:
    """Nonlinear NED strapdown mechanisation with the model's stated simplifications:
    radii of curvature and surface gravity frozen at the reference latitude, gravity
    g(h) = g0 (R0/(R0+h))^2 along Down."""

    def __init__(self, lat0: float):
        self.r_mer, self.r_tra = radii_of_curvature(lat0)
        self.r0 = math.sqrt(self.r_mer * self.r_tra)
        self.g0 = normal_gravity(lat0, 0.0)

    def rates(self, lat, lon, h, v, c, w_ib, f_b):
        r_m, r_n = self.r_mer + h, self.r_tra + h
        w_ie = EARTH_RATE * np.array([math.cos(lat), 0.0, -math.sin(lat)])
        w_en = np.array([v[1] / r_n, -v[0] / r_m, -v[1] * math.tan(lat) / r_n])
        gravity = np.array([0.0, 0.0, self.g0 * (self.r0 / (self.r0 + h)) ** 2])
        return (v[0] / r_m, v[1] / (r_n * math.cos(lat)), -v[2],
                c @ f_b - np.cross(2 * w_ie + w_en, v) + gravity,
                c @ cross_matrix(w_ib) - cross_matrix(w_ie + w_en) @ c)


def left_jacobian_inverse(p):
    th = np.linalg.norm(p)
    k = cross_matrix(p)
    coef = 1 / 12 if th < 1e-6 else 1 / th**2 - (1 + math.cos(th)) / (2 * th * math.sin(th))
    return np.eye(3) - 0.5 * k + coef * k @ k


def error_rate(mech, truth, e, tau_g, tau_a):
    """Exact time derivative of the error state e for the computed solution defined by e."""
    lat, lon, h, v, c, w_ib, f_b = truth
    r_m, r_n = mech.r_mer + h, mech.r_tra + h
    dr, dv, phi, bg, ba = (e[s] for s in (DR, DV, PHI, BG, BA))
    lat_c, lon_c, h_c = lat + dr[0] / r_m, lon + dr[1] / (r_n * math.cos(lat)), h - dr[2]
    c_c = expm(-cross_matrix(phi)) @ c  # C_hat = exp(-[phi x]) C = (I - [phi x]) C + O(phi^2)
    t = mech.rates(lat, lon, h, v, c, w_ib, f_b)
    k = mech.rates(lat_c, lon_c, h_c, v + dv, c_c, w_ib + bg, f_b + ba)
    out = np.zeros(N_STATES)
    out[0] = t[2] * (lat_c - lat) + r_m * (k[0] - t[0])
    out[1] = ((t[2] * math.cos(lat) - r_n * math.sin(lat) * t[0]) * (lon_c - lon)
              + r_n * math.cos(lat) * (k[1] - t[1]))
    out[2] = -(k[2] - t[2])
    out[DV] = k[3] - t[3]
    e_rot = c @ c_c.T  # = exp([phi x])
    e_dot = t[4] @ c_c.T + c @ k[4].T
    m = e_dot @ e_rot.T
    out[PHI] = left_jacobian_inverse(phi) @ np.array([m[2, 1], m[0, 2], m[1, 0]])
    out[BG] = -bg / tau_g
    out[BA] = -ba / tau_a
    return out


TRAJECTORIES = [
    # lat, h, velocity NED, attitude (roll, pitch, heading), body rate, body specific force
    (0.6, 300.0, (120.0, -80.0, 5.0), (0.1, -0.05, 2.0), (0.01, -0.02, 0.03), (0.5, -0.3, -9.7)),
    (-1.1, 9000.0, (-200.0, 150.0, -12.0), (-0.4, 0.2, -1.0), (0.0, 0.05, -0.01), (2.0, 1.0, -10.5)),
    (0.05, 0.0, (0.0, 250.0, 0.0), (0.0, 0.0, 1.57), (0.0, 0.0, 0.0), (0.0, 0.0, -9.78)),
]


@pytest.mark.parametrize("lat, h, vel, att, w_ib, f_b", TRAJECTORIES)
def test_moving_case_matches_nonlinear_mechanisation(lat, h, vel, att, w_ib, f_b):
    """Central differences of the exact error rate against the linear model.

    Compared in scaled units M = S^-1 F S with S = diag(eps) (the perturbation sizes).
    Central differences leave O(eps^2) cubic terms: ~eps_phi^2 = 1e-8 relative for the
    attitude nonlinearity, (eps_r / R)^2 ~ 1e-12 for position; rounding gives ~1e-14 in
    scaled units.  Hence rtol 1e-6 and atol 1e-12; the smallest nonzero scaled entry
    (transport-rate partials, ~1e-7) is checked to be far above atol, so a missing term fails.
    """
    tau_g, tau_a = np.array([300.0, 1e3, 2e3]), np.array([100.0, 500.0, np.inf])
    mech = Mechanisation(lat)
    c = dcm_body_to_ned(*att)
    truth = (lat, 0.3, h, np.array(vel), c, np.array(w_ib), np.array(f_b))
    sys = ned15(lat, height=h, velocity=vel, attitude=att, specific_force_body=f_b,
                tau_gyro=tau_g, tau_accel=tau_a)
    eps = np.array([10.0] * 3 + [0.01] * 3 + [1e-4] * 3 + [1e-6] * 3 + [1e-3] * 3)
    f_fd = np.column_stack([
        (error_rate(mech, truth, d, tau_g, tau_a) - error_rate(mech, truth, -d, tau_g, tau_a)) / (2 * d[j])
        for j, d in enumerate(np.diag(eps))
    ])
    m_model = sys.A * eps[None, :] / eps[:, None]
    m_fd = f_fd * eps[None, :] / eps[:, None]
    atol = 1e-12
    assert np.min(np.abs(m_model[m_model != 0])) > 1e3 * atol
    np.testing.assert_allclose(m_fd, m_model, rtol=1e-6, atol=atol)


def test_moving_model_tends_to_stationary():
    lat = 0.9
    still = ned15(lat)
    slow = ned15(lat, velocity=(1e-9, -1e-9, 1e-9))
    np.testing.assert_allclose(slow.A, still.A, rtol=0, atol=1e-14)


def test_velocity_changes_transport_terms():
    lat = 0.9
    moving = ned15(lat, velocity=(100.0, 0.0, 0.0))
    r_m, _ = radii_of_curvature(lat)
    # north velocity: d(dr_N)/dt gains v_N/R_m dr_D; -[omega_in x] gains -omega_en,E = v_N/R_m at (N, D)
    assert moving.A[0, 2] == pytest.approx(100.0 / r_m, rel=1e-14)
    assert moving.A[PHI, PHI][0, 2] == pytest.approx(100.0 / r_m, rel=1e-14)


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize("kwargs, message", [
    ({"latitude": 45.0}, "radians"),
    ({"latitude": math.pi / 2}, "latitude"),
    ({"latitude": math.nan}, "latitude"),
    ({"latitude": "north"}, "latitude"),
    ({"height": -5e6}, "height"),
    ({"velocity": (1.0, 2.0)}, "velocity"),
    ({"attitude": 0.0}, "attitude"),
    ({"specific_force_body": (0.0, 0.0, math.inf)}, "specific_force_body"),
    ({"tau_gyro": 0.0}, "tau_gyro"),
    ({"tau_accel": (10.0, -1.0, 5.0)}, r"tau_accel\[1\]"),
    ({"tau_accel": math.nan}, "tau_accel"),
    ({"measure": ()}, "measure"),
    ({"measure": ("position", "attitude")}, "measure"),
    ({"gravity": -9.8}, "gravity"),
])
def test_ned15_rejects(kwargs, message):
    args = {"latitude": 0.5}
    args.update(kwargs)
    with pytest.raises(ModelError, match=message):
        ned15(**args)
