"""The standard 15-state strapdown INS error model (phi-angle, North-East-Down frame).

Sources: P.D. Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation
Systems*, 2nd ed., Artech House 2013, sect. 14.2.4 (local-navigation-frame error equations,
written there for the opposite attitude-error sign and curvilinear position); D.H.
Titterton, J.L. Weston, *Strapdown Inertial Navigation Technology*, 2nd ed., IET 2004,
ch. 12.  Restated for this project in ``notes/ned15-model.md``.

States (units)::

    DR  = dr   (m)       NED position error   dr = (R_M+h) dL, (R_N+h) cos L dlambda, -dh
    DV  = dv   (m/s)     NED velocity error   dv = v_hat - v
    PHI = phi  (rad)     attitude error       C_hat = (I - [phi x]) C,  C = C_b^n
    BG  = b_g  (rad/s)   gyro bias            measured rate  = true + b_g
    BA  = b_a  (m/s^2)   accelerometer bias   measured force = true + b_a

Error dynamics (first order in the errors)::

    d(dr)/dt  = F_rr dr + dv
    d(dv)/dt  = F_vr dr + F_vv dv + [f^n x] phi + C b_a
    d(phi)/dt = F_pr dr + F_pv dv - [omega_in^n x] phi - C b_g
    d(b)/dt   = -b / tau                                 (per axis; tau = inf: constant)

with ``omega_in = omega_ie + omega_en`` and, writing ``R_m = R_M + h``, ``R_n = R_N + h``,
``W_v = d omega_en / d v`` and ``W_r = d omega_en / d r`` (the transport-rate partials)::

    F_pv = W_v = [[0, 1/R_n, 0], [-1/R_m, 0, 0], [0, -tan L/R_n, 0]]
    F_pr = Omega_r + W_r,   Omega_r = d omega_ie / d r = Omega/R_m [[-sin L, 0, 0], [0, 0, 0], [-cos L, 0, 0]]
    W_r  = [[0, 0, v_E/R_n^2], [0, 0, -v_N/R_m^2], [-v_E/(R_m R_n cos^2 L), 0, -v_E tan L/R_n^2]]
    F_vv = [v x] W_v - [(2 omega_ie + omega_en) x]
    F_vr = [v x] (2 Omega_r + W_r) + diag(0, 0, 2 g/R),   R = sqrt(R_M R_N) + h
    F_rr = [[-v_D/R_m, 0, v_N/R_m], [v_E tan L/R_m, -v_D/R_n - v_N tan L/R_m, v_E/R_n], [0, 0, 0]]

``F_rr`` is the derivative of the metre scaling of the curvilinear position error along
the trajectory.  The latitude dependence of ``R_M``, ``R_N`` and of gravity is neglected (as
in the textbook models: relative size ``e^2 ~ 7e-3`` of terms already of order ``v/R^2``);
gravity is ``g(L, h) = g_0(L) (R_0 / (R_0 + h))^2`` with ``R_0 = sqrt(R_M R_N)`` and the
WGS-84 Somigliana ``g_0`` (:func:`normal_gravity`), whose height derivative gives the
vertical-channel term ``2 g / R``.  At rest (``v = 0``) the blocks reduce to the stationary
model of the note: ``F_rr = 0``, ``F_vr = diag(0, 0, 2g/R)``, ``F_vv = -[2 omega_ie x]``,
``F_pr = [omega_ie x] W_v``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem
from .markov import rates_from_taus
from .parameters import positive_value, real_value, selection_value, triple_value
from .seed_blocks import axis_rotation

__all__ = [
    "DR", "DV", "PHI", "BG", "BA", "N_STATES", "STATE_NAMES",
    "EARTH_RATE", "WGS84_A", "WGS84_E2",
    "skew", "radii_of_curvature", "normal_gravity", "earth_rate_ned", "transport_rate_ned",
    "dcm_body_to_ned", "ned15",
]

DR, DV, PHI, BG, BA = (slice(3 * k, 3 * k + 3) for k in range(5))
N_STATES = 15
STATE_NAMES = tuple(
    f"{blk}_{ax}" for blk in ("dr", "dv", "phi") for ax in "NED"
) + tuple(f"{blk}_{ax}" for blk in ("bg", "ba") for ax in "xyz")

EARTH_RATE = 7.292115e-5
"""WGS-84 Earth rotation rate Omega (rad/s)."""
WGS84_A = 6378137.0
"""WGS-84 semi-major axis a (m)."""
WGS84_E2 = 6.69437999014e-3
"""WGS-84 first eccentricity squared e^2."""
_GAMMA_E = 9.7803253359  # WGS-84 normal gravity at the equator (m/s^2)
_SOMIGLIANA_K = 1.931853e-3  # Somigliana constant (Groves 2013, eq. 2.134)

_MEASURES = ("position", "velocity")


def skew(v: ArrayLike) -> NDArray[np.float64]:
    """The cross-product matrix ``[v x]`` with ``[v x] u = v x u``."""
    x, y, z = triple_value("v", v)
    return frozen([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def radii_of_curvature(latitude: float) -> tuple[float, float]:
    """WGS-84 meridian and transverse radii ``(R_M, R_N)`` (m) at geodetic ``latitude`` (rad).

    ``R_M = a (1 - e^2) / (1 - e^2 sin^2 L)^(3/2)``, ``R_N = a / sqrt(1 - e^2 sin^2 L)``
    (Groves 2013, eqs. 2.105-2.106).
    """
    lat = _latitude(latitude)
    w = 1.0 - WGS84_E2 * math.sin(lat) ** 2
    return WGS84_A * (1.0 - WGS84_E2) / w ** 1.5, WGS84_A / math.sqrt(w)


def normal_gravity(latitude: float, height: float = 0.0) -> float:
    """Gravity magnitude ``g(L, h) = g_0(L) (R_0/(R_0 + h))^2`` (m/s^2).

    ``g_0(L) = 9.7803253359 (1 + 0.001931853 sin^2 L) / sqrt(1 - e^2 sin^2 L)`` is the
    WGS-84 Somigliana normal gravity on the ellipsoid (Groves 2013, eq. 2.134);
    ``R_0 = sqrt(R_M R_N)`` is the Gaussian mean radius at ``L``.  The inverse-square height
    scaling is the model whose height derivative ``-2 g / (R_0 + h)`` the error model uses.
    """
    lat = _latitude(latitude)
    h = _height(height, lat)
    s2 = math.sin(lat) ** 2
    g0 = _GAMMA_E * (1.0 + _SOMIGLIANA_K * s2) / math.sqrt(1.0 - WGS84_E2 * s2)
    r_m, r_n = radii_of_curvature(lat)
    r0 = math.sqrt(r_m * r_n)
    return g0 * (r0 / (r0 + h)) ** 2


def earth_rate_ned(latitude: float) -> NDArray[np.float64]:
    """``omega_ie^n = Omega (cos L, 0, -sin L)`` (rad/s)."""
    lat = _latitude(latitude)
    return frozen(EARTH_RATE * np.array([math.cos(lat), 0.0, -math.sin(lat)]))


def transport_rate_ned(latitude: float, height: float, velocity: ArrayLike) -> NDArray[np.float64]:
    """``omega_en^n = (v_E/(R_N+h), -v_N/(R_M+h), -v_E tan L/(R_N+h))`` (rad/s)."""
    lat = _latitude(latitude)
    h = _height(height, lat)
    v_n, v_e, _ = triple_value("velocity", velocity)
    r_m, r_n = (r + h for r in radii_of_curvature(lat))
    return frozen([v_e / r_n, -v_n / r_m, -v_e * math.tan(lat) / r_n])


def dcm_body_to_ned(roll: float, pitch: float, heading: float) -> NDArray[np.float64]:
    """``C_b^n = R_z(heading) R_y(pitch) R_x(roll)`` for a forward-right-down body frame.

    Aerospace 3-2-1 Euler angles (Groves 2013, eq. 2.22): heading clockwise from North seen
    from above (right-handed about Down), pitch nose-up, roll right-wing-down.
    """
    return frozen(axis_rotation("z", heading) @ axis_rotation("y", pitch) @ axis_rotation("x", roll))


def ned15(
    latitude: float,
    height: float = 0.0,
    velocity: ArrayLike = (0.0, 0.0, 0.0),
    attitude: ArrayLike = (0.0, 0.0, 0.0),
    specific_force_body: ArrayLike | None = None,
    tau_gyro: ArrayLike = math.inf,
    tau_accel: ArrayLike = math.inf,
    measure: Sequence[str] = ("position",),
    gravity: float | None = None,
) -> LinearSystem:
    """Build the 15-state phi-angle NED error model (see the module docstring for the blocks).

    Parameters
    ----------
    latitude
        Geodetic latitude L in **radians**, ``|L| < pi/2``.
    height
        Height above the ellipsoid (m).
    velocity
        ``(v_N, v_E, v_D)`` (m/s); zero gives the stationary model.
    attitude
        ``(roll, pitch, heading)`` in radians (:func:`dcm_body_to_ned`).
    specific_force_body
        ``f^b`` (m/s^2); ``f^n = C f^b``.  ``None``: ``f^n = (0, 0, -g)``, the specific force at
        rest or in unaccelerated level flight (Coriolis and centripetal terms neglected).
    tau_gyro, tau_accel
        Gauss-Markov correlation times (s) of the biases, one number or one per axis;
        ``inf`` (default) gives random constants (zero blocks).
    measure
        Aiding measurements in output order, a selection from ``("position", "velocity")``:
        position ``H = [I 0 0 0 0]``, velocity ``H = [0 I 0 0 0]``.
    gravity
        Gravity magnitude (m/s^2); default :func:`normal_gravity` at ``(L, h)``.

    Returns
    -------
    LinearSystem
        States :data:`STATE_NAMES`.  ``B = G``, the white-noise input matrix, inputs
        ``[w_a (accelerometer noise, velocity random walk), w_g (gyro noise, angle random
        walk), w_bg, w_ba (bias driving noises)]``, each 3 body axes:
        ``G = [[0, 0, 0, 0], [C, 0, 0, 0], [0, -C, 0, 0], [0, 0, I, 0], [0, 0, 0, I]]``.
    """
    lat = _latitude(latitude)
    h = _height(height, lat)
    v = triple_value("velocity", velocity)
    roll, pitch, heading = triple_value("attitude", attitude)
    outputs = selection_value("measure", measure, _MEASURES, allow_empty=False)
    alpha_g = rates_from_taus("tau_gyro", tau_gyro, 3)
    alpha_a = rates_from_taus("tau_accel", tau_accel, 3)
    g = normal_gravity(lat, h) if gravity is None else positive_value("gravity", gravity)

    c_bn = dcm_body_to_ned(roll, pitch, heading)
    f_n = np.array([0.0, 0.0, -g]) if specific_force_body is None else c_bn @ triple_value(
        "specific_force_body", specific_force_body)
    r_mer, r_tra = radii_of_curvature(lat)
    r_m, r_n = r_mer + h, r_tra + h
    radius = math.sqrt(r_mer * r_tra) + h
    v_n, v_e, v_d = v
    sin_l, cos_l, tan_l = math.sin(lat), math.cos(lat), math.tan(lat)
    w_ie = earth_rate_ned(lat)
    w_en = transport_rate_ned(lat, h, v)
    w_v = np.array([[0.0, 1.0 / r_n, 0.0], [-1.0 / r_m, 0.0, 0.0], [0.0, -tan_l / r_n, 0.0]])
    w_r = np.array([
        [0.0, 0.0, v_e / r_n**2],
        [0.0, 0.0, -v_n / r_m**2],
        [-v_e / (r_m * r_n * cos_l**2), 0.0, -v_e * tan_l / r_n**2],
    ])
    omega_r = EARTH_RATE / r_m * np.array([[-sin_l, 0.0, 0.0], [0.0, 0.0, 0.0], [-cos_l, 0.0, 0.0]])
    v_x = skew(v)

    a = np.zeros((N_STATES, N_STATES))
    a[DR, DR] = [[-v_d / r_m, 0.0, v_n / r_m],
                 [v_e * tan_l / r_m, -v_d / r_n - v_n * tan_l / r_m, v_e / r_n],
                 [0.0, 0.0, 0.0]]
    a[DR, DV] = np.eye(3)
    a[DV, DR] = v_x @ (2.0 * omega_r + w_r) + np.diag([0.0, 0.0, 2.0 * g / radius])
    a[DV, DV] = v_x @ w_v - skew(2.0 * w_ie + w_en)
    a[DV, PHI] = skew(f_n)
    a[DV, BA] = c_bn
    a[PHI, DR] = omega_r + w_r
    a[PHI, DV] = w_v
    a[PHI, PHI] = -skew(w_ie + w_en)
    a[PHI, BG] = -c_bn
    a[BG, BG] = np.diag(alpha_g)
    a[BA, BA] = np.diag(alpha_a)

    b = np.zeros((N_STATES, 12))
    b[DV, 0:3] = c_bn
    b[PHI, 3:6] = -c_bn
    b[BG, 6:9] = np.eye(3)
    b[BA, 9:12] = np.eye(3)
    rows = {"position": DR, "velocity": DV}
    c = np.vstack([np.eye(N_STATES)[rows[kind]] for kind in outputs])
    out_names = [f"y_{STATE_NAMES[i]}" for kind in outputs for i in range(N_STATES)[rows[kind]]]
    noise = [f"{w}_{ax}" for w in ("w_a", "w_g", "w_bg", "w_ba") for ax in "xyz"]
    return LinearSystem(a, c, B=b, state_names=STATE_NAMES, output_names=out_names, input_names=noise)


def _latitude(latitude: float) -> float:
    lat = real_value("latitude", latitude)
    if not abs(lat) < math.pi / 2:
        raise ModelError(
            f"parameter latitude must be in radians with |latitude| < pi/2 (the model is "
            f"singular at the poles), found {latitude!r}"
        )
    return lat


def _height(height: float, lat: float) -> float:
    h = real_value("height", height)
    r_m, _ = radii_of_curvature(lat)
    if not h > -0.5 * r_m:
        raise ModelError(f"parameter height must be above -R_M/2 (m), found {height!r}")
    return h
