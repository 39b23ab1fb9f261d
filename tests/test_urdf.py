"""URDF in and out, against Pinocchio and the exact results.

The expected values come from Pinocchio's CRBA and generalised gravity of the URDF files
themselves (``independent/pinocchio_urdf.py``, which reads the URDF with Pinocchio's own
parser and reduces its tree by locking joints), and from the closed forms of a tip body on
a cantilever (``independent/tip_body.py``).  The public URDFs are vendored in
``tests/data/urdf`` (example-robot-data 6.0.0; sources and licences in its README).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
from independent import tip_body

import flexmodel
from flexmodel.face.cli import main

pu = pytest.importorskip(
    "independent.pinocchio_urdf", reason="the pinocchio test needs Pinocchio (pip install pin)"
)

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "urdf"

#: The vendored URDFs that reduce to a serial chain, by feature (tests/data/urdf/README.md):
#: fixed joints and origin rpy (ur5), a mimic finger pair locked (panda), out-of-order
#: elements (panda_shuffled), continuous joints and pi-valued rpy (kinova, the double
#: pendulum), negative axes (finger_edu, borinot), inertial rpy and a tree of 19 joints
#: reduced by locks (baxter).
PUBLIC = (
    "ur5.urdf",
    "panda.urdf",
    "panda_shuffled.urdf",
    "kinova.urdf",
    "double_pendulum_continuous.urdf",
    "finger_edu.urdf",
    "borinot_flying_arm_2.urdf",
    "baxter.urdf",
)


def _import(tmp_path: Path, urdf: Path, flexible: str | None = None, tip=None, lock=None):
    argv = ["import-urdf", str(urdf), "--out", str(tmp_path / "robot.toml")]
    if flexible is not None:
        (tmp_path / "flex.toml").write_text(flexible)
        argv += ["--flexible", str(tmp_path / "flex.toml")]
    if tip is not None:
        argv += ["--tip", tip]
    for k, v in (lock or {}).items():
        argv += ["--lock", f"{k}={v!r}"]
    assert main(argv) == 0
    import tomllib

    text = (tmp_path / "robot.toml").read_text()
    name = tomllib.loads(text)["name"]
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return flexmodel.load_model(path)


def _joint_block(model, q_joints: np.ndarray):
    n, nj = len(model.coordinates), len(model.joints)
    q = np.zeros(n)
    q[:nj] = q_joints
    p = model.Params().vector()
    M = np.array(model.function("M_full")(q, p))[:nj, :nj]
    g = np.array(model.function("g_full")(q, p)).ravel()[:nj]
    return M, g


@pytest.mark.parametrize("name", PUBLIC)
def test_a_rigid_import_equals_pinocchio(tmp_path, name):
    """Imported without annotations: M(q) and g(q) equal Pinocchio's to 1e-10 relative."""
    case = pu.CASES[name]
    model = _import(tmp_path, DATA / name, tip=case["tip"], lock=case["locked"])
    assert model.metadata.coordinates[-1].kind == "joint"  # a rigid robot derives
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = {j: float(rng.uniform(-2.5, 2.5)) for j in case["chain"]}
        names, M_ref, g_ref = pu.chain_dynamics(
            str(DATA / name), q, case["locked"], tip=case["tip"]
        )
        M, g = _joint_block(model, np.array([q[j] for j in names]))
        assert np.linalg.norm(M - M_ref) <= 1e-10 * np.linalg.norm(M_ref)
        assert np.linalg.norm(g - g_ref) <= 1e-10 * np.linalg.norm(g_ref)


#: finger_edu with its middle and lower links flexible (beams along tilted directions, the
#: lower one ending at a fixed joint) and two elastic joints (the first followed by the upper
#: link's inertia: its deflection a coordinate; the second straight into the flexible middle
#: link: condensed).
FINGER = textwrap.dedent(
    """
    [links.finger_middle_link]
    EI = [40.0, 55.0]
    GJ = 30.0
    [links.finger_lower_link]
    EI = 25.0
    to = "finger_lower_to_tip_joint"
    [joints.finger_base_to_upper_joint]
    stiffness = 800.0
    inertia = 0.002
    servo_gain = 0.5
    [joints.finger_upper_to_middle_joint]
    stiffness = 600.0
    """
)


def test_an_annotated_import_at_zero_deflection_equals_pinocchio(tmp_path):
    """A link annotated flexible and joints elastic: M and g at e = 0 are still the URDF's
    (the annotated actuator inertia added on its joint's diagonal)."""
    import tomllib

    flex = tomllib.loads(FINGER)
    case = pu.CASES["finger_edu.urdf"]
    model = _import(tmp_path, DATA / "finger_edu.urdf", FINGER, tip=case["tip"])
    elastic = {c.name for c in model.metadata.coordinates if c.kind == "elastic"}
    assert "finger_base_to_upper_joint_d" in elastic
    assert "finger_upper_to_middle_joint_d" not in elastic  # (condensed: springs in series)
    assert {"finger_middle_link_x1", "finger_lower_link_y1"} <= elastic
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = {j: float(rng.uniform(-2.5, 2.5)) for j in case["chain"]}
        names, M_ref, g_ref = pu.chain_dynamics(str(DATA / "finger_edu.urdf"), q, tip=case["tip"])
        M, g = _joint_block(model, np.array([q[j] for j in names]))
        M_ref = M_ref + np.diag([flex["joints"].get(j, {}).get("inertia", 0.0) for j in names])
        assert np.linalg.norm(M - M_ref) <= 1e-10 * np.linalg.norm(M_ref)
        assert np.linalg.norm(g - g_ref) <= 1e-10 * np.linalg.norm(g_ref)


