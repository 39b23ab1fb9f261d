"""Independent rigid-body reference: a flexmodel description -> URDF -> Pinocchio.

What it models
--------------
The RIGID equivalent, at zero elastic deformation, of a serial arm written in
flexmodel's TOML description format (docs/robots.md and the specification of
the new elements: bodies, ``offset`` / ``rpy_deg``, axis vectors, prismatic
and elastic joints).  Every beam is taken as rigid (its lumped masses at their
undeformed places) and every elastic joint as an ordinary joint with zero
deflection (its motor coordinate ``q`` is the joint coordinate).  For that
rigid chain it gives

* :func:`description_to_urdf` -- the URDF of the chain (one URDF ``revolute``
  or ``prismatic`` joint per chain joint, named after its coordinate; one URDF
  link per lumped mass or body, attached by a ``fixed`` joint);
* :func:`rigid_dynamics` -- the joint-space inertia matrix ``M(q)`` (Pinocchio's
  CRBA plus the motor inertias on the diagonal) and the generalised gravity
  ``g(q) = dV/dq`` (Pinocchio's ``computeGeneralizedGravity``), joints in chain
  order;
* :func:`motor_inertias`, :func:`joint_names` -- the joints' ``inertia`` entries
  (motor inertia [kg m^2] / actuator mass [kg]) and coordinate names.

Conventions (from the specification)
-----------------------------------
The current point ``o`` starts at the origin, the current frame ``R`` (columns =
local x, y, z in base coordinates) at the identity.

* ``joint``: sits at the current point; ``axis`` "x"|"y"|"z" or a vector in the
  current frame (normalised).  Revolute: ``R <- R Rot(a, q)`` about the current
  point.  ``type = "prismatic"``: ``o <- o + R a q``.  ``inertia`` is NOT in the
  URDF (it is added to ``M[i, i]``).  ``stiffness`` / ``damping`` (elastic
  joint) and ``servo_gain`` do not enter the rigid model.
* ``link``: along the current local z, length ``l``.  ``segments = N``,
  ``mass_per_length = rho``: node ``k = 1..N`` at ``s = k l / N`` carries
  ``rho l / N`` (``k < N``) or ``rho l / (2N)`` (``k = N``) plus ``tip_mass`` at
  node ``N``; the root half-segment ``rho l / (2N)`` sits at the root.  Then
  ``o <- o + R (0, 0, l)``.  Point masses have no rotary inertia.
* ``fixed = AXIS``, ``angle_deg = A``: ``R <- R Rot(AXIS, A)``.
* ``body``: ``mass``, ``com`` (current frame, from the current point),
  ``inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` about the com in the current
  frame's axes (URDF's ``<inertia>`` entries).  ``o``, ``R`` unchanged.
* ``offset = [x, y, z]``: ``o <- o + R [x, y, z]``; ``rpy_deg = [r, p, y]``:
  ``R <- R Rz(y) Ry(p) Rx(r)``; both: offset first (URDF ``<origin>``).

Every URDF joint's ``<origin>`` is the transform accumulated (offsets, fixed
rotations, rpy, link lengths) since the previous joint, written as xyz + rpy.

Independence: written from docs/robots.md and the format specification only;
it reads and imports nothing of flexmodel (``derive/``, ``flexmodel/``,
``generated/``).  Dependencies: numpy, tomllib, xml.etree, pinocchio
(``pip install pin``).

Resolutions of points the specification leaves open (see also the module's
``_selfcheck``):

* ``offset`` / ``rpy_deg`` are accepted as a chain element of their own and on
  a ``joint`` element, where they act before the joint like a URDF joint's
  ``<origin>`` (and persist).  On ``link``, ``fixed`` and ``body`` elements they
  are rejected (their meaning there is not specified).
* Unknown keys in a chain element are an error (``EXTRA_IGNORED_KEYS`` may be
  extended by a caller with keys known not to affect the rigid model).
* ``segments > 1`` without ``mass_per_length`` is an error (docs/robots.md).
* Vector entries (axis, com, inertia, offset, rpy_deg) may be numbers or
  parameter names, like every other chain quantity.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

__all__ = [
    "description_to_urdf",
    "rigid_dynamics",
    "motor_inertias",
    "joint_names",
    "EXTRA_IGNORED_KEYS",
]

_AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
}
_ORIGIN_KEYS = {"offset", "rpy_deg"}
_JOINT_KEYS = {
    "joint",
    "axis",
    "type",
    "inertia",
    "servo_gain",
    "stiffness",
    "damping",
} | _ORIGIN_KEYS
_LINK_KEYS = {
    "link",
    "length",
    "EI",
    "GJ",
    "tip_mass",
    "mass_per_length",
    "segments",
    "coordinates",
}
_FIXED_KEYS = {"fixed", "angle_deg"}
_BODY_KEYS = {"body", "mass", "com", "inertia"}
#: keys a caller knows to be irrelevant for the rigid model (accepted in any element)
EXTRA_IGNORED_KEYS: set[str] = set()

_LIMIT = 1.0e4  # wide joint limits: Pinocchio ignores them for the dynamics
_TOL_RPY = 1e-12


# --------------------------------------------------------------------------- rotations
def _rot(axis, angle: float) -> np.ndarray:
    """Right-handed rotation about the unit vector ``axis`` by ``angle`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's rpy: ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (angles in rad)."""
    return _rot(_AXES["z"], yaw) @ _rot(_AXES["y"], pitch) @ _rot(_AXES["x"], roll)


def _matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with ``R == Rz(yaw) Ry(pitch) Rx(roll)``; checked by reconstruction."""
    sy = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], sy)
    # yaw from the first column (any value when cos(pitch) = 0: gimbal lock); roll from the
    # remainder Rx(roll) = (Rz(yaw) Ry(pitch))^T R, which absorbs a yaw error along the
    # common axis near the gimbal lock (the residual is cos(pitch) * yaw error ~ 1e-16)
    yaw = math.atan2(R[1, 0], R[0, 0])
    rest = (_rot(_AXES["z"], yaw) @ _rot(_AXES["y"], pitch)).T @ R  # = Rx(roll)
    roll = math.atan2(rest[2, 1], rest[1, 1])
    err = np.abs(_rpy_matrix(roll, pitch, yaw) - R).max()
    if err > _TOL_RPY:
        raise ValueError(f"rpy conversion failed (reconstruction error {err:.3g})")
    return roll, pitch, yaw


# --------------------------------------------------------------------------- parsing
def _parameters(doc: dict) -> dict[str, float]:
    out = {}
    for name, entry in doc.get("parameters", {}).items():
        value = entry["value"] if isinstance(entry, dict) else entry
        out[name] = float(value)
    return out


def _num(v, params: dict[str, float], what: str) -> float:
    if isinstance(v, bool):
        raise ValueError(f"{what}: a boolean is not a quantity")
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, str):
        if v not in params:
            raise ValueError(f"{what}: unknown parameter {v!r}")
        return params[v]
    raise ValueError(f"{what}: expected a number or a parameter name, got {v!r}")


def _vec(v, params, n: int, what: str) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ValueError(f"{what}: expected a list of {n} values, got {v!r}")
    return np.array([_num(x, params, f"{what}[{i}]") for i, x in enumerate(v)])


def _axis(v, params, what: str) -> np.ndarray:
    if isinstance(v, str) and v in _AXES:
        return _AXES[v].copy()
    a = _vec(v, params, 3, what)
    n = np.linalg.norm(a)
    if not n > 0.0:
        raise ValueError(f"{what}: zero axis")
    return a / n


def _origin_ops(el: dict, params, where: str) -> list:
    ops = []
    if "offset" in el:
        ops.append(("translate", _vec(el["offset"], params, 3, f"{where}.offset")))
    if "rpy_deg" in el:
        r, p, y = np.radians(_vec(el["rpy_deg"], params, 3, f"{where}.rpy_deg"))
        ops.append(("rotate", _rpy_matrix(r, p, y)))
    return ops


def _check_keys(el: dict, allowed: set, where: str) -> None:
    extra = set(el) - allowed - EXTRA_IGNORED_KEYS
    if extra:
        raise ValueError(f"{where}: keys {sorted(extra)} not understood by this reference")


def _parse(toml_text: str):
    """The description as a list of primitive operations, plus gravity and the joints.

    Operations: ``("translate", v)`` (``o <- o + R v``), ``("rotate", Q)`` (``R <- R Q``),
    ``("mass", label, m, c, I)`` (mass ``m`` with com ``c`` and inertia ``I`` about the com,
    both in the current frame), ``("joint", name, kind, axis)``.
    Joints: list of ``(name, kind, axis, motor_inertia)``.
    """
    doc = tomllib.loads(toml_text)
    params = _parameters(doc)
    gravity = _num(doc.get("gravity", 0.0), params, "gravity")
    ops: list = []
    joints: list = []
    for i, el in enumerate(doc["chain"]):
        where = f"chain[{i}]"
        kinds = [k for k in ("joint", "link", "fixed", "body") if k in el]
        if len(kinds) > 1:
            raise ValueError(f"{where}: more than one element kind {kinds}")
        if not kinds:
            if not el or not set(el) & _ORIGIN_KEYS:
                raise ValueError(f"{where}: unknown element {el!r}")
            _check_keys(el, _ORIGIN_KEYS, where)
            ops += _origin_ops(el, params, where)
            continue
        kind = kinds[0]
        if kind == "joint":
            _check_keys(el, _JOINT_KEYS, where)
            name = el["joint"]
            jtype = el.get("type", "revolute")
            if jtype not in ("revolute", "prismatic"):
                raise ValueError(f"{where}: unknown joint type {jtype!r}")
            if "axis" not in el:
                raise ValueError(f"{where}: joint {name!r} has no axis")
            axis = _axis(el["axis"], params, f"{where}.axis")
            inertia = _num(el.get("inertia", 0.0), params, f"{where}.inertia")
            ops += _origin_ops(el, params, where)
            ops.append(("joint", name, jtype, axis))
            joints.append((name, jtype, axis, inertia))
        elif kind == "link":
            _check_keys(el, _LINK_KEYS, where)
            name = el["link"]
            length = _num(el["length"], params, f"{where}.length")
            n_seg = _num(el.get("segments", 1), params, f"{where}.segments")
            if n_seg != int(n_seg) or n_seg < 1:
                raise ValueError(f"{where}: segments must be a positive integer")
            n_seg = int(n_seg)
            rho = (
                _num(el["mass_per_length"], params, f"{where}.mass_per_length")
                if "mass_per_length" in el
                else 0.0
            )
            tip = _num(el["tip_mass"], params, f"{where}.tip_mass") if "tip_mass" in el else 0.0
            if n_seg > 1 and "mass_per_length" not in el:
                raise ValueError(f"{where}: segments > 1 needs mass_per_length")
            zero3 = np.zeros((3, 3))
            if rho > 0.0:
                ops.append(("mass", f"{name}_root", rho * length / (2 * n_seg), np.zeros(3), zero3))
            if rho > 0.0 or tip > 0.0:
                for k in range(1, n_seg + 1):
                    m = rho * length / n_seg if k < n_seg else rho * length / (2 * n_seg) + tip
                    if m > 0.0:
                        ops.append(
                            (
                                "mass",
                                f"{name}_node{k}",
                                m,
                                np.array([0.0, 0.0, k * length / n_seg]),
                                zero3,
                            )
                        )
            ops.append(("translate", np.array([0.0, 0.0, length])))
        elif kind == "fixed":
            _check_keys(el, _FIXED_KEYS, where)
            ax = el["fixed"]
            if ax not in _AXES:
                raise ValueError(f"{where}: fixed axis must be 'x', 'y' or 'z'")
            ang = math.radians(_num(el["angle_deg"], params, f"{where}.angle_deg"))
            ops.append(("rotate", _rot(_AXES[ax], ang)))
        else:  # body
            _check_keys(el, _BODY_KEYS, where)
            m = _num(el["mass"], params, f"{where}.mass")
            c = _vec(el.get("com", [0.0, 0.0, 0.0]), params, 3, f"{where}.com")
            ixx, iyy, izz, ixy, ixz, iyz = _vec(
                el.get("inertia", [0.0] * 6), params, 6, f"{where}.inertia"
            )
            inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            ops.append(("mass", f"body_{el['body']}", m, c, inertia))
    if not joints:
        raise ValueError("the description has no joint")
    names = [j[0] for j in joints]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate joint names {names}")
    return ops, gravity, joints


# --------------------------------------------------------------------------- URDF
def _f(x: float) -> str:
    return format(float(x), ".17g")


def _fv(v) -> str:
    return " ".join(_f(x) for x in v)


def _origin(parent: ET.Element, R: np.ndarray, o: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_fv(o), rpy=_fv(_matrix_to_rpy(R)))


def description_to_urdf(toml_text: str, q_names_out: list | None = None) -> str:
    """URDF (a string) of the rigid equivalent of a flexmodel description.

    One URDF revolute/prismatic joint per chain joint, named after its coordinate, in
    chain order; its ``<origin>`` is the accumulated transform since the previous joint
    (or the base).  One URDF link per lumped mass / body, attached by a fixed joint at the
    current frame, its ``<inertial>`` at the mass's position (com) in that frame.  Motor
    inertias are not in the URDF (:func:`motor_inertias`).  If ``q_names_out`` is a
    list, it is cleared and filled with the joint names in chain order.
    """
    ops, _gravity, joints = _parse(toml_text)
    robot = ET.Element("robot", name="flexmodel_rigid")
    used_names = {j[0] for j in joints}
    base = "base_link"
    ET.SubElement(robot, "link", name=base)
    parent = base
    R = np.eye(3)  # current frame relative to the parent URDF link's frame
    o = np.zeros(3)
    n_mass = 0
    for op in ops:
        if op[0] == "translate":
            o = o + R @ op[1]
        elif op[0] == "rotate":
            R = R @ op[1]
        elif op[0] == "mass":
            _, label, m, c, inertia = op
            n_mass += 1
            lname, jname = f"mass{n_mass}_{label}", f"fix{n_mass}_{label}"
            if lname in used_names or jname in used_names:
                raise ValueError(f"name clash: {lname!r} / {jname!r}")
            used_names |= {lname, jname}
            link = ET.SubElement(robot, "link", name=lname)
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz=_fv(c), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=_f(m))
            ET.SubElement(
                inertial,
                "inertia",
                ixx=_f(inertia[0, 0]), ixy=_f(inertia[0, 1]), ixz=_f(inertia[0, 2]),
                iyy=_f(inertia[1, 1]), iyz=_f(inertia[1, 2]), izz=_f(inertia[2, 2]),
            )  # fmt: skip
            joint = ET.SubElement(robot, "joint", name=jname, type="fixed")
            _origin(joint, R, o)
            ET.SubElement(joint, "parent", link=parent)
            ET.SubElement(joint, "child", link=lname)
        else:  # joint
            _, name, jtype, axis = op
            child = f"after_{name}"
            if child in used_names:
                raise ValueError(f"name clash: {child!r}")
            used_names.add(child)
            ET.SubElement(robot, "link", name=child)
            joint = ET.SubElement(robot, "joint", name=name, type=jtype)
            _origin(joint, R, o)
            ET.SubElement(joint, "parent", link=parent)
            ET.SubElement(joint, "child", link=child)
            ET.SubElement(joint, "axis", xyz=_fv(axis))
            ET.SubElement(
                joint,
                "limit",
                lower=_f(-_LIMIT),
                upper=_f(_LIMIT),
                effort=_f(1e9),
                velocity=_f(1e9),
            )
            parent, R, o = child, np.eye(3), np.zeros(3)
    if q_names_out is not None:
        q_names_out.clear()
        q_names_out.extend(j[0] for j in joints)
    return ET.tostring(robot, encoding="unicode")


def joint_names(toml_text: str) -> list[str]:
    """The joint coordinates' names in chain order."""
    return [j[0] for j in _parse(toml_text)[2]]


def motor_inertias(toml_text: str) -> np.ndarray:
    """Each joint's ``inertia`` (motor inertia or actuator mass), chain order."""
    return np.array([j[3] for j in _parse(toml_text)[2]])


# --------------------------------------------------------------------------- dynamics
def rigid_dynamics(toml_text: str, q, gravity: float | None = None):
    """``(M, g)`` of the rigid equivalent at the joint coordinates ``q`` (chain order).

    ``M = crba (symmetrised) + diag(motor inertias)``, ``g = dV/dq`` with gravity
    ``(0, 0, -g0)``, ``g0`` the description's gravity unless ``gravity`` is given.
    """
    import pinocchio as pin

    names: list = []
    urdf = description_to_urdf(toml_text, names)
    _ops, g_desc, joints = _parse(toml_text)
    g0 = g_desc if gravity is None else float(gravity)
    model = pin.buildModelFromXML(urdf)
    pin_names = list(model.names)[1:]
    if pin_names != names:
        raise RuntimeError(
            f"Pinocchio's joint order {pin_names} differs from the chain order {names}"
        )
    n = len(names)
    if model.nq != n or model.nv != n:
        raise RuntimeError(f"Pinocchio model has nq={model.nq}, nv={model.nv}, expected {n}")
    model.gravity = pin.Motion(np.array([0.0, 0.0, -g0]), np.zeros(3))
    data = model.createData()
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (n,):
        raise ValueError(f"q must have {n} entries")
    M = np.array(pin.crba(model, data, q), dtype=float)
    M = np.triu(M) + np.triu(M, 1).T
    M = M + np.diag([j[3] for j in joints])
    g = np.array(pin.computeGeneralizedGravity(model, data, q), dtype=float)
    return M, g


# --------------------------------------------------------------------------- self-check
def _reference_energy_dynamics(toml_text: str, q, gravity: float | None = None, h: float = 1e-5):
    """Brute-force rigid ``(M, g)`` without Pinocchio: own forward kinematics of every mass,
    ``M = sum m Jv^T Jv + Jw^T (R I R^T) Jw`` with central-difference Jacobians,
    ``g = dV/dq`` by central differences of ``V = g0 sum m z``."""
    ops, g_desc, joints = _parse(toml_text)
    g0 = g_desc if gravity is None else float(gravity)
    n = len(joints)
    q = np.asarray(q, dtype=float)

    def state(qv):
        R, o, out, j = np.eye(3), np.zeros(3), [], 0
        for op in ops:
            if op[0] == "translate":
                o = o + R @ op[1]
            elif op[0] == "rotate":
                R = R @ op[1]
            elif op[0] == "mass":
                out.append((op[2], o + R @ op[3], R, op[4]))
            else:
                if op[2] == "revolute":
                    R = R @ _rot(op[3], qv[j])
                else:
                    o = o + R @ op[3] * qv[j]
                j += 1
        return out

    base = state(q)
    plus = [state(q + h * e) for e in np.eye(n)]
    minus = [state(q - h * e) for e in np.eye(n)]
    M = np.diag([j[3] for j in joints]).astype(float)
    for k, (m, _p, R, inertia) in enumerate(base):
        Jv = np.column_stack([(plus[i][k][1] - minus[i][k][1]) / (2 * h) for i in range(n)])
        cols = []
        for i in range(n):
            W = (plus[i][k][2] - minus[i][k][2]) / (2 * h) @ R.T
            cols.append(np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2)
        Jw = np.column_stack(cols)
        M += m * Jv.T @ Jv + Jw.T @ (R @ inertia @ R.T) @ Jw
    g = np.array(
        [
            g0 * sum(pm[0] * (pm[1][2] - mm[1][2]) for pm, mm in zip(plus[i], minus[i])) / (2 * h)
            for i in range(n)
        ]
    )
    return M, g


def _selfcheck(verbose: bool = True) -> float:
    """Compare :func:`rigid_dynamics` with hand-derived closed forms; return the largest
    relative discrepancy (raises AssertionError above 1e-10, 1e-7 for the finite-difference
    energy reference)."""
    import pinocchio as pin

    worst = {"closed": 0.0, "energy": 0.0}

    def cmp(label, got, want, tol=1e-10, kind="closed"):
        got, want = np.asarray(got, float), np.asarray(want, float)
        scale = max(1.0, float(np.abs(want).max()))
        err = float(np.abs(got - want).max()) / scale
        worst[kind] = max(worst[kind], err)
        if verbose:
            print(f"  {label:<58s} rel. err {err:.2e}")
        assert err <= tol, f"{label}: got\n{got}\nwant\n{want}"

    def c_s(x):
        return math.cos(x), math.sin(x)

    def Rx(a):
        c, s = c_s(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], float)

    def Ry(a):
        c, s = c_s(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], float)

    def Rz(a):
        c, s = c_s(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)

    ez = np.array([0.0, 0.0, 1.0])
    G = 9.80665
    if verbose:
        print("pinocchio_rigid self-check")

    # the URDF rpy convention of this module == Pinocchio's (== URDF's)
    for rpy in (
        [0.3, -0.7, 1.1],
        [0.0, math.pi / 2, 0.4],
        [2.0, -math.pi / 2, -1.0],
        [-2.9, 0.2, 3.0],
    ):
        cmp(f"rpy matrix {rpy}", _rpy_matrix(*rpy), pin.rpy.rpyToMatrix(np.array(rpy)))
        cmp(
            f"rpy matrix {rpy} = Rz Ry Rx by hand",
            _rpy_matrix(*rpy),
            Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0]),
        )
        back = _matrix_to_rpy(_rpy_matrix(*rpy))
        cmp(f"rpy round trip {rpy}", _rpy_matrix(*back), _rpy_matrix(*rpy))
    cmp(
        "Rot(y, a) z = (sin a, 0, cos a)",
        _rot(_AXES["y"], 0.4) @ ez,
        [math.sin(0.4), 0, math.cos(0.4)],
    )

    # 1. single pendulum: point mass on a link along z, joint about y
    m, l, Ia, q = 1.3, 0.7, 0.21, 0.63
    txt = f"""
name = "p1"
gravity = "g"
[parameters]
m = {{ value = {m}, unit = "kg", doc = "" }}
l = {{ value = {l}, unit = "m", doc = "" }}
Ia = {{ value = {Ia}, unit = "kg m^2", doc = "" }}
g = {{ value = {G}, unit = "m/s^2", doc = "" }}
[[chain]]
joint = "q1"
axis = "y"
inertia = "Ia"
[[chain]]
link = "l1"
length = "l"
tip_mass = "m"
"""
    M, g = rigid_dynamics(txt, [q])
    cmp("pendulum M = m l^2 + Ia", M, [[m * l * l + Ia]])
    cmp("pendulum g = -m g0 l sin q", g, [-m * G * l * math.sin(q)])
    M, g = rigid_dynamics(txt, [q], gravity=3.0)
    cmp("pendulum, gravity argument 3.0", g, [-m * 3.0 * l * math.sin(q)])
    elastic = txt.replace(
        'inertia = "Ia"', 'inertia = "Ia"\nstiffness = 500.0\ndamping = 2.0\nservo_gain = 9.0'
    )
    M2, g2 = rigid_dynamics(elastic, [q])
    cmp("elastic joint == rigid joint (M)", M2, [[m * l * l + Ia]])
    cmp("elastic joint == rigid joint (g)", g2, [-m * G * l * math.sin(q)])
    vec_axis = txt.replace('axis = "y"', "axis = [0.0, 2.5, 0.0]")
    cmp("axis [0, 2.5, 0] == 'y'", rigid_dynamics(vec_axis, [q])[1], [-m * G * l * math.sin(q)])

    # 2. double pendulum (y, y), tip masses, motor inertias
    m1, m2, l1, l2, I1, I2 = 1.5, 0.3, 0.5, 0.44, 0.326, 0.041
    txt = f"""
name = "p2"
gravity = {G}
[parameters]
l1 = {{ value = {l1}, unit = "m", doc = "" }}
[[chain]]
joint = "a"
axis = "y"
inertia = {I1}
[[chain]]
link = "L1"
length = "l1"
tip_mass = {m1}
[[chain]]
joint = "b"
axis = "y"
inertia = {I2}
[[chain]]
link = "L2"
length = {l2}
tip_mass = {m2}
"""
    for q1, q2 in [(0.0, 0.0), (0.4, -1.1), (2.0, 0.7)]:
        c2 = math.cos(q2)
        Mw = np.array([
            [m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * c2) + I1, m2 * (l2**2 + l1 * l2 * c2)],
            [m2 * (l2**2 + l1 * l2 * c2), m2 * l2**2 + I2],
        ])  # fmt: skip
        gw = -G * np.array(
            [
                (m1 + m2) * l1 * math.sin(q1) + m2 * l2 * math.sin(q1 + q2),
                m2 * l2 * math.sin(q1 + q2),
            ]
        )
        M, g = rigid_dynamics(txt, [q1, q2])
        cmp(f"double pendulum M at ({q1}, {q2})", M, Mw)
        cmp(f"double pendulum g at ({q1}, {q2})", g, gw)

    # 3. distributed link with segments on a hub (fixed y 90: horizontal), and as a pendulum
    L, rho, mt, Ih, N = 1.0, 0.4355, 0.1, 0.05, 5
    s = [k * L / N for k in range(1, N + 1)]
    mk = [rho * L / N] * (N - 1) + [rho * L / (2 * N) + mt]
    link = f"""
[[chain]]
link = "beam"
length = {L}
EI = 9.3
mass_per_length = {rho}
tip_mass = {mt}
segments = {N}
"""
    hub = f'name = "hub"\ngravity = {G}\n[parameters]\n[[chain]]\njoint = "t"\naxis = "z"\ninertia = {Ih}\n'
    hub += '[[chain]]\nfixed = "y"\nangle_deg = 90\n' + link
    M, g = rigid_dynamics(hub, [0.8])
    cmp(
        "hub + horizontal beam: M = Ih + sum m_k s_k^2",
        M,
        [[Ih + sum(a * b * b for a, b in zip(mk, s))]],
    )
    cmp("hub + horizontal beam: g = 0", g, [0.0])
    pend = hub.replace('axis = "z"', 'axis = "y"').replace(
        '[[chain]]\nfixed = "y"\nangle_deg = 90\n', ""
    )
    M, g = rigid_dynamics(pend, [0.8])
    cmp("pendulum beam: M", M, [[Ih + sum(a * b * b for a, b in zip(mk, s))]])
    cmp(
        "pendulum beam: g = -g0 sin q sum m_k s_k",
        g,
        [-G * math.sin(0.8) * sum(a * b for a, b in zip(mk, s))],
    )

    # 4. the root half-segment: rigid massless link 1, link 2 with rho, N = 2 (root mass at the elbow)
    l1, l2, rho, mt, N = 0.6, 0.5, 2.0, 0.25, 2
    masses = [(rho * l2 / 4, 0.0), (rho * l2 / 2, l2 / 2), (rho * l2 / 4 + mt, l2)]
    txt = f"""
name = "root"
gravity = {G}
[parameters]
[[chain]]
joint = "a"
axis = "y"
[[chain]]
link = "L1"
length = {l1}
[[chain]]
joint = "b"
axis = "y"
inertia = 0.07
[[chain]]
link = "L2"
length = {l2}
mass_per_length = {rho}
segments = {N}
tip_mass = {mt}
"""
    q1, q2 = 0.3, 1.2
    c2, s1, s12 = math.cos(q2), math.sin(q1), math.sin(q1 + q2)
    Mw = np.array([
        [sum(mj * (l1**2 + sj**2 + 2 * l1 * sj * c2) for mj, sj in masses),
         sum(mj * (sj**2 + l1 * sj * c2) for mj, sj in masses)],
        [sum(mj * (sj**2 + l1 * sj * c2) for mj, sj in masses), 0.07 + sum(mj * sj**2 for mj, sj in masses)],
    ])  # fmt: skip
    gw = -G * np.array(
        [
            sum(mj * (l1 * s1 + sj * s12) for mj, sj in masses),
            sum(mj * sj * s12 for mj, sj in masses),
        ]
    )
    M, g = rigid_dynamics(txt, [q1, q2])
    cmp("root half-segment at the elbow: M", M, Mw)
    cmp("root half-segment at the elbow: g", g, gw)

    # 5. prismatic joints
    m, Ia1, Ia2 = 2.0, 0.3, 0.5
    body = f'[[chain]]\nbody = "b"\nmass = {m}\ncom = [0.1, -0.2, 0.3]\ninertia = [0.02, 0.03, 0.04, 0.001, -0.002, 0.003]\n'
    txt = (
        f'name = "pr"\ngravity = {G}\n[parameters]\n'
        f"[[chain]]\nrpy_deg = [30.0, 0.0, 0.0]\n"
        f'[[chain]]\njoint = "d"\ntype = "prismatic"\naxis = [1.0, 0.0, 2.0]\ninertia = {Ia2}\n'
        + body
    )
    a = np.array([1.0, 0.0, 2.0]) / math.sqrt(5.0)
    M, g = rigid_dynamics(txt, [0.37])
    cmp("prismatic carrying a body: M = m + inertia", M, [[m + Ia2]])
    cmp(
        "prismatic carrying a body: g = m g0 a_z (a after rpy)",
        g,
        [m * G * (Rx(math.radians(30)) @ a)[2]],
    )
    txt = (
        f'name = "rp"\ngravity = {G}\n[parameters]\n'
        f'[[chain]]\njoint = "t"\naxis = "z"\ninertia = {Ia1}\n'
        f'[[chain]]\njoint = "r"\ntype = "prismatic"\naxis = "x"\ninertia = {Ia2}\n'
        f'[[chain]]\nbody = "p"\nmass = {m}\n'
    )
    M, g = rigid_dynamics(txt, [0.9, 0.45])
    cmp("revolute z + prismatic x + point mass: M", M, [[m * 0.45**2 + Ia1, 0.0], [0.0, m + Ia2]])
    cmp("revolute z + prismatic x + point mass: g", g, [0.0, 0.0])

    # 6. body with offset com and full inertia about a tilted axis, behind rpy / offset / fixed / link
    m, Ia = 1.7, 0.11
    com = np.array([0.05, -0.12, 0.2])
    Ib = np.array([[0.031, 0.004, -0.006], [0.004, 0.027, 0.002], [-0.006, 0.002, 0.019]])
    a_raw = np.array([0.3, -0.5, 0.8])
    a = a_raw / np.linalg.norm(a_raw)
    rpy0, off0, rpy1, off1, l = (
        [20.0, -35.0, 50.0],
        [0.1, 0.2, 0.3],
        [-40.0, 15.0, 70.0],
        [0.03, 0.04, -0.02],
        0.35,
    )
    txt = f"""
name = "tilt"
gravity = {G}
[parameters]
cz = {{ value = {com[2]}, unit = "m", doc = "" }}
[[chain]]
offset = {off0}
rpy_deg = {rpy0}
[[chain]]
fixed = "x"
angle_deg = 25
[[chain]]
joint = "t"
axis = {[float(x) for x in a_raw]}
inertia = {Ia}
[[chain]]
link = "arm"
length = {l}
[[chain]]
offset = {off1}
[[chain]]
rpy_deg = {rpy1}
[[chain]]
body = "tool"
mass = {m}
com = [{com[0]}, {com[1]}, "cz"]
inertia = [{Ib[0, 0]}, {Ib[1, 1]}, {Ib[2, 2]}, {Ib[0, 1]}, {Ib[0, 2]}, {Ib[1, 2]}]
"""
    R0 = (
        Rz(math.radians(rpy0[2]))
        @ Ry(math.radians(rpy0[1]))
        @ Rx(math.radians(rpy0[0]))
        @ Rx(math.radians(25))
    )
    R1 = Rz(math.radians(rpy1[2])) @ Ry(math.radians(rpy1[1])) @ Rx(math.radians(rpy1[0]))
    r = np.array([0.0, 0.0, l]) + np.array(off1) + R1 @ com  # com in the joint frame
    Ij = R1 @ Ib @ R1.T  # inertia about the com in the joint frame
    Mw = a @ (Ij + m * (r @ r * np.eye(3) - np.outer(r, r))) @ a + Ia
    for q in (0.0, 0.8, -2.3):
        K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        Rq = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K
        gw = m * G * ez @ R0 @ np.cross(a, Rq @ r)
        M, g = rigid_dynamics(txt, [q])
        cmp(f"tilted axis, body (com, full inertia) M at q={q}", M, [[Mw]])
        cmp(f"tilted axis, body g at q={q}", g, [gw])

    # 7. offset + rpy in one element: the offset first, in the frame before the rotation
    d, hh, m = 0.3, 0.1, 0.8
    txt = (
        f'name = "ord"\n[parameters]\n[[chain]]\njoint = "t"\naxis = "z"\n'
        f"[[chain]]\noffset = [0.0, {d}, 0.0]\nrpy_deg = [90.0, 0.0, 0.0]\n"
        f'[[chain]]\nbody = "p"\nmass = {m}\ncom = [0.0, 0.0, {hh}]\n'
    )
    cmp(
        "offset then rpy: mass at (0, d - h, 0), M = m (d - h)^2",
        rigid_dynamics(txt, [0.5])[0],
        [[m * (d - hh) ** 2]],
    )
    # ... and on a joint element, acting like the joint's URDF <origin>
    txt = (
        f'name = "jo"\ngravity = {G}\n[parameters]\n[[chain]]\njoint = "t"\naxis = "y"\n'
        f"offset = [0.0, 0.0, 0.5]\nrpy_deg = [0.0, 90.0, 0.0]\n"
        f'[[chain]]\nbody = "p"\nmass = {m}\ncom = [0.0, 0.0, {hh}]\n'
    )
    # joint at (0,0,0.5) about Ry(90) y = y; mass at Ry(90) Ry(q) (0,0,h): z = h cos(q + 90)
    cmp("offset/rpy on a joint: M = m h^2", rigid_dynamics(txt, [0.4])[0], [[m * hh * hh]])
    cmp(
        "offset/rpy on a joint: g = -m g0 h cos q",
        rigid_dynamics(txt, [0.4])[1],
        [-m * G * hh * math.sin(0.4 + math.pi / 2)],
    )

    # 8. fixed rotation before a pendulum (tilted plane) and a body at the base (no effect)
    m, l, a_deg, q = 0.9, 0.6, 35.0, 1.1
    txt = (
        f'name = "fx"\ngravity = {G}\n[parameters]\n'
        f'[[chain]]\nbody = "base_block"\nmass = 5.0\ncom = [0.3, 0.0, 0.1]\ninertia = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]\n'
        f'[[chain]]\nfixed = "x"\nangle_deg = {a_deg}\n'
        f'[[chain]]\njoint = "t"\naxis = "y"\n'
        f'[[chain]]\nlink = "L"\nlength = {l}\ntip_mass = {m}\n'
    )
    M, g = rigid_dynamics(txt, [q])
    cmp("fixed x rotation: M = m l^2", M, [[m * l * l]])
    cmp(
        "fixed x rotation: g = -m g0 l cos(a) sin q",
        g,
        [-m * G * l * math.cos(math.radians(a_deg)) * math.sin(q)],
    )

    # 9. joint order: chain order, not alphabetical
    txt = (
        'name = "ordr"\n[parameters]\n'
        '[[chain]]\njoint = "zeta"\naxis = "z"\n[[chain]]\njoint = "alpha"\naxis = "x"\n'
        '[[chain]]\nlink = "L"\nlength = 0.4\ntip_mass = 1.0\n[[chain]]\njoint = "mid"\naxis = "y"\n'
        '[[chain]]\nlink = "L2"\nlength = 0.3\ntip_mass = 0.5\n'
    )
    names: list = []
    description_to_urdf(txt, names)
    assert names == ["zeta", "alpha", "mid"], names
    assert joint_names(txt) == names
    rigid_dynamics(txt, [0.1, 0.2, 0.3])  # raises if Pinocchio's order differs

    # 10. every feature at once vs. a brute-force energy reference (own kinematics, no Pinocchio)
    rich = f"""
name = "rich"
gravity = "g"
[parameters]
g = {{ value = {G}, unit = "m/s^2", doc = "" }}
l2 = {{ value = 0.5, unit = "m", doc = "" }}
[[chain]]
joint = "q1"
axis = "z"
inertia = 0.3
[[chain]]
offset = [0.05, 0.0, 0.2]
rpy_deg = [10.0, 20.0, 30.0]
[[chain]]
joint = "q2"
axis = [0.2, 1.0, -0.1]
inertia = 0.2
stiffness = 1000.0
[[chain]]
link = "L2"
length = "l2"
EI = [40.0, 30.0]
GJ = 20.0
mass_per_length = 1.2
segments = 3
tip_mass = 0.7
[[chain]]
body = "elbow"
mass = 0.9
com = [0.02, -0.03, 0.04]
inertia = [0.01, 0.012, 0.008, 0.001, -0.0005, 0.0007]
[[chain]]
fixed = "z"
angle_deg = -30
[[chain]]
joint = "q3"
type = "prismatic"
axis = [0.0, 0.3, 1.0]
inertia = 0.4
stiffness = 2000.0
damping = 3.0
[[chain]]
rpy_deg = [0.0, 90.0, 45.0]
[[chain]]
joint = "q4"
axis = "x"
inertia = 0.02
[[chain]]
link = "L4"
length = 0.25
tip_mass = 0.2
[[chain]]
body = "tool"
mass = 0.4
com = [0.0, 0.05, 0.03]
inertia = [0.002, 0.003, 0.001, 0.0, 0.0002, 0.0]
"""
    rng = np.random.default_rng(7)
    descs = [("rich", rich)]
    from pathlib import Path

    for path in sorted((Path(__file__).resolve().parents[2] / "robots").glob("*.toml")):
        descs.append((path.name, path.read_text()))
    for label, t in descs:
        n = len(joint_names(t))
        for _ in range(3):
            qv = rng.uniform(-2.0, 2.0, n)
            M, g = rigid_dynamics(t, qv)
            Mr, gr = _reference_energy_dynamics(t, qv)
            cmp(f"{label}: M vs brute-force energy reference", M, Mr, tol=1e-7, kind="energy")
            cmp(f"{label}: g vs brute-force energy reference", g, gr, tol=1e-7, kind="energy")
            assert np.allclose(M, M.T, atol=0) and np.all(np.linalg.eigvalsh(M) > 0)

    if verbose:
        print(f"largest relative discrepancy: closed forms {worst['closed']:.2e}, "
              f"finite-difference energy reference {worst['energy']:.2e}")  # fmt: skip
    return max(worst.values())


if __name__ == "__main__":
    _selfcheck()
