"""The plain-float faces of vehicles.limits give what the numpy functions give, bit for bit."""

import math

from hypothesis import given
from hypothesis import strategies as st

from vehicles.limits import wrap, wrap_scalar

angles = st.floats(-1e4, 1e4, allow_nan=False) | st.sampled_from([-math.pi, math.pi, 0.0, 2 * math.pi, -3 * math.pi])


@given(angles)
def test_wrap_scalar_equals_wrap(a):
    w = wrap_scalar(a)
    assert type(w) is float
    assert w == float(wrap(a))
    assert -math.pi <= w < math.pi or math.isclose(w, math.pi)
