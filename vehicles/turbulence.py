"""Dryden turbulence (MIL-F-8785C, low altitude), horizontal gusts, seeded. Pure numpy, no I/O.

Used by the batch simulator (both engines) and the mock vehicle, so the same seed gives the
same gusts everywhere. Sources: MIL-F-8785C §3.7 (the Dryden forms), the low-altitude (< 1000
ft) scale lengths and intensities as JSBSim's FGWinds implements them:

    L_u = L_v = h / (0.177 + 0.000823 h)^1.2   (ft),
    sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,

W20 (wind at 20 ft) 15 / 30 / 45 kt for light / moderate / severe (JSBSim: 25 / 50 / 75 fps).
Heights are clamped to [10, 1000] ft: above 1000 ft the medium-altitude table would apply and
is not modelled (the stack flies at ~100 m).

Longitudinal gust: first-order, ``Phi_u ~ 1 / (1 + (L_u Omega)^2)``, autocorrelation
``e^(-xi/L_u)``. Lateral: second-order, ``H_v(s) ~ (1 + sqrt3 T s) / (1 + T s)^2`` with
``T = L_v / V``, autocorrelation ``e^(-xi/L)(1 - xi/(2L))``. Both are discretised *exactly* for
the update interval (state transition ``Phi = e^(A dt)``, noise covariance ``P - Phi P Phi^T``
from the stationary covariance ``P``), so the statistics do not depend on the step.
The gusts are along (``u``) and to the left of (``v``) the air heading, frozen field passed at
the airspeed ``V``; vertical gusts are not modelled (altitude is held by the autopilot).
"""

import math

import numpy as np

FT = 0.3048
W20_FPS = {"none": 0.0, "light": 25.0, "moderate": 50.0, "severe": 75.0}
GUST_DT_S = 0.05  # gusts are updated at 20 Hz: the spectrum above ~1 Hz carries ~nothing


def dryden_parameters(level: str, altitude_m: float) -> tuple[float, float]:
    """``(sigma, L)``: horizontal gust intensity (m/s, both axes) and scale length (m)."""
    h = min(max(altitude_m / FT, 10.0), 1000.0)
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * W20_FPS[level] * FT
    return sigma_w / base**0.4, h / base**1.2 * FT


def lateral_system(tau_s: float):
    """``(A, B, C)`` of the lateral Dryden filter ``(1 + sqrt3 tau s)/(1 + tau s)^2``, unit gain."""
    a = np.array([[0.0, 1.0], [-1.0 / tau_s**2, -2.0 / tau_s]])
    b = np.array([0.0, 1.0 / tau_s**2])
    c = np.array([1.0, math.sqrt(3.0) * tau_s])
    return a, b, c


def _stationary_covariance(a, b):
    """Solve ``A P + P A^T + B B^T = 0`` for the symmetric 2x2 ``P``."""
    (a11, a12), (a21, a22) = a
    # Unknowns p11, p12, p22.
    m = np.array([[2 * a11, 2 * a12, 0.0], [a21, a11 + a22, a12], [0.0, 2 * a21, 2 * a22]])
    rhs = -np.array([b[0] * b[0], b[0] * b[1], b[1] * b[1]])
    p11, p12, p22 = np.linalg.solve(m, rhs)
    return np.array([[p11, p12], [p12, p22]])


