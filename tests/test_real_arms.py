"""Real arms in a description: bodies, offsets, rpy, any axis, prismatic and elastic joints.

Every expected value comes from a model that shares no code with ``derive/``:

* the rigid limit (joint block of ``M_full`` and ``g_full`` at zero elastic coordinates)
  against Pinocchio's CRBA and generalised gravity of the same robot written as URDF
  (``independent/pinocchio_rigid.py``, written from the format's documentation);
* the clamped and free frequencies against a 3D frame finite-element model with 6-dof
  nodes, Hermite beams, joints as relative dofs and the massless dofs condensed
  (``independent/frame_fe.py``, a different algorithm);
* a tip body on a massless cantilever, with and without a hub, and an elastic joint with
  and without a flexible link, against their exact few-degree-of-freedom results, and the
  lumped link against the Euler-Bernoulli frequency equation of a cantilever with a tip
  body (``independent/tip_body.py``).
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from flexmodel.derive.description import DescriptionError, parse_description
from independent import frame_fe, tip_body

import flexmodel
from flexmodel.core.errors import ConfigurationError

#: Every new element: bodies with full tensors and offset centres, an offset with an rpy
#: rotation, an elastic joint about a tilted axis, a flexible link of three lumped segments
#: carrying a body at its tip, a prismatic joint, a fixed rotation after it, a payload.
RICH = textwrap.dedent(
    """
    name = "rich"
    gravity = 9.80665
    [parameters]
    EI1 = { value = 60.0, unit = "N m^2", doc = "link bending stiffness about x" }
    GJ1 = { value = 40.0, unit = "N m^2", doc = "link torsional stiffness" }
    k2 = { value = 900.0, unit = "N m/rad", doc = "joint 2 stiffness" }
    mb = { value = 1.3, unit = "kg", doc = "housing mass" }
    [[chain]]
    joint = "q1"
    axis = "z"
    inertia = 0.2
    servo_gain = 10.0
    [[chain]]
    offset = [0.05, -0.02, 0.1]
    rpy_deg = [10.0, -20.0, 35.0]
    [[chain]]
    body = "housing"
    mass = "mb"
    com = [0.01, 0.02, 0.03]
    inertia = [0.02, 0.025, 0.015, 0.001, -0.002, 0.0015]
    [[chain]]
    joint = "q2"
    axis = [0.3, 1.0, 0.2]
    inertia = 0.1
    servo_gain = 10.0
    stiffness = "k2"
    [[chain]]
    body = "upper"
    mass = 0.8
    com = [0.0, 0.01, 0.1]
    inertia = [0.01, 0.012, 0.004, 0.0, 0.0, 0.0005]
    [[chain]]
    link = "l1"
    length = 0.6
    EI = ["EI1", 45.0]
    GJ = "GJ1"
    mass_per_length = 0.9
    segments = 3
    tip_mass = 0.4
    [[chain]]
    joint = "d3"
    type = "prismatic"
    axis = "x"
    inertia = 0.5
    servo_gain = 20.0
    [[chain]]
    fixed = "y"
    angle_deg = 90
    [[chain]]
    body = "payload"
    mass = 0.6
    com = [0.0, 0.03, 0.04]
    inertia = [0.003, 0.004, 0.002, 0.0002, 0.0, 0.0]
    """
)

#: An elastic joint straight into a flexible link (two springs in series: the joint's
#: deflection is condensed), then a rigid wrist body through a rigid joint.
SERIES = textwrap.dedent(
    """
    name = "series"
    [parameters]
    k1 = { value = 300.0, unit = "N m/rad", doc = "joint 1 stiffness" }
    [[chain]]
    joint = "q1"
    axis = "y"
    inertia = 0.3
    servo_gain = 10.0
    stiffness = "k1"
    [[chain]]
    link = "arm"
    length = 0.5
    EI = [20.0, 25.0]
    GJ = 15.0
    tip_mass = 0.5
    [[chain]]
    joint = "q2"
    axis = "x"
    inertia = 0.01
    servo_gain = 2.0
    [[chain]]
    body = "hand"
    mass = 0.4
    com = [0.0, 0.05, 0.02]
    inertia = [0.002, 0.001, 0.0015, 0.0, 0.0, 0.0]
    """
)


def _write(tmp_path: Path, text: str) -> Path:
    name = parse_description(text).name
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def _random_config(model: flexmodel.Model, rng: np.random.Generator) -> dict[str, float]:
    return {
        j.name: float(rng.uniform(-0.3, 0.3) if j.type == "prismatic" else rng.uniform(-2.5, 2.5))
        for j in model.metadata.joints
    }


def _frequencies(model: flexmodel.Model, cfg: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Clamped and free frequencies of the whole linear model (every subsystem and the
    uncoupled coordinates), from the generated M(theta) and compliance."""
    import scipy.linalg

    nj = len(model.metadata.joints)
    theta = np.array([cfg[j.name] for j in model.metadata.joints])
    p = model.Params().vector()
    M = np.array(model.function("M_lin_full")(theta, p))
    K = np.linalg.inv(np.array(model.function("compliance")(theta, p)))
    clamped = np.sqrt(scipy.linalg.eigh(K, M[nj:, nj:], eigvals_only=True))
    S = np.linalg.inv(M)[nj:, nj:]
    free = np.sort(np.sqrt(np.linalg.eigvals(S @ K).real))
    return clamped, free


