"""`mission sim` and `mission check` as a user runs them (real processes)."""

import json
import subprocess
import sys

import pytest

from tests.conftest import CONFIG

# each test runs `mission sim` or `mission check` as a process
pytestmark = pytest.mark.integration

BROKEN_GRAPH = """
schema = 1
name = "two_cycle"
[world]
target = [0.0, 0.0]
origin = { lat = 47.0, lon = 8.0 }
[guidance]
c1 = 1.0
c2 = 0.7
graph = "GRAPH"
[defaults]
turn_rate_limits = [-8.0, 4.0]
[[vehicle]]
id = 1
role = "leader"
position = [0.0, 0.0]
gamma = 0.0
speed = 20.0
orbit_radius = 30.0
[[vehicle]]
id = 2
role = "follower"
position = [100.0, 0.0]
gamma = 1.0
speed = 22.0
[[vehicle]]
id = 3
role = "follower"
position = [105.0, 0.0]
gamma = 2.0
speed = 25.0
"""


def mission(*args):
    return subprocess.run([sys.executable, "-m", "mission.cli", *args], capture_output=True, text=True, timeout=300)


def test_sim_json_case1():
    r = mission("sim", str(CONFIG / "case1.toml"), "--json", "-", "--duration", "60")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["scenario"] == "case1" and summary["backend"] == "batch" and summary["duration"] == 60.0
    assert summary["converged"] is True
    last = max(v["t_converged"] for v in summary["vehicles"])
    assert r.stderr.strip().splitlines()[-1] == f"converged: 5/5 aircraft within 1% of their radius by t={last:.0f} s"
    assert {v["id"] for v in summary["vehicles"]} == {1, 2, 3, 4, 5}


def test_sim_writes_figures(tmp_path):
    r = mission("sim", str(CONFIG / "case2.toml"), "--duration", "10", "--plot", str(tmp_path))
    assert r.returncode == 1, r.stderr  # 10 s is too short to converge: figures anyway, and exit 1
    assert r.stderr.strip().splitlines()[-1].startswith("NOT converged: ")
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == ["case2_distance.png", "case2_graph.png", "case2_trajectories.png", "case2_turn_rates.png"]


def test_check_flags_unstable_edges():
    r = mission("check", str(CONFIG / "case1_unstable.toml"), "--json", "-")
    assert r.returncode == 1
    report = json.loads(r.stdout)
    unstable = {f["vehicle"] for f in report["findings"] if f["check"] == "stability" and f["status"] == "fail"}
    assert unstable == {2, 3}
    suggestion = [f for f in report["findings"] if f["check"] == "gains" and "c1" in f.get("data", {})][0]
    assert suggestion["status"] == "info" and suggestion["data"]["slowest_decay"] > 0


def test_check_passes_shipped_good_scenarios():
    for name in ("case1.toml", "case2.toml", "realistic.toml"):
        r = mission("check", str(CONFIG / name))
        assert r.returncode == 0, r.stdout


def test_two_cycle_refused_by_check_and_sim_fixed_by_connected_rule(tmp_path):
    raw = tmp_path / "two_cycle.toml"
    raw.write_text(BROKEN_GRAPH.replace("GRAPH", "nearest"))
    r = mission("check", str(raw))
    assert r.returncode == 1
    assert "2-cycle" in r.stdout and "FAIL assumption1 vehicle 2" in r.stdout
    r = mission("sim", str(raw))
    assert r.returncode == 2 and "Assumption 1" in r.stderr and "Traceback" not in r.stderr
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(BROKEN_GRAPH.replace("GRAPH", "nearest-connected"))
    r = mission("check", str(fixed))
    assert r.returncode == 0, r.stdout


def test_advice_for_a_follower_with_no_path_fits_the_graph_rule(tmp_path):
    raw = tmp_path / "two_cycle.toml"
    raw.write_text(BROKEN_GRAPH.replace("GRAPH", "nearest"))
    r = mission("sim", str(raw))
    assert r.returncode == 2 and 'graph = "nearest-connected" avoids this' in r.stderr
    # Already nearest-connected, but nobody in range: the advice is about sensing, not the rule.
    far = tmp_path / "far.toml"
    far.write_text(
        BROKEN_GRAPH.replace("GRAPH", "nearest-connected").replace("c2 = 0.7", "c2 = 0.7\nsensing_range = 50.0")
    )
    r = mission("sim", str(far))
    assert r.returncode == 2 and "Assumption 1" in r.stderr, r.stderr
    assert "avoids this" not in r.stderr and "sensing_range" in r.stderr


