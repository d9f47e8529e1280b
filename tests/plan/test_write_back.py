"""Designed gains written back into a scenario's text (mission.plan.write_back)."""

from pathlib import Path

from mission.plan import build_plan
from mission.plan.write_back import with_gains
from mission.scenario.loader import scenario_from_toml

BUILTIN = Path("mission/scenario/builtin.toml")


def test_gains_and_graph_are_written_and_the_file_still_loads_with_its_comments():
    text = BUILTIN.read_text(encoding="utf-8")
    out = with_gains(text, {2: (0.2, 0.08), 5: (0.0135, 0.1491)}, "fastest-certified")
    sc = scenario_from_toml(out, source="tuned.toml")
    assert sc.vehicle(2).gains == (0.2, 0.08) and sc.vehicle(5).gains == (0.0135, 0.1491)
    assert sc.vehicle(3).gains is None and sc.guidance.graph == "fastest-certified"
    assert "# damaged aileron" in out and out.count("graph =") == 1
    plan = build_plan(sc)
    assert plan.gains_of(2) == (0.2, 0.08) and plan.gains_of(3) == (plan.c1, plan.c2)


def test_writing_again_replaces_the_old_gains_wherever_they_are_in_the_table():
    text = 'schema = 1\nname = "x"\n[world]\ntarget = [0.0, 0.0]\n\n[[vehicle]]\ngains = [1.0, 1.0]\nid = 2\n'
    out = with_gains(with_gains(text, {2: (0.5, 0.25)}), {2: (0.3, 0.1)})
    assert out.count("gains =") == 1 and "gains = [0.3, 0.1]" in out


def test_a_graph_without_a_guidance_table_goes_before_the_first_table():
    text = "schema = 1\n[world]\ntarget = [0.0, 0.0]\n"
    out = with_gains(text, {}, "fastest-certified")
    assert out.index("[guidance]") < out.index("[world]") and out.startswith("schema = 1\n")
