"""Bryson's-rule weights from the model, the ``[bryson]`` table, ``--bryson`` and the deflection check.

The expected scales are written here from the descriptions (their TOML read
by the test) and from the subsystem's mass and stiffness matrices (a
generalised eigenproblem solved by SciPy), not from the module's rule.
"""

from __future__ import annotations

import json
import math
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from flexmodel.derive.description import DescriptionError, parse_description

import flexmodel as fm
from flexmodel.control import (
    LargeDeflectionWarning,
    bryson_scales,
    closed_loop,
    default_weights,
    deflection_report,
    warn_large_deflection,
)
from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.face.cli import main

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def _toml(name: str) -> dict:
    return tomllib.loads((ROBOTS / f"{name}.toml").read_text())


def _lowest_clamped(sub, config, params=None) -> float:
    """The lowest clamped frequency [rad/s] from K_ee phi = w^2 M_ee phi (SciPy)."""
    mats = sub.matrices(sub.theta(config), params)
    nj = sub.n_joints
    M, K = np.asarray(mats["M"]), np.asarray(mats["K"])
    w2 = scipy.linalg.eigh(K[nj:, nj:], M[nj:, nj:], eigvals_only=True)
    return math.sqrt(w2.min())


def test_flebot2_keeps_the_scales_its_description_states():
    table = _toml("flebot2")["bryson"]
    model = fm.load_model("flebot2")
    for name in model.subsystem_names:
        sub = model.subsystem(name)
        w = default_weights(sub)
        nj, m = sub.n_joints, sub.n_elastic
        x = [table["theta"]] * nj + [table["e"]] * m + [table["dtheta"]] * nj
        x += [table["de"]] * m + [table["u"]] * nj
        np.testing.assert_array_equal(np.diag(w.Q), 1.0 / np.square(x))
        np.testing.assert_array_equal(w.Q, np.diag(np.diag(w.Q)))
        np.testing.assert_array_equal(w.R, np.eye(nj) / table["v"] ** 2)
    # a --set of a length does not move them (they are stated, not derived)
    sub = model.subsystem("horizontal")
    par = model.Params().with_values({"l3": 0.6})
    np.testing.assert_array_equal(default_weights(sub, par).Q, default_weights(sub).Q)


def test_a_robot_without_the_table_gets_them_from_its_lengths_and_frequency():
    desc = _toml("arm3")
    assert "bryson" not in desc
    lengths = {
        e["link"]: desc["parameters"][e["length"]]["value"] for e in desc["chain"] if "link" in e
    }
    model = fm.load_model("arm3")
    for name in model.subsystem_names:
        sub = model.subsystem(name)
        s = bryson_scales(sub)
        links = [model.metadata.coordinate(c).link for c in sub.coordinates[sub.n_joints :]]
        e = np.array([0.01 * lengths[k] for k in links])
        np.testing.assert_allclose(s["e"], e, rtol=1e-15)
        omega = _lowest_clamped(sub, dict.fromkeys(sub.configuration, 0.0))
        np.testing.assert_allclose(s["de"], e * omega, rtol=1e-10)
        for key, value in (("theta", 0.1), ("dtheta", 1.0), ("u", 1.0), ("v", 10.0)):
            np.testing.assert_array_equal(s[key], np.full(sub.n_joints, value))
    # they follow the parameters: twice the length of the first link, twice its scale
    sub = model.subsystem("horizontal")
    first = next(e for e in desc["chain"] if "link" in e)
    par = model.Params().with_values({first["length"]: 2 * lengths[first["link"]]})
    links = [model.metadata.coordinate(c).link for c in sub.coordinates[sub.n_joints :]]
    i = links.index(first["link"])
    assert bryson_scales(sub, par)["e"][i] == pytest.approx(0.02 * lengths[first["link"]])


