"""The rc-loss fault's channel into a vehicle process (mission/faults/vehicle_control.py): its
lines, one clear error for anything else, and the schedule form."""

import io
import threading

import pytest

from mission.faults import Fault, parse_fault
from mission.faults.vehicle_control import ControlError, parse_line, rc_line, serve


def test_rc_loss_needs_a_duration():
    assert parse_fault("20:rc-loss:2:30") == Fault(20.0, "rc-loss", 2, 30.0)
    with pytest.raises(Exception, match="needs a duration"):
        parse_fault("20:rc-loss:2")


def test_lines_round_trip():
    assert parse_line(rc_line(3, ok=False), {3}) == (3, False)
    assert parse_line(rc_line(3, ok=True), {3}) == (3, True)


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ("rc 3", "expected"),
        ("rc x lost", "not an integer"),
        ("rc 4 lost", r"serves aircraft \[3\]"),
        ("gps 3 lost", "expected"),
    ],
)
def test_a_bad_line_is_one_clear_error(line, words):
    with pytest.raises(ControlError, match=words):
        parse_line(line, {3})


class Recorder:
    def __init__(self):
        self.links = []

    def set_rc_link(self, ok):
        self.links.append(ok)


def test_serve_sets_the_named_aircrafts_link_and_survives_bad_lines(capsys):
    a, b = Recorder(), Recorder()
    thread = serve(io.StringIO("rc 1 lost\nnonsense\nrc 2 ok\nrc 1 ok\n"), {1: a, 2: b}, threading.Event())
    thread.join(5)
    assert a.links == [False, True] and b.links == [True]
    assert "nonsense" in capsys.readouterr().err
