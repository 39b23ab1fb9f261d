"""Kinematics and mass distribution of any serial flexible chain.

Walks a :class:`~derive.description.Description` from the base outward and
returns, in SymPy, the positions of every lumped mass as functions of the
coordinates ``q = [joints, elastic]``, the beam segments with their frames
and stiffnesses, and the load points (nodes) they carry (``docs/robots.md``).

Positions are expressed in the frame that follows the first joint when the
chain starts with a joint: velocities (hence ``M``) are invariant under that
rotation, so ``M`` does not carry ``cos``/``sin`` of the first angle; its
column of the Jacobian is ``a_1 x p``.  Every other joint angle enters through
the pair ``(c_k, s_k)`` of :mod:`derive.trig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import sympy as sp

from . import trig
from .description import Body, Description, DescriptionError, Fixed, Frame, Joint, Link, Quantity

__all__ = [
    "Segment",
    "Node",
    "MassPoint",
    "BodyMass",
    "Spring",
    "Chain",
    "build_chain",
    "has_fixed_trig",
    "skew",
    "unit_vector",
]

_UNIT = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def rotation(axis: str | tuple[float, float, float], c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Right-handed rotation about ``axis`` with ``cos = c``, ``sin = s``.

    ``axis`` is ``"x"``, ``"y"``, ``"z"`` or a vector (normalised here, in double
    precision, then carried as rational numbers: Rodrigues' formula
    ``c I + s [a]x + (1 - c) a a^T``).
    """
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    if axis == "z":
        return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    a = unit_vector(axis)
    K = sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return c * sp.eye(3) + s * K + (1 - c) * (a * a.T)


def unit_vector(axis: str | tuple[float, float, float]) -> sp.Matrix:
    """The unit vector of a joint axis, exact for a coordinate axis or its negative."""
    if isinstance(axis, str):
        return sp.Matrix(_UNIT[axis])
    v = [float(x) for x in axis]
    nz = [i for i, x in enumerate(v) if x != 0.0]
    if len(nz) == 1:  # along a coordinate axis: exactly +-1
        out = [0, 0, 0]
        out[nz[0]] = 1 if v[nz[0]] > 0 else -1
        return sp.Matrix(out)
    n = math.sqrt(sum(x * x for x in v))
    return sp.Matrix([sp.Rational(repr(x / n)) for x in v])


@dataclass
class FixedAngles:
    """The cosines and sines of the fixed angles of ``rpy_deg`` elements, as constants.

    A multiple of 90 deg (to 1e-10 rad: URDFs write pi/2 to 11 or 12 digits) is exact; any other angle is a pair of symbols
    ``rpy<i>_c``, ``rpy<i>_s`` of the ring, with ``c^2 + s^2 = 1`` as one more trigonometric pair
    (so zero tests stay exact), replaced by their double-precision values in the
    generated code: rationals of double precision would make every product's coefficients
    grow without bound.
    """

    pairs: list[trig.TrigPair] = field(default_factory=list)
    values: dict[sp.Symbol, float] = field(default_factory=dict)
    by_angle: dict[float, tuple[sp.Symbol, sp.Symbol]] = field(default_factory=dict)

    def cos_sin(self, deg: float) -> tuple[sp.Expr, sp.Expr]:
        quarter = deg / 90.0
        k = round(quarter)
        if abs(math.radians((quarter - k) * 90.0)) < 1e-10:
            return [(sp.Integer(1), sp.Integer(0)), (sp.Integer(0), sp.Integer(1)),
                    (sp.Integer(-1), sp.Integer(0)), (sp.Integer(0), sp.Integer(-1))][k % 4]  # fmt: skip
        key = math.remainder(deg, 360.0)
        if key not in self.by_angle:
            i = len(self.by_angle)
            c, s = sp.Symbol(f"rpy{i}_c", real=True), sp.Symbol(f"rpy{i}_s", real=True)
            self.by_angle[key] = (c, s)
            r = math.radians(key)
            self.values[c], self.values[s] = math.cos(r), math.sin(r)
            self.pairs.append(trig.TrigPair(sp.Symbol(f"rpy{i}", real=True), c, s))
        return self.by_angle[key]

    def rpy(self, rpy_deg: tuple[float, float, float]) -> sp.Matrix:
        """URDF's fixed rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` of ``rpy_deg`` [deg]."""
        roll, pitch, yaw = (self.cos_sin(a) for a in rpy_deg)
        return rotation("z", *yaw) * rotation("y", *pitch) * rotation("x", *roll)


