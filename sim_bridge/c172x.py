"""Facts about the c172x airframe (from ``aircraft/c172x/c172x.xml`` in the jsbsim wheel) that
the loops need, and the pure maps built on them. Radians, normalised surface commands."""

# Usable true-airspeed band for our loops: clean stall ~25 m/s, ~28 m/s in a 35° bank.
TAS_RANGE_MPS = (28.0, 55.0)

# Elevator channel: fcs/pitch-trim-sum (elevator-cmd + pitch-trim, clipped to ±1) is scaled to
# -28..+23 deg, then an actuator with a 0.05 rad hysteresis band and a 0.002 rad bias.
ELEVATOR_DEG_RANGE = (-28.0, 23.0)
ELEVATOR_HYSTERESIS_RAD = 0.05
ELEVATOR_BIAS_RAD = 0.002
_DEG = 0.01745  # the file's own degrees-to-radians gain


def elevator_rad_from_norm(norm: float) -> float:
    """The aerosurface_scale of the c172x elevator: [-1, 1] -> rad (piecewise linear about 0)."""
    lo, hi = ELEVATOR_DEG_RANGE
    return norm * (hi if norm >= 0.0 else -lo) * _DEG


def elevator_norm_from_rad(rad: float) -> float:
    """Inverse of :func:`elevator_rad_from_norm`, clipped to [-1, 1]."""
    lo, hi = ELEVATOR_DEG_RANGE
    norm = rad / ((hi if rad >= 0.0 else -lo) * _DEG)
    return -1.0 if norm < -1.0 else 1.0 if norm > 1.0 else norm  # not min/max: per-tick cost


def backlash_inverse(desired: float, actual: float, width: float, tol: float = 1e-6) -> float:
    """Input that drives a JSBSim hysteresis element of band ``width`` to ``desired``.

    JSBSim's hysteresis output follows its input only once the input is ``width/2`` past it;
    an integrating pitch loop then limit-cycles through the 3° dead band (seen on the c172x as a
    ~5 s pitch oscillation that shows up as ±10 % turn-rate ripple in a bank). Leading the
    command by half the band in the direction of travel removes the dead band.
    """
    if desired > actual + tol:
        return desired + 0.5 * width
    if desired < actual - tol:
        return desired - 0.5 * width
    return desired


def elevator_command(elevator_norm: float, pitch_trim_norm: float, elevator_pos_rad: float) -> float:
    """The ``fcs/elevator-cmd-norm`` that puts the surface where ``elevator_norm`` (on top of
    the trimmer's ``pitch_trim_norm``) asks, compensating the actuator hysteresis."""
    total = elevator_norm + pitch_trim_norm
    want = elevator_rad_from_norm(-1.0 if total < -1.0 else 1.0 if total > 1.0 else total)
    actual = elevator_pos_rad - ELEVATOR_BIAS_RAD
    lead = backlash_inverse(want, actual, ELEVATOR_HYSTERESIS_RAD)
    return elevator_norm_from_rad(lead) - pitch_trim_norm


# Aileron channel: fcs/roll-trim-sum (aileron-cmd + roll-trim, clipped to ±1) is scaled to
# -20..+15 deg for the left surface (the right one gets its negative), then each actuator has a
# 0.005 rad hysteresis band. Small, but in a steady turn the bank loop's aileron sits inside it
# and limit-cycles: a 0.3° bank ripple with a ~6 s period, ±1% of turn rate.
AILERON_DEG_RANGE = (-20.0, 15.0)
AILERON_HYSTERESIS_RAD = 0.005


def aileron_command(aileron_norm: float, left_aileron_pos_rad: float) -> float:
    """The ``fcs/aileron-cmd-norm`` that puts the left aileron (and so, mirrored, the right one)
    where ``aileron_norm`` asks, compensating the actuators' hysteresis (roll trim is 0: the
    trimmer uses the aileron command itself)."""
    lo, hi = AILERON_DEG_RANGE
    n = -1.0 if aileron_norm < -1.0 else 1.0 if aileron_norm > 1.0 else aileron_norm
    want = n * (hi if n >= 0.0 else -lo) * _DEG
    lead = backlash_inverse(want, left_aileron_pos_rad, AILERON_HYSTERESIS_RAD)
    out = lead / ((hi if lead >= 0.0 else -lo) * _DEG)
    return -1.0 if out < -1.0 else 1.0 if out > 1.0 else out
