"""The lanes kernel's transcendental functions: the guidance's ``np.arctan2``, ``np.arctan``,
``np.hypot``, ``np.sin``, ``np.cos`` and ``np.mod`` as inline arithmetic instead of libm calls.

Why: a libm call cannot be packed into SIMD lanes, and costs 20-40 ns. The leader's law calls
three per RK4 stage (hypot, atan2, atan in the orbit hold) and six more per step (its phase
logic), about 400 ns a leader-step: measured, two thirds of the lanes kernel's time with one
leader in ten vehicles and three quarters with one in five (docs/benchmarks.md). These versions
are branch-free (selects, min/max), so the leaders' loop vectorises too.

The guidance source is not copied: :func:`lanes_compile` compiles the very functions of
``mission.guidance`` with ``np`` bound to :data:`LANE_NP`, numpy with these six replaced (as
``mission.guidance.rebind.scalar`` binds it to ``math`` for the agent). Accuracy: within a few
ulp of libm over the whole range the guidance uses (tests/sim/test_lane_math.py), which keeps
the lanes kernel within 1e-12 of the numpy reference, far inside its 1e-9 rad / 1e-6 m bound.
Elementwise on float64 scalars (numba) or arrays (numpy: the tests call them directly).
"""

import types

import numba
import numpy as np

from mission.guidance.rebind import rebound
from mission.sim import numba_engine as ne

_PIO2 = np.pi / 2
_PIO2_LO = 0.5 * float(np.sin(np.pi))  # pi/2 - fl(pi/2): fl(pi) = pi - sin(fl(pi)) to 1e-32
_PIO4 = np.pi / 4
_TWO_OVER_PI = 2.0 / np.pi
# Taylor coefficients: atan (odd, 1/(2k+1) with alternating sign), sin and cos.
_A = tuple((-1.0) ** k / (2 * k + 1) for k in range(1, 12))
_S = tuple((-1.0) ** k / float(np.prod(np.arange(1, 2 * k + 2, dtype=np.float64))) for k in range(1, 9))
_C = tuple((-1.0) ** k / float(np.prod(np.arange(1, 2 * k + 1, dtype=np.float64))) for k in range(1, 9))
_A3, _A5, _A7, _A9, _A11, _A13, _A15, _A17, _A19, _A21, _A23 = _A
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = _S
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16 = _C


def select(cond, a, b):
    """``a`` where ``cond``, else ``b`` (numpy: ``where``; numba: a scalar select, which packs,
    where numba's ``np.where`` of scalars would allocate an array per call)."""
    return np.where(cond, a, b)


@numba.njit(inline="always")
def _select_scalar(cond, a, b):
    return a if cond else b


def atan_unit(t):
    """``atan t`` for ``0 <= t <= 1``: two half-angle steps (``atan t = 2 atan(t / (1 +
    sqrt(1 + t^2)))``) bring ``t`` below tan(pi/16) = 0.199, where the odd Taylor series is
    below half an ulp after the t^23 term."""
    t = t / (1.0 + np.sqrt(1.0 + t * t))
    t = t / (1.0 + np.sqrt(1.0 + t * t))
    z = t * t
    p = _A13 + z * (_A15 + z * (_A17 + z * (_A19 + z * (_A21 + z * _A23))))
    p = _A3 + z * (_A5 + z * (_A7 + z * (_A9 + z * (_A11 + z * p))))
    return 4.0 * (t + t * z * p)


def arctan(x):
    """``atan x``: ``atan_unit`` of ``min(|x|, 1/|x|)``, reflected about pi/4 when ``|x| > 1``."""
    t = np.abs(x)
    a = atan_unit(np.minimum(t, 1.0 / t))
    a = select(t > 1.0, _PIO2 - a, a)
    return np.copysign(a, x)


def arctan2(y, x):
    """``atan2(y, x)`` with numpy's quadrants and signed zeros (``atan2(0, -0) = pi``)."""
    ax, ay = np.abs(x), np.abs(y)
    hi, lo = np.maximum(ax, ay), np.minimum(ax, ay)
    a = atan_unit(lo / select(hi > 0.0, hi, 1.0))
    a = select(ay > ax, _PIO2 - a, a)
    a = select(np.copysign(1.0, x) < 0.0, np.pi - a, a)
    return np.copysign(a, y)


def hypot(x, y):
    """``sqrt(x^2 + y^2)``: within an ulp of libm's for the metres and m/s the guidance has
    (it does not guard overflow beyond 1e154)."""
    return np.sqrt(x * x + y * y)


def _sincos(x):
    """``(cos x, sin x)``: ``x = k pi/2 + r`` (two-part pi/2, exact for |k| <= 2), Taylor on
    |r| <= pi/4, the quadrant put back with 0/1 arithmetic. Accurate for |x| up to ~1e5."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - k * _PIO2) - k * _PIO2_LO
    z = r * r
    s = r + r * z * (_S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (_S15 + z * _S17)))))))
    c = 1.0 + z * (_C2 + z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * _C16)))))))
    half = np.floor(0.5 * k)
    odd = k - 2.0 * half
    sigma = 1.0 - 2.0 * (half - 2.0 * np.floor(0.5 * half))
    return sigma * ((1.0 - odd) * c - odd * s), sigma * ((1.0 - odd) * s + odd * c)


def sin(x):
    return _sincos(x)[1]


def cos(x):
    return _sincos(x)[0]


def mod(a, b):
    """numpy's float ``mod`` (the sign of the divisor), exact where ``|a| < |b|`` (the guidance
    wraps angles in (-pi, pi] by 2 pi), ``a - b trunc(a/b)`` beyond."""
    r = a - b * np.trunc(a / b)
    return select((r != 0.0) & ((r < 0.0) != (b < 0.0)), r + b, r)


_OWN = {f.__name__: f for f in (arctan, arctan2, hypot, sin, cos, mod)}


def _jit(fn):
    """njit one of this module's functions (they call only numpy and each other)."""
    if fn not in ne._COMPILED:  # registered there: the kernels' cache is keyed by this file too
        helpers = {n: _jit(g) for n, g in _HELPERS.items() if n in fn.__code__.co_names}
        helpers["select"] = _select_scalar
        ne._COMPILED[fn] = numba.njit(inline="always")(rebound(fn, _jit, helpers))
    return ne._COMPILED[fn]


_HELPERS = {"atan_unit": atan_unit, "_sincos": _sincos}
LANE_NP = types.ModuleType("lane_np")  # numpy, with the six above compiled inline
LANE_NP.__dict__.update({k: v for k, v in np.__dict__.items() if not k.startswith("__")})
LANE_NP.__dict__.update({name: _jit(fn) for name, fn in _OWN.items()})
_LANES: dict = {}


def lanes_compile(fn):
    """``fn`` (a guidance function) compiled inline with ``np`` = :data:`LANE_NP`, its guidance
    helpers likewise (recursively)."""
    if fn not in _LANES:
        _LANES[fn] = numba.njit(inline="always")(rebound(fn, lanes_compile, {"np": LANE_NP}))
    return _LANES[fn]
