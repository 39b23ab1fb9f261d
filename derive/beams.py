"""Compliance of a chain of massless, axially rigid beams carrying point masses.

The Holzer-style step of Section 4.2, for any serial chain: the links are
massless, so they carry only the point forces applied at the lumped masses
(the nodes), and their massless rotations (slopes, twist) are condensed
statically by Castigliano's second theorem on the complementary energy of
the chain with the joints locked (the unit-load method):

* a segment with root ``r``, axis ``t`` and local axes ``ex, ey`` stores
  ``U* = 1/2 int_0^l M(s)^T F M(s) ds`` with
  ``F = ex ex^T / EIx + ey ey^T / EIy + t t^T / GJ`` (a missing stiffness
  is a rigid direction and drops its term);
* the internal moment at ``r + s t`` is the moment of every force applied
  downstream of the section, ``M(s) = sum_k (p_k - r - s t) x f_k``.

The elastic coordinates of node ``k`` are its displacement relative to the
translation of its link's root (the node before it, ``prev``), projected on
the link's ``ex``, ``ey``.  The generalised force of a unit coordinate force
is therefore the self-equilibrated pair ``+u`` at ``k``, ``-u`` at ``prev``;
its section moment is ``(p_k - p_prev) x u`` on segments that carry both, and
``(p_k - r - s t) x u`` on segments that carry only ``k``.  With
``M(s) = A + s B`` the integral is exact:
``C = sum_segments l A^T F A + l^2/2 (A^T F B + B^T F A) + l^3/3 B^T F B``.

The relative displacement along each node's link axis must have identically
zero compliance (axially rigid links, every node moving normal to its link
relative to its root): :func:`relative_compliance` proves it, or raises.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from .chain import Chain, Segment, Spring, has_fixed_trig
from .description import DescriptionError

__all__ = [
    "Load",
    "loads",
    "generic_columns",
    "relative_compliance",
    "root_moment_rows",
    "root_moment_table",
]

Simplify = Callable[[sp.Expr], sp.Expr]


def _flexibility(seg: Segment) -> sp.Matrix:
    F = sp.zeros(3, 3)
    if seg.EIx is not None:
        F += seg.ex * seg.ex.T / seg.EIx
    if seg.EIy is not None:
        F += seg.ey * seg.ey.T / seg.EIy
    if seg.GJ is not None:
        F += seg.t * seg.t.T / seg.GJ
    return F


@dataclass(frozen=True)
class Load:
    """A unit generalised force: the load system conjugate to one generic coordinate.

    ``kind`` is ``"t"`` (the translation of ``node`` along its link's axis ``a``: a force
    ``u`` at the node, ``-u`` at the node before its link and, where a frame's rotation
    upstream is a coordinate, the moment that makes the system self-equilibrated there),
    ``"r"`` (the rotation of ``node`` about ``u``: a moment, cancelled at the last frame
    whose rotation is a coordinate) or ``"j"`` (an elastic joint's deflection: a torque or
    force pair across the joint, which loads its spring only).
    """

    col: int
    kind: str
    node: int  # the node (kinds "t", "r"), the spring's index (kind "j")
    a: int
    u: sp.Matrix


def loads(ch: Chain) -> list[Load]:
    """Every load, columns ``3 i + a`` for the translations of node ``i`` first, then the
    rotations of the nodes that carry a body, then the deflections of the elastic joints."""
    out = [
        Load(3 * nd.index + a, "t", nd.index, a, u)
        for nd in ch.nodes
        for a, u in enumerate(nd.frame)
    ]
    col = 3 * len(ch.nodes)
    for nd in ch.nodes:
        if nd.rot:
            for a, u in enumerate(nd.frame):
                out.append(Load(col, "r", nd.index, a, u))
                col += 1
    for i, spr in enumerate(ch.springs):
        if spr.symbol is not None:
            out.append(Load(col, "j", i, 0, spr.axis))
            col += 1
    return out


def generic_columns(ch: Chain) -> list[int]:
    """The column of :func:`loads` of each generic coordinate, ``ch.generic`` order."""
    col: dict[sp.Symbol, int] = {}
    for ld in loads(ch):
        if ld.kind == "t" and ld.a < 2:
            col[ch.nodes[ld.node].coords[ld.a]] = ld.col
        elif ld.kind == "r":
            col[ch.nodes[ld.node].rot[ld.a]] = ld.col
        elif ld.kind == "j":
            sym = ch.springs[ld.node].symbol
            assert sym is not None
            col[sym] = ld.col
    return [col[s] for s in ch.generic]


def _moment_on(ch: Chain, ld: Load, element: int, root: sp.Matrix, t: sp.Matrix, first_node: int):
    """``(A, B)``: the section moment ``A + s B`` of ``ld`` along a beam at chain position
    ``element`` (root ``root``, axis ``t``), ``None`` where the load does not reach it.

    A node's own link is reached from the node's root side: the caller passes the segment
    (``first_node``: the index of the first node at or beyond the segment's end).
    """
    if ld.kind == "j":
        return None
    nd = ch.nodes[ld.node]
    u = ld.u
    if ld.kind == "r":
        if nd.rot_zero_upto < element <= nd.element:
            return u, sp.zeros(3, 1)
        return None
    if element == nd.element:
        if nd.index < first_node:
            return None
        return (nd.rigid - root).cross(u), -t.cross(u)
    if nd.prev_element < element < nd.element:
        return (nd.rigid - root).cross(u), -t.cross(u)
    if nd.trans_zero_upto < element <= nd.prev_element:
        assert nd.prev is not None
        return (nd.rigid - ch.nodes[nd.prev].rigid).cross(u), sp.zeros(3, 1)
    return None


def _spring_load(ch: Chain, ld: Load, spr: Spring) -> sp.Expr:
    """The torque (force, prismatic) that ``ld`` puts on the condensed spring ``spr``."""
    if ld.kind == "j":
        return sp.Integer(0)
    nd = ch.nodes[ld.node]
    i = spr.element
    if ld.kind == "r":
        if spr.prismatic or not (nd.rot_zero_upto < i < nd.element):
            return sp.Integer(0)
        return (spr.axis.T * ld.u)[0, 0]
    if nd.prev_element < i < nd.element:
        if spr.prismatic:
            return (spr.axis.T * ld.u)[0, 0]
        return (spr.axis.T * (nd.rigid - spr.point).cross(ld.u))[0, 0]
    if nd.trans_zero_upto < i < nd.prev_element and not spr.prismatic:
        assert nd.prev is not None
        return (spr.axis.T * (nd.rigid - ch.nodes[nd.prev].rigid).cross(ld.u))[0, 0]
    return sp.Integer(0)


def _moment_matrices(ch: Chain, seg: Segment) -> tuple[sp.Matrix, sp.Matrix]:
    """``A, B`` (3 x columns) with section moment ``(A + s B) Q`` per unit coordinate force."""
    lds = loads(ch)
    ncol = len(lds)
    A = sp.zeros(3, ncol)
    B = sp.zeros(3, ncol)
    for ld in lds:
        ab = _moment_on(ch, ld, seg.element, seg.root, seg.t, seg.first_node)
        if ab is not None:
            A[:, ld.col], B[:, ld.col] = ab
    return A, B


def _links(ch: Chain) -> list[list[Segment]]:
    """The segments grouped by link, in chain order."""
    groups: list[list[Segment]] = []
    for seg in ch.segments:
        if seg.index == 1:
            groups.append([])
        groups[-1].append(seg)
    return groups


def _link_compliance(
    ch: Chain,
    segs: list[Segment],
    C: sp.Matrix,
    simplify: Simplify,
    dirty: set[tuple[int, int]],
    all_loads: list[Load],
) -> None:
    """Add one link's share of the compliance to ``C`` (3n x 3n), in closed form.

    The sum over the link's segments of the per-segment integrals is one
    integral over the link, ``x`` from its root: every load beyond the link
    has a moment ``A + x B`` over the whole link (a node of a later link whose
    link root is carried by a node at or beyond this link: ``A = (p_k -
    p_prev) x u``, ``B = 0``; beyond a massless link of one segment: ``A = (p_k
    - r) x u``, ``B = -t x u``), and a node of the link itself at ``s_k``
    loads only ``x < s_k``, with the moment ``(s_k - x) (t x u)``.  The
    integrals of products of these are exact polynomials in ``s_k`` (the
    cantilever influence table ``s_i^2 (3 s_j - s_i) / 6`` on one link), so a
    link of N segments costs one term per pair of loads, not N.
    """
    first = segs[0]
    F = _flexibility(first)
    if F == sp.zeros(3, 3):
        return
    N = len(segs)
    L = N * first.length
    t, root, n0 = first.t, first.root, first.first_node
    # columns: own nodes (fraction r of the link, axis a) and the loads beyond
    own: list[tuple[int, int, Fraction]] = []
    far: list[tuple[int, sp.Matrix, sp.Matrix]] = []
    for ld in all_loads:
        nd = ch.nodes[ld.node] if ld.kind != "j" else None
        if nd is not None and ld.kind == "t" and nd.element == first.element:
            own.append((ld.col, ld.a, Fraction(nd.k, N)))
            continue
        ab = _moment_on(ch, ld, first.element, root, t, n0)
        if ab is None:
            continue
        if ab[1] != sp.zeros(3, 1) and ld.kind == "t":
            assert N == 1  # only a massless link (one segment) carries such loads
        far.append((ld.col, ab[0], ab[1]))
    # every product in the link's own frame, where F is diagonal: the components of
    # each moment vector are brought to normal form once (the angles upstream of the
    # link cancel there), so the products of pairs stay small
    # (a frame with an unevaluated cos or sin of a fixed angle stays in frame 1: products
    # of such constants have no unique normal form, and would only grow)
    axes = first.ex, first.ey, first.t
    if has_fixed_trig(*axes):
        basis: tuple[sp.Matrix, ...] = tuple(sp.eye(3)[:, i] for i in range(3))
        Fm = F
    else:
        basis = axes
        Fm = sp.diag(
            *(sp.Integer(0) if k is None else 1 / k for k in (first.EIx, first.EIy, first.GJ))
        )
    pairs = [(i, j, Fm[i, j]) for i in range(3) for j in range(3) if Fm[i, j] != 0]

    def local(v: sp.Matrix) -> list[sp.Expr]:
        return [simplify((e.T * v)[0, 0]) for e in basis]

    def dot(x: list[sp.Expr], y: list[sp.Expr]) -> sp.Expr:
        return sum((fij * x[i] * y[j] for i, j, fij in pairs), sp.Integer(0))

    w = [local(t.cross(u)) for u in axes]
    L2, L3 = L**2, L**3
    # (t x u)^T F (t x v) L^3 in normal form, once per pair of axes: each own-own entry is
    # a rational multiple of one of them, distributed over its terms (already normal)
    G = [[simplify(L3 * dot(w[a], w[b])) for b in range(3)] for a in range(3)]
    for i, (ci, ai, ri) in enumerate(own):
        for cj, aj, rj in own[i:]:
            base = G[ai][aj]
            if base == 0:
                continue
            m = min(ri, rj)
            k = ri * rj * m - (ri + rj) * m**2 / 2 + m**3 / 3
            kk = sp.Rational(k.numerator, k.denominator)
            e = sp.Add(*(kk * term for term in base.args)) if base.is_Add else kk * base
            _add(C, ci, cj, e, dirty, clean=True)
    AB = [(local(A), local(B)) for _, A, B in far]
    for (cj, _, _), (Aj, Bj) in zip(far, AB):
        ab = [(simplify(L2 * dot(w[a], Aj)), simplify(L3 * dot(w[a], Bj))) for a in range(3)]
        for ci, ai, ri in own:
            a_, b_ = ab[ai]
            e = sp.Rational(ri**2 / 2) * a_ + sp.Rational(ri**3 / 6) * b_
            if e != 0:
                _add(C, ci, cj, e, dirty)
    for i, (ci, _, _) in enumerate(far):
        Ai, Bi = AB[i]
        for j in range(i, len(far)):
            cj = far[j][0]
            Aj, Bj = AB[j]
            e = L * dot(Ai, Aj) + L2 / 2 * (dot(Ai, Bj) + dot(Bi, Aj)) + L3 / 3 * dot(Bi, Bj)
            if e != 0:
                _add(C, ci, cj, e, dirty)


def _add(
    C: sp.Matrix, i: int, j: int, e: sp.Expr, dirty: set[tuple[int, int]], clean: bool = False
) -> None:
    """``C[i, j] += e`` and its mirror; an entry not known to be in normal form is dirty."""
    if C[i, j] != 0 or not clean:
        dirty.add((min(i, j), max(i, j)))
    C[i, j] += e
    if i != j:
        C[j, i] = C[i, j]


def relative_compliance(ch: Chain, simplify: Simplify) -> sp.Matrix:
    """Compliance of the generic elastic coordinates (``ch.generic`` order).

    The translations of the nodes (x, y along their link's axes), the rotations of the
    nodes that carry a body, the deflections of the elastic joints; the condensed elastic
    joints (two springs in series) add their flexibility to the loads through them.

    Raises
    ------
    DescriptionError
        If a node could move along its link relative to its root (the chain
        is not axially rigid in these coordinates).
    """
    lds = loads(ch)
    ncol = len(lds)
    C = sp.zeros(ncol, ncol)
    dirty: set[tuple[int, int]] = set()
    for segs in _links(ch):
        _link_compliance(ch, segs, C, simplify, dirty, lds)
    _spring_compliance(ch, lds, C, dirty)
    for i, j in dirty:
        C[i, j] = simplify(C[i, j])
        C[j, i] = C[i, j]
    for node in ch.nodes:
        ax = 3 * node.index + 2
        if any(C[ax, j] != 0 for j in range(ncol)):
            raise DescriptionError(
                f"{ch.desc.name}: node {node.k} of link {node.link!r} can move along its link "
                "relative to the node before it (a massless flexible link or elastic joint "
                "between them, or an offset after a point mass whose rotation is condensed); "
                "put a mass at the joint between them, or a body with an inertia tensor at the "
                "node before it"
            )
    keep = generic_columns(ch)
    return C.extract(keep, keep)


def _spring_compliance(
    ch: Chain, lds: list[Load], C: sp.Matrix, dirty: set[tuple[int, int]]
) -> None:
    """The elastic joints' share: ``1/k`` on an explicit deflection, and the flexibility
    ``(a . M_i)(a . M_j) / k`` of a condensed spring under the loads through it."""
    col_of = {ld.node: ld.col for ld in lds if ld.kind == "j"}
    for i, spr in enumerate(ch.springs):
        if spr.symbol is not None:
            c = col_of[i]
            _add(C, c, c, 1 / spr.stiffness, dirty)
            continue
        through = [(ld.col, _spring_load(ch, ld, spr)) for ld in lds]
        through = [(c, x) for c, x in through if x != 0]
        for a, (ci, xi) in enumerate(through):
            for cj, xj in through[a:]:
                _add(C, ci, cj, xi * xj / spr.stiffness, dirty)


def relative_compliance_by_segments(ch: Chain, simplify: Simplify) -> sp.Matrix:
    """:func:`relative_compliance` summed segment by segment (every load column, no check).

    The direct form of the unit-load method, one integral per segment, kept
    as the reference that the closed form per link is tested against.
    """
    lds = loads(ch)
    C = sp.zeros(len(lds), len(lds))
    for seg in ch.segments:
        F = _flexibility(seg)
        if F == sp.zeros(3, 3):
            continue
        A, B = _moment_matrices(ch, seg)
        l = seg.length
        FA, FB = F * A, F * B
        X = A.T * FB
        C += l * (A.T * FA) + l**2 / 2 * (X + X.T) + l**3 / 3 * (B.T * FB)
    _spring_compliance(ch, lds, C, set())
    return C.applyfunc(simplify)


def root_moment_rows(ch: Chain, simplify: Simplify) -> tuple[list[str], sp.Matrix]:
    """Root bending moments of every bending-flexible link per unit coordinate force.

    Rows ``"<link> x-bending"`` (the moment about ``ey``, positive for a load
    along ``+ex`` beyond the root) and ``"<link> y-bending"`` (about ``-ex``,
    positive for a load along ``+ey``); columns the generic coordinates.
    """
    keep = generic_columns(ch)
    names: list[str] = []
    rows: list[sp.Matrix] = []
    for seg in ch.segments:
        if seg.index != 1 or (seg.EIx is None and seg.EIy is None):
            continue
        A, _ = _moment_matrices(ch, seg)
        A = A.extract([0, 1, 2], keep)
        names += [f"{seg.link} x-bending", f"{seg.link} y-bending"]
        rows += [seg.ey.T * A, -seg.ex.T * A]
    if not rows:
        return [], sp.zeros(0, len(keep))
    return names, sp.Matrix.vstack(*rows).applyfunc(simplify)


def root_moment_table(ch: Chain, simplify: Simplify) -> tuple[list[str], sp.Matrix]:
    """Root moments of every link (flexible or rigid) per unit coordinate force, 3 rows each.

    For each link, in chain order, the rows ``"<link> x-bending"`` (``ey . M``),
    ``"<link> y-bending"`` (``-ex . M``) and ``"<link> torsion"`` (``t . M``) of the moment
    ``M`` of every load beyond the link's root, taken at the root (the sensors' map:
    a positive torsion twists the link's far end positively about ``+t``); columns the
    generic coordinates.
    """
    keep = generic_columns(ch)
    names: list[str] = []
    rows: list[sp.Matrix] = []
    for seg in ch.segments:
        if seg.index != 1:
            continue
        A, _ = _moment_matrices(ch, seg)
        A = A.extract([0, 1, 2], keep)
        names += [f"{seg.link} x-bending", f"{seg.link} y-bending", f"{seg.link} torsion"]
        rows += [seg.ey.T * A, -seg.ex.T * A, seg.t.T * A]
    if not rows:
        return [], sp.zeros(0, len(keep))
    return names, sp.Matrix.vstack(*rows).applyfunc(simplify)
