"""The explorer's state and address, its computations against the CLI's, and the command's
bad input (no browser here: tests/test_explore_browser.py drives one)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import flexmodel
from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.face.cli import main
from flexmodel.face.explore.state import ExploreState, parameter_range


def test_query_round_trip() -> None:
    """A state's address gives the same state back (angles in degrees, parameters by name)."""
    m = flexmodel.load_model("arm3")
    st = ExploreState.from_query(m, "theta2=31.4&theta3=-47.2&theta4=12.5&m4=0.13&law=structured")
    assert st.angles_deg == {"theta2": 31.4, "theta3": -47.2, "theta4": 12.5}
    assert st.parameters.m4 == 0.13 and st.law == "structured"
    assert st.config["theta4"] == math.radians(12.5)
    back = ExploreState.from_query(m, st.query())
    assert back.query() == st.query()
    assert "m4=0.13" in st.url("http://h/explore")


def test_bad_query_is_refused() -> None:
    m = flexmodel.load_model("flebot2")
    with pytest.raises(ConfigurationError, match="unknown query parameter 'bogus'"):
        ExploreState.from_query(m, "bogus=1")
    with pytest.raises(ConfigurationError, match="law must be one of"):
        ExploreState.from_query(m, "law=pid")
    with pytest.raises(ParameterError):
        ExploreState.from_query(m, "GJ2=-3")


def test_parameter_range_holds_the_value() -> None:
    m = flexmodel.load_model("flebot2")
    p = m.Params().with_values({"GJ2": 500.0})
    lo, hi = parameter_range(p, "GJ2")
    assert lo == pytest.approx(32.17 / 3) and hi == 500.0
    lo, hi = parameter_range(m.Params(), "g")
    assert lo == pytest.approx(9.80665 / 3) and hi == pytest.approx(3 * 9.80665)


def test_numbers_are_the_cli_s(capsys) -> None:  # type: ignore[no-untyped-def]
    """The numbers panel's frequencies and poles are those `flexmodel modes/poles --json` print."""
    import json

    from flexmodel.face.explore import compute

    m = flexmodel.load_model("flebot2")
    st = ExploreState.from_query(m, "theta2=-33.3&theta3=71.9&EI3=11.7")
    n = compute.numbers(st)
    args = ["--theta2", "-33.3", "--theta3", "71.9", "--set", "EI3=11.7", "--json"]
    assert main(["modes", *args]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert main(["poles", *args]) == 0
    poles = json.loads(capsys.readouterr().out)
    np.testing.assert_array_equal(n.clamped_rad_s, modes["clamped_rad_s"])
    np.testing.assert_array_equal(n.free_rad_s, modes["free_rad_s"])
    assert [p[0] for p in n.poles] == [q["real"] for q in poles["modes"]]  # type: ignore[index]
    assert n.zeta == [q["zeta"] for q in poles["modes"]]


def test_explore_command_bad_port(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["explore", "--port", "70000", "--no-browser"]) == 2
    assert "--port must be in [0, 65535]" in capsys.readouterr().err
