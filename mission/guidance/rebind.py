"""The guidance functions, rebound: the same code objects run in another setting.

The guidance is written once, in numpy (``mission.guidance``, ``vehicles.limits``). Two consumers
need it in another form without a second copy of any formula:

- the numba kernel compiles it (:mod:`mission.sim.numba_engine`, through :func:`rebound`);
- the live agent runs it on one aircraft's plain floats (:func:`scalar`): the same code with
  ``np`` bound to :data:`SCALAR_NP`, a stand-in built on :mod:`math`. A numpy ufunc on a Python
  float costs 0.3-2 us even with warm caches; on a busy machine an agent's tick runs with cold
  ones, and the follower's demand (a dozen ufuncs) took ~55-65 us of it, against ~30 us for the
  same arithmetic in plain floats.

The stand-in gives what numpy gives for scalars, non-finite values included (NaN propagates
through ``maximum``/``minimum``; ``cos(inf)`` is NaN, not an error). ``math`` and numpy may
round a transcendental function (and ``hypot``) differently in the last place; a property test
holds every scalar clone to its numpy original within a few ulps.
"""

from __future__ import annotations

import math
import types

GUIDANCE_MODULES = ("mission.guidance.", "vehicles.limits")  # whose helpers are rebound too
_NAN = math.nan


def rebound(fn, helper, env_extra: dict | None = None):
    """A function with ``fn``'s code object whose globals have every guidance helper it calls
    replaced by ``helper(that helper)`` (recursively: the caller's ``helper`` usually rebinds
    again), and the names in ``env_extra`` replaced by their values."""
    env = dict(fn.__globals__)
    env.update(env_extra or {})
    for name in fn.__code__.co_names:
        dep = env.get(name)
        if isinstance(dep, types.FunctionType) and dep.__module__.startswith(GUIDANCE_MODULES):
            env[name] = helper(dep)
    return types.FunctionType(fn.__code__, env, fn.__name__, fn.__defaults__, fn.__closure__)


# -- numpy for one float -------------------------------------------------------------------------


def _maximum(a, b):
    return a if a > b or a != a else b  # as numpy: NaN wins, and a tie (0.0 vs -0.0) gives b


def _minimum(a, b):
    return a if a < b or a != a else b


def _floor(x):
    if not math.isfinite(x):
        return x  # numpy keeps inf and NaN (math raises)
    r = float(math.floor(x))
    return r if r != 0.0 else math.copysign(0.0, x)  # floor(-0.0) is -0.0


def _finite_only(f):
    def g(x):
        try:
            return f(x)
        except ValueError:  # math refuses inf where numpy gives NaN
            return _NAN

    g.__name__ = f.__name__
    return g


def _sqrt(x):
    return math.sqrt(x) if x >= 0.0 else _NAN  # NaN for a negative (numpy), and NaN stays NaN


def _sign(x):
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0 if x == 0.0 else x


def _mod(a, b):
    return a % b if b != 0.0 else _NAN  # Python's float % is numpy's mod (sign of the divisor)


class _ScalarNumpy:
    """The part of numpy the guidance uses, for Python floats."""

    pi = math.pi
    inf = math.inf
    nan = math.nan
    abs = staticmethod(abs)
    sqrt = staticmethod(_sqrt)
    maximum = staticmethod(_maximum)
    minimum = staticmethod(_minimum)
    floor = staticmethod(_floor)
    sign = staticmethod(_sign)
    mod = staticmethod(_mod)
    copysign = staticmethod(math.copysign)
    hypot = staticmethod(math.hypot)
    arctan = staticmethod(math.atan)
    arctan2 = staticmethod(math.atan2)
    cos = staticmethod(_finite_only(math.cos))
    sin = staticmethod(_finite_only(math.sin))
    tan = staticmethod(_finite_only(math.tan))
    isfinite = staticmethod(math.isfinite)
    radians = staticmethod(math.radians)
    degrees = staticmethod(math.degrees)

    @staticmethod
    def logical_and(a, b):
        return bool(a) and bool(b)

    @staticmethod
    def logical_or(a, b):
        return bool(a) or bool(b)

    @staticmethod
    def where(cond, a, b):
        return a if cond else b

    def __getattr__(self, name):
        raise AttributeError(f"numpy.{name} has no scalar stand-in (mission.guidance.rebind): add one")


SCALAR_NP = _ScalarNumpy()
_SCALAR: dict = {}


def scalar(fn):
    """``fn`` (a guidance function) for plain floats: its own code, ``np`` = :data:`SCALAR_NP`."""
    if fn not in _SCALAR:
        _SCALAR[fn] = rebound(fn, scalar, {"np": SCALAR_NP})
    return _SCALAR[fn]