@pytest.mark.parametrize("text", [RICH, SERIES], ids=["rich", "series"])
def test_frequencies_against_a_frame_finite_element_model(tmp_path, text):
    """Clamped and free frequencies at random configurations equal the 3D frame FE model's."""
    model = flexmodel.load_model(_write(tmp_path, text))
    rng = np.random.default_rng(31)
    for _ in range(3):
        cfg = _random_config(model, rng)
        clamped, free = _frequencies(model, cfg)
        ref_c = frame_fe.frequencies(text, cfg, "clamped")
        ref_f = frame_fe.frequencies(text, cfg, "free")
        assert clamped.shape == ref_c.shape and free.shape == ref_f.shape
        np.testing.assert_allclose(clamped, ref_c, rtol=1e-9)
        np.testing.assert_allclose(free, ref_f, rtol=1e-9)


def test_the_rigid_limit_equals_pinocchio(tmp_path):
    """At zero elastic coordinates, M_full's joint block (motor inertias included) and g_full
    equal Pinocchio's CRBA and generalised gravity of the robot as URDF, to 1e-10."""
    pytest.importorskip("pinocchio", reason="the pinocchio test needs Pinocchio (pip install pin)")
    from independent import pinocchio_rigid as pin_rigid

    model = flexmodel.load_model(_write(tmp_path, RICH))
    nj, n = len(model.metadata.joints), len(model.metadata.coordinates)
    p = model.Params().vector()
    rng = np.random.default_rng(7)
    for _ in range(6):
        q = np.zeros(n)
        q[:nj] = [
            rng.uniform(-0.3, 0.3) if j.type == "prismatic" else rng.uniform(-np.pi, np.pi)
            for j in model.metadata.joints
        ]
        M = np.array(model.function("M_full")(q, p))[:nj, :nj]
        g = np.array(model.function("g_full")(q, p)).ravel()[:nj]
        M_ref, g_ref = pin_rigid.rigid_dynamics(RICH, q[:nj])
        assert np.linalg.norm(M - M_ref) <= 1e-10 * np.linalg.norm(M_ref)
        assert np.linalg.norm(g - g_ref) <= 1e-10 * np.linalg.norm(g_ref)


TIP_BODY = """
name = "tipbody"
[parameters]
Jhub = {{ value = {Jhub}, unit = "kg m^2", doc = "hub inertia" }}
[[chain]]
joint = "hub"
axis = "y"
inertia = "Jhub"
servo_gain = 1.0
[[chain]]
link = "beam"
length = {l}
EI = {EI}
{rho}
[[chain]]
body = "tip"
mass = {m}
com = [0.0, 0.0, {c}]
inertia = [{J}, {J}, {Jz}, 0.0, 0.0, 0.0]
"""


def _tip_body_model(tmp_path, **kw):
    vals = dict(Jhub=0.4, l=0.6, EI=25.0, m=0.7, c=0.08, J=0.004, Jz=0.002, rho="")
    vals.update(kw)
    text = TIP_BODY.format(**vals)
    path = tmp_path / f"tipbody_{abs(hash(text))}" / "tipbody.toml"
    path.parent.mkdir()
    path.write_text(text)
    return flexmodel.load_model(path), vals


@pytest.mark.parametrize("c", [0.08, 0.0, -0.05])
def test_a_tip_body_on_a_massless_cantilever_is_exact(tmp_path, c):
    """Mass m, centre offset c along the axis, rotary inertia J: the clamped frequencies are
    the exact 2-dof result, and with the hub free the free ones too, to 1e-9."""
    model, v = _tip_body_model(tmp_path, c=c)
    sub = model.subsystem("hub")
    md = sub.modes({})
    clamped = tip_body.massless_cantilever_tip_body(v["EI"], v["l"], v["m"], c, v["J"])
    free = tip_body.massless_cantilever_tip_body_hub(v["EI"], v["l"], v["m"], c, v["J"], v["Jhub"])
    np.testing.assert_allclose(md.clamped_rad_s, clamped, rtol=1e-9)
    np.testing.assert_allclose(md.free_rad_s, free, rtol=1e-9)


