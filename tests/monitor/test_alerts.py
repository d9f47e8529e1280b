"""Each monitor alert on its own, against the thresholds `mission.monitor.alerts` defines."""

import msgspec
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.monitor import alerts as A
from mission.monitor.colours import OKABE_ITO, aircraft_colour
from mission.monitor.view import Observed, ScenarioFacts, build_view
from tests.bus.helpers import follower, leader

FACTS = ScenarioFacts(
    name="t",
    target_m=(0.0, 0.0),
    origin_alt_m=500.0,
    roles={1: "leader", 2: "follower", 3: "follower", 4: "follower", 5: "follower"},
    speed_mps={i: 25.0 for i in range(1, 6)},
    orbits={1: (250.0, 1)},
)


def _row(view, i):
    return next(r for r in view["aircraft"] if r["id"] == i)


def _kinds(row):
    return [a["kind"] for a in row["alerts"]]


def test_off_radius_threshold_is_50_m_or_10_percent():
    assert A.off_radius_threshold_m(250.0) == A.OFF_RADIUS_M == 50.0
    assert A.off_radius_threshold_m(1000.0) == pytest.approx(100.0)
    assert A.off_radius_alert(49.0, 250.0, False) is None
    alert = A.off_radius_alert(-51.0, 250.0, False)
    assert alert.kind == "off radius" and alert.level == "warn" and "-51 m" in alert.text
    assert A.off_radius_alert(None, 250.0, False) is None and A.off_radius_alert(80.0, None, False) is None


def test_off_radius_clears_only_below_80_percent_of_its_threshold():
    assert A.off_radius_alert(45.0, 250.0, was_raised=True) is not None  # 45 > 0.8 * 50
    assert A.off_radius_alert(39.0, 250.0, was_raised=True) is None
    assert A.off_radius_alert(45.0, 250.0, was_raised=False) is None


@given(st.floats(-5000, 5000), st.floats(10, 5000))
def test_off_radius_raises_exactly_beyond_its_threshold(error, expected):
    raised = A.off_radius_alert(error, expected, False) is not None
    assert raised == (abs(error) > max(50.0, 0.1 * expected))


def test_aircraft_5_805_m_off_its_radius_has_an_alert():
    # the case: a follower 805 m off its expected circle with an empty alerts column
    observed = {
        1: Observed(leader(1, x_m=250.0, y_m=0.0, alt_m=600.0), 0.1, True),
        5: Observed(follower(5, out=1, root=1, x_m=250.0 + 805.0, y_m=0.0, alt_m=640.0), 0.1, True),
    }
    row = _row(build_view(observed, FACTS, 1.5), 5)
    assert row["radius_expected"] == pytest.approx(250.0) and row["radius_error"] == pytest.approx(805.0)
    assert _kinds(row) == ["off radius"] and "+805 m" in row["alerts"][0]["text"]


def test_lost_neighbour_when_the_out_neighbour_is_stale_or_never_heard():
    heard = {1, 2, 3}
    assert A.neighbour_alert("follower", 1, 1, stale_ids=set(), heard_ids=heard) is None
    stale = A.neighbour_alert("follower", 1, 1, stale_ids={1}, heard_ids=heard)
    assert stale.kind == "lost neighbour" and "1 stale" in stale.text
    assert "not heard" in A.neighbour_alert("follower", 4, 2, stale_ids=set(), heard_ids=heard).text
    assert A.neighbour_alert("follower", None, None, set(), heard).kind == "no path"
    assert A.neighbour_alert("leader", None, 0, {1}, heard) is None
    # in a view: aircraft 1 silent for 3 s -> 1 stale, 2 (steering from 1) lost its neighbour
    observed = {
        1: Observed(leader(1, x_m=250.0, y_m=0.0), 3.0, True),
        2: Observed(follower(2, out=1, root=1, x_m=-250.0, y_m=0.0), 0.1, True),
    }
    view = build_view(observed, FACTS, 1.5)
    assert _kinds(_row(view, 1)) == ["stale"] and _kinds(_row(view, 2)) == ["lost neighbour"]


def test_stale_after_the_timeout_or_without_a_liveliness_token():
    m = leader(1, x_m=250.0, y_m=0.0)
    assert _kinds(_row(build_view({1: Observed(m, 1.4, True)}, FACTS, 1.5), 1)) == []
    assert _kinds(_row(build_view({1: Observed(m, 1.6, True)}, FACTS, 1.5), 1)) == ["stale"]
    assert _kinds(_row(build_view({1: Observed(m, 0.0, False)}, FACTS, 1.5), 1)) == ["stale"]