ONE_LINK = """<?xml version="1.0"?>
<robot name="cantilever">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 {lc}" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{J}" ixy="0" ixz="0" iyy="{J}" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="hub" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="arm"/><child link="tip"/>
    <origin xyz="0 0 {l}" rpy="0 0 0"/>
  </joint>
</robot>
"""


def test_a_single_annotated_link_carrying_its_urdf_body_is_exact(tmp_path):
    """The link's inertial (mass m, centre c beyond the tip, rotary inertia J) is carried by
    the beam's tip: the clamped frequencies are the exact 2-dof result, to 1e-9."""
    EI, l, m, c, J = 25.0, 0.6, 0.7, 0.08, 0.004
    urdf = tmp_path / "cantilever.urdf"
    urdf.write_text(ONE_LINK.format(lc=l + c, m=m, J=J, l=l))
    flex = (
        f'[links.arm]\nEI = {EI}\nto = "tip_joint"\n[joints.hub]\ninertia = 0.4\nservo_gain = 1.0\n'
    )
    model = _import(tmp_path, urdf, flex)
    md = model.subsystem(model.subsystem_names[0]).modes({})
    exact = tip_body.massless_cantilever_tip_body(EI, l, m, c, J)
    np.testing.assert_allclose(md.clamped_rad_s, exact, rtol=1e-9)


def _functions_equal(a, b, tol=1e-12):
    assert a.coordinates == b.coordinates
    pa, pb = a.Params().vector(), b.Params().vector()
    nj, n = len(a.joints), len(a.coordinates)
    rng = np.random.default_rng(2)
    for _ in range(3):
        q = rng.uniform(-1, 1, n) * np.r_[np.full(nj, 2.5), np.full(n - nj, 0.01)]
        qd = rng.uniform(-1, 1, n)
        th = q[:nj]
        for f, args in (
            ("M_full", (q,)), ("g_full", (q,)), ("h_full", (q, qd)), ("M_lin_full", (th,)),
            ("compliance", (th,)), ("K_full", (th,)), ("node_positions", (q,)),
            ("points", (th,)), ("root_moments", (th,)),
        ):  # fmt: skip
            x = np.array(a.function(f)(*args, pa))
            y = np.array(b.function(f)(*args, pb))
            assert np.max(np.abs(x - y)) <= tol * max(np.max(np.abs(x)), 1e-300), f


@pytest.mark.parametrize("name", ["flebot2", "arm3", "reach3"])
def test_export_then_import_gives_the_same_model(tmp_path, name):
    """export-urdf then import-urdf: every Function equal to 1e-12; and Pinocchio on the
    exported URDF gives M_full's joint block at zero deflection, less the actuator
    inertias, and g_full, to 1e-10."""
    out = tmp_path / f"{name}.urdf"
    assert main(["export-urdf", "--model", name, "--out", str(out)]) == 0
    back = tmp_path / "back"
    back.mkdir()
    model = _import(back, out, (tmp_path / f"{name}.flex.toml").read_text())
    orig = flexmodel.load_model(name)
    _functions_equal(orig, model)
    rng = np.random.default_rng(9)
    Ia = np.array(
        [orig.Params().to_dict().get(j.inertia, j.inertia) or 0.0 for j in orig.metadata.joints],
        dtype=float,
    )
    for _ in range(3):
        q = {j: float(rng.uniform(-2.5, 2.5)) for j in orig.joints}
        names, M_ref, g_ref = pu.chain_dynamics(str(out), q)
        assert names == list(orig.joints)
        M, g = _joint_block(orig, np.array([q[j] for j in names]))
        M = M - np.diag(Ia)
        assert np.linalg.norm(M - M_ref) <= 1e-10 * np.linalg.norm(M_ref)
        assert np.linalg.norm(g - g_ref) <= 1e-10 * max(np.linalg.norm(g_ref), 1.0)


