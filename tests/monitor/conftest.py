from tests.bus.conftest import router  # noqa: F401  (one `mission bus` per module)