def test_check_flags_infeasible_leader_and_theorem3(tmp_path):
    text = BROKEN_GRAPH.replace("GRAPH", "nearest-connected").replace(
        "orbit_radius = 30.0", 'orbit_radius = 30.0\norbit_direction = "ccw"\nturn_rate_limits = [-8.0, 0.5]'
    )
    path = tmp_path / "tight.toml"
    path.write_text(text)
    r = mission("check", str(path))
    assert r.returncode == 1
    assert "FAIL leader vehicle 1" in r.stdout  # orbit 0.667 rad/s > 0.5 limit
    text = (
        BROKEN_GRAPH.replace("GRAPH", "nearest-connected")
        .replace("speed = 22.0", "speed = 22.0\nturn_rate_limits = [-0.3, 4.0]")
        .replace("orbit_radius = 30.0", 'orbit_radius = 30.0\norbit_direction = "cw"')
    )
    path.write_text(text)
    r = mission("check", str(path))
    assert r.returncode == 1 and "FAIL saturation vehicle 2" in r.stdout and "Theorem 3" in r.stdout


def test_bad_scenario_is_one_line_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("schema = 1\n[world]\ntarget = [0, 0]\n")
    r = mission("sim", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    # Two problems, one line each, each naming the command and the file.
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith(f"mission sim: error: {bad}: ") for line in lines), lines
    assert "[world]: missing key 'origin'" in lines[0] and "no [[vehicle]] tables" in lines[1]


def test_unwritable_outputs_fail_before_any_work(tmp_path):
    r = mission("sim", str(CONFIG / "case1.toml"), "--json", str(tmp_path / "missing" / "s.json"))
    assert r.returncode == 2 and "does not exist" in r.stderr and "Traceback" not in r.stderr
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = mission("sim", str(CONFIG / "case1.toml"), "--plot", str(blocker / "figs"))
    assert r.returncode == 2 and "cannot create directory" in r.stderr and "Traceback" not in r.stderr


def test_sim_that_does_not_converge_exits_1_and_names_the_aircraft():
    r = mission("sim", str(CONFIG / "case1_unstable.toml"), "--json", "-")
    assert r.returncode == 1, r.stderr
    summary = json.loads(r.stdout)
    assert summary["converged"] is False
    line = r.stderr.strip().splitlines()[-1]
    missing = [v["id"] for v in summary["vehicles"] if not v["converged"]]
    assert line.startswith(f"NOT converged: {5 - len(missing)}/5 aircraft within 1% of their radius; ")
    assert f"aircraft {missing[0]} ends " in line


def test_version_comes_from_the_package_metadata():
    from importlib.metadata import version

    r = mission("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"mission {version('circumnav')}"


def test_help_texts_say_percent_once_and_document_the_exit_codes():
    for command in ("sim", "sweep", "swarm", "check"):
        r = mission(command, "--help")
        assert r.returncode == 0 and "%%" not in r.stdout, (command, r.stdout)
    assert "1% of both over the last 10% of the run" in " ".join(mission("sim", "--help").stdout.split())
    for command in ("sim", "swarm"):
        text = " ".join(mission(command, "--help").stdout.split())
        assert "Exit 0 if all converged, 1 if any did not" in text, (command, text)


def test_check_and_sim_agree_on_a_run_too_short_to_converge():
    # The same scenario, judged over the same 10 s: sim does not converge, so check must not pass.
    sim = mission("sim", str(CONFIG / "case2.toml"), "--duration", "10", "--json", "-")
    check = mission("check", str(CONFIG / "case2.toml"), "--duration", "10", "--json", "-")
    assert sim.returncode == 1 and check.returncode == 1, (sim.stderr, check.stdout)
    not_converged = {v["id"] for v in json.loads(sim.stdout)["vehicles"] if not v["converged"]}
    failed_flights = {
        f["vehicle"] for f in json.loads(check.stdout)["findings"] if f["check"] == "flight" and f["status"] == "fail"
    }
    assert failed_flights == not_converged - {1, 6}  # the leaders' lines are "leader", not "flight"
    r = mission("check", str(CONFIG / "case2.toml"), "--duration", "nan")
    assert r.returncode == 2 and "--duration" in r.stderr
