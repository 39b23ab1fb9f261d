"""Sensors and vibration observability (flexmodel.core.sensors, flexmodel.analysis.observability).

The references are independent of the code under test: closed forms derived by hand from
the beam theory in the docstrings, static moments from the applied load alone, and LAPACK
on an observability matrix built here from the model's M, K and the servo gains.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODEL, random_params

import flexmodel
from flexmodel.analysis import singular_points
from flexmodel.analysis.observability import (
    modal_observability,
    observe,
    servo_plant,
    unobservable_points,
)
from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.core.sensors import Sensor, named_sensors, output_matrices, parse_sensor
from flexmodel.face.cli import main

H = MODEL.subsystem("horizontal")
V = MODEL.subsystem("vertical")


def test_parse_sensor_canonical_and_units():
    s = parse_sensor("Strain:link2:Y@0.005", MODEL)
    assert s == Sensor("strain:link2:y", "strain", "link2", "y", 0.005, "N m")
    assert parse_sensor("coord:theta1", MODEL).unit == "rad"
    assert parse_sensor("rate:w3", MODEL).unit == "m/s"
    assert parse_sensor("accel:link3:z", MODEL).unit == "m/s^2"
    assert parse_sensor("torsion:link2", MODEL).axis is None


@pytest.mark.parametrize(
    "spec, words",
    [
        ("gyro:theta1", "unknown sensor kind"),
        ("coord:w9", "not a coordinate"),
        ("strain:link9:x", "not a link"),
        ("strain:link2:z", "axis"),
        ("accel:link3", "of the form"),
        ("torsion:link2:x", "of the form"),
    ],
)
def test_bad_specs_are_configuration_errors(spec, words):
    with pytest.raises(ConfigurationError, match=words):
        parse_sensor(spec, MODEL)


@pytest.mark.parametrize("noise", ["-1", "0", "nan", "abc"])
def test_bad_noise_is_a_parameter_error(noise):
    with pytest.raises(ParameterError, match="noise standard deviation"):
        parse_sensor(f"coord:w3@{noise}", MODEL)


def test_coordinate_sensor_unobservable_points_closed_form():
    """coord:w3 on the horizontal subsystem is blind where the clamped compliance decouples.

    Hand derivation.  The horizontal elastic coordinates are ``w2`` (m2 normal to the arm's
    plane) and ``w3`` (m3's absolute displacement normal to it), so the clamped kinetic
    energy is ``(m2 w2'^2 + m3 w3'^2) / 2``: ``M22 = diag(m2, m3)``.  The clamped modes
    solve ``C M22 phi = phi / omega^2`` with the compliance ``C``.  The sensor ``w3`` misses
    a mode iff ``phi = (1, 0)``, i.e. ``C21 = 0``: a unit force normal to the plane at the
    elbow bends link 2 as a cantilever (tip deflection ``l2^3 / (3 EI2)``, tip slope
    ``l2^2 / (2 EI2)``) and twists nothing (the force acts on link 2's axis); m3 moves with
    the elbow's deflection plus the slope times m3's distance along link 2's axis,
    ``l3 cos(theta3)``:  ``C21 = l2^3/(3 EI2) + l2^2 l3 cos(theta3) / (2 EI2) = 0``, so
    ``cos(theta3) = -2 l2 / (3 l3)``, for every theta2 (straight lines).  The lost mode moves
    m2 alone, on link 2's cantilever stiffness: ``omega^2 = 3 EI2 / (m2 l2^3)``.
    """
    par = MODEL.params(l2=0.45, l3=0.5, EI2=35.0, m2=1.2, m3=0.41, GJ2=27.0, EI3=11.0)
    c = -2 * 0.45 / (3 * 0.5)
    b0 = math.acos(c)
    pts = unobservable_points(H, ["coord:w3"], math.radians(23.7), par)
    assert len(pts) == 2
    assert sorted(p.angles[1] for p in pts) == pytest.approx([-b0, b0], abs=1e-9)
    w = math.sqrt(3 * 35.0 / (1.2 * 0.45**3))
    for p in pts:
        assert p.omega == pytest.approx(w, rel=1e-9)
        # the mode index: the lost mode is the slower one iff its frequency is the smaller
        modes = H.modes({"theta2": math.radians(23.7), "theta3": p.angles[1]}, par)
        assert modes.clamped_rad_s[p.mode - 1] == pytest.approx(w, rel=1e-9)


def test_strain_and_torsion_moments_of_a_tip_load():
    """A static load F on m3 normal to the arm's plane: root moments from the load alone.

    The load acts along ``+w3`` (m3's absolute coordinate), so its generalised forces are
    ``Q_w3 = F``, ``Q_w2 = 0``.  Static deflection ``e = K22^-1 Q``.  Link 3 is a cantilever
    with the load at its tip: root bending ``F l3``.  Link 2 carries the load at m3, whose
    lever along link 2's axis is ``l2 + l3 cos(theta3)``: bending ``F (l2 + l3 cos theta3)``;
    the lever normal to link 2's axis, in the plane, ``l3 |sin theta3|``, twists it:
    ``|torsion| = F l3 |sin theta3|``.
    """
    par = random_params(np.random.default_rng(7))
    for th2, th3 in [(0.4, 0.9), (-1.1, 2.3), (2.0, -0.6)]:
        cfg = {"theta2": th2, "theta3": th3}
        K22 = H.matrices(cfg, par)["K22"]
        F = 3.7
        e = np.linalg.solve(K22, [0.0, F])
        q = np.concatenate([[0.0], e])
        specs = ["strain:link3:y", "strain:link2:y", "torsion:link2"]
        Cq, Cv, Ca = output_matrices(H, specs, cfg, par)
        assert not Cv.any() and not Ca.any()
        y = Cq @ q
        l2, l3 = par.l2, par.l3
        assert y[0] == pytest.approx(F * l3, rel=1e-10)
        assert y[1] == pytest.approx(F * (l2 + l3 * math.cos(th3)), rel=1e-10)
        assert abs(y[2]) == pytest.approx(F * l3 * abs(math.sin(th3)), rel=1e-10)


def test_tip_accelerometer_row_from_the_geometry():
    """accel:link3:y at theta1 = 0: m3 moves along base Y by its radius times theta1'' plus w3''.

    The radius (docs/model.md, geometry) is ``l2 sin(theta2) + l3 sin(theta2 + theta3)``; w3
    is m3's absolute displacement normal to the plane (base +Y at theta1 = 0).
    """
    par = random_params(np.random.default_rng(8))
    th2, th3 = 0.7, -1.9
    _, _, Ca = output_matrices(H, ["accel:link3:y", "accel:link3:x"], (th2, th3), par)
    r = par.l2 * math.sin(th2) + par.l3 * math.sin(th2 + th3)
    assert Ca[0] == pytest.approx([r, 0.0, 1.0], abs=1e-12)
    assert Ca[1] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_observability_sigma_against_lapack():
    """Singular values of the servo-loop observability matrix, built here independently.

    x = [q; q'], A = [[0, I], [-M^-1 K, -M^-1 L Lambda L^T]]; sensors coord:theta1 (row e1)
    and strain:link2:y (row [0, Y_row] with the generated root-moment map Y = W K22); time
    scaled by omega_ref = sqrt(trace(S K22) / m); numpy.linalg.svd.
    """
    par = random_params(np.random.default_rng(9))
    cfg = {"theta2": -0.8, "theta3": 1.3}
    mats = H.matrices(cfg, par)
    M, K = mats["M"], mats["K"]
    lam = par.Lambda1
    D = np.zeros((3, 3))
    D[0, 0] = lam
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    A = A / math.sqrt(np.trace(mats["S"] @ mats["K22"]) / 2)
    C = np.zeros((2, 6))
    C[0, 0] = 1.0
    C[1, 1:3] = mats["Y"][0]  # "link2 y-bending"
    O = np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(6)])
    ref = np.linalg.svd(O, compute_uv=False)
    got = observe(H, ["coord:theta1", "strain:link2:y"], cfg, par)["sigma"]
    assert np.allclose(got, ref, rtol=1e-10, atol=1e-12 * ref[0])


def test_encoder_is_blind_where_the_mode_is_uncontrollable():
    """A collocated encoder sees mode i iff the mode's joint reaction M12 phi_i is nonzero:
    its unobservable points are the singular points of the controllability analysis."""
    ours = unobservable_points(H, ["coord:theta1"], math.radians(-10))
    ref = singular_points(H, math.radians(-10))
    assert [p.mode for p in ours] == [p.mode for p in ref]
    assert [p.angles[1] for p in ours] == pytest.approx([p.angles[1] for p in ref], abs=1e-9)


def test_modal_readings_of_a_coordinate_sensor():
    """coord:w2 reads |phi_i[w2]| per unit modal amplitude; mass normalisation phi^T M phi = 1."""
    cfg = {"theta2": 0.3, "theta3": 0.7}
    mo = modal_observability(H, ["coord:w2", "rate:w2"], cfg)
    modes = H.modes(cfg)
    M22 = H.matrices(cfg)["M22"]
    assert np.allclose(np.einsum("ij,ik,kj->j", modes.clamped_shapes, M22, modes.clamped_shapes), 1)
    assert mo.per_sensor[:, 0] == pytest.approx(np.abs(modes.clamped_shapes[0]), rel=1e-12)
    w = modes.clamped_rad_s
    assert mo.per_sensor[:, 1] == pytest.approx(w * np.abs(modes.clamped_shapes[0]), rel=1e-12)
    assert mo.observable.all()


def test_cli_observe_json_and_errors(capsys):
    code = main(
        ["observe", "--sensor", "coord:theta1", "--sensor", "accel:link3:y"]
        + ["--theta2", "-10", "--theta3", "41", "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [m["mode"] for m in out["modes"]] == [1, 2]
    assert set(out["modes"][0]["per_sensor"]) == {"coord:theta1", "accel:link3:y"}
    assert out["observable"] is True and len(out["sigma"]) == 6
    code = main(["observe", "--sensor", "strain:link2:q", "--theta2", "1", "--theta3", "2"])
    assert code == 2
    assert "axis" in capsys.readouterr().err


def test_cli_singular_sensor(capsys):
    code = main(["singular", "--sensor", "coord:w3", "--theta2", "20", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    b = math.degrees(math.acos(-2 * 0.5 / (3 * 0.44)))
    assert [p["mode"] for p in out["points"]] == [1, 1]
    assert [p["theta3_deg"] for p in out["points"]] == pytest.approx([-b, b], abs=1e-7)


ONE_LINK = """
name = "onelink_sensors"
title = "One flexible link with named sensors"
gravity = 0.0

[parameters]
L = { value = 0.8, unit = "m", doc = "length" }
EI = { value = 5.0, unit = "N m^2", doc = "bending stiffness" }
m = { value = 0.4, unit = "kg", doc = "tip mass" }
Ih = { value = 0.05, unit = "kg m^2", doc = "hub inertia" }
Lambda1 = { value = 5.0, unit = "N m s/rad", doc = "servo gain" }

[[chain]]
joint = "theta1"
axis = "z"
inertia = "Ih"
servo_gain = "Lambda1"

[[chain]]
fixed = "y"
angle_deg = 90

[[chain]]
link = "beam"
length = "L"
EI = "EI"
tip_mass = "m"

[sensors]
hub = "coord:theta1@2e-4"
gauge = "strain:beam:y"
"""


@pytest.mark.slow
def test_cantilever_root_moment_and_named_sensors(tmp_path):
    """One cantilever with a tip mass: a tip deflection delta needs the tip load
    F = 3 EI delta / L^3 (Euler-Bernoulli), whose root moment is F L = 3 EI delta / L^2; the
    tip node's base-frame Y per hub angle is its radius L.  The description names two
    sensors (its [sensors] table)."""
    path = tmp_path / "onelink.toml"
    path.write_text(ONE_LINK)
    model = flexmodel.load_model(str(path))
    named = named_sensors(model)
    assert list(named) == ["hub", "gauge"]
    assert named["hub"].spec == "coord:theta1" and named["hub"].noise_sd == 2e-4
    assert parse_sensor("gauge@0.03", model).noise_sd == 0.03
    sub = model.subsystem(model.subsystem_names[0])
    L, EI = 0.8, 5.0
    Cq, _, Ca = output_matrices(sub, ["gauge", "accel:beam:y"], {})
    delta = 0.013
    assert Cq[0] @ [0.0, delta] == pytest.approx(3 * EI * delta / L**2, rel=1e-12)
    assert Ca[1] == pytest.approx([L, 1.0], rel=1e-12)
    with pytest.raises(ConfigurationError, match="named sensors of model onelink_sensors"):
        parse_sensor("nosuch", model)


def test_in_plane_tip_load_bending_moments():
    """A static load F on m3 along link 3's in-plane normal n3 (the direction of v3).

    m3's in-plane displacement is ``v2 n2 + v3 n3`` (docs/model.md), so the load's generalised
    forces are ``Q_v3 = F n3.n3 = F`` and ``Q_v2 = F n2.n3 = F cos(theta3)``.  Link 3 is a
    cantilever with a tip load along its ``+ex``: root bending ``+F l3``.  At link 2's root
    the load's lever is its position's component along n3's normal t3,
    ``l2 cos(theta3) + l3``: ``|bending| = F |l2 cos(theta3) + l3|``.
    """
    par = random_params(np.random.default_rng(11))
    for th3 in (0.6, -2.2, 2.9):
        cfg = {"theta3": th3}
        K22 = V.matrices(cfg, par)["K22"]
        F = 2.3
        e = np.linalg.solve(K22, [F * math.cos(th3), F])
        Cq, _, _ = output_matrices(V, ["strain:link3:x", "strain:link2:x"], cfg, par)
        y = Cq @ np.concatenate([[0.0, 0.0], e])
        assert y[0] == pytest.approx(F * par.l3, rel=1e-10)
        assert abs(y[1]) == pytest.approx(F * abs(par.l2 * math.cos(th3) + par.l3), rel=1e-10)


def test_servo_plant_outputs_match_the_equation_of_motion():
    """y = C x + D u of the servo-loop plant equals the sensors' map of Eq. (13)'s motion:
    M q'' = L Lambda (u - L^T q') - K q solved here, then y = Cq q + Cv q' + Ca q''."""
    rng = np.random.default_rng(12)
    cfg = {"theta2": 0.5, "theta3": -1.2}
    specs = ["coord:theta1", "rate:w3", "strain:link2:y@0.02", "accel:link3:y"]
    pl = servo_plant(H, specs, cfg)
    mats = H.matrices(cfg)
    M, K = mats["M"], mats["K"]
    lam = MODEL.Params().Lambda1
    q, qd, u = rng.normal(size=3), rng.normal(size=3), rng.normal(size=1)
    qdd = np.linalg.solve(M, np.array([lam * (u[0] - qd[0]), 0.0, 0.0]) - K @ q)
    Cq, Cv, Ca = output_matrices(H, specs, cfg)
    x = np.concatenate([q, qd])
    assert pl["C"] @ x + pl["D"] @ u == pytest.approx(Cq @ q + Cv @ qd + Ca @ qdd, rel=1e-12)
    assert pl["A"] @ x + pl["B"] @ u == pytest.approx(np.concatenate([qd, qdd]), rel=1e-12)
    assert np.diag(pl["R"]) == pytest.approx([1e-8, 1e-6, 4e-4, 1e-4])