def skew(v: sp.Matrix) -> sp.Matrix:
    """The cross-product matrix ``[v]x``: ``skew(v) * w = v x w``."""
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def has_fixed_trig(*vectors: sp.Matrix) -> bool:
    """Whether a cos or sin of a fixed angle stays unevaluated in ``vectors`` (say of 37 deg).

    Products of such constants have no unique normal form in :mod:`derive.trig`, so
    the derivation keeps expressions with them in frame 1 instead of projecting them.
    """
    return any(v.atoms(sp.cos, sp.sin) for v in vectors)


@dataclass(frozen=True)
class Segment:
    """A massless straight beam: root, frame (ex, ey, t), length, stiffnesses."""

    link: str
    index: int  # 1-based within its link
    root: sp.Matrix
    ex: sp.Matrix
    ey: sp.Matrix
    t: sp.Matrix
    length: sp.Expr
    EIx: sp.Expr | None
    EIy: sp.Expr | None
    GJ: sp.Expr | None
    first_node: int  # nodes with index >= first_node are downstream
    element: int = 0  # the link's position in the chain


@dataclass(frozen=True)
class Node:
    """A lumped mass that carries elastic coordinates."""

    index: int
    link: str
    k: int  # 1-based within its link
    rigid: sp.Matrix  # rigid position (frame 1)
    frame: tuple[sp.Matrix, sp.Matrix, sp.Matrix]  # ex, ey, t of its link
    prev: int | None  # node whose translation the link root carries
    coords: tuple[sp.Symbol, sp.Symbol]  # generic x, y coordinates
    mass: sp.Expr
    #: the rotation coordinates about ex, ey, t (a node that carries a body), else ()
    rot: tuple[sp.Symbol, ...] = ()
    element: int = 0  # its link's position in the chain
    #: the chain position of the link of ``prev`` (-1: the base)
    prev_element: int = -1
    #: loads of its translation vanish at and before this chain position (the last frame
    #: whose rotation is a coordinate, at or before ``prev``; -1: none)
    trans_zero_upto: int = -1
    #: ... and loads of its rotation at and before this one (the last such frame before it)
    rot_zero_upto: int = -1


@dataclass(frozen=True)
class MassPoint:
    mass: sp.Expr
    position: sp.Matrix  # frame 1, function of q (generic coordinates)
    what: str


@dataclass(frozen=True)
class BodyMass:
    """A rigid body: its points move as ``x(r) = p + A r``, ``r`` in the body's frame.

    ``p`` (3) and ``A`` (3 x 3, ``(I + [W]x) R``: the rigid rotation with the elastic
    rotation ``W`` to first order) are linear in the elastic coordinates; ``h = m c`` its
    first moment and ``S = int r r^T dm`` its second moment about the body frame's origin.
    """

    name: str
    mass: sp.Expr
    h: sp.Matrix
    S: sp.Matrix
    p: sp.Matrix
    A: sp.Matrix


@dataclass(frozen=True)
class Spring:
    """An elastic joint: a spring between the motor side and the link side."""

    joint: str
    element: int
    point: sp.Matrix  # rigid position of the joint (frame 1)
    axis: sp.Matrix  # unit axis (frame 1)
    prismatic: bool
    stiffness: sp.Expr
    damping: sp.Expr | None
    #: the deflection's coordinate, or None where it is condensed (no inertia between it and
    #: the next flexible link: two springs in series)
    symbol: sp.Symbol | None


