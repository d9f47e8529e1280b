"""The sweep itself: the physics it reports, the certificate, and the same answer on Dask."""

import math

import pytest

from mission.check import certify
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.sim.run import simulate
from mission.sweep import SweepSettings, run_sweep
from mission.sweep import run as sweep_run
from mission.sweep.aggregate import cell_summary
from mission.sweep.evaluate import PairResult
from tests.conftest import CONFIG

SMALL = SweepSettings(c1=(0.7, 1.0), c2=(1.0, 2.0), n_scenes=3, duration_s=20.0, dt_s=0.01, seed=5)


@pytest.fixture(scope="module")
def case1():
    return load_scenario(CONFIG / "case1.toml")


@pytest.fixture(scope="module")
def serial_result(case1):
    return run_sweep(case1, SMALL)


def test_unperturbed_case1_converges_at_1_1_and_oscillates_at_the_papers_1_2(case1):
    # docs/guides/paper-findings.md: (1, 1) converges in 18-29 s, (1, 2) leaves pursuers 2 and 3 oscillating.
    settings = SweepSettings(
        c1=(1.0,), c2=(1.0, 2.0), n_scenes=1, duration_s=120.0, dt_s=0.01, spread_m=0.0, heading_spread_rad=0.0
    )
    good, paper = run_sweep(case1, settings)["cells"]
    assert (good["c2"], paper["c2"]) == (1.0, 2.0)
    assert good["converged_fraction"] == 1.0 and paper["converged_fraction"] == 0.0
    assert good["certified_fraction"] == 1.0 and paper["certified_fraction"] == 0.0
    assert good["worst_edge_max_real"] < 0 < paper["worst_edge_max_real"]
    # the settling time is the last vehicle's, as `mission sim` reports it for the same run
    summary, _ = simulate(build_plan(case1), 120.0, 0.01)
    assert good["settling_median_s"] == max(v["t_converged"] for v in summary["vehicles"])
    assert good["settling_p95_s"] == good["settling_median_s"]


def test_certificate_is_mission_checks_stability_verdict(case1):
    from dataclasses import replace

    from mission.sweep.evaluate import worst_edge_max_real

    for c2 in (1.0, 2.0):
        plan = replace(build_plan(case1), c2=c2)
        stab = [f for f in certify(plan) if f.check == "stability"]
        assert (worst_edge_max_real(plan, plan.c1, c2) < 0) == all(f.status == "ok" for f in stab)
        assert worst_edge_max_real(plan, plan.c1, c2) == pytest.approx(max(f.data["max_real"] for f in stab))


def test_result_shape(serial_result):
    r = serial_result
    assert r["c1"] == [0.7, 1.0] and r["c2"] == [1.0, 2.0]
    assert r["scenes"]["requested"] == 3 and r["scenes"]["flown"] + len(r["scenes"]["dropped"]) == 3
    assert [(c["c1"], c["c2"]) for c in r["cells"]] == [(0.7, 1.0), (0.7, 2.0), (1.0, 1.0), (1.0, 2.0)]
    for c in r["cells"]:
        assert c["scenes"] == r["scenes"]["flown"]
        assert 0 <= c["converged_fraction"] <= 1 and 0 <= c["certified_fraction"] <= 1


def test_chunking_does_not_change_the_result(case1, serial_result, monkeypatch):
    monkeypatch.setattr(sweep_run, "TARGET_CHUNKS", 1)
    assert run_sweep(case1, SMALL) == serial_result


@pytest.mark.integration
def test_dask_local_cluster_gives_the_same_result_as_the_plain_run(case1, serial_result):
    from mission.sweep.cluster import dask_client

    seen = []
    with dask_client(n_workers=2) as client:
        assert len(client.nthreads()) == 2
        distributed = run_sweep(case1, SMALL, client=client, progress=seen.append)
    assert distributed == serial_result
    assert seen and seen[-1] == 1.0


def test_cell_summary_counts_and_percentiles():
    rs = [
        PairResult(0, 0, True, 10.0, True, -0.2),
        PairResult(0, 1, True, 30.0, True, -0.1),
        PairResult(0, 2, False, math.nan, False, 0.3),
        PairResult(0, 3, False, math.nan, False, math.inf),
    ]
    c = cell_summary(1.0, 2.0, rs)
    assert c["converged_fraction"] == 0.5 and c["certified_fraction"] == 0.5
    assert c["settling_median_s"] == 20.0 and c["settling_p95_s"] == 29.0
    assert c["worst_edge_max_real"] is None  # an edge without equilibrium: no finite worst
    assert c["no_equilibrium_fraction"] == 0.25
    c = cell_summary(1.0, 2.0, rs[:3])
    assert c["worst_edge_max_real"] == 0.3 and c["no_equilibrium_fraction"] == 0.0
    assert cell_summary(1.0, 2.0, rs[2:3])["settling_median_s"] is None