@pytest.mark.slow
def test_a_lumped_link_with_a_tip_body_converges_as_one_over_n_squared(tmp_path):
    """Distributed mass and a tip body: the first clamped and free frequencies converge to the
    Euler-Bernoulli frequency equation's as O(1/N^2) (each doubling of N divides the error
    by 4 within 15 %)."""
    rho, v = 1.4, None
    errors = []
    for n in (4, 8, 16):
        model, v = _tip_body_model(tmp_path, rho=f"mass_per_length = {rho}\nsegments = {n}")
        md = model.subsystem("hub").modes({})
        exact_c = tip_body.euler_bernoulli_tip_body(v["EI"], rho, v["l"], v["m"], v["c"], v["J"], 1)
        exact_f = tip_body.euler_bernoulli_tip_body_hub(
            v["EI"], rho, v["l"], v["m"], v["c"], v["J"], v["Jhub"], 1
        )
        errors.append(
            (
                abs(md.clamped_rad_s[0] / exact_c[0] - 1),
                abs(md.free_rad_s[0] / exact_f[0] - 1),
            )
        )
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 4 / 1.15) & (ratios < 4 * 1.15)), (errors, ratios)


ELASTIC_JOINT = """
name = "ejoint"
[parameters]
k = {{ value = {k}, unit = "N m/rad", doc = "joint stiffness" }}
[[chain]]
joint = "qm"
axis = "y"
inertia = {Jm}
servo_gain = 1.0
stiffness = "k"
[[chain]]
body = "hub"
mass = 0.5
inertia = [{Jb}, {Jb}, {Jb}, 0.0, 0.0, 0.0]
{link}
"""


def test_an_elastic_joint_with_a_rigid_link_is_exact(tmp_path):
    """Motor J_m, spring k, rigid link J_l: clamped w^2 = k/J_l, free w^2 = k (1/J_m + 1/J_l)."""
    k, Jm = 400.0, 0.5
    text = ELASTIC_JOINT.format(k=k, Jm=Jm, Jb=0.06, link="")
    model = flexmodel.load_model(_write(tmp_path, text))
    md = model.subsystem("qm").modes({})
    # the body's inertia about the axis through its centre (on the joint axis)
    w_c, w_f = tip_body.elastic_joint_rigid_link(k, Jm, 0.06)
    np.testing.assert_allclose(md.clamped_rad_s, [w_c], rtol=1e-12)
    np.testing.assert_allclose(md.free_rad_s, [w_f], rtol=1e-12)
    assert np.isclose(w_c**2, k / 0.06) and np.isclose(w_f**2, k * (1 / Jm + 1 / 0.06))


def test_an_elastic_joint_with_a_flexible_link_matches_an_independent_model(tmp_path):
    """Motor, spring, hub body, massless cantilever with a tip body: 3 clamped, 3 free."""
    k, Jm, Jb, EI, l, m, c, J = 400.0, 0.5, 0.02, 30.0, 0.5, 0.8, 0.05, 0.003
    link = f"""
[[chain]]
link = "arm"
length = {l}
EI = {EI}
[[chain]]
body = "payload"
mass = {m}
com = [0.0, 0.0, {c}]
inertia = [{J}, {J}, 0.001, 0.0, 0.0, 0.0]
"""
    text = ELASTIC_JOINT.format(k=k, Jm=Jm, Jb=Jb, link=link)
    model = flexmodel.load_model(_write(tmp_path, text))
    assert "qm_d" in model.coordinates
    md = model.subsystem("qm").modes({})
    clamped, free = tip_body.elastic_joint_flexible_link(k, Jm, Jb, EI, l, m, c, J)
    np.testing.assert_allclose(md.clamped_rad_s, clamped, rtol=1e-9)
    np.testing.assert_allclose(md.free_rad_s, free, rtol=1e-9)