@dataclass
class Chain:
    desc: Description
    params: dict[str, sp.Symbol]
    joints: list[sp.Symbol]
    joint_axes: list
    pairs: list[trig.TrigPair]
    first_joint_eliminated: bool
    segments: list[Segment] = field(default_factory=list)
    nodes: list[Node] = field(default_factory=list)
    masses: list[MassPoint] = field(default_factory=list)
    bodies: list[BodyMass] = field(default_factory=list)
    springs: list[Spring] = field(default_factory=list)
    generic: list[sp.Symbol] = field(default_factory=list)  # generic elastic coordinates
    end_point: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 1))
    frame1_to_base: sp.Matrix = field(default_factory=lambda: sp.eye(3))
    gravity_dir: sp.Matrix = field(default_factory=lambda: sp.Matrix([0, 0, 1]))
    #: the prismatic joints' coordinates (they enter as themselves, not through a pair)
    prismatic: list[sp.Symbol] = field(default_factory=list)
    #: the constants of the fixed rotations of rpy_deg elements
    fixed_angles: FixedAngles = field(default_factory=lambda: FixedAngles())

    def value(self, q: Quantity | None) -> sp.Expr:
        """A description quantity as a SymPy expression (0 if absent)."""
        if q is None:
            return sp.Integer(0)
        if isinstance(q, str):
            return self.params[q]
        return sp.Rational(repr(float(q)))

    @property
    def gravity(self) -> sp.Expr:
        return self.value(self.desc.gravity)

    def inertia(self, j: Joint) -> sp.Expr:
        return self.value(j.inertia)

    @property
    def rotation_frames(self) -> bool:
        """Whether any frame's rotation is a coordinate (a body's node, an elastic joint)."""
        return any(nd.rot for nd in self.nodes) or any(
            sp_.symbol is not None for sp_ in self.springs
        )


def _flexible(el: object) -> bool:
    return isinstance(el, Link) and (el.EI is not None or el.GJ is not None)


def _has_mass(el: object) -> bool:
    return isinstance(el, Body) or (
        isinstance(el, Link)
        and not _flexible(el)
        and (el.tip_mass is not None or el.mass_per_length is not None)
    )


def _carries(chain: tuple, i: int, what) -> bool:
    """Whether an element for which ``what`` holds follows position ``i`` before the next
    flexible link (what the frame at ``i`` carries rigidly, through joints and offsets)."""
    for el in chain[i + 1 :]:
        if _flexible(el):
            return False
        if what(el):
            return True
    return False


def _next_flexible(chain: tuple, i: int) -> int:
    """The position of the first flexible link after ``i`` (the chain's length if none)."""
    for k in range(i + 1, len(chain)):
        if _flexible(chain[k]):
            return k
    return len(chain)


