"""The pure ArduPlane rules of the vehicle (docs/reference/arduplane.md): failsafe actions per
mode, the RC/GCS failsafe state machine, the attitude mask rules, the GUIDED state, parameters."""

from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vehicles import arduplane as ap
from vehicles.endpoint.guided import GuidedState
from vehicles.endpoint.messages import forced_axes
from vehicles.endpoint.params import param_specs
from vehicles.endpoint.safety import Failsafes
from vehicles.mavlink_profile import BANK_SETPOINT_MASK, FULL_ATTITUDE_MASK, MODES, TURN_RATE_SETPOINT_MASK

G, RTL, LOITER, FBWA, CIRCLE, AUTO = (MODES[n] for n in ("GUIDED", "RTL", "LOITER", "FBWA", "CIRCLE", "AUTO"))


@pytest.mark.parametrize(
    "mode, action, expected",
    [
        (G, 0, None),  # events.cpp failsafe_long_on_event: GUIDED continues with 0
        (G, 1, RTL),
        (G, 2, FBWA),
        (AUTO, 0, None),
        (LOITER, 0, RTL),  # non-auto modes go home with 0 or 1
        (FBWA, 1, RTL),
        (CIRCLE, 2, FBWA),
        (RTL, 1, None),
    ],
)
def test_long_failsafe_mode(mode, action, expected):
    assert ap.long_failsafe_mode(mode, action) == expected


@pytest.mark.parametrize(
    "mode, action, expected",
    [(G, 0, None), (G, 1, CIRCLE), (G, 2, FBWA), (FBWA, 0, CIRCLE), (RTL, 1, None), (CIRCLE, 2, None), (G, 3, None)],
)
def test_short_failsafe_mode(mode, action, expected):
    assert ap.short_failsafe_mode(mode, action) == expected


PARAMS = {"THR_FAILSAFE": 1, "FS_SHORT_ACTN": 0, "FS_SHORT_TIMEOUT": 1.5, "FS_LONG_TIMEOUT": 5.0, "FS_GCS_ENABL": 1}


def run(fs: Failsafes, until_s: float, params=PARAMS, mode=G, start_s: float = 0.0):
    events, t = [], start_s
    while t <= until_s + 1e-9:
        events += [(round(t, 2), e.kind, e.cause) for e in fs.update(t, params, mode)]
        t += 0.02
    return events


def test_gcs_failsafe_counts_from_boot_and_only_gcs_heartbeats_reset_it():
    fs = Failsafes()
    assert run(fs, 5.0) == []  # exactly FS_LONG_TIMEOUT: not yet ("> timeout")
    assert run(fs, 5.1, start_s=5.02) == [(5.02, "long_on", "GCS")]
    fs.gcs_heartbeat(5.2)
    assert run(fs, 5.3, start_s=5.2) == [(5.2, "long_off", "GCS")]


def test_gcs_failsafe_off_and_auto_only():
    assert run(Failsafes(), 20.0, {**PARAMS, "FS_GCS_ENABL": 0}) == []
    assert run(Failsafes(), 20.0, {**PARAMS, "FS_GCS_ENABL": 3}, mode=G) == []  # AUTO only
    assert run(Failsafes(), 5.1, {**PARAMS, "FS_GCS_ENABL": 3}, mode=AUTO)[0][1] == "long_on"


def test_rc_loss_short_after_fs_short_timeout_long_after_fs_long_timeout_from_the_short():
    fs = Failsafes(gcs_seen_s=1e9)
    fs.rc(False, 0.0)
    events = run(fs, 7.0, {**PARAMS, "FS_GCS_ENABL": 0})
    assert [e[1:] for e in events] == [("short_on", "RC"), ("long_on", "RC")]
    assert events[0][0] == pytest.approx(1.5, abs=0.03) and events[1][0] == pytest.approx(6.52, abs=0.03)
    fs.rc(True, 7.0)
    assert [e[1] for e in run(fs, 7.1, {**PARAMS, "FS_GCS_ENABL": 0}, start_s=7.0)] == ["long_off"]