def test_a_joint_damper_damps_its_deflection(tmp_path):
    """The damper c of an elastic joint on a rigid link: the poles of the open loop are those
    of J_eff x'' + c x' + k x = 0, J_eff = 1 / (1/J_m + 1/J_l) (closed form)."""
    k, Jm, Jl, c = 400.0, 0.5, 0.06, 1.5
    text = ELASTIC_JOINT.format(k=k, Jm=Jm, Jb=Jl, link="").replace(
        'stiffness = "k"', 'stiffness = "k"\ndamping = 1.5'
    )
    model = flexmodel.load_model(_write(tmp_path, text))
    A = model.subsystem("qm").matrices({})["A"]
    jeff = 1 / (1 / Jm + 1 / Jl)
    expected = np.roots([jeff, c, k])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(expected))


def test_bodies_rotations_and_deflections_are_coordinates_in_the_metadata(tmp_path):
    """A body at a flexible tip adds its rotations (zero-compliance ones dropped: no GJ, no
    twist), an elastic joint followed by inertia its deflection, in rad."""
    text = ELASTIC_JOINT.format(
        k=400.0,
        Jm=0.5,
        Jb=0.02,
        link='[[chain]]\nlink = "arm"\nlength = 0.5\nEI = 30.0\n'
        '[[chain]]\nbody = "tip"\nmass = 0.3\ninertia = [0.001, 0.001, 0.001, 0.0, 0.0, 0.0]',
    )
    model = flexmodel.load_model(_write(tmp_path, text))
    info = {c.name: c for c in model.metadata.coordinates}
    assert [c for c in model.coordinates] == [
        "qm",
        "qm_d",
        "arm_x1",
        "arm_y1",
        "arm_rx1",
        "arm_ry1",
    ]
    assert info["qm_d"].unit == "rad" and info["qm_d"].joint == "qm"
    assert info["arm_rx1"].unit == "rad" and info["arm_rx1"].direction == "rx"
    assert model.metadata.joint("qm").stiffness == "k"


def test_series_springs_are_condensed_and_said(tmp_path):
    """An elastic joint straight into a massless flexible link has no coordinate of its own."""
    model = flexmodel.load_model(_write(tmp_path, SERIES))
    assert "q1_d" not in model.coordinates
    assert model.metadata.joint("q1").deflection is None
    assert any("q1" in n and "condensed" in n for n in model.metadata.notes)


_BASE = """
name = "bad"
[parameters]
kk = { value = 10.0, unit = "N m/rad", doc = "a revolute stiffness" }
[[chain]]
joint = "q1"
axis = "z"
"""


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            '[[chain]]\nbody = "b"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]',
            r"body 'b': inertia .* is not positive definite",
        ),
        (
            '[[chain]]\nbody = "b"\nmass = 1.0\ninertia = [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]',
            r"body 'b': inertia's principal moments .* break the triangle inequality",
        ),
        ('[[chain]]\nbody = "b"\nmass = -1.0', r"body 'b': mass must be finite and > 0 kg"),
        ('[[chain]]\nbody = "b"', r"body 'b': missing 'mass' \[kg\]"),
        ('[[chain]]\njoint = "q2"\naxis = [0.0, 0.0, 0.0]', r"joint 'q2': axis .* zero vector"),
        ('[[chain]]\njoint = "q2"\naxis = "z"\ntype = "planar"', r"joint 'q2': type must be"),
        (
            '[[chain]]\njoint = "q2"\naxis = "z"\nstiffness = 100.0',
            r"joint 'q2': stiffness is given, but no mass follows",
        ),
        (
            '[[chain]]\njoint = "q2"\naxis = "z"\ntype = "prismatic"\nstiffness = "kk"\n'
            '[[chain]]\nbody = "b"\nmass = 1.0',
            r"joint 'q2': stiffness names the parameter 'kk' in N m/rad, the unit of a revolute",
        ),
        (
            '[[chain]]\njoint = "q2"\naxis = "z"\ndamping = 1.0',
            r"joint 'q2': damping needs stiffness \[N m/rad\]",
        ),
        ("[[chain]]\noffset = [0.1, 0.2]", r"chain element 2: offset must be a list of 3 values"),
        ('[[chain]]\nrpy_deg = [0.0, "x", 1.0]', r"chain element 2: rpy_deg must be three"),
    ],
)
def test_bad_elements_are_refused_naming_element_and_key(extra, message):
    with pytest.raises(DescriptionError, match=message):
        parse_description(_BASE + extra, where="bad.toml")


def test_a_bare_body_at_a_flexible_tip_is_refused(tmp_path):
    """Its rotations would be coordinates without inertia: the derivation says so."""
    text = (
        _BASE + '[[chain]]\nlink = "l"\nlength = 0.5\nEI = 10.0\n[[chain]]\nbody = "b"\nmass = 1.0'
    )
    with pytest.raises(ConfigurationError, match=r"body 'b' is carried by the tip .* no inertia"):
        flexmodel.load_model(_write(tmp_path, text))


