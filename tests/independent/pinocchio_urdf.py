"""Independent reference: a real URDF file -> Pinocchio -> M(q), g(q) of one serial chain.

What it gives
-------------
:func:`chain_dynamics` loads a URDF with ``pin.buildModelFromUrdf`` (kinematics
and inertias only, no geometry), locks joints with ``pin.buildReducedModel``
and returns, for the joints left, in Pinocchio's order,

* the joint-space inertia matrix ``M(q)`` (``pin.crba``, symmetrised from its
  upper triangle), and
* the generalised gravity ``g(q) = dV/dq`` (``pin.computeGeneralizedGravity``),
  with gravity ``(0, 0, -gravity)`` in the URDF root frame.

The test data are the URDF files vendored in ``tests/data/urdf/`` (see its
README.md for their sources, licences and features); :data:`CASES` gives, per
file, the tip link and the joints to lock that reduce it to one serial chain.

Independence: written from the URDF specification and Pinocchio's documented
API only; it reads and imports nothing of flexmodel (``derive/``,
``flexmodel/``, ``generated/``).  Dependencies: numpy, xml.etree, pinocchio
(PyPI ``pin``).  ``_selfcheck`` also carries a second, numpy-only
implementation of the same quantities (:func:`_numpy_chain_dynamics`, a
direct reading of the URDF conventions) and a hand-derived closed form for the
double pendulum, both compared against Pinocchio.

Conventions a URDF importer has to match (each one checked in ``_selfcheck``)
----------------------------------------------------------------------------
* Joint placement: child frame = parent frame * Trans(origin.xyz) *
  Rot(origin.rpy) * (joint motion), Rot(rpy) = Rz(yaw) Ry(pitch) Rx(roll)
  (fixed axes x, y, z).  A missing ``<origin>`` or missing ``rpy``/``xyz``
  attribute is zero.
* Joint motion: revolute/continuous ``Rot(axis, q)``, prismatic
  ``Trans(axis q)``, axis in the joint (child) frame.  A negative axis
  (``0 0 -1``) is honoured as written (Pinocchio builds a
  ``JointModelRevoluteUnaligned`` / ``PrismaticUnaligned`` for it): it is NOT
  the same as the positive axis.
* Continuous joints: the coordinate is the angle ``q`` (Pinocchio stores
  ``(cos q, sin q)``, nq = 2, nv = 1; here the caller gives the angle).  Their
  ``<limit lower/upper>`` is ignored (the double pendulum writes
  ``lower=upper=0``, kinova writes +-2 pi): not a locked joint.
* Joint limits of revolute/prismatic joints do not enter M or g; Pinocchio
  does not clip ``q`` to them.
* Fixed joints are not joints of the model: the child link's inertia is
  merged rigidly into the parent body (tool flanges, fixed fingers, cameras);
  their names are frames, not joints.
* ``<inertial><origin xyz rpy>``: the centre of mass is at ``xyz`` in the link
  frame; ``<inertia>`` (ixx ixy ixz iyy iyz izz, about the centre of mass) is
  given in the axes of the rotated frame, so in link axes it is
  ``R I R^T`` with ``R = Rot(rpy)`` as above.  A link without ``<inertial>``
  is massless.
* ``<mimic joint= multiplier= offset=>``: ``buildModelFromUrdf(..., mimic=False)``
  (Pinocchio's default, and the default here) IGNORES the mimic tag and makes
  the mimic joint an ordinary independent joint.  With ``mimic=True`` the
  mimic joint has no coordinate of its own (nq = nv = 0) and follows
  ``q_mimic = multiplier * q_primary + offset``; then M and g are the
  projections ``S^T M S`` and ``S^T g`` of the independent-joint ones.
* Joint order: Pinocchio numbers joints depth-first over the kinematic tree
  from the root link, NOT in file order (so101.urdf lists its joints tip
  first; panda_shuffled.urdf is shuffled).  ``<transmission>`` elements
  contain nested ``<joint name=...>`` tags that are not joints (kinova.urdf).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

__all__ = ["chain_dynamics", "CASES", "DATA_DIR", "JointNameError", "random_configuration"]

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "urdf"

#: Per vendored URDF: the tip link of the serial chain, the joints to lock (at
#: 0, or the value given) to reduce the file to that chain, and the chain's
#: movable joints in Pinocchio's (root -> tip) order.
CASES: dict[str, dict] = {
    "ur5.urdf": dict(
        tip="tool0",
        locked={},
        chain=[
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ],
    ),
    "panda.urdf": dict(
        tip="panda_hand_tcp",
        locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
        chain=[f"panda_joint{i}" for i in range(1, 8)],
    ),
    "panda_shuffled.urdf": dict(
        tip="panda_hand_tcp",
        locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
        chain=[f"panda_joint{i}" for i in range(1, 8)],
    ),
    "kinova.urdf": dict(
        tip="j2s6s200_end_effector",
        locked={},
        chain=[f"j2s6s200_joint_{i}" for i in range(1, 7)],
    ),
    "baxter.urdf": dict(
        tip="left_gripper",
        locked={
            name: 0.0
            for name in ["head_pan"]
            + [f"right_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
            + [
                "r_gripper_l_finger_joint",
                "r_gripper_r_finger_joint",
                "l_gripper_l_finger_joint",
                "l_gripper_r_finger_joint",
            ]
        },
        chain=[f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")],
    ),
    "finger_edu.urdf": dict(
        tip="finger_tip_link",
        locked={},
        chain=[
            "finger_base_to_upper_joint",
            "finger_upper_to_middle_joint",
            "finger_middle_to_lower_joint",
        ],
    ),
    "borinot_flying_arm_2.urdf": dict(
        tip="flying_arm_2__ee",
        locked={},
        chain=["flying_arm_2__j_bl_link1", "flying_arm_2__j_link1_link2"],
    ),
    "double_pendulum_continuous.urdf": dict(
        tip="link2",
        locked={},
        chain=["joint1", "joint2"],
    ),
    "so101.urdf": dict(
        tip="gripper_frame_link",
        locked={"gripper": 0.0},
        chain=["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"],
    ),
}


class JointNameError(ValueError):
    """A joint name that is not a movable joint of the model, or a bad q/locked set."""


# ----------------------------------------------------------------------------
# URDF text helpers (xml only, no Pinocchio)
# ----------------------------------------------------------------------------


def _urdf_joints(urdf_path) -> dict[str, ET.Element]:
    """Top-level <joint> elements by name (nested transmission <joint> tags excluded)."""
    root = ET.parse(str(urdf_path)).getroot()
    return {j.get("name"): j for j in root.findall("joint")}


def _mimic_map(urdf_path) -> dict[str, tuple[str, float, float]]:
    """mimic joint -> (primary joint, multiplier, offset) as written in the URDF."""
    out = {}
    for name, j in _urdf_joints(urdf_path).items():
        m = j.find("mimic")
        if m is not None and j.get("type") != "fixed":
            out[name] = (
                m.get("joint"),
                float(m.get("multiplier", 1.0)),
                float(m.get("offset", 0.0)),
            )
    return out


def random_configuration(urdf_path, names, rng) -> dict[str, float]:
    """A random value per joint name, inside its URDF limits (continuous: [-pi, pi])."""
    joints = _urdf_joints(urdf_path)
    q = {}
    for n in names:
        j = joints[n]
        lim = j.find("limit")
        if j.get("type") == "continuous" or lim is None or lim.get("lower") is None:
            lo, hi = -math.pi, math.pi
        else:
            lo, hi = float(lim.get("lower")), float(lim.get("upper"))
        q[n] = float(rng.uniform(lo, hi))
    return q


# ----------------------------------------------------------------------------
# Pinocchio reference
# ----------------------------------------------------------------------------


def _set_coordinate(model, qvec, jid, value, name):
    jm = model.joints[jid]
    if jm.nq == 1 and jm.nv == 1:  # revolute / prismatic (aligned or not)
        qvec[jm.idx_q] = value
    elif jm.nq == 2 and jm.nv == 1:  # continuous: JointModelRUB* stores (cos, sin)
        qvec[jm.idx_q] = math.cos(value)
        qvec[jm.idx_q + 1] = math.sin(value)
    else:
        raise JointNameError(
            f"joint {name!r} is a {jm.shortname()} (nq={jm.nq}, nv={jm.nv}); "
            "only revolute, continuous and prismatic joints are supported"
        )


def _joint_id(model, name, path, role):
    if name == "universe" or not model.existJointName(name):
        if model.existFrame(name, pin.FrameType.FIXED_JOINT):
            why = "it is a fixed joint (Pinocchio merges it; it has no coordinate)"
        else:
            why = "there is no such joint"
        movable = [model.names[i] for i in range(1, model.njoints)]
        raise JointNameError(
            f"{role} names joint {name!r}, which is not a movable joint of {Path(path).name}: "
            f"{why}; movable joints: {movable}"
        )
    return model.getJointId(name)


def chain_dynamics(
    urdf_path,
    q: dict[str, float],
    locked: dict[str, float] | None = None,
    gravity: float = 9.80665,
    tip: str | None = None,
    *,
    mimic: bool = False,
):
    """Joint-space inertia matrix and generalised gravity of a URDF chain, by Pinocchio.

    Parameters
    ----------
    urdf_path : path of the URDF file (meshes are not loaded).
    q : joint name -> coordinate [rad or m] for EVERY movable joint that is not
        locked (continuous joints: the angle, not cos/sin).  A name that is not a
        movable joint of the model, a name that is also locked, and a missing
        name are errors (:class:`JointNameError`).
    locked : joint name -> value at which the joint is locked (removed with
        ``pin.buildReducedModel``; its child bodies are merged at that value).
    gravity : magnitude [m/s^2]; the gravity vector is ``(0, 0, -gravity)`` in
        the root frame.
    tip : optional link name.  Every movable joint that is not on the path from
        the root link to ``tip`` is locked too, at its value in ``locked`` or 0.
    mimic : keyword only.  False (Pinocchio's default): ``<mimic>`` tags are
        ignored, mimic joints are independent joints.  True: mimic joints follow
        their primary joint and have no coordinate (they must not appear in
        ``q``/``locked``; locking a primary locks its mimic joints).

    Returns
    -------
    names : the movable joints left, in Pinocchio's order (depth-first from the
        root); the rows/columns of ``M`` and the entries of ``g``.
    M : (n, n) ndarray, symmetric positive definite.
    g : (n,) ndarray, ``dV/dq`` (so the equation of motion is M qdd + C qd + g = tau).
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise FileNotFoundError(f"URDF file not found: {path}")
    model = pin.buildModelFromUrdf(str(path), mimic)
    q = dict(q)
    locked = dict(locked or {})

    ids = {}
    for role, d in (("q", q), ("locked", locked)):
        for name in d:
            ids[name] = _joint_id(model, name, path, role)
    both = sorted(set(q) & set(locked))
    if both:
        raise JointNameError(f"joints given in both q and locked: {both}")

    mimics = _mimic_map(path) if mimic else {}
    for name in list(q) + list(locked):
        if name in mimics:
            raise JointNameError(
                f"joint {name!r} mimics {mimics[name][0]!r} (mimic=True): it has no coordinate; "
                "give or lock its primary joint instead"
            )

    if tip is not None:
        if not model.existFrame(tip, pin.FrameType.BODY):
            raise JointNameError(f"tip {tip!r} is not a link of {path.name}")
        jid = model.frames[model.getFrameId(tip, pin.FrameType.BODY)].parentJoint
        on_chain = set()
        while jid > 0:
            on_chain.add(jid)
            jid = model.parents[jid]
        for i in range(1, model.njoints):
            name = model.names[i]
            if i in on_chain or name in locked or name in mimics:
                continue
            if name in q:
                raise JointNameError(
                    f"joint {name!r} is not on the chain from the root to {tip!r}; it is locked "
                    "(at 0, or give its value in locked), so it must not be in q"
                )
            locked[name] = 0.0
            ids[name] = i

    qref = pin.neutral(model)
    for name, value in locked.items():
        _set_coordinate(model, qref, ids[name], float(value), name)
    lock_ids = {ids[name] for name in locked}
    for name, (primary, _, _) in mimics.items():  # a mimic joint goes with its primary
        if primary in locked:
            lock_ids.add(model.getJointId(name))
    lock_ids = sorted(lock_ids)

    reduced = pin.buildReducedModel(model, lock_ids, qref) if lock_ids else model
    reduced.gravity.linear = np.array([0.0, 0.0, -float(gravity)])

    names = [reduced.names[i] for i in range(1, reduced.njoints) if reduced.joints[i].nv > 0]
    missing = [n for n in names if n not in q]
    if missing:
        raise JointNameError(f"q has no value for the movable joints {missing}")
    extra = [n for n in q if n not in names]
    if extra:
        raise JointNameError(f"q names joints that are not left in the reduced model: {extra}")

    qv = pin.neutral(reduced)
    for n in names:
        _set_coordinate(reduced, qv, reduced.getJointId(n), float(q[n]), n)
    data = reduced.createData()
    M = np.array(pin.crba(reduced, data, qv), dtype=float)
    M = np.triu(M) + np.triu(M, 1).T  # CRBA fills (at least) the upper triangle
    g = np.array(pin.computeGeneralizedGravity(reduced, data, qv), dtype=float).copy()
    return names, M, g