def test_the_single_link_scales_follow_its_length():
    desc = _toml("single_link")
    model = fm.load_model("single_link")
    sub = model.subsystem(model.subsystem_names[0])
    (link,) = [e for e in desc["chain"] if "link" in e]
    L = (
        desc["parameters"][link["length"]]["value"]
        if isinstance(link["length"], str)
        else link["length"]
    )
    s = bryson_scales(sub)
    np.testing.assert_allclose(s["e"], 0.01 * L, rtol=1e-15)
    np.testing.assert_allclose(s["de"], 0.01 * L * _lowest_clamped(sub, {}), rtol=1e-10)


PARTIAL = """
name = "bryson_partial"
[parameters]
L = { value = 0.8, unit = "m", doc = "length" }
EI = { value = 20.0, unit = "N m^2", doc = "bending stiffness" }
m = { value = 0.5, unit = "kg", doc = "tip mass" }
I = { value = 0.1, unit = "kg m^2", doc = "hub inertia" }
Lam = { value = 30.0, unit = "N m s/rad", doc = "servo gain" }
[bryson]
e = 0.02
v = 4.0
[[chain]]
joint = "theta1"
axis = "y"
inertia = "I"
servo_gain = "Lam"
[[chain]]
link = "link1"
length = "L"
EI = ["EI", "EI"]
tip_mass = "m"
coordinates = ["v1", "w1"]
"""


def test_a_partial_table_replaces_only_its_keys(tmp_path):
    path = tmp_path / "bryson_partial.toml"
    path.write_text(PARTIAL)
    model = fm.load_model(str(path))
    for name in model.subsystem_names:
        sub = model.subsystem(name)
        s = bryson_scales(sub)
        np.testing.assert_array_equal(s["e"], np.full(sub.n_elastic, 0.02))
        np.testing.assert_array_equal(s["v"], np.full(sub.n_joints, 4.0))
        np.testing.assert_array_equal(s["theta"], np.full(sub.n_joints, 0.1))
        omega = _lowest_clamped(sub, dict.fromkeys(sub.configuration, 0.0))
        np.testing.assert_allclose(s["de"], 0.02 * omega, rtol=1e-10)
        # overrides win over the table, for one call
        o = bryson_scales(sub, overrides={"e": 0.001, "de": 0.3})
        np.testing.assert_array_equal(o["e"], np.full(sub.n_elastic, 0.001))
        np.testing.assert_array_equal(o["de"], np.full(sub.n_elastic, 0.3))


@pytest.mark.parametrize(
    "table,message",
    [
        ("e = -1.0", r"\[bryson\] e must be a positive finite number \[m\], got -1.0"),
        ("de = 'fast'", r"\[bryson\] de must be a positive finite number \[m/s\]"),
        ("theta = 0", r"\[bryson\] theta must be a positive finite number \[rad\], got 0"),
        (
            "x = 1.0",
            r"\[bryson\]: unknown key 'x' \(allowed: de, dtheta, e, rotation, theta, u, v\)",
        ),
        ("v = inf", r"\[bryson\] v must be a positive finite number \[rad/s\^2\], got inf"),
    ],
)
def test_a_bad_table_is_refused(table, message):
    text = PARTIAL.replace("e = 0.02\nv = 4.0", table)
    with pytest.raises(DescriptionError, match=message):
        parse_description(text, "bad.toml")


def test_overrides_are_checked():
    sub = fm.load_model("flebot2").subsystem("horizontal")
    with pytest.raises(ConfigurationError, match="unknown Bryson scale 'q'"):
        default_weights(sub, overrides={"q": 1.0})
    with pytest.raises(ParameterError, match=r"Bryson scale e must be positive and finite \[m\]"):
        default_weights(sub, overrides={"e": 0.0})
    with pytest.raises(ParameterError, match=r"Bryson scale v must be positive and finite"):
        default_weights(sub, overrides={"v": float("nan")})