def test_failsafe_from_a_mode_and_override_from_schema_1():
    assert [a.kind for a in A.mode_alerts("RTL", False, False)] == ["failsafe"]
    assert [a.kind for a in A.mode_alerts("GUIDED", True, False)] == ["failsafe"]
    assert [a.kind for a in A.mode_alerts("GUIDED", False, False)] == []
    assert [a.kind for a in A.mode_alerts(None, False, True)] == ["pilot override"]
    row = _row(build_view({1: Observed(leader(1, x_m=250.0, y_m=0.0, pilot_override=True), 0.1, True)}, FACTS, 1.5), 1)
    assert _kinds(row) == ["pilot override"] and row["mode"] == "not GUIDED"


def test_fence_circle_and_altitude_band():
    fence = A.FenceLimits(radius_m=1000.0, alt_min_m=50.0, alt_max_m=300.0)
    assert A.fence_alert(600.0, 700.0, 100.0, fence) is None  # 922 m out
    assert "1063 m out > 1000 m" in A.fence_alert(750.0, 753.0, 100.0, fence).text
    assert "40 m up < 50 m" in A.fence_alert(0.0, 0.0, 40.0, fence).text
    assert "301 m up > 300 m" in A.fence_alert(0.0, 0.0, 301.0, fence).text
    assert A.fence_alert(5e4, 0.0, -5.0, None) is None
    assert A.fence_alert(5e4, 0.0, 100.0, A.FenceLimits(alt_max_m=300.0)) is None


def test_separation_horizontal_and_vertical_minima():
    ids, xy = [1, 2, 3], [(0.0, 0.0), (30.0, 40.0), (500.0, 0.0)]  # 1 and 2 are 50 m apart
    assert A.separation_pairs(ids, xy, [100.0, 100.0, 100.0]) == {}  # 50 m is not < 50 m
    xy[1] = (30.0, 39.0)
    pairs = A.separation_pairs(ids, xy, [100.0, 105.0, 100.0])
    assert set(pairs) == {1, 2} and pairs[1][0] == 2 and pairs[2][0] == 1
    assert pairs[1][1] == pytest.approx((30**2 + 39**2) ** 0.5)
    assert A.separation_pairs(ids, xy, [100.0, 110.0, 100.0]) == {}  # 10 m apart vertically
    assert set(A.separation_pairs(ids, xy, [100.0, 110.0, 100.0], min_vertical_m=20.0)) == {1, 2}
    assert A.separation_alert(pairs[1]).kind == "separation"
    # in a view, stale aircraft are not counted (their position is old)
    observed = {
        2: Observed(follower(2, x_m=250.0, y_m=0.0, alt_m=600.0), 0.1, True),
        3: Observed(follower(3, x_m=260.0, y_m=0.0, alt_m=602.0), 0.1, True),
    }
    assert "separation" in _kinds(_row(build_view(observed, FACTS, 1.5), 2))
    observed[3] = Observed(observed[3].msg, 5.0, True)
    assert "separation" not in _kinds(_row(build_view(observed, FACTS, 1.5), 2))


def test_hysteresis_reaches_the_view_through_the_previous_kinds():
    m = follower(2, out=1, root=1, x_m=250.0 + 45.0, y_m=0.0)
    observed = {1: Observed(leader(1, x_m=0.0, y_m=250.0), 0.1, True), 2: Observed(m, 0.1, True)}
    assert _kinds(_row(build_view(observed, FACTS, 1.5), 2)) == []
    after = build_view(observed, FACTS, 1.5, raised={2: frozenset({"off radius"})})
    assert _kinds(_row(after, 2)) == ["off radius"]


def test_colours_are_the_figures_okabe_ito_by_id_with_black_drawn_white():
    from mission.analysis.style import PALETTE  # the figures' colours: the same, by id

    assert aircraft_colour(1) == "#0072B2" == PALETTE[0] and aircraft_colour(2) == "#E69F00"
    assert [aircraft_colour(i) for i in range(1, 8)] == list(PALETTE[:7]) and "#000000" not in OKABE_ITO
    assert aircraft_colour(8) == "#FFFFFF"  # the palette's black, on the dark map
    assert aircraft_colour(9) == aircraft_colour(1)
    row = _row(build_view({3: Observed(follower(3), 0.1, True)}, None, 1.5), 3)
    assert row["colour"] == OKABE_ITO[2]


def test_alerts_are_json_ready():
    alert = A.Alert("fence", "bad", "x")
    assert msgspec.json.decode(msgspec.json.encode(alert.as_json())) == {"kind": "fence", "level": "bad", "text": "x"}
