"""The --fault parser and schedule checks: every malformed value is one clear error."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission.faults import ACTIONS, Fault, FaultError, check_schedule, parse_fault
from mission.faults.schedule import TAKES_DURATION


def test_parses_each_form():
    assert parse_fault("20:partition:3:10") == Fault(20.0, "partition", 3, 10.0)
    assert parse_fault("5.5:kill-agent:2") == Fault(5.5, "kill-agent", 2, None)
    assert parse_fault("0:restart-router:1") == Fault(0.0, "restart-router", 1, None)
    assert parse_fault("7:restart-router:1:2") == Fault(7.0, "restart-router", 1, 2.0)


@pytest.mark.parametrize(
    "text, words",
    [
        ("20:partition:3", "needs a duration"),
        ("20:stop-agent:3", "needs a duration"),
        ("20:kill-agent:3:5", "permanent"),
        ("20:explode:3", "unknown action"),
        ("x:kill-agent:3", "not a number"),
        ("-1:kill-agent:3", ">= 0"),
        ("nan:kill-agent:3", "finite"),
        ("20:kill-agent:three", "not an integer"),
        ("20:partition:3:0", "> 0"),
        ("20:partition:3:inf", "finite"),
        ("20:partition", "T:ACTION:ID"),
        ("1:2:3:4:5", "T:ACTION:ID"),
    ],
)
def test_malformed_values_are_refused_with_the_reason(text, words):
    with pytest.raises(FaultError, match=words) as exc:
        parse_fault(text)
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_schedule_refuses_unknown_ids_and_late_faults():
    check_schedule([parse_fault("10:kill-agent:2")], [1, 2], 60.0)
    with pytest.raises(FaultError, match="no aircraft 9"):
        check_schedule([parse_fault("10:kill-agent:9")], [1, 2], 60.0)
    with pytest.raises(FaultError, match="lasts 60"):
        check_schedule([parse_fault("60:kill-agent:2")], [1, 2], 60.0)


@given(
    at=st.floats(0, 1e5, allow_nan=False),
    action=st.sampled_from(ACTIONS),
    aircraft=st.integers(1, 250),
    duration=st.floats(0.01, 1e4, allow_nan=False),
)
def test_round_trip_through_its_text(at, action, aircraft, duration):
    f = Fault(at, action, aircraft, duration if action in TAKES_DURATION else None)
    text = f"{f.at_s!r}:{f.action}:{f.id}" + ("" if f.duration_s is None else f":{f.duration_s!r}")
    assert parse_fault(text) == f
    assert (f.ends_s is None) == (action in ("kill-agent", "kill-vehicle", "kill-router"))
