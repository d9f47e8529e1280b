import os
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"

# CI machines are slow and noisy: property tests check behaviour, never speed.
settings.register_profile("ci", deadline=None, max_examples=60)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="module")
def router():
    """One `mission bus` router subprocess per test module, ended by its pid."""
    from tests.bus.helpers import start_router, stop

    r = start_router()
    try:
        yield r
    finally:
        assert stop(r.proc) == 0, "mission bus did not stop cleanly on SIGTERM"