def gust_coefficients(sigma: float, scale_m: float, airspeed_mps: float, dt_s: float) -> np.ndarray:
    """The 12 numbers one gust update needs (see :func:`gust_step`), for one vehicle.

    ``[phi_u, q_u, f11, f12, f21, f22, l11, l21, l22, c1, c2, sigma]``: the longitudinal AR(1)
    pole and noise, the lateral transition ``Phi``, the Cholesky factor of its noise, and the
    output row scaled so the lateral gust has standard deviation ``sigma``. sigma 0: all zero.
    """
    if sigma <= 0.0:
        return np.zeros(12)
    tau = scale_m / airspeed_mps
    phi_u = math.exp(-dt_s / tau)
    a, b, c = lateral_system(tau)
    p = _stationary_covariance(a, b)
    gain = sigma / math.sqrt(c @ p @ c)
    e = math.exp(-dt_s / tau)
    phi = e * (np.eye(2) + dt_s * (a + np.eye(2) / tau))  # e^(A dt): a double pole at -1/tau
    q = p - phi @ p @ phi.T
    chol = np.linalg.cholesky(q + 1e-300 * np.eye(2))
    return np.array(
        [
            phi_u,
            sigma * math.sqrt(1.0 - phi_u * phi_u),
            phi[0, 0],
            phi[0, 1],
            phi[1, 0],
            phi[1, 1],
            chol[0, 0],
            chol[1, 0],
            chol[1, 1],
            gain * c[0],
            gain * c[1],
            sigma,
        ]
    )


def gust_initial(coef: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """A draw ``(u, z1, z2)`` from the stationary distribution, from three standard normals."""
    if coef[11] <= 0.0:
        return np.zeros(3)
    # The stationary covariance from Phi and Q = L L^T: P = Phi P Phi^T + Q, solved directly.
    phi = np.array([[coef[2], coef[3]], [coef[4], coef[5]]])
    chol = np.array([[coef[6], 0.0], [coef[7], coef[8]]])
    q = chol @ chol.T
    # vec(P) = (I - Phi (x) Phi)^-1 vec(Q)
    p = np.linalg.solve(np.eye(4) - np.kron(phi, phi), q.reshape(4)).reshape(2, 2)
    z = np.linalg.cholesky(0.5 * (p + p.T)) @ normals[1:3]
    return np.array([coef[11] * normals[0], z[0], z[1]])


def gust_step(u, z1, z2, n0, n1, n2, phi_u, q_u, f11, f12, f21, f22, l11, l21, l22):
    """One exact update of the gust state ``(u, z1, z2)`` with standard normals ``n0..n2``.

    Elementwise (numpy arrays or numba scalars), the one update both engines and the mock run.
    """
    u_next = phi_u * u + q_u * n0
    z1_next = f11 * z1 + f12 * z2 + l11 * n1
    z2_next = f21 * z1 + f22 * z2 + l21 * n1 + l22 * n2
    return u_next, z1_next, z2_next


def gust_output(u, z1, z2, c1, c2):
    """``(u_g, v_g)``: gusts (m/s) along and to the left of the air heading."""
    return u, c1 * z1 + c2 * z2


def vehicle_rng(seed: int, vehicle_id: int) -> np.random.Generator:
    """The gust noise stream of one vehicle: a function of the scenario seed and its id only."""
    return np.random.default_rng([int(seed), int(vehicle_id)])


class DrydenGust:
    """One aircraft's gusts, stepped at GUST_DT_S (the mock vehicle; the engines use arrays)."""

    def __init__(self, level: str, altitude_m: float, airspeed_mps: float, seed: int, vehicle_id: int):
        sigma, scale = dryden_parameters(level, altitude_m)
        self.coef = gust_coefficients(sigma, scale, airspeed_mps, GUST_DT_S)
        self.rng = vehicle_rng(seed, vehicle_id)
        self.state = gust_initial(self.coef, self.rng.standard_normal(3))

    def step(self) -> tuple[float, float]:
        """Advance by GUST_DT_S; return ``(u_g, v_g)`` m/s along / left of the air heading."""
        if self.coef[11] > 0.0:
            n = self.rng.standard_normal(3)
            self.state = np.array(gust_step(*self.state, *n, *self.coef[:9]))
        u, z1, z2 = self.state  # named: mypy cannot count a star-unpacked array's items
        ug, vg = gust_output(u, z1, z2, self.coef[9], self.coef[10])
        return float(ug), float(vg)
