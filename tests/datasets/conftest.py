import pytest

from snmode_drake.datasets.robottasks import ENV_VAR


@pytest.fixture(autouse=True)
def no_env_root(monkeypatch):
    """Dataset tests see no RoboTasks9 folder from the environment unless they set one."""
    monkeypatch.delenv(ENV_VAR, raising=False)
