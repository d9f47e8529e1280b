"""The gust noise in the kernels: :func:`vehicles.turbulence.gust_normals` compiled by numba.

The generator is written once, as elementwise numpy (``vehicles/turbulence.py``: SplitMix64 at
counter values, Box-Muller with polynomial log and sin/cos). Its only numpy-specific steps are
the two bit reinterpretations of a float64 (``as_bits``/``from_bits``, an array ``view`` in
numpy); here they are LLVM bitcasts, which cost nothing and keep the loop packed. Everything
else is the same source, so the kernels' normals are the reference's to the last bit (integer
arithmetic is exact; the float steps may differ by an FMA's rounding where a kernel contracts).
"""

import types

import numba
from numba.core import types as nt
from numba.extending import intrinsic

from mission.guidance.rebind import rebound
from mission.sim import numba_engine as ne
from vehicles import turbulence


@intrinsic
def _as_bits(typingctx, x):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(signature.return_type))

    return nt.uint64(nt.float64), codegen


@intrinsic
def _from_bits(typingctx, b):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(signature.return_type))

    return nt.float64(nt.uint64), codegen


_BITCASTS = {"as_bits": _as_bits, "from_bits": _from_bits}


def compile_turbulence(fn):
    """njit ``fn`` (a function of vehicles.turbulence) with its helpers compiled the same way and
    the bit reinterpretations as bitcasts. Registered with the kernels' compiled guidance, so
    their on-disk cache is keyed by turbulence.py's source too."""
    if fn not in ne._COMPILED:
        extra = {}
        for name in fn.__code__.co_names:
            dep = fn.__globals__.get(name)
            if name in _BITCASTS:
                extra[name] = _BITCASTS[name]
            elif isinstance(dep, types.FunctionType) and dep.__module__ == turbulence.__name__:
                extra[name] = compile_turbulence(dep)
        ne._COMPILED[fn] = numba.njit(inline="always")(rebound(fn, ne._compile, extra))
    return ne._COMPILED[fn]


gust_normals = compile_turbulence(turbulence.gust_normals)
# The bitcasts above are inlined into the kernels too: key their on-disk cache by this file as well
# (the stamp covers the source file of every function in that table).
ne._COMPILED.setdefault(compile_turbulence, gust_normals)