def test_the_cli_option_reaches_the_design():
    """``poles --bryson e=0.01`` designs with 1 cm of deflection: Q's deflection entries are 1e4."""
    base = ["poles", "--theta2", "30", "--theta3", "60", "--json"]

    def run(extra):
        import contextlib
        import io

        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(base + extra) == 0
        return json.loads(out.getvalue())

    nominal, changed = run([]), run(["--bryson", "e=0.01"])
    Q = np.array(changed["Q"])
    np.testing.assert_array_equal(np.diag(Q)[1:3], [1e4, 1e4])  # 1 / 0.01^2, both deflections
    np.testing.assert_array_equal(np.diag(Q)[0], np.diag(np.array(nominal["Q"]))[0])
    assert changed["cost"] != nominal["cost"]


def test_deflection_report_undoes_the_redefinition():
    """FLEBOT II's ``w3 = w2 + w3r``: link 3's own deflection is ``w3 - w2``."""
    model = fm.load_model("flebot2")
    sub = model.subsystem("horizontal")
    names = sub.coordinates[sub.n_joints :]
    assert names == ("w2", "w3")
    d = np.array([[0.01, 0.03], [-0.02, 0.01]])  # w2, w3 at two instants [m]
    r = deflection_report(sub, d)
    assert r["w2"]["max_m"] == pytest.approx(0.02)
    assert r["w3"]["max_m"] == pytest.approx(0.03)  # |0.01 - (-0.02)| > |0.03 - 0.01|
    assert r["w3"]["length_m"] == 0.44 and r["w3"]["link"] == "link3"


def test_the_warning_fires_beyond_ten_percent_and_not_below():
    sub = fm.load_model("flebot2").subsystem("horizontal")
    inside = np.array([[0.049, 0.049 + 0.043]])  # 9.8 % of l2, 9.8 % of l3 (own)
    outside = np.array([[0.0, 0.045]])  # 10.2 % of l3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_large_deflection(sub, inside)
    with pytest.warns(LargeDeflectionWarning, match=r"link3 deflects 45 mm at w3 .* 10\.2 %"):
        warn_large_deflection(sub, outside, what="x")


def test_a_step_beyond_the_range_warns_on_the_command_line(capsys):
    """A design that lets the tip swing (tiny deflection weights) is warned of, in one line."""
    assert main(["step", "--theta2", "30", "--theta3", "60", "--bryson", "theta=0.001"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("flexmodel step: warning: the step response: link3 deflects")
    # and the nominal design of the paper's step stays inside it (no warning)
    assert main(["step", "--theta2", "30", "--theta3", "60"]) == 0
    assert capsys.readouterr().err == ""


def test_plumbing_closed_loop_weights_follow_the_parameters():
    """Plumbing: the loop's default weights are those of its parameters, not the nominal ones."""
    model = fm.load_model("arm3")
    sub = model.subsystem("horizontal")
    par = model.Params().with_values({model.metadata.links[0].length: 0.7})
    cfg = dict.fromkeys(sub.configuration, 0.3)
    loop = closed_loop(sub, cfg, par)
    np.testing.assert_array_equal(loop.weights.Q, default_weights(sub, par).Q)
    assert not np.array_equal(loop.weights.Q, default_weights(sub).Q)


def test_the_reference_frequency_follows_a_parameter_change():
    """arm3 has no [bryson] table: ``de`` is ``e`` times the lowest clamped frequency at the
    zero configuration, computed once per parameter values.  Asked again after a stiffness
    change (and then back), the scale is that of the parameters of the call, not a stale one."""
    model = fm.load_model("arm3")
    sub = model.subsystem("vertical")
    zero = dict.fromkeys(sub.configuration, 0.0)
    stiff = model.Params().with_values({"EI2": 4.0 * model.Params().EI2})
    for par in (None, stiff, None, stiff):
        s = bryson_scales(sub, par)
        np.testing.assert_allclose(s["de"], s["e"] * _lowest_clamped(sub, zero, par), rtol=1e-10)
    assert bryson_scales(sub, stiff)["de"][0] != bryson_scales(sub)["de"][0]
    # a new Subsystem object of the same model and name shares the value
    np.testing.assert_array_equal(
        bryson_scales(model.subsystem("vertical", 0.02), stiff)["de"],
        bryson_scales(sub, stiff)["de"],
    )
