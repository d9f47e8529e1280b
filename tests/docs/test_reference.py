"""The reference in docs/reference/ against the code it documents, both ways where the code has
the list: the scenario loader's keys, every sub-command's flags, the summary JSON's fields."""

import argparse
import json
import re

import numpy as np
import pytest

from mission.cli import SUBCOMMANDS, build_parser, main
from mission.plan import build_plan
from mission.scenario import load_scenario, scenario_from_toml
from mission.scenario.raw import SECTION_KEYS
from tests.conftest import CONFIG, ROOT
from tests.docs.markdown import code_block, first_column_keys, sections

DOCS = ROOT / "docs" / "reference"


# --- scenario.md ------------------------------------------------------------------------------


def _documented_scenario_keys() -> dict[str, set[str]]:
    """Section of the loader ("" top level, "world.origin" ...) -> keys the doc's tables list."""
    docs = sections((DOCS / "scenario.md").read_text(encoding="utf-8"))
    found: dict[str, set[str]] = {}
    for title, body in docs.items():
        m = re.fullmatch(r"\[{1,2}(\w+)\]{1,2}", title.strip("`"))
        if title == "Top level":
            name = ""
        elif m:
            name = m.group(1)
        else:
            continue
        for key in first_column_keys(body):
            head, _, tail = key.partition(".")
            if tail:  # origin.lat -> section world.origin, key lat
                found.setdefault(f"{name}.{head}", set()).add(tail)
            else:
                found.setdefault(name, set()).add(key)
    return found


def test_every_scenario_key_the_loader_accepts_is_documented_and_nothing_else():
    documented = _documented_scenario_keys()
    assert set(documented) == set(SECTION_KEYS), "docs/reference/scenario.md: tables differ from the loader's"
    for section, keys in SECTION_KEYS.items():
        where = f"[{section}]" if section else "top level"
        assert documented[section] - keys == set(), f"scenario.md {where} documents keys the loader refuses"
        assert keys - documented[section] == set(), f"scenario.md {where} misses keys the loader accepts"


def test_every_documented_default_is_the_loaders(tmp_path):
    """The defaults column of [guidance], [sim], [leaders] and the vehicle's altitude/aircraft/
    orbit_direction, read back through the real loader from a scenario that omits them."""
    text = code_block((DOCS / "scenario.md").read_text(encoding="utf-8"), "A first scenario", "toml")
    s = scenario_from_toml(re.sub(r"\nduration = .*", "", text), source="first.toml")
    docs = sections((DOCS / "scenario.md").read_text(encoding="utf-8"))

    def default(section: str, key: str) -> str:
        for line in docs[section].splitlines():
            if line.startswith(f"| `{key}` |"):
                return line.replace("\\|", "/").split("|")[4].strip()
        raise AssertionError(f"{section}: no row for {key}")

    assert default("[guidance]", "graph") == f'`"{s.guidance.graph}"`'
    assert default("[guidance]", "rate_hz") == f"`{s.guidance.rate_hz}`"
    assert default("[sim]", "duration") == f"`{s.sim.duration_s}`"
    assert default("[sim]", "dt") == f"`{s.sim.dt_s}`"
    follower = s.vehicle(2)
    assert default("[[vehicle]]", "aircraft") == f'`"{follower.aircraft}"`'
    assert default("[[vehicle]]", "orbit_direction") == f'`"{s.vehicle(1).orbit_direction}"`'
    with_leaders = scenario_from_toml(text + "\n[leaders]\n", source="first.toml")
    assert default("[leaders]", "beta") == f"`{with_leaders.leaders.beta}`"
    assert default("[leaders]", "alpha") == f"`{with_leaders.leaders.alpha}`"
    no_altitude = scenario_from_toml(re.sub(r"\naltitude = .*", "", text), source="first.toml")
    assert default("[[vehicle]]", "altitude") == f"`{no_altitude.vehicle(1).altitude_m}`"


