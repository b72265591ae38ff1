"""Where the tests find ../shared/data (beside the repository, as in CI; never copied in)."""

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
ROBOTTASKS9 = DATA / "robottasks9"
needs_robottasks = pytest.mark.skipif(
    not ROBOTTASKS9.is_dir(),
    reason=f"RoboTasks9 files not found at {ROBOTTASKS9} (../shared/data/robottasks9)",
)
