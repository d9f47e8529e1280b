"""The telemetry the ``px4`` profile streams: the shared list with PX4's wind message in place of
ArduPilot's (``docs/reference/px4.md``).

PX4 has no WIND (168, an ArduPilot dialect message); its wind estimate goes out as WIND_COV
(231), ``src/modules/mavlink/streams/WIND_COV.hpp`` (``MavlinkStreamWindCov::send``), at 0.5 Hz
in the Normal link mode a ground station's port runs (``src/modules/mavlink/mavlink_main.cpp``
``Mavlink::configure_streams_to_default``, MAVLINK_MODE_NORMAL; 10 Hz in Onboard mode).
"""

from vehicles.endpoint import telemetry
from vehicles.mavlink_profile import DEFAULT_STREAM_HZ
from vehicles.mavlink_profile import mavlink as M

WIND_COV_HZ = 0.5  # mavlink_main.cpp, MAVLINK_MODE_NORMAL: configure_stream_local("WIND_COV", 0.5f)


def wind_cov(snap: telemetry.Snapshot):
    """WIND_COV as WIND_COV.hpp fills it from ``vehicle_wind``: ``wind_x``/``wind_y`` the wind's
    north/east velocity (where it blows TO), ``wind_z`` 0, ``var_horiz`` the north + east
    variances (0 here: the estimate is the wind triangle, with no covariance of its own),
    ``var_vert`` 0, ``wind_alt`` the AMSL altitude, both accuracies 0."""
    wind_n, wind_e = telemetry.wind_ne_mps(snap.state)
    return M.MAVLink_wind_cov_message(int(snap.sim_s * 1e6), wind_n, wind_e, 0.0, 0.0, 0.0, snap.state.alt_m, 0.0, 0.0)


STREAM_HZ: dict[int, float] = {
    **{m: hz for m, hz in DEFAULT_STREAM_HZ.items() if m != M.MAVLINK_MSG_ID_WIND},
    M.MAVLINK_MSG_ID_WIND_COV: WIND_COV_HZ,
}
ENCODERS = {
    **{m: enc for m, enc in telemetry.ENCODERS.items() if m != M.MAVLINK_MSG_ID_WIND},
    M.MAVLINK_MSG_ID_WIND_COV: wind_cov,
}