def build_chain(desc: Description) -> Chain:
    """Positions of every mass, the segments and the nodes of ``desc``."""
    params = {
        p.name: sp.Symbol(p.name, nonnegative=True)
        if p.allow_zero
        else sp.Symbol(p.name, positive=True)
        for p in desc.parameters
    }
    joints = [sp.Symbol(j.name, real=True) for j in desc.joints]
    revolute = [(th, j) for th, j in zip(joints, desc.joints) if j.type == "revolute"]
    pairs = [
        trig.TrigPair(th, sp.Symbol(f"c_{th}", real=True), sp.Symbol(f"s_{th}", real=True))
        for th, _ in revolute
    ]
    pair_of = {pr.angle: pr for pr in pairs}
    first = desc.chain[0]
    eliminate = isinstance(first, Joint) and first.type == "revolute"
    ch = Chain(desc, params, joints, [j.axis for j in desc.joints], pairs, eliminate)
    ch.prismatic = [th for th, j in zip(joints, desc.joints) if j.type == "prismatic"]
    if eliminate:
        assert isinstance(first, Joint)
        pr = pairs[0]
        R1 = rotation(first.axis, pr.c, pr.s)
        ch.frame1_to_base = R1
        ch.gravity_dir = R1.T * sp.Matrix([0, 0, 1])  # base +Z in frame 1
    R = sp.eye(3)
    o = sp.zeros(3, 1)
    # the elastic motion of the frame: a point x rigidly carried moves by T + W x x
    T = sp.zeros(3, 1)
    W = sp.zeros(3, 1)
    prev_node: int | None = None
    state = _Walk()
    jpos = 0
    for i, el in enumerate(desc.chain):
        if isinstance(el, Joint):
            th = joints[jpos]
            a_local = unit_vector(el.axis)
            if el.stiffness is not None:
                explicit = _carries(desc.chain, i, _has_mass)
                sym = sp.Symbol(str(el.deflection), real=True) if explicit else None
                a = R * a_local
                ch.springs.append(
                    Spring(
                        el.name,
                        i,
                        o,
                        a,
                        el.type == "prismatic",
                        ch.value(el.stiffness),
                        None if el.damping is None else ch.value(el.damping),
                        sym,
                    )  # fmt: skip
                )
                if sym is not None:
                    ch.generic.append(sym)
                    if el.type == "prismatic":
                        T = T + sym * a
                    else:
                        W = W + sym * a
                        T = T - sym * a.cross(o)
                        state.rot_frame = i
            if el.type == "prismatic":
                o = o + R * a_local * th
            elif not (eliminate and jpos == 0):
                pr = pair_of[th]
                R = (R * rotation(el.axis, pr.c, pr.s)).applyfunc(sp.expand)
            jpos += 1
        elif isinstance(el, Fixed):
            a = sp.pi * sp.Rational(repr(el.angle_deg)) / 180
            R = (R * rotation(el.axis, sp.cos(a), sp.sin(a))).applyfunc(sp.expand)
        elif isinstance(el, Frame):
            if el.offset is not None:
                o = o + R * sp.Matrix([_signed(ch, v) for v in el.offset])
            if el.rpy_deg is not None:
                R = (R * ch.fixed_angles.rpy(el.rpy_deg)).applyfunc(sp.expand)
        elif isinstance(el, Body):
            _add_body(ch, el, R, o, T, W)
        else:
            assert isinstance(el, Link)
            o, T, W, prev_node = _add_link(ch, el, i, R, o, T, W, prev_node, state)
    ch.end_point = o
    return ch


@dataclass
class _Walk:
    """Where the last frame whose rotation is a coordinate sits in the chain (-1: none)."""

    rot_frame: int = -1
    #: ... as it was at the last node (the zone of a translation load ends there)
    at_prev: int = -1
    prev_element: int = -1


def _signed(ch: Chain, v: Quantity) -> sp.Expr:
    return ch.value(v) if isinstance(v, str) or v != 0 else sp.Integer(0)


def _add_body(
    ch: Chain, body: Body, R: sp.Matrix, o: sp.Matrix, T: sp.Matrix, W: sp.Matrix
) -> None:
    m = ch.value(body.mass)
    c = sp.Matrix([_signed(ch, v) for v in body.com])
    S = m * (c * c.T)
    if body.inertia is not None:
        ixx, iyy, izz, ixy, ixz, iyz = (
            ch.value(v) if isinstance(v, str) else sp.Rational(repr(float(v))) for v in body.inertia
        )
        Ic = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        S = S + (Ic.trace() / 2) * sp.eye(3) - Ic
    p = o + T + W.cross(o)
    A = (sp.eye(3) + skew(W)) * R
    ch.bodies.append(BodyMass(body.name, m, m * c, S, p, A))


