"""Can JSBSim fly each vehicle's airframe at its speed and bank limits? (``mission check``)

Only vehicles that name an airframe other than the default c172x are checked here: the
default also stands for "any aircraft" in mock-backend scenarios, and the c172x's own range
is checked by its backend at start-up. The answer comes from the shipped survey table
(``sim_bridge/airframes.json``), so it is cheap; ``mission swarm --backend jsbsim`` runs the
same check on every vehicle before it starts one.
"""

from mission.check.finding import FAIL, INFO, OK, Finding
from mission.errors import MissionError
from mission.scenario.model import Scenario


def refusal(aircraft: str, speed_mps: float, bank_limits_deg: tuple[float, float]) -> str | None:
    """One line why JSBSim cannot fly this, or None. Raises MissionError if jsbsim is missing."""
    try:
        from sim_bridge import airframes
        from sim_bridge.errors import SimulatorError
    except ImportError as e:  # jsbsim is a runtime dependency, but say so plainly if it is gone
        raise MissionError(f"cannot check airframes: {e}") from e
    try:
        airframes.check_flyable(aircraft, speed_mps, *bank_limits_deg)
    except SimulatorError as e:
        return str(e)
    return None


def airframe_checks(scenario: Scenario) -> list[Finding]:
    out = []
    for v in scenario.vehicles:
        if v.aircraft == "c172x":
            continue
        try:
            why = refusal(v.aircraft, v.speed_mps, v.bank_limits_deg)
        except MissionError as e:
            return [Finding(INFO, "airframe", str(e))]
        if why:
            out.append(Finding(FAIL, "airframe", why, v.id))
        else:
            out.append(Finding(OK, "airframe", f"{v.aircraft} at {v.speed_mps:g} m/s within its envelope", v.id))
    return out