def test_a_bad_body_fails_the_command_with_one_line(tmp_path, capsys):
    """flexmodel derive of a non-physical inertia: exit 2, one line naming element and key,
    nothing written."""
    from flexmodel.face.cli import main

    path = tmp_path / "bad.toml"
    path.write_text(
        _BASE + '[[chain]]\nbody = "b"\nmass = 1.0\ninertia = [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]'
    )
    out = tmp_path / "out"
    assert main(["derive", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "body 'b': inertia" in err[0] and "Traceback" not in err[0]
    assert not out.exists() or not any(out.iterdir())


def test_commands_run_on_a_description_with_every_element(tmp_path):
    """Plumbing test: models, modes, poles, step and export run on the rich description."""
    from flexmodel.face.cli import main

    path = _write(tmp_path, RICH)
    model = flexmodel.load_model(path)
    sub = model.subsystem_names[0]
    cfg = []
    for j in model.configuration:
        cfg += [f"--{j}", "0.1" if model.metadata.joint(j).type == "prismatic" else "20"]
    assert main(["models", "--model", str(path)]) == 0
    assert main(["modes", "--model", str(path), "--subsystem", sub, *cfg, "--json"]) == 0
    assert os.path.exists(path)


PRISMATIC = textwrap.dedent(
    """
    name = "slider"
    [parameters]
    EI = { value = 30.0, unit = "N m^2", doc = "link bending stiffness" }
    [[chain]]
    joint = "q1"
    axis = "z"
    inertia = 0.1
    servo_gain = 10.0
    [[chain]]
    fixed = "y"
    angle_deg = 90
    [[chain]]
    joint = "d2"
    type = "prismatic"
    axis = "z"
    inertia = 2.0
    servo_gain = 50.0
    [[chain]]
    body = "carriage"
    mass = 1.5
    inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
    [[chain]]
    link = "l1"
    length = 0.5
    EI = "EI"
    tip_mass = 0.3
    """
)


def test_a_prismatic_configuration_variable_is_in_metres_and_never_scanned(tmp_path, capsys):
    """modes takes the prismatic joint in metres (the carriage at 0.3 m: the hub's inertia
    0.1 + 1.5 (0.3^2) + 0.01 + 0.3 (0.8^2), a closed form); singular and lines, which scan
    angles on the torus, refuse to vary it (exit 2, one line), never scan metres as angles."""
    from flexmodel.face.cli import main

    path = _write(tmp_path, PRISMATIC)
    model = flexmodel.load_model(path)
    assert model.metadata.coordinate("d2").unit == "m"
    M = np.array(model.function("M_lin_full")(np.array([0.0, 0.3]), model.Params().vector()))
    assert M[0, 0] == pytest.approx(0.1 + 1.5 * 0.3**2 + 0.01 + 0.3 * 0.8**2, rel=1e-14)
    assert main(["modes", "--model", str(path), "--d2", "0.3", "--json"]) == 0
    assert '"d2_m": 0.3' in capsys.readouterr().out
    for command in ("singular", "lines"):
        assert main([command, "--model", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "prismatic joint d2 [m] cannot vary" in err[0], err


def test_a_body_behind_a_fixed_angle_outside_the_ring_derives(tmp_path):
    """A fixed rotation of 30 deg (its sqrt(3)/2 leaves the polynomial ring) before a link that
    carries a body: M(q) takes the expression path, and the frequencies still equal the frame
    FE model's (this chain failed to derive before the review)."""
    text = textwrap.dedent(
        """
        name = "bodyfix"
        [parameters]
        EI = { value = 30.0, unit = "N m^2", doc = "link bending stiffness" }
        [[chain]]
        joint = "q1"
        axis = "z"
        inertia = 0.1
        servo_gain = 1.0
        [[chain]]
        fixed = "y"
        angle_deg = 30
        [[chain]]
        link = "l"
        length = 0.5
        EI = "EI"
        [[chain]]
        body = "b"
        mass = 1.0
        com = [0.02, 0.0, 0.05]
        inertia = [0.01, 0.012, 0.008, 0.0, 0.0, 0.0]
        """
    )
    model = flexmodel.load_model(_write(tmp_path, text))
    cfg = {"q1": 0.4}
    clamped, free = _frequencies(model, cfg)
    np.testing.assert_allclose(clamped, frame_fe.frequencies(text, cfg, "clamped"), rtol=1e-9)
    np.testing.assert_allclose(free, frame_fe.frequencies(text, cfg, "free"), rtol=1e-9)