def _add_link(
    ch: Chain,
    link: Link,
    element: int,
    R: sp.Matrix,
    o: sp.Matrix,
    T: sp.Matrix,
    W: sp.Matrix,
    prev_node: int | None,
    state: _Walk,
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, int | None]:
    ex, ey, t = R[:, 0], R[:, 1], R[:, 2]
    L = ch.value(link.length)
    N = link.segments
    rho = ch.value(link.mass_per_length) if link.mass_per_length is not None else None
    EI = link.EI
    EIx = ch.value(EI[0]) if EI is not None else None
    EIy = ch.value(EI[1]) if EI is not None else None
    GJ = ch.value(link.GJ) if link.GJ is not None else None
    for k in range(1, N + 1):
        ch.segments.append(
            Segment(
                link.name,
                k,
                o + (k - 1) * L / N * t,
                ex,
                ey,
                t,
                L / N,
                EIx,
                EIy,
                GJ,
                len(ch.nodes) + (k - 1),
                element,
            )
        )
    desc_chain = ch.desc.chain
    flexible = _flexible(link)
    carries_body = flexible and _carries(desc_chain, element, lambda e: isinstance(e, Body))
    if carries_body:
        bare = next(
            e for e in desc_chain[element + 1 :] if isinstance(e, Body) and e.inertia is None
        ) if any(
            isinstance(e, Body) and e.inertia is None
            for e in desc_chain[element + 1 : _next_flexible(desc_chain, element)]
        ) else None  # fmt: skip
        if bare is not None:
            raise DescriptionError(
                f"{ch.desc.name}: body {bare.name!r} is carried by the tip of the flexible link "
                f"{link.name!r}, whose rotations are then coordinates, but it has no inertia "
                "tensor (its rotations would carry no kinetic energy): give its inertia, or use "
                "the link's tip_mass for a point mass at the tip"
            )
    has_nodes = link.tip_mass is not None or rho is not None or carries_body
    rotating = W != sp.zeros(3, 1)
    if rho is not None:
        root = o + T + W.cross(o) if rotating else o + T
        ch.masses.append(MassPoint(rho * L / (2 * N), root, f"{link.name} root half-segment"))
    d_root = T
    last = T
    node_id = prev_node
    # (a translation load is cancelled at the last frame whose rotation is a coordinate, at
    # or before the node before this link; a rotation load at the last one before the link)
    trans_zero = state.at_prev
    rot_zero = state.rot_frame
    prev_element = state.prev_element
    if has_nodes:
        names = link.coordinates or ()
        for k in range(1, N + 1):
            if 2 * k <= len(names):
                x, y = (sp.Symbol(n, real=True) for n in names[2 * k - 2 : 2 * k])
            else:
                x, y = (sp.Symbol(f"{link.name}_{a}{k}", real=True) for a in ("x", "y"))
            ch.generic += [x, y]
            rot: tuple[sp.Symbol, ...] = ()
            if k == N and carries_body:
                rot = tuple(sp.Symbol(f"{link.name}_r{a}{k}", real=True) for a in ("x", "y", "z"))
                ch.generic += list(rot)
            m = sp.Integer(0)
            if rho is not None:
                m += rho * L / N if k < N else rho * L / (2 * N)
            if k == N and link.tip_mass is not None:
                m += ch.value(link.tip_mass)
            rigid = o + k * L / N * t
            disp = d_root + x * ex + y * ey
            if rotating:
                disp = disp + W.cross(rigid)
            idx = len(ch.nodes)
            ch.nodes.append(
                Node(
                    idx,
                    link.name,
                    k,
                    rigid,
                    (ex, ey, t),
                    prev_node,
                    (x, y),
                    m,
                    rot,
                    element,
                    prev_element,
                    trans_zero,
                    rot_zero,
                )  # fmt: skip
            )
            ch.masses.append(MassPoint(m, rigid + disp, f"{link.name} node {k}"))
            last, node_id = disp, idx
            if rot:
                W = W + rot[0] * ex + rot[1] * ey + rot[2] * t
                rotating = True
        # the frame after the link is carried by its tip node: a point x moves by
        # disp + W x (x - tip), i.e. T' + W x x with T' = disp - W x tip
        tip = o + L * t
        T = last - W.cross(tip) if rotating else last
        if rot:
            state.rot_frame = element
        state.at_prev = state.rot_frame
        state.prev_element = element
    # a link without nodes (massless) passes the previous node's motion on; its deflection
    # is condensed onto the nodes beyond it
    return o + L * t, T, W, node_id


def check_names(ch: Chain) -> None:
    """Parameter, joint and coordinate names must not collide."""
    names = (
        [str(s) for s in ch.params.values()]
        + [str(j) for j in ch.joints]
        + [str(e) for e in ch.generic]
        + [str(c) for c in ch.fixed_angles.values]
    )
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise DescriptionError(f"{ch.desc.name}: the name {n!r} is used twice")
        seen.add(n)
