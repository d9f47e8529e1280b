import pytest

from tests.bus.helpers import start_router, stop


@pytest.fixture(scope="module")
def router():
    """One `mission bus` router subprocess per test module, ended by its pid."""
    r = start_router()
    try:
        yield r
    finally:
        assert stop(r.proc) == 0, "mission bus did not stop cleanly on SIGTERM"
