"""URDF in and out: a URDF plus an annotation file <-> a flexmodel description.

``import_urdf`` reads a URDF (the standard library's XML parser; geometry is ignored)
and an optional annotation file (TOML: which links bend, which joints are elastic,
docs/howto/urdf.md) and writes the text of a description (docs/robots.md): the serial
chain from the root link to the tip, by the parent/child relations (not by file order),
each joint's origin as an ``offset``/``rpy_deg`` element, its axis as a vector, each
link's inertial as a ``body`` (its own origin's translation and rotation applied), the
links fixed to the chain merged in as bodies, and each flexible link as a straight beam
from its frame's origin to the origin of the joint it ends at, with the link's inertial
carried by the beam's tip.  At zero deflection the imported robot is the URDF's.

``export_urdf`` writes the rigid equivalent of a description as URDF (every lumped mass
and body an inertial, every offset an origin) and the annotation file that makes
``import_urdf`` give the same model back.

Every refusal is a :class:`UrdfError` (a :class:`DescriptionError`) of one line that
names the URDF element or the annotation entry.
"""

from __future__ import annotations

import keyword
import math
import re
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .description import (
    _RESERVED,
    Body,
    Description,
    DescriptionError,
    Fixed,
    Frame,
    Joint,
    Link,
    Quantity,
)

__all__ = ["UrdfError", "Urdf", "read_urdf", "import_urdf", "export_urdf", "ANNOTATION_KEYS"]

#: The keys of the annotation file's tables (docs/howto/urdf.md).
ANNOTATION_KEYS = {
    "links": {"EI", "GJ", "segments", "mass_per_length", "to", "includes_beam_mass", "coordinates"},
    "joints": {"stiffness", "damping", "inertia", "servo_gain", "deflection"},
}
#: Top-level tables of the annotation file passed to the description as they are.
_PASSED = ("name", "title", "coordinates", "subsystems", "bryson", "sensors")
_MOVING = ("revolute", "continuous", "prismatic")
_TOL = 1e-12


class UrdfError(DescriptionError):
    """A URDF or its annotation file cannot be imported (names the element)."""


# -- reading ------------------------------------------------------------------------------


@dataclass
class Inertial:
    mass: float
    xyz: np.ndarray
    R: np.ndarray
    inertia: np.ndarray  # 3x3 about the centre, in the inertial frame's axes


@dataclass
class UJoint:
    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray
    mimic: str | None


@dataclass
class Urdf:
    """A URDF's kinematic tree: links (with inertials) and joints, by name."""

    name: str
    links: dict[str, Inertial | None]
    joints: dict[str, UJoint]
    geometry: bool = False
    order: list[str] = field(default_factory=list)

    def children(self, link: str) -> list[UJoint]:
        return [j for j in self.joints.values() if j.parent == link]

    @property
    def root(self) -> str:
        kids = {j.child for j in self.joints.values()}
        roots = [name for name in self.links if name not in kids]
        if len(roots) != 1:
            raise UrdfError(
                f"URDF {self.name!r}: {len(roots)} root links ({', '.join(roots) or 'none'}): "
                "a robot has one root (a link that is no joint's child)"
            )
        return roots[0]


def _floats(text: str | None, n: int, what: str, default: tuple[float, ...]) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        vals = [float(x) for x in text.split()]
    except ValueError:
        raise UrdfError(f"{what}: {text!r} is not {n} numbers") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise UrdfError(f"{what}: {text!r} is not {n} finite numbers")
    return np.array(vals)


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp_, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def matrix_rpy(R: np.ndarray) -> np.ndarray:
    """The URDF roll, pitch, yaw of a rotation matrix (the inverse of :func:`rpy_matrix`)."""
    sy = -R[2, 0]
    sy = max(-1.0, min(1.0, sy))
    pitch = math.asin(sy)
    if abs(R[2, 0]) < 1 - 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: roll and yaw share one angle
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return np.array([roll, pitch, yaw])


