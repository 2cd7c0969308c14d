"""Shared test fixtures."""

import mujoco
import pytest


@pytest.fixture(autouse=True)
def _no_leaked_callback():
    """Every test starts and ends with no MuJoCo passive callback installed (the callback is
    process-wide, so a leak would change the physics of every later test)."""
    mujoco.set_mjcb_passive(None)
    yield
    leaked = mujoco.get_mjcb_passive()
    mujoco.set_mjcb_passive(None)
    assert leaked is None, f"a passive callback was left installed: {leaked!r}"