def test_the_first_scenario_in_the_docs_and_the_readme_loads_and_passes_check():
    from mission.check import certify

    doc = code_block((DOCS / "scenario.md").read_text(encoding="utf-8"), "A first scenario", "toml")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert f"```toml\n{doc}```" in readme, "README.md's first scenario differs from docs/reference/scenario.md's"
    assert len(doc.splitlines()) <= 30
    scenario = scenario_from_toml(doc, source="first.toml", default_name="first")
    assert [v.role for v in scenario.vehicles] == ["leader", "follower"]
    findings = certify(build_plan(scenario))
    assert not [f.line() for f in findings if f.status == "fail"]


def test_every_toml_example_in_the_scenario_reference_is_a_valid_table():
    """Each section's example, spliced into the first scenario in place of that table, loads."""
    text = (DOCS / "scenario.md").read_text(encoding="utf-8")
    base = code_block(text, "A first scenario", "toml")
    blocks = re.findall(r"^```toml\n(.*?)^```", text, re.S | re.M)[1:]
    assert len(blocks) >= 8
    for block in blocks:
        if block.startswith("schema"):
            scenario_from_toml(block + base.replace("schema = 1\n", ""), source="example")
        elif block.startswith("[[vehicle]]"):
            scenario_from_toml(base + "\n" + block, source="example")
        else:
            table = block.splitlines()[0]
            head, sep, _rest = base.partition(table + "\n")
            if sep:  # the first scenario has this table: replace it
                rest = _rest.split("\n[", 1)
                spliced = head + block + ("\n[" + rest[1] if len(rest) > 1 else "")
            else:
                spliced = base + "\n" + block
            if table == "[leaders]":
                spliced = spliced.replace("orbit_radius = 250.0", "")
            scenario_from_toml(spliced, source=f"example {table}")


def test_every_config_file_the_reference_lists_exists_and_loads():
    docs = sections((DOCS / "scenario.md").read_text(encoding="utf-8"))
    listed = first_column_keys(docs["The files in `config/`"])
    assert {p.name for p in CONFIG.glob("*.toml")} <= listed
    for name in listed:
        path = ROOT / name if "/" in name else CONFIG / name
        load_scenario(path)


# --- cli.md -----------------------------------------------------------------------------------


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_every_subcommand_and_flag_is_documented():
    docs = sections((DOCS / "cli.md").read_text(encoding="utf-8"))
    parsers = _subparsers()
    assert set(parsers) == set(SUBCOMMANDS)
    for name, parser in parsers.items():
        body = docs.get(f"mission {name}")
        assert body is not None, f"docs/reference/cli.md has no '## mission {name}'"
        rows = first_column_keys(body)
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings:
                if flag.startswith("--"):
                    assert any(r == flag or r.startswith(flag + " ") for r in rows), f"mission {name} {flag}"


def test_every_documented_flag_exists():
    docs = sections((DOCS / "cli.md").read_text(encoding="utf-8"))
    for name, parser in _subparsers().items():
        flags = {f for a in parser._actions for f in a.option_strings}
        for row in first_column_keys(docs[f"mission {name}"]):
            if row.startswith("--"):
                assert row.split()[0] in flags, (
                    f"cli.md documents mission {name} {row.split()[0]}, which does not exist"
                )


# --- summary.md -------------------------------------------------------------------------------


def _summary_fields() -> dict[str, dict[str, str]]:
    """Table -> field -> its 'in' column (sim / swarm / all ...)."""
    docs = sections((DOCS / "summary.md").read_text(encoding="utf-8"))
    out: dict[str, dict[str, str]] = {}
    for title in ("Top level", "Vehicle", "Lost", "Faults"):
        fields = {}
        header = None
        for line in docs[title].splitlines():
            if not line.startswith("|") or set(line) <= set("|-: "):
                continue
            cells = [c.strip() for c in line.replace("\\|", "/").strip().strip("|").split("|")]
            if header is None:
                header = cells
                continue
            name = re.findall(r"`([^`]+)`", cells[0])[0]
            fields[name] = cells[header.index("in")] if "in" in header else "swarm"
        out[title] = fields
    return out


