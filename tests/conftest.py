"""Fixtures shared by tests in several folders."""

import signal

import pytest


@pytest.fixture
def sigterm_guard():
    """A SIGTERM handler of the test's own, so that a SIGTERM the code under test fails to turn
    into an interrupt is counted (the list yielded) instead of ending pytest; restored after."""
    hits = []
    previous = signal.signal(signal.SIGTERM, lambda *_: hits.append(1))
    yield hits
    signal.signal(signal.SIGTERM, previous)
