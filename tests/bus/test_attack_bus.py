"""bench/attack_bus.py, short and seeded, against a real secure router: nothing gets through."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.bus.helpers import REPO


@pytest.mark.integration
@pytest.mark.slow
def test_a_router_key_holder_gets_nothing_through_a_signed_bus(tmp_path):
    out = tmp_path / "attack.json"
    run = subprocess.run(
        [sys.executable, str(REPO / "bench" / "attack_bus.py"), "--quick", "--seed", "7", "--json", str(out)],
        capture_output=True, text=True, timeout=240, cwd=REPO,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    report = json.loads(out.read_text())
    assert report["signed"] is True
    # Every attack was made, and the victim refused it for the reason it should.
    assert all(report["sent"][a] > 0 for a in ("presence", "spoof", "takeover", "recorded_session", "stale"))
    assert report["got_through"] == dict.fromkeys(report["got_through"], 0), report
    dropped = report["victim_dropped"]
    assert dropped.get("bad_signature", 0) > 0 and dropped.get("unsigned", 0) > 0 and dropped.get("stale", 0) > 0
    assert report["genuine_accepted"] > 20  # the genuine aircraft 3 kept being heard
    # Unproven presence and unsigned peers are said, not silent.
    assert "presence token is held, but nobody proved to be aircraft 3" in run.stderr
    assert "unsigned" in run.stderr