def test_rc_failsafe_needs_thr_failsafe():
    fs = Failsafes()
    fs.rc(False, 0.0)
    assert run(fs, 20.0, {**PARAMS, "THR_FAILSAFE": 0, "FS_GCS_ENABL": 0}) == []


@pytest.mark.parametrize(
    "mask, roll, pitch",
    [
        (BANK_SETPOINT_MASK, True, False),  # 198: the agent's roll-only form
        (71, True, True),  # attitude used: pitch (and yaw) forced from q as well
        (FULL_ATTITUDE_MASK, True, True),
        (TURN_RATE_SETPOINT_MASK, False, False),  # 195: body rates are never read
        (0xFF, False, False),
    ],
)
def test_mask_rules(mask, roll, pitch):
    assert forced_axes(mask) == (roll, pitch)


@given(st.integers(0, 255))
def test_a_mask_forces_roll_exactly_when_attitude_is_used_or_the_roll_rate_is_not_ignored(mask):
    roll, pitch = forced_axes(mask)
    assert roll == (not mask & 128 or not mask & 1)
    assert pitch == (not mask & 128 or not mask & 2)


def test_guided_state_enter_reposition_radius_direction():
    g = GuidedState()
    g.enter(1.0, 2.0, 100.0, wp_loiter_rad=60.0)
    assert (g.loiter_radius(60.0), g.ccw) == (60.0, False)
    g.set_wp(3.0, 4.0, 150.0, loc_ccw=True, wp_loiter_rad=60.0)
    g.set_radius_and_direction(-1e6, True)
    assert (g.lat_deg, g.alt_m, g.loiter_radius(60.0), g.ccw) == (3.0, 150.0, 65535.0, True)
    g.enter(5.0, 6.0, 90.0, wp_loiter_rad=-80.0)  # entering resets the radius; negative WP_LOITER_RAD: CCW
    assert (g.loiter_radius(-80.0), g.ccw) == (80.0, True)
    g.force_roll(0.1, 10.0)
    assert g.roll_forced(12.9) and not g.roll_forced(13.0)


def test_strict_profile_has_only_arduplane_parameters():
    strict = {p.name for p in param_specs(1, profile="strict")}
    ours = {p.name for p in param_specs(1)}
    assert ours - strict == set(ap.EXTENSION_PARAMS)
    assert not any(n.startswith("CN_") for n in strict)
    assert {"ROLL_LIMIT_DEG", "AIRSPEED_MIN", "AIRSPEED_MAX", "AIRSPEED_CRUISE", "PTCH_LIM_MAX_DEG"} <= strict
    assert all(len(n) <= 16 for n in ours)
    with pytest.raises(ValueError, match="vehicle profile"):
        param_specs(1, profile="px5")


def test_scenario_without_safety_gets_the_defaults_and_with_it_the_real_parameters():
    assert ap.scenario_params(SimpleNamespace(safety=None), 1) == {}
    safety = SimpleNamespace(
        fence_radius=900.0, fence_alt_min=None, fence_alt_max=300.0, fence_action="rtl",
        fs_long_timeout=20.0, fs_long_action="loiter",
    )  # fmt: skip
    scenario = SimpleNamespace(safety=safety, vehicle=lambda i: SimpleNamespace(altitude_m=120.0))
    assert ap.scenario_params(scenario, 1) == {
        "RTL_ALTITUDE": 120.0, "FENCE_RADIUS": 900.0, "FENCE_ALT_MAX": 300.0, "FENCE_ENABLE": 1.0,
        "FENCE_TYPE": 3.0, "FENCE_ACTION": 1.0, "FS_LONG_TIMEOUT": 20.0, "FS_LONG_ACTN": 0.0,
    }  # fmt: skip
