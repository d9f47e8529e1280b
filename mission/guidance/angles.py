"""Angle helpers. Radians; elementwise; numba-compilable."""

import numpy as np

from vehicles.limits import TWO_PI, wrap  # noqa: F401  (re-exported: the one home of the wrap)


def los_bearing(x_from, y_from, x_to, y_to):
    """Line-of-sight bearing (rad, CCW from east, ENU) from one point to another."""
    return np.arctan2(y_to - y_from, x_to - x_from)
