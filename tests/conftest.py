"""Shared fixtures: the ngspice executable (skip without it, unless CI requires it), and
hypothesis made deterministic: the same examples on every run and machine."""
import os

import pytest
from hypothesis import settings

from analog.ngspice import find_ngspice

# derandomize: examples seeded from each test's own code, so a failure on CI fails the
# same way on a laptop; no example database (a stored failure would change the next run),
# no reproduction blob (only useful with a random seed), no per-example deadline (a
# wall-clock limit fails on a loaded machine; pytest-timeout bounds a hang)
settings.register_profile("deterministic", derandomize=True, database=None, print_blob=False,
                          deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))


@pytest.fixture(scope="session")
def ngspice() -> str:
    """Path of ngspice; skips the test if absent, fails if ``ISD_REQUIRE_NGSPICE=1``."""
    path = find_ngspice()
    if path is None:
        if os.environ.get("ISD_REQUIRE_NGSPICE") == "1":
            pytest.fail("ngspice is required (ISD_REQUIRE_NGSPICE=1) but not on PATH")
        pytest.skip("ngspice not installed")
    return path