def read_urdf(text: str, where: str = "<urdf>") -> Urdf:
    """Parse a URDF's text into its tree.

    Raises
    ------
    UrdfError
        A malformed file, a floating or planar joint, a joint of an unknown link, an
        inertia that is not physical.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(f"{where}: not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise UrdfError(f"{where}: the root element is <{root.tag}>, not <robot>")
    rname = root.get("name", "robot")
    links: dict[str, Inertial | None] = {}
    geometry = False
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise UrdfError(f"{where}: a <link> without a name")
        if name in links:
            raise UrdfError(f"{where}: link {name!r} is defined twice")
        geometry |= el.find("visual") is not None or el.find("collision") is not None
        links[name] = _inertial(el, f"{where}: link {name!r}")
    joints: dict[str, UJoint] = {}
    for el in root.findall("joint"):
        name = el.get("name")
        what = f"{where}: joint {name!r}"
        if not name:
            raise UrdfError(f"{where}: a <joint> without a name")
        jtype = el.get("type")
        if jtype in ("floating", "planar"):
            raise UrdfError(
                f"{what}: a {jtype} joint is not modelled (flexmodel models serial chains of "
                "revolute and prismatic joints on a fixed base)"
            )
        if jtype not in (*_MOVING, "fixed"):
            raise UrdfError(f"{what}: unknown joint type {jtype!r}")
        parent, child = el.find("parent"), el.find("child")
        if parent is None or child is None or not parent.get("link") or not child.get("link"):
            raise UrdfError(f"{what}: needs <parent link=...> and <child link=...>")
        p, c = parent.get("link"), child.get("link")
        for ln in (p, c):
            if ln not in links:
                raise UrdfError(f"{what}: names link {ln!r}, which the URDF does not define")
        origin = el.find("origin")
        xyz = _floats(
            origin.get("xyz") if origin is not None else None, 3, f"{what}: origin xyz", (0, 0, 0)
        )
        rpy = _floats(
            origin.get("rpy") if origin is not None else None, 3, f"{what}: origin rpy", (0, 0, 0)
        )
        ax = el.find("axis")
        axis = _floats(ax.get("xyz") if ax is not None else None, 3, f"{what}: axis xyz", (1, 0, 0))
        if jtype in _MOVING and not np.linalg.norm(axis) > 0:
            raise UrdfError(
                f"{what}: axis xyz {ax.get('xyz') if ax is not None else ''!r} is the zero vector"
            )
        mimic = el.find("mimic")
        joints[name] = UJoint(
            name, jtype, p, c, xyz, rpy, axis, None if mimic is None else mimic.get("joint", "?")
        )
    if not links:
        raise UrdfError(f"{where}: no <link>")
    out = Urdf(rname, links, joints, geometry)
    kids: dict[str, str] = {}
    for j in joints.values():
        if j.child in kids:
            raise UrdfError(
                f"{where}: link {j.child!r} is the child of two joints ({kids[j.child]!r} and "
                f"{j.name!r}): a URDF is a tree"
            )
        kids[j.child] = j.name
    out.root  # one root  # noqa: B018
    return out


def _inertial(el: ET.Element, what: str) -> Inertial | None:
    inn = el.find("inertial")
    if inn is None:
        return None
    origin = inn.find("origin")
    xyz = _floats(
        origin.get("xyz") if origin is not None else None,
        3,
        f"{what}: inertial origin xyz",
        (0, 0, 0),
    )
    rpy = _floats(
        origin.get("rpy") if origin is not None else None,
        3,
        f"{what}: inertial origin rpy",
        (0, 0, 0),
    )
    m_el = inn.find("mass")
    if m_el is None or m_el.get("value") is None:
        raise UrdfError(f"{what}: <inertial> without <mass value=...>")
    mass = _floats(m_el.get("value"), 1, f"{what}: mass", (0,))[0]
    if mass < 0:
        raise UrdfError(f"{what}: mass {mass} kg is negative")
    i_el = inn.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    vals = dict.fromkeys(keys, 0.0)
    if i_el is not None:
        for k in keys:
            if i_el.get(k) is not None:
                vals[k] = _floats(i_el.get(k), 1, f"{what}: inertia {k}", (0,))[0]
    I = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    _check_physical(I, f"{what}: inertia")
    return Inertial(mass, xyz, rpy_matrix(rpy), I)


def _check_physical(I: np.ndarray, what: str) -> None:
    eig = np.linalg.eigvalsh((I + I.T) / 2)
    scale = max(float(np.max(np.abs(I))), 1e-300)
    if eig[0] < -1e-9 * scale:
        raise UrdfError(
            f"{what}: principal moments {eig.tolist()} kg m^2: not positive semidefinite"
        )
    if eig[2] > (eig[0] + eig[1]) * (1 + 1e-6) + 1e-12 * scale:
        raise UrdfError(
            f"{what}: principal moments {eig.tolist()} kg m^2 break the triangle inequality"
        )


# -- the annotation file ------------------------------------------------------------------


def _annotations(text: str | None, urdf: Urdf, where: str) -> dict:
    if text is None:
        return {"links": {}, "joints": {}}
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UrdfError(f"{where}: not valid TOML: {exc}") from None
    unknown = sorted(set(data) - {"links", "joints", *_PASSED})
    if unknown:
        raise UrdfError(
            f"{where}: unknown table {unknown[0]!r} (allowed: links, joints, {', '.join(_PASSED)})"
        )
    for table, names in (("links", urdf.links), ("joints", urdf.joints)):
        entries = data.get(table, {})
        if not isinstance(entries, dict):
            raise UrdfError(f"{where}: [{table}] must be a table of [{table}.NAME] tables")
        for name, entry in entries.items():
            if name not in names:
                raise UrdfError(
                    f"{where}: [{table}.{name}] names a {table[:-1]} the URDF does not have "
                    f"({', '.join(sorted(names))})"
                )
            if not isinstance(entry, dict):
                raise UrdfError(f"{where}: [{table}.{name}] must be a table")
            bad = sorted(set(entry) - ANNOTATION_KEYS[table])
            if bad:
                raise UrdfError(
                    f"{where}: [{table}.{name}]: unknown key {bad[0]!r} (allowed: "
                    f"{', '.join(sorted(ANNOTATION_KEYS[table]))})"
                )
    data.setdefault("links", {})
    data.setdefault("joints", {})
    return data


# -- importing ----------------------------------------------------------------------------


def _ident(name: str, used: set[str]) -> str:
    """An identifier from a URDF name, unique among ``used``."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not s or s[0].isdigit():
        s = "j_" + s
    if keyword.iskeyword(s) or s in _RESERVED or s.startswith("out_"):
        s = s + "_"
    base, k = s, 2
    while s in used:
        s = f"{base}_{k}"
        k += 1
    used.add(s)
    return s


