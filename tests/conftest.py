"""Shared fixtures: seeded random configurations and parameter sets."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import flexmodel
from flexmodel.core.params import Parameters

ROOT = Path(__file__).resolve().parent.parent
# the on-disk cache of flexmodel (subspace maps): fresh for every test session
os.environ["FLEXMODEL_CACHE"] = tempfile.mkdtemp(prefix="flexmodel-cache-")
# the independent reference models live in tests/independent/
sys.path.insert(0, str(Path(__file__).resolve().parent))

#: The paper's robot, FLEBOT II (robots/flebot2.toml).
MODEL = flexmodel.load_model("flebot2")


def random_params(rng: np.random.Generator, spread: float = 0.5) -> Parameters:
    """Table 1 with every value scaled by exp(U(-spread, spread))."""
    base = MODEL.Params()
    values = {
        name: getattr(base, name) * float(np.exp(rng.uniform(-spread, spread)))
        for name in MODEL.Params.NAMES
    }
    return base.with_values(values)


def random_configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    """n pairs (theta2, theta3) uniform on the torus (-pi, pi]^2 [rad]."""
    return rng.uniform(-np.pi, np.pi, size=(n, 2))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


#: Skips that must not pass green in CI: a missing compiler or python-control
#: would leave the compiled kernels or the LAPACK cross-checks untested.
#: With FLEXMODEL_REQUIRE_ALL=1 (set by .ci/run) such a skip is a failure.
REQUIRED_SKIPS = (
    "C compiler",
    "gcc",
    "'control'",
    "explore browser test needs",
    "pinocchio test needs",
)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):  # type: ignore[no-untyped-def]
    outcome = yield
    rep = outcome.get_result()
    if not rep.skipped or os.environ.get("FLEXMODEL_REQUIRE_ALL") != "1":
        return
    reason = str(rep.longrepr[2]) if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
    if "explore browser test" in reason and os.environ.get("FLEXMODEL_REQUIRE_EXPLORE") == "0":
        return  # the lower-bound run has no Panel (.ci/run)
    if "pinocchio test needs" in reason and os.environ.get("FLEXMODEL_REQUIRE_PINOCCHIO") == "0":
        return  # ... nor Pinocchio (its wheels need a newer NumPy than the lower bound)
    if any(s in reason for s in REQUIRED_SKIPS):
        rep.outcome = "failed"
        rep.longrepr = f"skipped in a run that requires it (FLEXMODEL_REQUIRE_ALL=1): {reason}"
