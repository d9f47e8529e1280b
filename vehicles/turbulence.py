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
the airspeed ``V``; vertical gusts are not modelled here (altitude is held by the autopilot);
the JSBSim backend makes one from :class:`DrydenGust` on a channel of its own (sim_bridge.gusts).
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
    """A draw ``(u, z1, z2)`` from the stationary distribution, from three standard normals.

    ``coef`` (12,) or (N, 12) and ``normals`` (3,) or (N, 3) alike: one vehicle or a batch (the
    batch in one stacked solve, not a Python loop). Rows without turbulence give zeros.
    """
    coef, normals = np.asarray(coef, dtype=np.float64), np.asarray(normals, dtype=np.float64)
    if coef.ndim == 1:
        return gust_initial(coef[None, :], normals[None, :])[0]
    on = coef[:, 11] > 0.0
    # The stationary covariance from Phi and Q = L L^T: P = Phi P Phi^T + Q, solved directly as
    # vec(P) = (I - Phi (x) Phi)^-1 vec(Q).
    phi = coef[:, 2:6].reshape(-1, 2, 2)
    chol = np.zeros((coef.shape[0], 2, 2))
    chol[:, 0, 0], chol[:, 1, 0], chol[:, 1, 1] = coef[:, 6], coef[:, 7], coef[:, 8]
    q = chol @ chol.transpose(0, 2, 1)
    kron = (phi[:, :, None, :, None] * phi[:, None, :, None, :]).reshape(-1, 4, 4)
    p = np.linalg.solve(np.eye(4) - kron, q.reshape(-1, 4, 1)).reshape(-1, 2, 2)
    p = np.where(on[:, None, None], 0.5 * (p + p.transpose(0, 2, 1)), np.eye(2))
    z = (np.linalg.cholesky(p) @ normals[:, 1:3, None])[:, :, 0]
    out = np.stack([coef[:, 11] * normals[:, 0], z[:, 0], z[:, 1]], axis=1)
    return np.where(on[:, None], out, 0.0)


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


# -- the gust noise: counter-based standard normals ------------------------------------------
# One stream per (scenario seed, vehicle id): SplitMix64 (Steele, Lea & Flood 2014; the
# generator of java.util.SplittableRandom) evaluated at counter values, not stepped, so the
# normals of gust update k are a pure function of (seed, id, k). The batch kernels make them in
# their inner loop (no host draws, the same numbers for any tile size or thread count), the
# numpy reference makes them on uint64 arrays, the mock vehicle on one-element arrays: this very
# source for all. Box-Muller turns two 53-bit uniforms into two normals; its log and sin/cos are
# the polynomials below (a few ulp of libm's, tests/sim/test_turbulence.py), written as plain
# arithmetic so numba packs them four to a register. Elementwise; numpy callers pass >= 1-d
# uint64 arrays (array integer arithmetic wraps modulo 2^64 silently, as the hash needs).
_GAMMA = np.uint64(0x9E3779B97F4A7C15)  # SplitMix64's increment, 2^64 / golden ratio
_MIX1, _MIX2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_S11, _S27, _S30, _S31, _S52 = (np.uint64(k) for k in (11, 27, 30, 31, 52))
_ONE, _FOUR = np.uint64(1), np.uint64(4)
_TWO_M53 = 2.0**-53
_MANTISSA = np.uint64(0x000FFFFFFFFFFFFF)
_SQRT_HALF_BITS = np.uint64(0x3FE6A09E667F3BCD)  # the bits of sqrt(1/2)
_LOG_SHIFT = np.uint64(0x3FF0000000000000 - 0x3FE6A09E667F3BCD)
_LN2 = 0.6931471805599453
_TWO_PI = 6.283185307179586


def as_bits(x):
    """The IEEE-754 bits of float64 ``x`` as uint64 (numba: a bitcast, mission.sim.gust_noise)."""
    return np.asarray(x, dtype=np.float64).view(np.uint64)


def from_bits(b):
    """The float64 whose bits are uint64 ``b``."""
    return np.asarray(b, dtype=np.uint64).view(np.float64)