# ----------------------------------------------------------------------------
# A second, numpy-only reading of the URDF (used by _selfcheck only)
# ----------------------------------------------------------------------------


def _vec(text, n=3):
    if text is None:
        return np.zeros(n)
    return np.array([float(v) for v in text.split()], dtype=float)


def _rot_rpy(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _rot_axis(a, t):
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def _origin(el):
    o = el.find("origin")
    if o is None:
        return np.zeros(3), np.zeros(3)
    return _vec(o.get("xyz")), _vec(o.get("rpy"))


def _numpy_chain_dynamics(urdf_path, q, locked, gravity=9.80665):
    """M and g of the joints in q (others at locked values / 0), mimic tags ignored.

    Forward kinematics of the whole tree from the URDF text, then
    M = sum_links m Jv^T Jv + Jw^T I_world Jw and g = sum_links m g0 Jv^T e_z.
    """
    root = ET.parse(str(urdf_path)).getroot()
    joints = root.findall("joint")
    links = {l.get("name"): l for l in root.findall("link")}
    child_of = {j.find("child").get("link"): j for j in joints}
    roots = [n for n in links if n not in child_of]
    assert len(roots) == 1, roots
    names = list(q)
    value = {**{j.get("name"): 0.0 for j in joints}, **locked, **q}
    pose = {roots[0]: (np.eye(3), np.zeros(3), [])}  # R, p, [(chain index, axis_w, point_w, type)]
    by_parent = {}
    for j in joints:
        by_parent.setdefault(j.find("parent").get("link"), []).append(j)
    stack = [roots[0]]
    while stack:
        pl = stack.pop()
        R, p, anc = pose[pl]
        for j in by_parent.get(pl, []):
            xyz, rpy = _origin(j)
            Rj, pj = R @ _rot_rpy(rpy), p + R @ xyz
            t, typ = value[j.get("name")], j.get("type")
            anc2 = list(anc)
            if typ != "fixed":
                ax_el = j.find("axis")
                a = _vec(ax_el.get("xyz")) if ax_el is not None else np.array([1.0, 0, 0])
                a = a / np.linalg.norm(a)
                a_w = Rj @ a
                if j.get("name") in q:
                    anc2.append((names.index(j.get("name")), a_w, pj.copy(), typ))
                if typ in ("revolute", "continuous"):
                    Rj = Rj @ _rot_axis(a, t)
                elif typ == "prismatic":
                    pj = pj + a_w * t
                else:
                    raise ValueError(typ)
            c = j.find("child").get("link")
            pose[c] = (Rj, pj, anc2)
            stack.append(c)
    n = len(names)
    M, g = np.zeros((n, n)), np.zeros(n)
    for ln, (R, p, anc) in pose.items():
        inert = links[ln].find("inertial")
        if inert is None:
            continue
        m = float(inert.find("mass").get("value"))
        xyz, rpy = _origin(inert)
        I = inert.find("inertia")
        ixx, ixy, ixz, iyy, iyz, izz = (
            float(I.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        Ic = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        Rc = R @ _rot_rpy(rpy)
        Iw = Rc @ Ic @ Rc.T
        c = p + R @ xyz
        Jv, Jw = np.zeros((3, n)), np.zeros((3, n))
        for k, a_w, o_w, typ in anc:
            if typ == "prismatic":
                Jv[:, k] = a_w
            else:
                Jv[:, k] = np.cross(a_w, c - o_w)
                Jw[:, k] = a_w
        M += m * Jv.T @ Jv + Jw.T @ Iw @ Jw
        g += m * gravity * Jv[2, :]
    return names, M, g


# ----------------------------------------------------------------------------
# self-check
# ----------------------------------------------------------------------------


def _double_pendulum_closed_form(urdf_path, th1, th2, g0):
    """Hand-derived M, g of the double pendulum (both axes +x, no rpy anywhere).

    In the y-z plane (rotation about x by t: R(t) = [[c, -s], [s, c]] acting on (y, z)):
    a = (y, z) of com1 in link1, d = joint2 origin in link1, b = com2 in link2,
    I1, I2 = ixx about the coms, o = joint1 origin (z part only matters for g).
      M11 = I1 + m1 |a|^2 + I2 + m2 |d + R(th2) b|^2
      M12 = I2 + m2 (|b|^2 + d . R(th2) b)
      M22 = I2 + m2 |b|^2
      V = g0 [m1 z(R(th1) a) + m2 z(R(th1) (d + R(th2) b))],  z(R(t) p) = s p_y + c p_z
      g1 = g0 [m1 (c1 a_y - s1 a_z) + m2 (c1 e_y - s1 e_z)],  e = d + R(th2) b
      g2 = g0 m2 [c12 b_y - s12 b_z]
    """
    root = ET.parse(str(urdf_path)).getroot()
    L = {l.get("name"): l for l in root.findall("link")}
    J = {j.get("name"): j for j in root.findall("joint")}

    def inertial(name):
        el = L[name].find("inertial")
        return (
            float(el.find("mass").get("value")),
            _vec(el.find("origin").get("xyz"))[1:],
            float(el.find("inertia").get("ixx")),
        )

    m1, a, I1 = inertial("link1")
    m2, b, I2 = inertial("link2")
    d = _vec(J["joint2"].find("origin").get("xyz"))[1:]

    def rot(t, v):
        c, s = math.cos(t), math.sin(t)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])

    e = d + rot(th2, b)
    M = np.array(
        [
            [I1 + m1 * a @ a + I2 + m2 * e @ e, I2 + m2 * (b @ b + d @ rot(th2, b))],
            [0.0, I2 + m2 * b @ b],
        ]
    )
    M[1, 0] = M[0, 1]
    c1, s1 = math.cos(th1), math.sin(th1)
    c12, s12 = math.cos(th1 + th2), math.sin(th1 + th2)
    g = g0 * np.array(
        [
            m1 * (c1 * a[0] - s1 * a[1]) + m2 * (c1 * e[0] - s1 * e[1]),
            m2 * (c12 * b[0] - s12 * b[1]),
        ]
    )
    return M, g


def _edit_urdf(src, edit):
    """Parse src, apply edit(root) in place, return the XML text."""
    tree = ET.parse(str(src))
    edit(tree.getroot())
    return ET.tostring(tree.getroot(), encoding="unicode")


def _from_xml_text(text, q, locked=None, gravity=9.80665, tip=None):
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "edited.urdf"
        p.write_text(text)
        return chain_dynamics(p, q, locked, gravity, tip)


def _selfcheck(seed: int = 20260101, verbose: bool = True):
    rng = np.random.default_rng(seed)
    log = print if verbose else (lambda *a, **k: None)
    total = sum(f.stat().st_size for f in DATA_DIR.iterdir())
    assert total < 2_000_000, total

    # 1. every vendored URDF, reduced to its chain: SPD M, finite g, agreement
    #    with the numpy reading of the URDF, explicit locks == tip-derived locks.
    for fname, case in CASES.items():
        path = DATA_DIR / fname
        q = random_configuration(path, case["chain"], rng)
        names, M, g = chain_dynamics(path, q, case["locked"])
        assert names == case["chain"], (fname, names)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14), fname
        ev = np.linalg.eigvalsh(M)
        assert ev.min() > 0, (fname, ev)
        np.linalg.cholesky(M)
        assert np.all(np.isfinite(g)), fname
        names_t, M_t, g_t = chain_dynamics(path, q, tip=case["tip"])
        assert (
            names_t == names and np.allclose(M_t, M, atol=1e-13) and np.allclose(g_t, g, atol=1e-12)
        ), fname
        names_n, M_n, g_n = _numpy_chain_dynamics(path, q, case["locked"])
        assert np.allclose(M_n, M, rtol=1e-9, atol=1e-12), (fname, np.abs(M_n - M).max())
        assert np.allclose(g_n, g, rtol=1e-9, atol=1e-11), (fname, np.abs(g_n - g).max())
        log(
            f"  {fname:34s} n={len(names)}  eig(M) in [{ev.min():.3e}, {ev.max():.3e}]  "
            f"|g|={np.linalg.norm(g):.3e}  numpy-vs-pinocchio dM={np.abs(M_n - M).max():.1e}"
        )

    # 2. double pendulum (continuous joints) against the hand-derived closed form
    dp = DATA_DIR / "double_pendulum_continuous.urdf"
    for th1, th2 in [(0.0, 0.0), (0.3, -1.1), (2.5, 3.0), (-2.0, 0.7)]:
        names, M, g = chain_dynamics(dp, {"joint1": th1, "joint2": th2}, gravity=9.81)
        Mc, gc = _double_pendulum_closed_form(dp, th1, th2, 9.81)
        assert np.allclose(M, Mc, rtol=1e-12, atol=1e-15), (M, Mc)
        assert np.allclose(g, gc, rtol=1e-12, atol=1e-14), (g, gc)
    log("  double pendulum == closed form (4 configurations)")

    # 3. continuous == revolute with the same angle (the cos/sin storage is internal)
    def to_revolute(root):
        for j in root.findall("joint"):
            if j.get("type") == "continuous":
                j.set("type", "revolute")
                lim = j.find("limit")
                lim.set("lower", "-10")
                lim.set("upper", "10")

    q = {"joint1": 2.9, "joint2": -2.2}
    _, M1, g1 = chain_dynamics(dp, q)
    _, M2, g2 = _from_xml_text(_edit_urdf(dp, to_revolute), q)
    assert np.allclose(M1, M2, atol=1e-15) and np.allclose(g1, g2, atol=1e-14)
    log("  continuous == revolute at the same angle")

    # 4. negative axis: axis -x at q == axis +x at -q (M -> D M D, g -> D g)
    fe = DATA_DIR / "finger_edu.urdf"
    chain = CASES["finger_edu.urdf"]["chain"]

    def flip_first(root):
        for j in root.findall("joint"):
            if j.get("name") == chain[0]:
                assert j.find("axis").get("xyz").split() == ["-1", "0", "0"]
                j.find("axis").set("xyz", "1 0 0")

    q = random_configuration(fe, chain, rng)
    _, M1, g1 = chain_dynamics(fe, q)
    qf = dict(q)
    qf[chain[0]] = -q[chain[0]]
    _, M2, g2 = _from_xml_text(_edit_urdf(fe, flip_first), qf)
    D = np.diag([-1.0, 1.0, 1.0])
    assert np.allclose(M1, D @ M2 @ D, atol=1e-15) and np.allclose(g1, D @ g2, atol=1e-14)
    assert not np.allclose(g1, g2)  # the sign matters
    log("  negative axis honoured: axis -x at q == axis +x at -q")

    # 5. inertial rpy: I in link axes is R I R^T, R = Rz Ry Rx.  Give every UR5
    #    inertial a random rpy with I' = R^T I R: M and g must not change.
    ur5 = DATA_DIR / "ur5.urdf"
    chain = CASES["ur5.urdf"]["chain"]
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

    def random_inertial_rpy(transposed):
        def edit(root):
            r = np.random.default_rng(7)
            for l in root.findall("link"):
                el = l.find("inertial")
                if el is None:
                    continue
                I = el.find("inertia")
                ixx, ixy, ixz, iyy, iyz, izz = (float(I.get(k)) for k in keys)
                Ic = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
                rpy = r.uniform(-math.pi, math.pi, 3)
                R = _rot_rpy(rpy)
                In = R @ Ic @ R.T if transposed else R.T @ Ic @ R
                el.find("origin").set("rpy", " ".join(repr(float(v)) for v in rpy))
                for k, v in zip(keys, (In[0, 0], In[0, 1], In[0, 2], In[1, 1], In[1, 2], In[2, 2])):
                    I.set(k, repr(float(v)))

        return edit

    q = random_configuration(ur5, chain, rng)
    _, M1, g1 = chain_dynamics(ur5, q)
    _, M2, g2 = _from_xml_text(_edit_urdf(ur5, random_inertial_rpy(False)), q)
    assert np.allclose(M1, M2, rtol=1e-12, atol=1e-14) and np.allclose(g1, g2, atol=1e-12)
    #    ... and the opposite reading (link-axes inertia = R^T I R) would be detected:
    _, M3, _ = _from_xml_text(_edit_urdf(ur5, random_inertial_rpy(True)), q)
    assert not np.allclose(M1, M3, rtol=1e-6, atol=0), np.abs(M1 - M3).max()
    log("  inertial rpy: <inertia> is in the rotated frame (link axes: R I R^T)")

    # 6. shuffled panda == panda (out-of-order links/joints, mimic before its primary)
    case = CASES["panda.urdf"]
    q = random_configuration(DATA_DIR / "panda.urdf", case["chain"], rng)
    a = chain_dynamics(DATA_DIR / "panda.urdf", q, case["locked"])
    b = chain_dynamics(DATA_DIR / "panda_shuffled.urdf", q, case["locked"])
    assert (
        a[0] == b[0] and np.allclose(a[1], b[1], atol=1e-14) and np.allclose(a[2], b[2], atol=1e-13)
    )
    log("  panda_shuffled.urdf == panda.urdf")

    # 7. moving side branch with mimic: panda fingers and baxter's left gripper
    for fname, fingers in [
        ("panda.urdf", ["panda_finger_joint1", "panda_finger_joint2"]),
        ("baxter.urdf", ["l_gripper_l_finger_joint", "l_gripper_r_finger_joint"]),
    ]:
        path = DATA_DIR / fname
        chain = CASES[fname]["chain"]
        mm = _mimic_map(path)
        primary, mult, off = mm[fingers[1]]
        assert primary == fingers[0]
        qa = random_configuration(path, chain, rng)
        s = 0.013
        q_ind = {**qa, fingers[0]: s, fingers[1]: mult * s + off}
        locked = {k: v for k, v in CASES[fname]["locked"].items() if k not in fingers}
        # independent fingers (mimic=False): with the tip on the hand, the fingers
        # are off the chain, so here use explicit locks only
        names, M, g = chain_dynamics(path, q_ind, locked)
        assert names == chain + fingers, names
        assert np.linalg.eigvalsh(M).min() > 0
        names_n, M_n, g_n = _numpy_chain_dynamics(path, {n: q_ind[n] for n in names}, locked)
        assert np.allclose(M_n, M, rtol=1e-9, atol=1e-12) and np.allclose(
            g_n, g, rtol=1e-9, atol=1e-11
        )
        # mimic=True: projection S^T M S, S^T g
        # (with mimic=True a mimic joint has no coordinate: it is never named in locked)
        locked_m = {k: v for k, v in locked.items() if k not in mm}
        names_m, M_m, g_m = chain_dynamics(path, {**qa, fingers[0]: s}, locked_m, mimic=True)
        assert names_m == chain + fingers[:1], names_m
        S = np.zeros((len(names), len(names_m)))
        S[: len(names_m), :] = np.eye(len(names_m))
        S[-1, -1] = mult
        assert np.allclose(M_m, S.T @ M @ S, atol=1e-13), np.abs(M_m - S.T @ M @ S).max()
        assert np.allclose(g_m, S.T @ g, atol=1e-12)
        # locking the primary with mimic=True locks the mimic joint with it
        names_l, M_l, g_l = chain_dynamics(path, qa, {**locked_m, fingers[0]: s}, mimic=True)
        _, M_i, g_i = chain_dynamics(
            path, qa, {**locked, fingers[0]: s, fingers[1]: mult * s + off}
        )
        assert (
            names_l == chain
            and np.allclose(M_l, M_i, atol=1e-13)
            and np.allclose(g_l, g_i, atol=1e-12)
        )
        log(f"  {fname}: side branch {fingers} (mimic x{mult:+g}) -> mimic=True is S^T M S")

    # 8. locked values move the merged bodies: panda fingers open vs closed differ
    case = CASES["panda.urdf"]
    q = random_configuration(DATA_DIR / "panda.urdf", case["chain"], rng)
    _, Mc, _ = chain_dynamics(DATA_DIR / "panda.urdf", q, case["locked"])
    _, Mo, _ = chain_dynamics(
        DATA_DIR / "panda.urdf", q, {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    )
    assert not np.allclose(Mc, Mo, rtol=0, atol=1e-9)

    # 9. errors
    def raises(fn, text):
        try:
            fn()
        except JointNameError as exc:
            assert text in str(exc), (text, str(exc))
            return
        raise AssertionError(f"no JointNameError ({text})")

    kin = DATA_DIR / "kinova.urdf"
    qk = {n: 0.1 for n in CASES["kinova.urdf"]["chain"]}
    raises(lambda: chain_dynamics(kin, {**qk, "no_such_joint": 0.0}), "'no_such_joint'")
    raises(lambda: chain_dynamics(kin, qk, {"j2s6s200_joint_finger_1": 0.0}), "fixed joint")
    raises(
        lambda: chain_dynamics(kin, {k: v for k, v in qk.items() if k != "j2s6s200_joint_3"}),
        "no value",
    )
    raises(lambda: chain_dynamics(kin, qk, {"j2s6s200_joint_3": 0.2}), "both")
    raises(lambda: chain_dynamics(kin, qk, tip="no_such_link"), "not a link")
    raises(
        lambda: chain_dynamics(
            DATA_DIR / "panda.urdf",
            {**{n: 0.0 for n in CASES["panda.urdf"]["chain"]}, "panda_finger_joint1": 0.0},
            tip="panda_hand",
        ),
        "not on the chain",
    )
    raises(
        lambda: chain_dynamics(
            DATA_DIR / "panda.urdf",
            {n: 0.0 for n in CASES["panda.urdf"]["chain"]},
            {"panda_finger_joint2": 0.0},
            mimic=True,
        ),
        "mimics",
    )
    log(
        "  errors: unknown joint, fixed joint, missing q, q&locked overlap, bad tip, off-chain q, mimic"
    )

    # 10. gravity magnitude scales g linearly, leaves M alone
    q = random_configuration(ur5, CASES["ur5.urdf"]["chain"], rng)
    _, Ma, ga = chain_dynamics(ur5, q)
    _, Mb, gb = chain_dynamics(ur5, q, gravity=2 * 9.80665)
    assert np.allclose(Ma, Mb) and np.allclose(gb, 2 * ga)
    _, _, g0 = chain_dynamics(ur5, q, gravity=0.0)
    assert np.allclose(g0, 0.0)
    log("pinocchio_urdf selfcheck: OK")
    return True


if __name__ == "__main__":
    _selfcheck()