def test_the_sim_summary_has_exactly_the_documented_fields(tmp_path, capsys):
    out = tmp_path / "summary.json"
    code = main(["sim", str(CONFIG / "case1.toml"), "--duration", "5", "--engine", "numpy", "--json", str(out)])
    assert code in (0, 1)  # 5 s is too short to converge: exit 1 is the documented answer
    summary = json.loads(out.read_text())
    fields = _summary_fields()
    sim_top = {k for k, v in fields["Top level"].items() if v in ("all", "sim")}
    sim_vehicle = {k for k, v in fields["Vehicle"].items() if v in ("all", "sim")}
    assert set(summary) == sim_top
    assert set(summary["gains"]) == {"c1", "c2", "source"}
    for row in summary["vehicles"]:
        assert set(row) == sim_vehicle


def test_the_sim_summary_in_wind_has_exactly_the_documented_fields(tmp_path, capsys):
    """With [wind] the sim summary adds exactly the fields documented as "... in wind" for sim."""
    out = tmp_path / "summary.json"
    code = main(["sim", str(CONFIG / "wind.toml"), "--duration", "5", "--engine", "numpy", "--json", str(out)])
    assert code in (0, 1)
    summary = json.loads(out.read_text())
    fields = _summary_fields()

    def sim(table):
        return {k for k, v in fields[table].items() if v in ("all", "sim", "all, in wind", "sim, in wind")}

    assert set(summary) == sim("Top level")
    assert set(summary["wind"]) == {"speed", "from_deg", "design_speed", "turbulence", "seed", "mode", "band"}
    for row in summary["vehicles"]:
        assert set(row) == sim("Vehicle")


def test_the_swarm_summary_fields_are_documented():
    """`swarm_summary` (what `mission swarm` and `mission report` print) on tracks of a flown
    circle: every field it writes is in the doc, and every 'all' field is in it."""
    from mission.faults.measure import apply_to_summary
    from mission.report.summary import Track, swarm_summary

    plan = build_plan(load_scenario(CONFIG / "case1.toml"))
    t = np.arange(0.0, 60.0, 0.05)
    tracks = {}
    for k, vp in enumerate(plan.vehicles):
        r, w = vp.radius_expected, vp.omega_root
        ang = w * t + k
        x, y = r * np.cos(ang), r * np.sin(ang)
        out = None if vp.role == "leader" else vp.out_neighbour
        n = t.size
        # The last aircraft's log ends without a stop record: it is reported lost (killed).
        events = [] if k == len(plan.vehicles) - 1 else [{"t": 60.0, "event": "stopped"}]
        tracks[vp.id] = Track(
            vp.id, t, t, x, y, np.full(n, w), np.zeros(n), out, vp.root_leader, events, 0, 0, n,
            [out] * n, [vp.root_leader] * n, z=np.full(n, 100.0 + 10 * k), clock=t,
        )  # fmt: skip
    summary, _ = swarm_summary(plan, tracks, "swarm-mock", 60.0)
    apply_to_summary(summary, [], tracks, plan, 1.0)
    fields = _summary_fields()
    assert set(summary) <= set(fields["Top level"])
    assert {k for k, v in fields["Top level"].items() if v == "all"} <= set(summary)
    for row in summary["vehicles"]:
        assert set(row) <= set(fields["Vehicle"])
        assert {k for k, v in fields["Vehicle"].items() if v == "all"} <= set(row)
    assert summary["converged"] is True  # judged over the five still flying
    assert [lost["id"] for lost in summary["lost"]] == [plan.vehicles[-1].id]
    assert summary["vehicles"][-1]["lost"] is True
    assert summary["min_separation_pair"] is not None


def test_the_fault_and_lost_fields_are_the_codes():
    """The keys measure_faults and lost_aircraft write, read from their source."""
    import inspect

    from mission.faults import measure

    src = inspect.getsource(measure)
    written = set(re.findall(r'entry\["(\w+)"\]', src)) | {"at", "action", "id", "duration", "note"}
    assert written == set(_summary_fields()["Faults"])
    assert set(re.findall(r'r\["(lost\w*)"\]', src)) <= set(_summary_fields()["Vehicle"])
    assert set(_summary_fields()["Lost"]) == {"id", "at", "why"}


@pytest.mark.parametrize("doc", ["scenario.md", "cli.md", "summary.md", "mavlink.md", "bus.md"])
def test_reference_file_exists(doc):
    assert (DOCS / doc).is_file()