def mix64(z):
    """SplitMix64's output function: a bijection of uint64 that scatters every input bit."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


def stream_keys(seed, vehicle_id, channel: int = 0) -> np.ndarray:
    """The noise key (uint64, shape of the inputs, at least 1-d) of each (scenario seed, vehicle id).

    ``channel`` 0 is the horizontal gusts' stream, the one every engine and the mock fly. Another
    channel (the JSBSim backend's vertical gust) hashes its number into that key the way the id is
    hashed into the seed's, so its normals are a stream of their own from the same generator and
    channel 0 is left as it was."""
    if channel < 0:
        raise ValueError(f"gust noise channel must be >= 0, got {channel}")
    s = np.atleast_1d(np.asarray(seed, dtype=np.int64)).astype(np.uint64)
    i = np.atleast_1d(np.asarray(vehicle_id, dtype=np.int64)).astype(np.uint64)
    key = mix64(mix64(s + _GAMMA) ^ i)
    return key if channel == 0 else mix64(key ^ np.uint64(channel))


# Series coefficients (exact reciprocals, so no table to get wrong): 1/(2k+1) for the log,
# (-1)^k/(2k+1)! and (-1)^k/(2k)! for sin and cos.
_L3, _L5, _L7, _L9, _L11, _L13, _L15, _L17, _L19, _L21 = (1.0 / d for d in range(3, 22, 2))
_SIN = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(1, 9))  # a^3 .. a^17
_COS = tuple((-1.0) ** k / math.factorial(2 * k) for k in range(1, 9))  # a^2 .. a^16
_S3, _S5, _S7, _S9, _S11F, _S13, _S15, _S17 = _SIN
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16 = _COS


def log_positive(x):
    """``ln x`` for a positive normal float64, no libm: ``x = 2^k f`` with ``f`` in
    [sqrt(1/2), sqrt(2)) by integer arithmetic on the bits, then ``ln f = 2 atanh(s)``,
    ``s = (f - 1)/(f + 1)``, whose odd series is below half an ulp after the s^21 term."""
    b = as_bits(x) + _LOG_SHIFT
    k = (b >> _S52) * 1.0 - 1023.0
    f = from_bits((b & _MANTISSA) + _SQRT_HALF_BITS)
    s = (f - 1.0) / (f + 1.0)
    z = s * s
    p = _L3 + z * (
        _L5 + z * (_L7 + z * (_L9 + z * (_L11 + z * (_L13 + z * (_L15 + z * (_L17 + z * (_L19 + z * _L21)))))))
    )
    return 2.0 * s + 2.0 * s * z * p + k * _LN2


def sincos_turns(u):
    """``(cos 2 pi u, sin 2 pi u)`` for ``u`` in [0, 1), no libm: the quadrant ``q`` is taken
    exactly from ``u`` (``u - q/4`` is exact), the rest is Taylor on [-pi/4, pi/4] to degree
    17/16 (the first term left out is below 1e-19), and the quadrant is put back with 0/1
    arithmetic (no branch)."""
    q = np.floor(4.0 * u + 0.5)
    a = _TWO_PI * (u - 0.25 * q)
    z = a * a
    sp = _S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11F + z * (_S13 + z * (_S15 + z * _S17))))))
    cp = _C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * _C16)))))
    sin = a + a * z * sp
    cos = 1.0 + z * (_C2 + z * cp)
    half = np.floor(0.5 * q)
    odd = q - 2.0 * half  # q mod 2
    sigma = 1.0 - 2.0 * (half - 2.0 * np.floor(0.5 * half))  # -1 in quadrants 2 and 3
    return sigma * ((1.0 - odd) * cos - odd * sin), sigma * ((1.0 - odd) * sin + odd * cos)


def _uniforms(key, counter, j):
    """Uniform ``(0, 1]`` and ``[0, 1)`` from SplitMix64 outputs 4 counter + j + 1 and + 2."""
    n = counter * _FOUR + j
    h0 = mix64(key + (n + _ONE) * _GAMMA)
    h1 = mix64(key + (n + _ONE + _ONE) * _GAMMA)
    return ((h0 >> _S11) + _ONE) * _TWO_M53, (h1 >> _S11) * _TWO_M53


def gust_normals(key, counter):
    """Three standard normals ``(n0, n1, n2)`` for gust update ``counter`` (uint64; 0 is the
    initial state) of the stream ``key`` (:func:`stream_keys`): two Box-Muller pairs, the
    fourth normal unused."""
    u1, u2 = _uniforms(key, counter, np.uint64(0))
    u3, u4 = _uniforms(key, counter, np.uint64(2))
    r1 = np.sqrt(-2.0 * log_positive(u1))
    c1, s1 = sincos_turns(u2)
    c2, _ = sincos_turns(u4)
    return r1 * c1, r1 * s1, np.sqrt(-2.0 * log_positive(u3)) * c2


class DrydenGust:
    """One aircraft's gusts, stepped at GUST_DT_S (the mock vehicle; the engines use arrays).

    The noise is :func:`gust_normals` of the batch engines at the same counters (0 the initial
    state, k the k-th update), so a scenario's vehicle meets the same gust sequence here as in
    ``mission sim``. ``channel`` and ``parameters`` (``(sigma, L)``, default
    :func:`dryden_parameters`) make another gust of the same form on its own noise stream (the
    JSBSim backend's vertical gust is the lateral form with ``sigma_w``, ``L_w``)."""

    BLOCK = 256  # updates whose normals are made in one array call (~1 us each, not ~100)

    def __init__(
        self,
        level: str,
        altitude_m: float,
        airspeed_mps: float,
        seed: int,
        vehicle_id: int,
        *,
        channel: int = 0,
        parameters: tuple[float, float] | None = None,
    ):
        sigma, scale = dryden_parameters(level, altitude_m) if parameters is None else parameters
        self.coef = gust_coefficients(sigma, scale, airspeed_mps, GUST_DT_S)
        self.key = stream_keys(seed, vehicle_id, channel)
        self.updates = 0
        self._block = np.zeros((0, 3))
        self._first = 0  # the update number of the block's first row
        self.state = gust_initial(self.coef, self._normals())

    def _normals(self) -> np.ndarray:
        """The three normals of update ``self.updates`` (the counter, as in the batch engines)."""
        k = self.updates - self._first
        if not 0 <= k < self._block.shape[0]:
            self._first, k = self.updates, 0
            counters = np.arange(self.updates, self.updates + self.BLOCK, dtype=np.uint64)
            self._block = np.stack(gust_normals(np.repeat(self.key, self.BLOCK), counters), axis=1)
        return self._block[k]

    def step(self) -> tuple[float, float]:
        """Advance by GUST_DT_S; return ``(u_g, v_g)`` m/s along / left of the air heading."""
        if self.coef[11] > 0.0:
            self.updates += 1
            self.state = np.array(gust_step(*self.state, *self._normals(), *self.coef[:9]))
        u, z1, z2 = self.state  # named: mypy cannot count a star-unpacked array's items
        ug, vg = gust_output(u, z1, z2, self.coef[9], self.coef[10])
        return float(ug), float(vg)
