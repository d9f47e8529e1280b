"""`mission check --tune --write` and `mission sweep --compare-designed`, run in this process."""

import json
import math

from mission.cli import main
from mission.scenario import load_scenario
from mission.sweep.compare import compare_designed, compare_table

BUILTIN = "mission/scenario/builtin.toml"


def test_check_tune_writes_a_scenario_whose_followers_fly_their_designed_gains(tmp_path, capsys):
    out = tmp_path / "tuned.toml"
    js = tmp_path / "check.json"
    code = main(["check", BUILTIN, "--tune", "--graph", "fastest-certified", "--duration", "60",
                 "--write", str(out), "--json", str(js)])  # fmt: skip
    text = capsys.readouterr().out
    assert f"wrote {out}" in text and "INFO tune vehicle 2: designed C1 =" in text
    assert "aircraft vehicle 4: edge 4->" in text
    assert code == 1  # 60 s is too short to converge: the flight lines fail, the design still stands
    sc = load_scenario(out)
    assert sc.guidance.graph == "fastest-certified"
    assert all(v.gains is not None for v in sc.vehicles if v.role == "follower")
    per = json.loads(js.read_text())["gains"]["per_vehicle"]
    assert {k: (v["c1"], v["c2"]) for k, v in per.items()} == {str(v.id): v.gains for v in sc.vehicles if v.gains}


def test_write_without_tune_is_refused(tmp_path, capsys):
    assert main(["check", BUILTIN, "--write", str(tmp_path / "x.toml")]) == 2
    assert "--write and --refine need --tune" in capsys.readouterr().err


def test_compare_flies_both_arms_over_the_same_scenes():
    r = compare_designed(load_scenario(BUILTIN), 3, 120.0, 0.02, seed=1)
    n = r["scenes"]["flown"]
    assert n + len(r["scenes"]["dropped"]) == 3 and n >= 1
    for arm in ("uniform", "designed"):
        a = r[arm]
        assert 0.0 <= a["converged_fraction"] <= 1.0 and math.isfinite(a["worst_band_pct"])
        assert all(len(t) == n for t in a["per_vehicle_t_converged"].values())
    assert all(s["gains"].get("per_vehicle") for s in r["designed"]["per_scene"])
    assert not any(s["gains"].get("per_vehicle") for s in r["uniform"]["per_scene"])
    assert "designed" in compare_table(r)


def test_compare_in_wind_flies_every_scene_in_its_wind():
    r = compare_designed(load_scenario(BUILTIN), 2, 30.0, 0.05, seed=1, wind=(5.0, 2))
    assert r["wind"] == {"speed": 5.0, "directions": 2}
    assert "wind 5 m/s" in compare_table(r)


def test_the_designed_arm_is_refined_by_flight_as_check_tune_refine_is():
    import dataclasses

    from mission.check.refine import REFINE_DT_S, refine_by_flight
    from mission.plan import build_plan
    from mission.plan.design import design_plan
    from mission.sweep.scenes import perturb, scene_rng

    sc = load_scenario(BUILTIN)
    r = compare_designed(sc, 1, 200.0, 0.05, seed=3)
    assert r["refined"] is True and r["scenes"]["flown"] == 1
    nominal = build_plan(sc)
    base = dataclasses.replace(sc, guidance=dataclasses.replace(sc.guidance, c1=nominal.c1, c2=nominal.c2))
    plan = dataclasses.replace(build_plan(perturb(base, scene_rng(3, 0), 10.0, math.pi)), vehicle_gains=())
    want = refine_by_flight(design_plan(plan, "mock"), "mock", 200.0, REFINE_DT_S).plan.gains_summary()
    assert r["designed"]["per_scene"][0]["gains"]["per_vehicle"] == want["per_vehicle"]
    unrefined = compare_designed(sc, 1, 200.0, 0.05, seed=3, refine=False)
    assert unrefined["refined"] is False
