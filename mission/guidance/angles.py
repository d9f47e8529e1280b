"""Angle helpers. Radians; elementwise; numba-compilable."""

import numpy as np

TWO_PI = 2.0 * np.pi


def wrap(angle_rad):
    """Wrap to [-pi, pi). Elementwise, any shape."""
    return angle_rad - TWO_PI * np.floor((angle_rad + np.pi) / TWO_PI)


def los_bearing(x_from, y_from, x_to, y_to):
    """Line-of-sight bearing (rad, CCW from east, ENU) from one point to another."""
    return np.arctan2(y_to - y_from, x_to - x_from)
