"""The swarm and report summaries in wind: the batch simulator's wind keys and rule, computed from
flight-log traces (mission/report/wind.py), on tracks whose answer is known."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v10 import ardupilotmega as M1

from mission.cli._common import result_line
from mission.plan import build_plan
from mission.report.autopilot_wind import estimated_wind, wind_samples
from mission.report.summary import Track, swarm_summary
from mission.report.wind import WindTrace, ground_speed, settle_window, wind_judgement, winding
from mission.scenario import load_scenario
from tests.conftest import CONFIG
from vehicles.mavlink_io import new_codec, signing_key
from vehicles.mavlink_profile import mavlink as M
from vehicles.tlog import TlogWriter, VehicleClock

R, RATE = 300.0, 25.0 / 300.0  # a 300 m orbit at 25 m/s, counter-clockwise


def circle(duration=600.0, rate=RATE, radius=R, wobble=0.0, hz=20.0) -> WindTrace:
    """A ground circle flown at ``rate``, its distance swinging by ``wobble`` x radius once a lap."""
    t = np.arange(0.0, duration, 1.0 / hz)
    ang = rate * t
    d = radius * (1.0 + wobble * np.sin(ang))
    n = t.size
    return WindTrace(t, d * np.cos(ang), d * np.sin(ang), np.full(n, rate), 25.0 + 5.0 * np.sin(ang), np.full(n, 0.3))


def test_the_window_is_the_simulators_two_laps_or_the_last_tenth():
    lap = 2 * math.pi / RATE
    assert settle_window(RATE, 600.0) == pytest.approx((600.0 - 2 * lap, lap))
    assert settle_window(RATE, 10_000.0) == pytest.approx((9000.0, lap))  # 10% is longer than two laps
    assert settle_window(RATE, 50.0) == pytest.approx((0.0, 50.0))  # shorter than a lap: all of it


def test_a_steady_ground_circle_converges_and_reports_its_airspeed_and_bank():
    j = wind_judgement(circle(), (0.0, 0.0), R, RATE, 600.0, band=0.01)
    assert j["converged"] and j["encircles"]
    assert j["ground_distance_min"] == pytest.approx(R) and j["ground_distance_max"] == pytest.approx(R)
    assert j["ground_distance_rms_error"] == pytest.approx(0.0, abs=1e-9)
    assert j["airspeed_min"] == pytest.approx(20.0, abs=0.01) and j["airspeed_max"] == pytest.approx(30.0, abs=0.01)
    assert j["bank_peak_deg"] == pytest.approx(math.degrees(0.3))


def test_lap_means_judge_a_once_a_lap_swing_but_a_drift_fails_the_band():
    # A swing of +-8% once a lap averages out over the lap: in the 1% band, its extremes reported.
    swing = wind_judgement(circle(wobble=0.08), (0.0, 0.0), R, RATE, 600.0, band=0.01)
    assert swing["converged"]
    assert swing["ground_distance_min"] == pytest.approx(0.92 * R, rel=1e-3)
    assert swing["ground_distance_max"] == pytest.approx(1.08 * R, rel=1e-3)
    # 3% too wide for the whole window: out of the steady band, inside light turbulence's 5%.
    wide = circle(radius=1.03 * R)
    assert not wind_judgement(wide, (0.0, 0.0), R, RATE, 600.0, band=0.01)["converged"]
    assert wind_judgement(wide, (0.0, 0.0), R, RATE, 600.0, band=0.05)["converged"]
    assert wind_judgement(wide, (0.0, 0.0), R, RATE, 600.0, band=0.05)["lap_distance_error_max"] == pytest.approx(0.03)


def test_circling_the_wrong_way_or_not_at_all_does_not_encircle():
    cw = circle(rate=-RATE)
    j = wind_judgement(cw, (0.0, 0.0), R, RATE, 600.0, band=0.05)
    assert not j["encircles"] and not j["converged"]
    t = np.arange(0.0, 600.0, 0.05)
    away = WindTrace(t, 500.0 + 0.0 * t, 25.0 * t, np.zeros(t.size), np.full(t.size, 25.0), np.zeros(t.size))
    assert not wind_judgement(away, (0.0, 0.0), R, RATE, 600.0, band=0.15)["encircles"]


@settings(max_examples=30, deadline=None)
@given(turns=st.floats(-5.0, 5.0), start=st.floats(-math.pi, math.pi))
def test_winding_counts_turns_about_the_target(turns, start):
    ang = start + np.linspace(0.0, 2 * math.pi * turns, 4000)
    assert winding(ang, np.cos(ang), np.sin(ang)) == pytest.approx(turns, abs=1e-6)


def test_ground_speed_from_logged_positions():
    c = circle()
    assert np.nanmax(np.abs(ground_speed(c.t, c.x, c.y) - R * RATE)) < 0.01 * R * RATE


def test_the_swarm_summary_in_wind_has_the_wind_keys_and_judges_by_the_band():
    """swarm_summary (mission swarm, mission report) on config/wind.toml with every aircraft on
    its expected ground circle, the turbulence swinging it by 3% (inside light's 5% band)."""
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    leader = plan.vehicles[0]
    omega = leader.orbit_direction * plan.scenario.vehicle(leader.id).speed_mps / leader.orbit_radius
    tracks = {}
    for vp in plan.vehicles:
        r = leader.orbit_radius if vp.role == "leader" else plan.scenario.vehicle(vp.id).speed_mps / abs(omega)
        c = circle(duration=450.0, rate=omega, radius=r, wobble=0.03)
        n = c.t.size
        out = None if vp.role == "leader" else vp.out_neighbour
        tracks[vp.id] = Track(
            vp.id, c.t, c.t, c.x, c.y, c.u, np.zeros(n), out, leader.id, [{"t": 450.0, "event": "stopped"}], 0, 0,
            n, [out] * n, [leader.id] * n, z=np.full(n, 100.0), clock=c.t, airspeed=c.airspeed, bank=c.bank,
        )  # fmt: skip
    summary, _ = swarm_summary(plan, tracks, "swarm-mock", 450.0)
    assert summary["wind"]["band"] == 0.05 and summary["wind"]["turbulence"] == "light"
    assert summary["converged"] is True  # the still-air 1% rule would fail every one of them
    for row in summary["vehicles"]:
        assert row["encircles"] and row["converged"] and row["t_converged"] is not None
        assert row["ground_distance_min"] < row["radius_expected"] < row["ground_distance_max"]
        assert row["ground_distance_max"] / row["radius_expected"] == pytest.approx(1.03, abs=1e-3)
        assert row["airspeed_min"] == pytest.approx(20.0, abs=0.01)
        assert row["bank_peak_deg"] == pytest.approx(math.degrees(0.3), abs=0.01)


def test_the_autopilots_estimate_is_read_back_from_a_tlog_with_signed_and_trimmed_frames(tmp_path):
    """A real tlog (vehicles.tlog's writer, a signed MAVLink 2 codec, an unsigned MAVLink 1
    frame among them) with ArduPilot's WIND in its -180..180 form and PX4's WIND_COV."""
    now = {"s": 0.0}
    clock = VehicleClock(lambda: now["s"], epoch_s=1.7e9)
    codec = new_codec(7, 1, signing_key("secret"))
    v1 = M1.MAVLink(None, srcSystem=7, srcComponent=1)
    log = TlogWriter(tmp_path / "agent-7-1.tlog", clock)
    try:
        for k in range(100):
            now["s"] = float(k)
            msgs = [M.MAVLink_system_time_message(int((1.7e9 + k) * 1e6), k * 1000)]
            # 5 m/s from 306.87 deg (north-west), sent as ArduPlane does: -53.13
            msgs.append(M.MAVLink_wind_message(-53.13, 5.0, 0.0) if k % 2 else M.MAVLink_wind_cov_message(
                k * 1_000_000, -3.0, 4.0, 0.0, 0.0, 0.0, 588.0, 0.0, 0.0))  # fmt: skip
            for m in msgs:
                m.pack(codec)
            log.write_many(msgs)
        heartbeat = M1.MAVLink_heartbeat_message(1, 3, 0, 0, 4, 3)
        heartbeat.pack(v1)
        assert heartbeat.get_msgbuf()[0] == 0xFE  # a MAVLink 1 frame
        log.write(heartbeat)
    finally:
        log.close()
    samples = wind_samples(tmp_path / "agent-7-1.tlog")
    assert samples.shape == (100, 3)
    assert samples[:, 0] == pytest.approx(np.arange(100.0), abs=1e-3)  # vehicle seconds
    assert samples[:, 1:] == pytest.approx(np.tile([-3.0, 4.0], (100, 1)), abs=1e-3)
    est = estimated_wind([tmp_path / "agent-7-1.tlog", tmp_path / "missing.tlog"], 50.0, 99.0)
    assert est == {"speed": pytest.approx(5.0, abs=0.01), "from_deg": pytest.approx(306.9, abs=0.1), "samples": 50}
    assert estimated_wind([tmp_path / "agent-7-1.tlog"], 200.0, 300.0) is None


def test_the_result_line_says_the_wind_rule():
    summary = {"converged": False, "wind": {"band": 0.05}, "vehicles": [
        {"id": 1, "converged": True, "t_converged": 150.0, "radius_final": 301.0, "radius_expected": 300.0,
         "encircles": True, "lap_distance_error_max": 0.01},
        {"id": 2, "converged": False, "t_converged": None, "radius_final": 620.0, "radius_expected": 360.0,
         "encircles": False, "lap_distance_error_max": 0.3},
    ]}  # fmt: skip
    line = result_line(summary)
    assert line.startswith("NOT converged: 1/2 aircraft encircling within 5% of their radius (lap means); ")
    assert line.endswith("aircraft 2 does not encircle the target")
    summary["vehicles"][1].update(encircles=True)
    assert result_line(summary).endswith("aircraft 2's lap means are out of the band (distance 30.0% off 360.0 m)")