def _num(x: float) -> str:
    """A number as TOML, the shortest repr that round-trips."""
    x = float(x)
    if x == 0:
        return "0.0"
    return repr(x)


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _axis_text(a: np.ndarray) -> str:
    n = a / np.linalg.norm(a)
    for k, name in enumerate("xyz"):
        e = np.zeros(3)
        e[k] = 1
        if np.allclose(n, e, atol=0, rtol=0):
            return f'"{name}"'
    return _vec(a)


@dataclass
class _Mass:
    """Mass, first moment and second moment of a rigid distribution, in one frame."""

    m: float = 0.0
    h: np.ndarray = field(default_factory=lambda: np.zeros(3))
    S: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    @staticmethod
    def of(inertial: Inertial, T: np.ndarray) -> _Mass:
        """An inertial (in its link's frame) seen from a frame: ``x_frame = T @ [x_link; 1]``."""
        R, p = T[:3, :3], T[:3, 3]
        c = R @ inertial.xyz + p
        Rc = R @ inertial.R
        Ic = Rc @ inertial.inertia @ Rc.T
        m = inertial.mass
        S = m * np.outer(c, c) + np.trace(Ic) / 2 * np.eye(3) - Ic
        return _Mass(m, m * c, S)

    def __add__(self, other: _Mass) -> _Mass:
        return _Mass(self.m + other.m, self.h + other.h, self.S + other.S)

    def body(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(mass, centre, inertia about the centre)."""
        c = self.h / self.m
        Sc = self.S - self.m * np.outer(c, c)
        I = np.trace(Sc) * np.eye(3) - Sc
        I = (I + I.T) / 2
        # the rounding of S - m c c^T (a point mass away from the frame's origin) is not inertia
        noise = 64 * np.finfo(float).eps * float(np.trace(self.S) + self.m * np.dot(c, c))
        return self.m, c, np.where(np.abs(I) <= noise, 0.0, I)


def _T(xyz: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, xyz
    return T


def _joint_T(j: UJoint, value: float = 0.0) -> np.ndarray:
    """A joint's transform parent -> child at a coordinate ``value`` (a locked joint)."""
    T = _T(j.xyz, rpy_matrix(j.rpy))
    if value and j.type in _MOVING:
        a = j.axis / np.linalg.norm(j.axis)
        if j.type == "prismatic":
            M = _T(a * value, np.eye(3))
        else:
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            M = _T(np.zeros(3), np.eye(3) + math.sin(value) * K + (1 - math.cos(value)) * K @ K)
        T = T @ M
    return T


def import_urdf(
    urdf_text: str,
    flexible_text: str | None = None,
    tip: str | None = None,
    lock: dict[str, float] | None = None,
    where: str = "<urdf>",
    flexible_where: str = "<annotations>",
    gravity: float = 9.80665,
) -> str:
    """The text of a description of ``urdf_text`` with the annotations ``flexible_text``.

    Parameters
    ----------
    urdf_text : str
        The URDF.
    flexible_text : str, optional
        The annotation file (TOML, docs/howto/urdf.md).
    tip : str, optional
        The link the serial chain ends at (needed when the tree has several moving ends).
    lock : dict of str to float, optional
        Joints held at a value [rad or m]: a locked joint is fixed (a side branch, a mimic).
    where, flexible_where : str
        The files' names, for the messages.
    gravity : float
        The gravitational acceleration of the description's parameter ``g`` [m/s^2].

    Returns
    -------
    str
        The description (TOML), with a comment naming the URDF element of each entry.

    Raises
    ------
    UrdfError
        For everything that cannot be imported (one line naming the element).
    """
    urdf = read_urdf(urdf_text, where)
    ann = _annotations(flexible_text, urdf, flexible_where)
    lock = dict(lock or {})
    for jn, value in lock.items():
        if jn not in urdf.joints:
            raise UrdfError(f"--lock {jn}: the URDF has no joint {jn!r}")
        if not math.isfinite(value):
            raise UrdfError(f"--lock {jn}: {value!r} is not a finite number [rad or m]")
    for j in urdf.joints.values():
        if j.mimic is not None and j.name not in lock:
            raise UrdfError(
                f"{where}: joint {j.name!r} mimics {j.mimic!r}: coupled joints are not modelled; "
                f"lock it (--lock {j.name}=VALUE)"
            )
    moving = lambda j: j.type in _MOVING and j.name not in lock  # noqa: E731
    path = _chain(urdf, tip, moving, where, set(ann["links"]))
    on_path = {j.name for j in path}
    # every moving joint off the chain must be locked
    for j in urdf.joints.values():
        if j.name not in on_path and moving(j):
            raise UrdfError(
                f"{where}: joint {j.name!r} ({j.type}, child {j.child!r}) moves a side branch "
                f"of the chain to {path[-1].child if path else urdf.root!r}: lock it "
                f"(--lock {j.name}=VALUE) or choose another --tip"
            )
    for name in ann["links"]:
        if name not in {j.child for j in path}:
            raise UrdfError(f"{flexible_where}: [links.{name}] is not a link of the serial chain")
    for name in ann["joints"]:
        if name not in on_path or not moving(urdf.joints[name]):
            raise UrdfError(f"{flexible_where}: [joints.{name}] is not a moving joint of the chain")
    return _Writer(urdf, ann, path, lock, moving, where, gravity).text()


def _chain(urdf: Urdf, tip: str | None, moving, where: str, flexible: set[str]) -> list[UJoint]:
    """The joints from the root to ``tip`` (or to the one moving or flexible end of the tree)."""
    if tip is not None:
        if tip not in urdf.links:
            raise UrdfError(f"--tip {tip}: the URDF has no link {tip!r}")
        parent_joint = {j.child: j for j in urdf.joints.values()}
        path = []
        link = tip
        while link in parent_joint:
            j = parent_joint[link]
            path.append(j)
            link = j.parent
        return path[::-1]

    # without a tip: follow the moving joints; a fork of moving subtrees needs --tip
    def has_moving(link: str) -> bool:
        return any(
            moving(j) or j.child in flexible or has_moving(j.child) for j in urdf.children(link)
        )

    path: list[UJoint] = []
    link = urdf.root
    while True:
        branches = [
            j
            for j in urdf.children(link)
            if moving(j) or j.child in flexible or has_moving(j.child)
        ]
        if not branches:
            return path
        if len(branches) > 1:
            raise UrdfError(
                f"{where}: link {link!r} has {len(branches)} moving branches "
                f"({', '.join(j.name for j in branches)}): choose the chain's end with --tip LINK"
            )
        path.append(branches[0])
        link = branches[0].child


class _Writer:
    def __init__(self, urdf, ann, path, lock, moving, where, gravity) -> None:
        self.u, self.ann, self.path, self.lock, self.moving = urdf, ann, path, lock, moving
        self.where = where
        self.used: set[str] = {"g"}
        self.params: list[str] = [
            f'g = {{ value = {_num(gravity)}, unit = "m/s^2", doc = "gravitational acceleration", '
            "allow_zero = true }"
        ]
        self.chain: list[str] = []
        self.names: dict[str, str] = {}

    def param(self, name: str, value, unit: str, doc: str) -> str:
        p = _ident(name, self.used)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            raise UrdfError(f"{doc}: must be a positive number [{unit}], got {value!r}")
        self.params.append(f'{p} = {{ value = {_num(value)}, unit = "{unit}", doc = "{doc}" }}')
        return p

    def element(self, comment: str, lines: list[str]) -> None:
        self.chain.append(f"[[chain]]  # {comment}\n" + "\n".join(lines))

    def frame(self, comment: str, xyz: np.ndarray, R: np.ndarray) -> None:
        lines = []
        if np.any(np.abs(xyz) > 0):
            lines.append(f"offset = {_vec(xyz)}")
        if not np.allclose(R, np.eye(3), atol=1e-15, rtol=0):
            lines.append(f"rpy_deg = {_vec(np.degrees(matrix_rpy(R)))}")
        if lines:
            self.element(comment, lines)

    def body(self, name: str, comment: str, mass: _Mass, tip_point: bool = False) -> None:
        if mass.m <= 0:
            return
        m, c, I = mass.body()
        scale = max(np.max(np.abs(I)), 1e-300)
        point = np.max(np.abs(I)) <= 1e-12 * max(m * max(np.dot(c, c), 1.0), 1e-300)
        lines = [f'body = "{_ident(name, self.used)}"', f"mass = {_num(m)}"]
        if np.any(np.abs(c) > 0):
            lines.append(f"com = {_vec(c)}")
        if not point:
            I = np.where(np.abs(I) < 1e-15 * scale, 0.0, I)
            lines.append(
                f"inertia = {_vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"
            )
        self.element(comment, lines)

    def fixed_subtree(self, link: str, T: np.ndarray, skip: set[str]) -> _Mass:
        """The mass of everything fixed (or locked) to ``link`` off the chain, in the frame T."""
        total = _Mass()
        for j in self.u.children(link):
            if j.name in skip:
                continue
            Tj = T @ _joint_T(j, self.lock.get(j.name, 0.0))
            inn = self.u.links[j.child]
            if inn is not None and inn.mass > 0:
                total = total + _Mass.of(inn, Tj)
            total = total + self.fixed_subtree(j.child, Tj, skip)
        return total

    def link_mass(self, link: str, T: np.ndarray) -> _Mass:
        inn = self.u.links[link]
        own = _Mass.of(inn, T) if inn is not None and inn.mass > 0 else _Mass()
        return own + self.fixed_subtree(link, T, {j.name for j in self.path})

    def text(self) -> str:
        u = self.u
        head = [
            f"# Imported by `flexmodel import-urdf` from {self.where} (robot {u.name!r}): the serial",
            "# chain from the root link, each entry after the URDF element it comes from.",
        ]
        if u.geometry:
            head.append("# The URDF's geometry (<visual>, <collision>) is ignored.")
        if self.lock:
            head.append(
                "# Locked joints (fixed at): "
                + ", ".join(f"{k} = {_num(v)}" for k, v in self.lock.items())
            )
        # the root link's own mass and what is fixed to it does not move: it is left out
        for k, j in enumerate(self.path):
            nxt = self.path[k + 1] if k + 1 < len(self.path) else None
            self.joint(j)
            self.child_link(j.child, nxt)
        name = self.ann.get("name", _ident(u.name, set()))
        title = self.ann.get("title", f"{u.name} (imported from URDF)")
        top = [
            f"name = {_toml_value(name)}",
            f"title = {_toml_value(title)}",
            'gravity = "g"',
            "",
            "[parameters]",
        ]
        body = "\n".join(head) + "\n" + "\n".join(top + self.params) + "\n\n"
        body += "\n\n".join(self.chain) + "\n"
        for key in ("coordinates", "subsystems", "bryson", "sensors"):
            if key in self.ann:
                body += "\n" + _toml_table(key, self.ann[key])
        return body

    def joint(self, j: UJoint) -> None:
        origin = f"joint {j.name!r} ({j.type}): its origin"
        R = rpy_matrix(j.rpy)
        if j.name in self.lock or j.type == "fixed":
            T = _joint_T(j, self.lock.get(j.name, 0.0))
            self.frame(
                f"joint {j.name!r} ({j.type}{', locked' if j.name in self.lock else ''})",
                T[:3, 3],
                T[:3, :3],
            )
            return
        self.frame(origin, j.xyz, R)
        name = _ident(j.name, self.used)
        self.names[j.name] = name
        lines = [f'joint = "{name}"', f"axis = {_axis_text(j.axis)}"]
        if j.type == "prismatic":
            lines.append('type = "prismatic"')
        a = self.ann["joints"].get(j.name, {})
        units = ("kg", "N s/m", "N/m", "N s/m") if j.type == "prismatic" else (
            "kg m^2", "N m s/rad", "N m/rad", "N m s/rad")  # fmt: skip
        for key, unit, pre in (
            ("inertia", units[0], "Ia"),
            ("servo_gain", units[1], "Lambda"),
            ("stiffness", units[2], "k"),
            ("damping", units[3], "c"),
        ):
            if key in a:
                lines.append(
                    f'{key} = "{self.param(f"{pre}_{name}", a[key], unit, f"joint {j.name}: {key}")}"'
                )
        if "deflection" in a:
            lines.append(f'deflection = "{a["deflection"]}"')
        self.element(f"joint {j.name!r} ({j.type})", lines)

    def child_link(self, link: str, nxt: UJoint | None) -> None:
        a = self.ann["links"].get(link)
        if a is None:
            self.body(
                link,
                f"link {link!r}: its inertial and the links fixed to it",
                self.link_mass(link, np.eye(4)),
            )
            return
        # a flexible link: a beam from the frame's origin to the origin of the joint it ends at
        to = a.get("to")
        if to is None:
            if nxt is None:
                raise UrdfError(
                    f"[links.{link}]: the link ends the chain; say where its beam ends with "
                    "to = JOINT"
                )
            end = nxt
        else:
            if to not in self.u.joints or self.u.joints[to].parent != link:
                raise UrdfError(
                    f"[links.{link}]: to = {to!r} is not a joint whose parent is {link!r}"
                )
            end = self.u.joints[to]
            if nxt is not None and end is not nxt:
                raise UrdfError(
                    f"[links.{link}]: to = {to!r} is not the chain's next joint {nxt.name!r}"
                )
        d = end.xyz.copy()
        L = float(np.linalg.norm(d))
        if not L > 0:
            raise UrdfError(
                f"[links.{link}]: the joint {end.name!r} sits at the link's origin: its beam "
                "would have no length"
            )
        t = d / L
        Ra = _align(t)
        self.frame(f"link {link!r}: the beam's frame (its z along the beam)", np.zeros(3), Ra)
        lname = _ident(link, self.used)
        lines = [f'link = "{lname}"', f"length = {_num(L)}"]
        EI = a.get("EI")
        if EI is not None:
            pair = EI if isinstance(EI, list) else [EI]
            if len(pair) not in (1, 2):
                raise UrdfError(f"[links.{link}]: EI must be one value or two [N m^2]")
            names = [
                self.param(f"EI{ax}_{lname}" if len(pair) == 2 else f"EI_{lname}", v, "N m^2",
                           f"link {link}: bending stiffness" + (f" about {ax}" if len(pair) == 2 else ""))
                for ax, v in zip("xy", pair)
            ]  # fmt: skip
            lines.append(
                "EI = "
                + (
                    "[" + ", ".join(f'"{n}"' for n in names) + "]"
                    if len(names) == 2
                    else f'"{names[0]}"'
                )
            )
        if "GJ" in a:
            lines.append(
                f'GJ = "{self.param(f"GJ_{lname}", a["GJ"], "N m^2", f"link {link}: torsional stiffness")}"'
            )
        N = a.get("segments", 1)
        if isinstance(N, bool) or not isinstance(N, int) or N < 1:
            raise UrdfError(f"[links.{link}]: segments must be an integer >= 1, got {N!r}")
        rho = a.get("mass_per_length")
        if rho is not None:
            lines.append(
                f'mass_per_length = "{self.param(f"rho_{lname}", rho, "kg/m", f"link {link}: mass per length")}"'
            )
        if N > 1:
            lines.append(f"segments = {N}")
        if "coordinates" in a:
            lines.append("coordinates = [" + ", ".join(f'"{c}"' for c in a["coordinates"]) + "]")
        # the link's inertial and what is fixed to it, carried by the beam's tip, in the tip frame
        Ttip = np.linalg.inv(_T(d, Ra))
        mass = self.link_mass(link, Ttip)
        if a.get("includes_beam_mass", False):
            if rho is None:
                raise UrdfError(f"[links.{link}]: includes_beam_mass needs mass_per_length [kg/m]")
            mass = _remove_beam(mass, float(rho), L, N, f"[links.{link}]")
        tip_mass = None
        if mass.m > 0:
            m, c, I = mass.body()
            if (
                np.max(np.abs(I)) <= 1e-12 * m * max(L * L, 1e-300)
                and np.max(np.abs(c)) <= 1e-12 * L
            ):
                tip_mass = m  # a point mass at the tip
        if tip_mass is not None:
            lines.append(f"tip_mass = {_num(tip_mass)}")
        self.element(f"link {link!r}: flexible, the beam to joint {end.name!r}", lines)
        if tip_mass is None:
            self.body(link, f"link {link!r}: its inertial, carried by the beam's tip", mass)
        # back to the link's frame at the tip: the next joint's origin is then its rotation only
        self.frame(f"link {link!r}: back to its frame, at the beam's tip", np.zeros(3), Ra.T)
        if nxt is not None:
            nxt.xyz = nxt.xyz - d  # (the beam took the origin's translation)


def _remove_beam(mass: _Mass, rho: float, L: float, N: int, what: str) -> _Mass:
    """The link's inertial less the beam's lumped masses (tip frame: the beam on -z)."""
    out = _Mass(mass.m, mass.h.copy(), mass.S.copy())
    pts = [(rho * L / (2 * N), -L)]  # the root half-segment, at the root
    for k in range(1, N + 1):
        pts.append((rho * L / N if k < N else rho * L / (2 * N), -L + k * L / N))
    for m, z in pts:
        r = np.array([0.0, 0.0, z])
        out.m -= m
        out.h -= m * r
        out.S -= m * np.outer(r, r)
    if out.m <= 1e-12 * mass.m:
        if out.m < -1e-9 * mass.m:
            raise UrdfError(f"{what}: mass_per_length takes more mass than the link's inertial has")
        return _Mass()
    # what is left of the inertia is rounding where it is below the scale of what was taken out
    m, c, I = out.body()
    noise = 1e3 * np.finfo(float).eps * float(np.trace(mass.S) + mass.m * L * L)
    I = np.where(np.abs(I) <= noise, 0.0, I)
    _check_physical(I, f"{what}: the inertial less the beam's lumped masses")
    Sc = np.trace(I) / 2 * np.eye(3) - I
    return _Mass(m, m * c, Sc + m * np.outer(c, c))


def _align(t: np.ndarray) -> np.ndarray:
    """The rotation taking z to the unit vector ``t`` (the smallest; about x for -z)."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, t)
    c = float(np.dot(z, t))
    if np.linalg.norm(v) < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return _num(v) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise UrdfError(f"cannot write {v!r} as TOML")


def _toml_table(name: str, table: dict) -> str:
    return f"[{name}]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in table.items())


# -- exporting ----------------------------------------------------------------------------


def export_urdf(desc: Description) -> tuple[str, str]:
    """The rigid equivalent of ``desc`` as URDF, and the annotation file that gives it back.

    Every point mass and body is an inertial (at the parameters' default values), every
    offset and rotation an origin; each joint's child link carries the masses up to the next
    joint. A flexible link is a link of its own, reached by a fixed joint, whose inertial
    holds its lumped masses and what its tip carries (``includes_beam_mass`` in the
    annotation); actuator inertias, servo gains and springs go in the annotation file and,
    as comments, in the URDF.

    Returns
    -------
    (str, str)
        The URDF and the annotation file (TOML).
    """
    ex = _Exporter(desc)
    return ex.urdf(), ex.annotations()


class _Exporter:
    def __init__(self, desc: Description) -> None:
        self.d = desc
        self.values = {p.name: p.value for p in desc.parameters}
        self.links: list[tuple[str, _Mass, str]] = []  # (name, mass in its frame, comment)
        self.joints: list[str] = []
        self.parents: list[tuple[str, str]] = []  # (joint, its parent link), chain order
        self.ann_links: dict[str, dict] = {}
        self.ann_joints: dict[str, dict] = {}
        self.walk()

    def v(self, q: Quantity | None) -> float:
        if q is None:
            return 0.0
        return float(self.values[q]) if isinstance(q, str) else float(q)

    def walk(self) -> None:
        d = self.d
        T = np.eye(4)  # current frame in the current URDF link's frame
        link = "base"
        mass = _Mass()
        comment = "the base"
        for el in d.chain:
            if isinstance(el, Joint):
                self.links.append((link, mass, comment))
                a = np.array(_unit(el.axis))
                xyz, R = T[:3, 3], T[:3, :3]
                jtype = "prismatic" if el.type == "prismatic" else "revolute"
                child = f"{el.name}_link"
                self.joints.append(_joint_xml(el.name, jtype, link, child, xyz, R, a, el))
                self.parents.append((el.name, link))
                entry = {}
                for key in ("inertia", "servo_gain", "stiffness", "damping"):
                    val = getattr(el, key)
                    if val is not None:
                        entry[key] = self.v(val)
                if el.deflection is not None and el.deflection != f"{el.name}_d":
                    entry["deflection"] = el.deflection
                if entry:
                    self.ann_joints[el.name] = entry
                link, mass, T, comment = child, _Mass(), np.eye(4), f"moved by joint {el.name!r}"
            elif isinstance(el, Fixed):
                a = math.radians(el.angle_deg)
                T = T @ _T(np.zeros(3), _rot(el.axis, a))
            elif isinstance(el, Frame):
                if el.offset is not None:
                    T = T @ _T(
                        np.array(
                            [self.v(x) if isinstance(x, str) else float(x) for x in el.offset]
                        ),
                        np.eye(3),
                    )
                if el.rpy_deg is not None:
                    T = T @ _T(np.zeros(3), rpy_matrix(np.radians(el.rpy_deg)))
            elif isinstance(el, Body):
                c = np.array([self.v(x) if isinstance(x, str) else float(x) for x in el.com])
                I = np.zeros((3, 3))
                if el.inertia is not None:
                    ixx, iyy, izz, ixy, ixz, iyz = (
                        self.v(x) if isinstance(x, str) else float(x) for x in el.inertia
                    )
                    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
                mass = mass + _Mass.of(Inertial(self.v(el.mass), c, np.eye(3), I), T)
            else:
                assert isinstance(el, Link)
                L = self.v(el.length)
                flexible = el.EI is not None or el.GJ is not None
                rho = self.v(el.mass_per_length) if el.mass_per_length is not None else 0.0
                N = el.segments
                pts = []
                if rho:
                    pts.append((rho * L / (2 * N), 0.0))
                    pts += [
                        (rho * L / N if k < N else rho * L / (2 * N), k * L / N)
                        for k in range(1, N + 1)
                    ]
                if el.tip_mass is not None:
                    pts.append((self.v(el.tip_mass), L))
                if flexible:
                    # a link of its own, by a fixed joint at the beam's root, z along the beam
                    self.links.append((link, mass, comment))
                    beam = el.name
                    self.joints.append(_fixed_xml(f"{beam}_root", link, beam, T[:3, 3], T[:3, :3]))
                    self.parents.append((f"{beam}_root", link))
                    link, mass, T, comment = beam, _Mass(), np.eye(4), f"flexible link {beam!r}"
                    entry: dict = {}
                    if el.EI is not None:
                        ex_, ey_ = self.v(el.EI[0]), self.v(el.EI[1])
                        entry["EI"] = ex_ if ex_ == ey_ else [ex_, ey_]
                    if el.GJ is not None:
                        entry["GJ"] = self.v(el.GJ)
                    if N > 1:
                        entry["segments"] = N
                    if rho:
                        entry["mass_per_length"] = rho
                        entry["includes_beam_mass"] = True
                    if el.coordinates and not _default_coordinates(el):
                        entry["coordinates"] = list(el.coordinates)
                    self.ann_links[beam] = entry
                for m, s in pts:
                    mass = mass + _Mass.of(
                        Inertial(m, np.array([0.0, 0.0, s]), np.eye(3), np.zeros((3, 3))), T
                    )
                T = T @ _T(np.array([0.0, 0.0, L]), np.eye(3))
        self.links.append((link, mass, comment))
        # a flexible link's `to` is the joint after it (its child's origin)
        for ln in self.ann_links:
            nxt = next((name for name, parent in self.parents if parent == ln), None)
            if nxt is None:
                # the chain ends at the beam: a tip frame for `to`
                self.joints.append(
                    _fixed_xml(f"{ln}_tip", ln, f"{ln}_tip_link", T[:3, 3], np.eye(3))
                )
                self.links.append((f"{ln}_tip_link", _Mass(), "the tip of the last flexible link"))
                self.ann_links[ln]["to"] = f"{ln}_tip"
            else:
                self.ann_links[ln]["to"] = nxt

    def urdf(self) -> str:
        out = [
            '<?xml version="1.0"?>',
            f"<!-- exported by `flexmodel export-urdf` from the description {self.d.name!r}: the rigid equivalent at the parameters' defaults; flexible links and elastic joints are in the annotation file {self.d.name}.flex.toml -->",
            f'<robot name="{self.d.name}">',
        ]
        for name, mass, comment in self.links:
            out.append(f'  <link name="{name}">  <!-- {comment} -->')
            if mass.m > 0:
                m, c, I = mass.body()
                out.append("    <inertial>")
                out.append(f'      <origin xyz="{_xyz(c)}" rpy="0 0 0"/>')
                out.append(f'      <mass value="{_num(m)}"/>')
                out.append(
                    f'      <inertia ixx="{_num(I[0, 0])}" ixy="{_num(I[0, 1])}" ixz="{_num(I[0, 2])}" '
                    f'iyy="{_num(I[1, 1])}" iyz="{_num(I[1, 2])}" izz="{_num(I[2, 2])}"/>'
                )
                out.append("    </inertial>")
            out.append("  </link>")
        out += self.joints
        out.append("</robot>")
        return "\n".join(out) + "\n"

    def annotations(self) -> str:
        lines = [
            f"# The annotation of {self.d.name}.urdf (`flexmodel export-urdf`): `flexmodel import-urdf "
            f"{self.d.name}.urdf --flexible {self.d.name}.flex.toml` gives the model back.",
            f'name = "{self.d.name}"',
            f"title = {_toml_value(self.d.title)}",
            "",
        ]
        for name, entry in self.ann_links.items():
            lines.append(f"[links.{name}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in entry.items()]
            lines.append("")
        for name, entry in self.ann_joints.items():
            lines.append(f"[joints.{name}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in entry.items()]
            lines.append("")
        if self.d.redefinitions:
            lines.append("[coordinates]")
            for rd in self.d.redefinitions:
                expr = " + ".join(f"{c!r}*{n}" for n, c in rd.terms)
                lines.append(f'{rd.name} = {{ expr = "{expr}", replaces = "{rd.replaces}" }}')
            lines.append("")
        if self.d.subsystems:
            lines.append("[subsystems]")
            lines += [f"{n} = {_toml_value(list(js))}" for n, js in self.d.subsystems]
            lines.append("")
        if self.d.bryson:
            lines.append("[bryson]")
            lines += [f"{k} = {_num(v)}" for k, v in self.d.bryson]
            lines.append("")
        if self.d.sensors:
            lines.append("[sensors]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in self.d.sensors]
            lines.append("")
        return "\n".join(lines)


def _default_coordinates(el: Link) -> bool:
    n = len(el.coordinates or ()) // 2
    return tuple(el.coordinates or ()) == tuple(
        f"{el.name}_{a}{k}" for k in range(1, n + 1) for a in ("x", "y")
    )


def _unit(axis) -> tuple[float, float, float]:
    if isinstance(axis, str):
        return {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}[axis]
    v = np.array(axis, dtype=float)
    return tuple(v / np.linalg.norm(v))


def _rot(axis: str, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _xyz(v) -> str:
    return " ".join(_num(x) for x in v)


def _joint_xml(name, jtype, parent, child, xyz, R, axis, el: Joint) -> str:
    notes = []
    for key in ("inertia", "servo_gain", "stiffness", "damping"):
        val = getattr(el, key)
        if val is not None:
            notes.append(f"{key} {val}")
    note = f"  <!-- {'; '.join(notes)} (in the annotation file) -->" if notes else ""
    return (
        f'  <joint name="{name}" type="{jtype}">{note}\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(xyz)}" rpy="{_xyz(matrix_rpy(R))}"/>\n'
        f'    <axis xyz="{_xyz(axis)}"/>\n'
        f'    <limit lower="-1e4" upper="1e4" effort="1e6" velocity="1e6"/>\n'
        "  </joint>"
    )


def _fixed_xml(name, parent, child, xyz, R) -> str:
    return (
        f'  <joint name="{name}" type="fixed">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(xyz)}" rpy="{_xyz(matrix_rpy(R))}"/>\n'
        "  </joint>"
    )


def read_text(path: str | Path, what: str) -> str:
    """A file's text for the importer (a typed error naming it when it cannot be read)."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise UrdfError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise UrdfError(f"{path}: the {what} is not UTF-8 text") from None
