"""The flight log's tick records against their documentation (docs/guides/monitor-and-reports.md,
"Tick records"): the fields the agent writes are exactly the documented ones."""

from mission.agent.flightlog import TICK_FIELDS, FlightLog, read_flight_log
from mission.agent.model import Command
from mission.agent.runner import own_state, tick_record
from mission.link.base import VehicleState
from tests.conftest import ROOT
from tests.docs.markdown import first_column_keys, sections

GUIDE = ROOT / "docs" / "guides" / "monitor-and-reports.md"


def _documented() -> set[str]:
    body = sections(GUIDE.read_text(encoding="utf-8"), level=3)["Tick records"]
    return {name.strip() for key in first_column_keys(body) for name in key.split(",")}


def _written(tmp_path) -> dict:
    st = VehicleState(
        time_s=1.0, position_enu_m=(1.0, 2.0, 100.0), velocity_enu_mps=(20.0, 0.0, 0.0), lat_deg=47.0,
        lon_deg=8.0, alt_m=100.0, gamma_rad=0.0, course_rad=0.0, bank_rad=0.0, turn_rate_radps=0.0,
        airspeed_mps=20.0, groundspeed_mps=20.0, mode="GUIDED", armed=True, heartbeat_seq=1,
    )  # fmt: skip
    cmd = Command(1.0, 0.1, 0.1, -0.2, False, None, 0, 1, None, None, 1.0, course_error_rad=0.01)
    log = FlightLog(tmp_path / "a.jsonl", {})
    log.tick(tick_record(st, own_state(st), cmd, 5.0, 5.001, False, 0, False))
    log.close()
    (record,) = read_flight_log(tmp_path / "a.jsonl")[1]
    return record


def test_the_tick_record_has_exactly_the_documented_fields(tmp_path):
    record = _written(tmp_path)
    assert set(record) == set(TICK_FIELDS) == _documented()
    assert len(TICK_FIELDS) == len(set(TICK_FIELDS))
    assert record["ce"] == 0.01
