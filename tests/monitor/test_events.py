"""The event log: what changed between two views, derived from the bus alone."""

from mission.monitor.events import Event, changes, from_agent, row_changes


def _row(i=2, stale=False, mode="GUIDED", alerts=(), role="follower"):
    return {"id": i, "role": role, "stale": stale, "mode": mode, "alerts": [dict(a) for a in alerts]}


OFF = {"kind": "off radius", "level": "warn", "text": "off radius +805 m (> 50)"}
STALE = {"kind": "stale", "level": "bad", "text": "stale: not heard"}


def test_first_heard_stale_and_back():
    assert row_changes(None, _row()) == [Event(2, "info", "2 heard (follower, GUIDED)")]
    assert row_changes(None, _row(alerts=[OFF]))[1:] == [Event(2, "warn", "2 off radius +805 m (> 50)")]
    assert row_changes(_row(), _row(stale=True, alerts=[STALE])) == [Event(2, "bad", "2 stale")]
    assert row_changes(_row(stale=True, alerts=[STALE]), _row()) == [Event(2, "info", "2 heard again")]


def test_mode_changes_and_alerts_raised_and_cleared():
    assert row_changes(_row(), _row(mode="not GUIDED")) == [Event(2, "warn", "2 mode GUIDED -> not GUIDED")]
    assert row_changes(_row(mode="not GUIDED"), _row()) == [Event(2, "info", "2 mode not GUIDED -> GUIDED")]
    assert row_changes(_row(), _row(alerts=[OFF])) == [Event(2, "warn", "2 off radius +805 m (> 50)")]
    assert row_changes(_row(alerts=[OFF]), _row()) == [Event(2, "info", "2 off radius cleared")]
    assert row_changes(_row(alerts=[OFF]), _row(alerts=[OFF])) == []


def test_changes_of_a_swarm_come_in_id_order():
    before = {1: _row(1, role="leader")}
    after = {3: _row(3), 1: _row(1, role="leader", stale=True, alerts=[STALE])}
    assert [e.aircraft for e in changes(before, after)] == [1, 3]
    assert changes(after, after) == []


def test_what_an_agent_says_reads_as_a_line():
    assert from_agent(3, "vehicle", "Fence breached") == Event(3, "warn", "3 says: Fence breached")
    assert from_agent(2, "mode", "pilot override: vehicle now in RTL") == Event(
        2, "warn", "2 pilot override: vehicle now in RTL"
    )
    assert from_agent(2, "mode", "pilot override ended: vehicle back in GUIDED; steering again").level == "info"
    assert from_agent(4, "agent", "out-neighbour 1: nearest").level == "info"
