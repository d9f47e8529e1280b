"""Every bench script runs with --quick and writes its figures under the documented names.

Benchmarks, not timed tests: values are only checked to be real numbers of the right kind."""

import json
import math
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

BENCH = ROOT / "bench"


def run_bench(name, *args, timeout=600):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, str(BENCH / name), *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT
    )


def positive(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def fraction(value):
    return isinstance(value, (int, float)) and 0.0 <= value <= 1.0


def check_sim(r):
    for engine in ("numba", "numpy", "python"):
        assert set(r["mvs"][engine]) == {"10", "1000", "10000"}
        assert all(positive(v) for v in r["mvs"][engine].values())
    assert positive(r["montecarlo_s"]) and r["montecarlo_scenarios"] > 0
    assert 0 <= r["montecarlo_converged"] <= r["montecarlo_scenarios"]
    assert positive(r["sweep_pairs_per_s"]["numba"]) and positive(r["sweep_pairs_per_s"]["lanes"])


def check_kernel(r):
    assert set(r["cpu_ns"]) == {"numba", "lanes", "numba_wind", "lanes_wind"}
    assert all(positive(v) for v in r["cpu_ns"].values())
    assert r["build"] == "host" and r["cpu"]
    tiles = {"_integrate_tile", "_lanes_tile", "numba_wind._wind_tile", "lanes_wind._wind_tile"}
    assert set(r["asm"]) == tiles, "a kernel's tile function is missing from the asm dump"
    for lanes in ("_lanes_tile", "lanes_wind._wind_tile"):  # the lanes divide in packed registers
        c = r["asm"][lanes]
        assert c["div"] > 0 and c["zmm"] + c["ymm"] + c["xmm"] > 0


def check_swarm(r):
    assert r["sizes"], "no swarm size flown"
    for n, size in r["sizes"].items():
        assert int(n) > 0 and fraction(size["deadlines_met"]) and fraction(size["deadlines_met_steady"])
        assert positive(size["tick_us_p50"]) and size["tick_us_p99"] >= size["tick_us_p50"]
        assert positive(size["ticks"]) and positive(size["cpu_agent_pct"])
        assert 0 <= size["stopping_missed"] <= size["stopping_ticks"]
        assert 0.0 <= size["machine_idle_pct"] <= 100.0 and 0.0 <= size["machine_steal_pct"] <= 100.0
    assert r["largest_99"] is None or str(r["largest_99"]) in r["sizes"]


def check_agent(r):
    assert r["old"] is None and r["n"] >= 2
    new = r["new"]
    assert positive(new["ticks"]) and positive(new["tick_us_p50"]) and new["tick_us_p99"] >= new["tick_us_p50"]
    assert positive(new["cpu_us_per_tick"]) and positive(new["cpu_agent_pct_at_20hz"])
    assert new["peers_heard"] == r["n"] - 1
    assert positive(new["phases_us"]["bus.poll"]) and positive(new["phases_us"]["core.step"])


def check_jsbsim(r):
    assert positive(r["cpu_ratio"]) and positive(r["wall_ratio"])
    assert positive(r["bare_x"]["cpu"]) and positive(r["loops_x"]["wall"])
    assert all(positive(v) for v in r["aggregate_sim_s_per_s"].values())


def check_bus(r):
    for mode in ("raw", "bus"):
        assert positive(r["latency_us"][mode]["p50"]) and r["latency_us"][mode]["p99"] >= r["latency_us"][mode]["p50"]
    assert positive(r["flood"]["published_per_s"]) and fraction(r["flood"]["delivered_ratio"])
    assert r["mesh"] and all(fraction(m["delivery_ratio"]) for m in r["mesh"].values())
    assert positive(r["signing"]["sign_us"]) and positive(r["signing"]["ingest_signed_us"])


def check_mavlink(r):
    for side in ("link", "bare"):
        assert positive(r["round_trip_us"][side]["p50"])
    assert positive(r["setpoints_per_s"]) and positive(r["vehicles_per_core"])
    assert set(r["fleet"]) == {"10", "30"} and all(positive(f["realtime_factor"]) for f in r["fleet"].values())


@pytest.mark.slow
@pytest.mark.integration
@pytest.mark.parametrize(
    "script, check",
    [
        ("bench_sim.py", check_sim),
        ("bench_kernel.py", check_kernel),
        ("bench_swarm.py", check_swarm),
        ("bench_agent.py", check_agent),
        ("bench_jsbsim.py", check_jsbsim),
        ("bench_bus.py", check_bus),
        ("bench_mavlink.py", check_mavlink),
    ],
)
def test_quick_run_writes_the_documented_figures(script, check, tmp_path):
    out = tmp_path / "figures.json"
    res = run_bench(script, "--quick", "--json", str(out))
    assert res.returncode == 0, res.stderr[-2000:]
    report = json.loads(out.read_text())
    assert report["bench"] == script.removesuffix(".py") and report["quick"] is True
    assert report["cores"] == os.cpu_count()
    check(report)


@pytest.mark.integration
@pytest.mark.parametrize(
    "script",
    [
        "bench_sim.py",
        "bench_kernel.py",
        "bench_swarm.py",
        "bench_agent.py",
        "bench_jsbsim.py",
        "bench_bus.py",
        "bench_mavlink.py",
        "bench_flood.py",
        "attack_bus.py",
    ],  # fmt: skip
)
def test_unwritable_json_path_is_refused_before_the_run(script, tmp_path):
    res = run_bench(script, "--quick", "--json", str(tmp_path / "missing" / "x.json"), timeout=120)
    assert res.returncode != 0
    assert res.stderr.strip().count("\n") == 0 and "cannot write there" in res.stderr
