"""Shared fixtures of the Drake tests: one converted Panda cache per test session, in a temporary
folder (the user's ~/.cache is never touched)."""

import pytest


@pytest.fixture(scope="session")
def panda_cache_root(tmp_path_factory):
    """Root folder holding the session's converted Panda (converted on first use)."""
    pytest.importorskip("pydrake")
    from diagrams.panda import panda_cache

    root = tmp_path_factory.mktemp("snmode-cache")
    panda_cache(root)
    return root
