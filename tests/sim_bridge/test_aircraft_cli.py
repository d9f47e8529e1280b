"""`mission aircraft` and the scenario-level refusal of airframes JSBSim cannot fly."""

import json

import pytest

from mission.cli import main
from tests.conftest import CONFIG


def test_lists_the_flown_airframes_with_their_figures(capsys):
    assert main(["aircraft"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line for line in out.splitlines() if "m/s" in line}
    assert {"c172x", "c172p", "c172r", "J3Cub", "c182"} <= set(rows)
    assert "24..64" in rows["c172x"] and "bank" in rows["c172x"] and "bare JSBSim" in rows["c172x"]
    assert "refused" in out.splitlines()[-1]  # the others are counted, --all names them


def test_json_and_the_reason_for_each_refused_one(capsys):
    assert main(["aircraft", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["c182"]["flies"] and table["c182"]["trim_range_mps"] == [44.0, 68.0]
    assert not table["f16"]["flies"] and "jet" in table["f16"]["reason"]
    assert main(["aircraft", "c310", "Camel"]) == 1  # none of these flies
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and "2 engines" in out[0] and "Camel" in out[1] and "misses" in out[1]


def test_an_unknown_name_is_one_line_exit_2(capsys):
    assert main(["aircraft", "no-such-plane"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not in the jsbsim wheel" in err


@pytest.mark.slow  # JSBSim loads and trims each airframe: 5-10 s a case
@pytest.mark.parametrize(
    "swap, why",
    [
        (('aircraft = "c182"', 'aircraft = "f16"'), "a jet"),
        (('aircraft = "c182"', 'aircraft = "SGS"'), "no engine"),
        (('aircraft = "c182"', 'aircraft = "c310"'), "2 engines"),
        (("speed = 50.0", "speed = 80.0"), "does not trim at 80 m/s"),
    ],
)
def test_swarm_and_check_refuse_a_scenario_naming_what_jsbsim_cannot_fly(tmp_path, capsys, swap, why):
    text = (CONFIG / "jsbsim_mixed.toml").read_text()
    assert swap[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(swap[0], swap[1]))
    assert main(["swarm", str(path), "--backend", "jsbsim", "--log-dir", str(tmp_path / "logs")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "vehicle 5" in err and why in err
    assert not (tmp_path / "logs").exists()  # refused before anything started
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert any(line.startswith("FAIL airframe vehicle 5") and why in line for line in out.splitlines())


@pytest.mark.slow  # JSBSim trims five airframes
def test_the_mixed_swarm_passes_its_checks(capsys):
    assert main(["check", str(CONFIG / "jsbsim_mixed.toml")]) == 0
    assert "OK   airframe vehicle 5: c182" in capsys.readouterr().out
