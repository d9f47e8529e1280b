"""The agent start-up's wait for a steering ownership held by its own ids (its previous life)."""

import pytest

from mission.agent import startup as start
from vehicles.mavlink_profile import COMPANION_COMPONENT

OWN = 3 * 256 + COMPANION_COMPONENT
GCS = 255 * 256 + 190


class Link:
    def __init__(self, answers):
        self.answers = list(answers)
        self.reads = 0

    def steering_owner(self):
        self.reads += 1
        return self.answers.pop(0) if len(self.answers) > 1 else self.answers[0]


class Log:
    def __init__(self):
        self.events = []

    def event(self, t, text, **extra):
        self.events.append(text)


@pytest.fixture(autouse=True)
def quick(monkeypatch):
    monkeypatch.setattr(start, "OWN_LAPSE_WAIT_S", 1.0)
    monkeypatch.setattr(start.time, "sleep", lambda s: None)


def test_our_own_ids_are_waited_for_until_they_let_go():
    log = Log()
    assert start.steering_owner_after_own_lapse(Link([OWN, OWN, 0]), 3, log) == 0
    assert any("our own ids" in e for e in log.events)


def test_a_read_lost_while_waiting_does_not_count_as_let_go():
    # Owned, then a parameter read that timed out (None), then owned for good: still owned.
    assert start.steering_owner_after_own_lapse(Link([OWN, None, OWN]), 3, Log()) == OWN
    assert start.steering_owner_after_own_lapse(Link([OWN, None]), 3, Log()) == OWN


def test_someone_else_is_not_waited_for():
    link, log = Link([GCS]), Log()
    assert start.steering_owner_after_own_lapse(link, 3, log) == GCS
    assert link.reads == 1 and not log.events


def test_nobody_and_no_parameter_are_answered_at_once():
    assert start.steering_owner_after_own_lapse(Link([0]), 3, Log()) == 0
    assert start.steering_owner_after_own_lapse(Link([None]), 3, Log()) is None
