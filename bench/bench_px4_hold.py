"""The agent's PX4 speed and height hold (mission/link/px4_hold.py) on the JSBSim backend, in one
process: how far the airspeed strays and the height sinks in turbulence.

Not a test. The loop is the one the stack runs, without its sockets: every 0.1 s the hold turns
the c172x's height (above the start) and true airspeed into pitch and thrust, and they are flown
as the PX4 vehicle flies an OFFBOARD attitude setpoint (vehicles/px4/endpoint.py
``_fly_attitude`` and vehicles/endpoint/navigation.py): the pitch, clamped to FW_P_LIM_* and
less the sink of a thrust deficit (``offboard.ThrustModel``), as an altitude target
PITCH_HOLD_S ahead; the thrust as the airspeed of PX4's FW_THR_TRIM / FW_AIRSPD_* map. The bank
is held fixed. Figures over the last ``--settle``.. seconds: airspeed min/max, height error
min/max and RMS.

    python bench/bench_px4_hold.py [--turbulence light] [--seconds 240] [--bank 20] [--seeds 1 2 3]
"""

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from mission.link.px4_hold import HoldLimits, SpeedHeightHold  # noqa: E402
from sim_bridge import c172x  # noqa: E402
from sim_bridge.backend import JSBSimBackend  # noqa: E402
from vehicles.backend import InitialState  # noqa: E402
from vehicles.endpoint.navigation import PITCH_HOLD_S  # noqa: E402
from vehicles.px4 import facts  # noqa: E402
from vehicles.px4.offboard import ThrustModel  # noqa: E402

ORIGIN_ALT_M, HEIGHT_M, SPEED_MPS, TICK_S = 488.0, 100.0, 30.0, 0.1


def fly_hold(turbulence: str, seconds: float, bank_deg: float, seed: int, settle_s: float) -> dict:
    v_min, v_max = c172x.TAS_RANGE_MPS
    d = facts.DEFAULTS
    lim = HoldLimits(
        d["FW_P_LIM_MIN"],
        d["FW_P_LIM_MAX"],
        d["FW_THR_MIN"],
        d["FW_THR_TRIM"],
        d["FW_THR_MAX"],
        v_min,
        SPEED_MPS,
        v_max,
    )
    model = ThrustModel(d["FW_THR_TRIM"], v_min, SPEED_MPS, v_max, d[facts.THRUST_SINK_PARAM])
    b = JSBSimBackend(
        InitialState(
            lat_deg=47.397742, lon_deg=8.545594, alt_m=ORIGIN_ALT_M + HEIGHT_M, origin_alt_m=ORIGIN_ALT_M,
            yaw_rad=0.0, airspeed_mps=SPEED_MPS, bank_left_limit_rad=math.radians(35.0),
            bank_right_limit_rad=math.radians(35.0), turbulence=turbulence, turbulence_seed=seed, vehicle_id=2,
        )
    )  # fmt: skip
    hold = SpeedHeightHold(limits=lim, speed_mps=SPEED_MPS, height_m=HEIGHT_M)
    b.command_bank(math.radians(bank_deg))
    lo, hi = math.radians(lim.pitch_min_deg), math.radians(lim.pitch_max_deg)
    t, rows = 0.0, []
    while t < seconds:
        s = b.state()
        height = s.alt_m - ORIGIN_ALT_M
        pitch, thrust = hold.step(t, height, s.airspeed_mps)
        flown = model.flown_pitch(max(lo, min(hi, pitch)), thrust, s.airspeed_mps)
        b.command_altitude(s.alt_m + s.airspeed_mps * math.sin(flown) * PITCH_HOLD_S)
        b.command_airspeed(model.airspeed(thrust))
        if t >= settle_s:
            rows.append((s.airspeed_mps, height - HEIGHT_M, thrust))
        b.step(TICK_S)
        t += TICK_S
    a = np.array(rows)
    return {
        "seed": seed,
        "airspeed_min": round(float(a[:, 0].min()), 2),
        "airspeed_max": round(float(a[:, 0].max()), 2),
        "height_err_min": round(float(a[:, 1].min()), 2),
        "height_err_max": round(float(a[:, 1].max()), 2),
        "height_err_rms": round(float(np.sqrt(np.mean(a[:, 1] ** 2))), 2),
        "thrust_min": round(float(a[:, 2].min()), 3),
        "thrust_max": round(float(a[:, 2].max()), 3),
    }


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--turbulence", default="light", choices=["none", "light", "moderate", "severe"])
    p.add_argument("--seconds", type=float, default=240.0)
    p.add_argument("--settle", type=float, default=30.0, help="figures from this time on (s)")
    p.add_argument("--bank", type=float, default=20.0, help="held bank (deg)")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    a = p.parse_args(argv)
    for seed in a.seeds:
        print(json.dumps(fly_hold(a.turbulence, a.seconds, a.bank, seed, a.settle)), flush=True)


if __name__ == "__main__":
    main()
