"""Fixtures: a paced pty relay (tests/serial/relay.py) with its two ends' URLs."""

import pytest

from .relay import PtyRelay


@pytest.fixture
def relay_factory(tmp_path):
    made = []

    def factory(baud: int) -> PtyRelay:
        relay = PtyRelay(tmp_path, baud)
        made.append(relay)
        return relay

    yield factory
    for relay in made:
        relay.close()
