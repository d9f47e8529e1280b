"""`mission sweep` as a user runs it: a real process, a real Dask LocalCluster."""

import json
import subprocess
import sys

import pytest

from tests.conftest import CONFIG

# each test runs `mission sweep` as a process
pytestmark = pytest.mark.integration


def mission(*args):
    return subprocess.run([sys.executable, "-m", "mission.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--c1", "1:2", "--c2", "1:2:3"], "--c1 '1:2': expected A:B:N"),
        (["--c1", "1:2:3", "--c2", "3:2:3"], "--c2 '3:2:3': B must be >= A"),
        (["--c1", "0:2:3", "--c2", "1:2:3"], "gains must be > 0"),
        (["--c1", "1:2:3", "--c2", "1:2:3", "--scenes", "0"], "--scenes 0"),
        (["--c1", "1:2:3", "--c2", "1:2:3", "--spread", "-1"], "--spread"),
    ],
)
def test_bad_specs_are_one_line_and_exit_2(flags, words):
    args = ["sweep", str(CONFIG / "case1.toml"), "--scenes", "2", "--duration", "5", *flags]
    res = mission(*args)
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and words in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_missing_scenario_is_one_line():
    res = mission("sweep", "no-such.toml", "--c1", "1:1:1", "--c2", "1:1:1", "--scenes", "1")
    assert res.returncode == 2 and "no such scenario file" in res.stderr and res.stderr.count("\n") == 1


@pytest.mark.integration
def test_sweep_on_a_local_cluster_writes_json_table_and_figure(tmp_path):
    out = tmp_path / "sweep.json"
    res = mission(
        "sweep",
        str(CONFIG / "case1.toml"),
        "--c1",
        "0.5:1.5:2",
        "--c2",
        "1:2:2",
        "--scenes",
        "2",
        "--duration",
        "10",
        "--seed",
        "3",
        "--workers",
        "2",
        "--json",
        str(out),
        "--plot",
        str(tmp_path / "fig"),
    )
    assert res.returncode == 0, res.stderr
    result = json.loads(out.read_text())
    assert result["seed"] == 3 and result["c1"] == [0.5, 1.5] and result["c2"] == [1.0, 2.0]
    assert len(result["cells"]) == 4
    assert "converged fraction" in res.stdout
    png = tmp_path / "fig" / "sweep_converged.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.integration
@pytest.mark.slow
def test_sweep_on_a_real_dask_cluster_equals_the_local_cluster(tmp_path):
    """`dask scheduler` and `dask worker` as separate processes on loopback (a real cluster in
    miniature), then `mission sweep --scheduler ADDRESS`: the same JSON as the default LocalCluster."""
    import os
    import signal
    import time

    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [*dask, "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        deadline = time.monotonic() + 60
        while not sched_file.exists() or not sched_file.read_text().strip():  # readiness: the file it writes
            assert procs[0].poll() is None and time.monotonic() < deadline, "dask scheduler did not come up"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(
            subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1", "--nthreads", "1"]
                + ["--no-dashboard", "--host", "127.0.0.1"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        common = ["sweep", str(CONFIG / "case1.toml"), "--c1", "0.5:1.5:2", "--c2", "1:2:2", "--scenes", "2"]
        common += ["--duration", "10", "--seed", "4"]
        # the client waits for the worker: the sweep's first task runs once it has joined
        remote = mission(*common, "--scheduler", address, "--json", str(tmp_path / "remote.json"))
        assert remote.returncode == 0, remote.stderr
        local = mission(*common, "--workers", "1", "--json", str(tmp_path / "local.json"))
        assert local.returncode == 0, local.stderr
        assert json.loads((tmp_path / "remote.json").read_text()) == json.loads((tmp_path / "local.json").read_text())
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait(5)


def test_unreachable_scheduler_is_one_line():
    res = mission(
        "sweep", str(CONFIG / "case1.toml"), "--c1", "1:1:1", "--c2", "1:1:1", "--scenes", "1", "--duration", "1",
        "--scheduler", "tcp://127.0.0.1:9",
    )  # fmt: skip
    assert res.returncode == 2 and "cannot reach a Dask scheduler" in res.stderr
    assert res.stderr.strip().count("\n") == 0 and "Traceback" not in res.stderr