def test_the_shipped_flebot2_urdf_reproduces_flebot2(tmp_path):
    """robots/urdf/flebot2.urdf with its annotation: FLEBOT II's Functions to 1e-12, and its
    frequencies and Gc singular values at the paper's points A and B."""
    model = flexmodel.load_model(
        ROOT / "robots" / "urdf" / "flebot2.urdf",
        flexible=ROOT / "robots" / "urdf" / "flebot2.flex.toml",
    )
    orig = flexmodel.load_model("flebot2")
    _functions_equal(orig, model)
    from flexmodel.analysis import sigma

    for t2, t3 in ((-10.0, 41.0), (13.0, 20.0)):
        cfg = (np.radians(t2), np.radians(t3))
        for sub in ("horizontal", "vertical"):
            a, b = orig.subsystem(sub), model.subsystem(sub)
            np.testing.assert_allclose(
                b.modes(cfg).clamped_rad_s, a.modes(cfg).clamped_rad_s, rtol=1e-12
            )
            sa, sb = sigma(a, cfg), sigma(b, cfg)
            for key in ("sigma", "sigma_scaled"):
                np.testing.assert_allclose(sb[key], sa[key], rtol=1e-11)


BAD_URDF = {
    "malformed": ("<robot name='x'><link name='a'>", "not well-formed XML"),
    "floating": (
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='floating'>"
        "<parent link='a'/><child link='b'/></joint></robot>",
        "joint 'j': a floating joint is not modelled",
    ),
    "planar": (
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='planar'>"
        "<parent link='a'/><child link='b'/></joint></robot>",
        "joint 'j': a planar joint is not modelled",
    ),
    "mimic": (
        "<robot name='x'><link name='a'/><link name='b'/><link name='c'/>"
        "<joint name='j1' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint>"
        "<joint name='j2' type='revolute'><parent link='b'/><child link='c'/><axis xyz='0 0 1'/>"
        "<mimic joint='j1'/></joint></robot>",
        "joint 'j2' mimics 'j1'",
    ),
    "inertia": (
        "<robot name='x'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' iyy='1' izz='3' ixy='0' ixz='0' iyz='0'/></inertial></link>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>",
        "link 'b': inertia: principal moments",
    ),
    "unknown link": (
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='zz'/></joint></robot>",
        "joint 'j': names link 'zz', which the URDF does not define",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_URDF))
def test_a_bad_urdf_is_refused_with_one_line(tmp_path, capsys, case):
    text, message = BAD_URDF[case]
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    out = tmp_path / "out" / "x.toml"
    assert main(["import-urdf", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


@pytest.mark.parametrize(
    ("annotation", "extra", "message"),
    [
        ("[links.nolink]\nEI = 1.0\n", [], "[links.nolink] names a link the URDF does not have"),
        ("[joints.nojoint]\nstiffness = 1.0\n", [], "[joints.nojoint] names a joint"),
        ("[links.upper_arm_link]\nEJ = 1.0\n", [], "unknown key 'EJ'"),
        ("", ["--lock", "nojoint=0.1"], "--lock nojoint: the URDF has no joint"),
        ("", ["--tip", "nolink"], "--tip nolink: the URDF has no link"),
    ],
)
def test_bad_annotations_and_options_are_refused(tmp_path, capsys, annotation, extra, message):
    (tmp_path / "flex.toml").write_text(annotation)
    out = tmp_path / "x.toml"
    argv = ["import-urdf", str(DATA / "ur5.urdf"), "--out", str(out), *extra]
    if annotation:
        argv += ["--flexible", str(tmp_path / "flex.toml")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_a_moving_side_branch_needs_a_lock(tmp_path, capsys):
    """panda's fingers: refused (the mimic first), then accepted once locked."""
    out = tmp_path / "p.toml"
    assert main(["import-urdf", str(DATA / "panda.urdf"), "--out", str(out)]) == 2
    assert "mimics" in capsys.readouterr().err
    argv = ["import-urdf", str(DATA / "panda.urdf"), "--out", str(out), "--tip",
            "panda_hand_tcp", "--lock", "panda_finger_joint2=0.01"]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "panda_finger_joint1" in err and "--lock" in err and not out.exists()
    assert main([*argv, "--lock", "panda_finger_joint1=0.01"]) == 0


def test_flexible_is_refused_for_a_model_that_is_not_a_urdf(capsys):
    """Plumbing: --flexible with a shipped model exits 2 for every command that takes it."""
    from flexmodel.face.cli import COMMANDS, MODEL_FREE

    for command in COMMANDS:
        if command in MODEL_FREE or command == "export-urdf":
            continue
        assert main([command, "--model", "flebot2", "--flexible", "x.toml"]) == 2, command
        err = capsys.readouterr().err
        assert "for a URDF" in err, (command, err)


def test_a_description_with_every_element_round_trips(tmp_path):
    """test_real_arms.RICH (bodies, rpy, a tilted elastic axis, a prismatic joint, a link with
    distributed mass carrying a body: its URDF inertial less the lumped beam leaves the body)
    exported and imported again: every Function equal to 1e-12."""
    from test_real_arms import RICH

    src = tmp_path / "rich.toml"
    src.write_text(RICH)
    out = tmp_path / "rich.urdf"
    assert main(["export-urdf", "--model", str(src), "--out", str(out)]) == 0
    back = tmp_path / "back"
    back.mkdir()
    model = _import(back, out, (tmp_path / "rich.flex.toml").read_text())
    _functions_equal(flexmodel.load_model(src), model)
