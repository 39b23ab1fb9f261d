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

from dataclasses import dataclass, field

import sympy as sp

from . import trig
from .description import Description, DescriptionError, Fixed, Joint, Link, Quantity

__all__ = ["Segment", "Node", "MassPoint", "Chain", "build_chain", "has_fixed_trig"]

_UNIT = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def rotation(axis: str, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Right-handed rotation about ``axis`` with ``cos = c``, ``sin = s``."""
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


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


@dataclass(frozen=True)
class MassPoint:
    mass: sp.Expr
    position: sp.Matrix  # frame 1, function of q (generic coordinates)
    what: str


@dataclass
class Chain:
    desc: Description
    params: dict[str, sp.Symbol]
    joints: list[sp.Symbol]
    joint_axes: list[str]
    pairs: list[trig.TrigPair]
    first_joint_eliminated: bool
    segments: list[Segment] = field(default_factory=list)
    nodes: list[Node] = field(default_factory=list)
    masses: list[MassPoint] = field(default_factory=list)
    generic: list[sp.Symbol] = field(default_factory=list)  # generic elastic coordinates
    end_point: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 1))
    frame1_to_base: sp.Matrix = field(default_factory=lambda: sp.eye(3))
    gravity_dir: sp.Matrix = field(default_factory=lambda: sp.Matrix([0, 0, 1]))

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


def build_chain(desc: Description) -> Chain:
    """Positions of every mass, the segments and the nodes of ``desc``."""
    params = {
        p.name: sp.Symbol(p.name, nonnegative=True)
        if p.allow_zero
        else sp.Symbol(p.name, positive=True)
        for p in desc.parameters
    }
    joints = [sp.Symbol(j.name, real=True) for j in desc.joints]
    pairs = [
        trig.TrigPair(th, sp.Symbol(f"c_{th}", real=True), sp.Symbol(f"s_{th}", real=True))
        for th in joints
    ]
    eliminate = isinstance(desc.chain[0], Joint)
    ch = Chain(desc, params, joints, [j.axis for j in desc.joints], pairs, eliminate)
    if eliminate:
        pr = pairs[0]
        R1 = rotation(desc.chain[0].axis, pr.c, pr.s)
        ch.frame1_to_base = R1
        ch.gravity_dir = R1.T * sp.Matrix([0, 0, 1])  # base +Z in frame 1
    R = sp.eye(3)
    o = sp.zeros(3, 1)
    d_prev = sp.zeros(3, 1)  # displacement of the last node so far
    prev_node: int | None = None
    jpos = 0
    for el in desc.chain:
        if isinstance(el, Joint):
            if not (eliminate and jpos == 0):
                pr = pairs[jpos]
                R = R * rotation(el.axis, pr.c, pr.s)
            jpos += 1
        elif isinstance(el, Fixed):
            a = sp.pi * sp.Rational(repr(el.angle_deg)) / 180
            R = R * rotation(el.axis, sp.cos(a), sp.sin(a))
        else:
            assert isinstance(el, Link)
            o, d_prev, prev_node = _add_link(ch, el, R, o, d_prev, prev_node)
    ch.end_point = o
    return ch


def _add_link(
    ch: Chain, link: Link, R: sp.Matrix, o: sp.Matrix, d_prev: sp.Matrix, prev_node: int | None
) -> tuple[sp.Matrix, sp.Matrix, int | None]:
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
            )
        )
    has_nodes = link.tip_mass is not None or rho is not None
    if rho is not None:
        ch.masses.append(MassPoint(rho * L / (2 * N), o + d_prev, f"{link.name} root half-segment"))
    d_root = d_prev
    last = d_prev
    node_id = prev_node
    if has_nodes:
        for k in range(1, N + 1):
            x, y = (sp.Symbol(n, real=True) for n in link.coordinates[2 * k - 2 : 2 * k])
            ch.generic += [x, y]
            m = sp.Integer(0)
            if rho is not None:
                m += rho * L / N if k < N else rho * L / (2 * N)
            if k == N and link.tip_mass is not None:
                m += ch.value(link.tip_mass)
            rigid = o + k * L / N * t
            disp = d_root + x * ex + y * ey
            idx = len(ch.nodes)
            ch.nodes.append(Node(idx, link.name, k, rigid, (ex, ey, t), prev_node, (x, y), m))
            ch.masses.append(MassPoint(m, rigid + disp, f"{link.name} node {k}"))
            last, node_id = disp, idx
    # a link without nodes (massless) passes the previous node's translation on;
    # its deflection is condensed onto the nodes beyond it
    return o + L * t, last, node_id


def check_names(ch: Chain) -> None:
    """Parameter, joint and coordinate names must not collide."""
    names = (
        [str(s) for s in ch.params.values()]
        + [str(j) for j in ch.joints]
        + [str(e) for e in ch.generic]
    )
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise DescriptionError(f"{ch.desc.name}: the name {n!r} is used twice")
        seen.add(n)
