"""Equations of motion of a serial flexible chain, and their decoupled blocks.

Lagrange's equations (Eq. 1-2 of the FLEBOT II paper, for any chain)::

    M(q) qdd + h(q, qd) + g(q) + f_e(q) = L tau

* ``M = sum_k m_k J_k^T J_k + diag(Ia)`` from the exact Jacobians of the
  mass positions (:mod:`derive.chain`);
* ``g = dV/dq`` with ``V = g0 sum_k m_k Z_k`` (gravity along ``-Z``);
* the elastic energy ``U = 1/2 e^T K(theta) e``, ``K = C_e^-1`` the inverse
  of the condensed compliance of :mod:`derive.beams`;
* ``h`` follows from ``M`` (``h = d(M qd)/dq qd - 1/2 d(qd^T M qd)/dq``, the
  Christoffel form) and is formed in the generated code by CasADi AD, as are
  ``K = C_e^-1`` and ``f_e = dU/dq``.

The linearisation at ``qd = 0, e = 0`` (Eq. 4-5) is ``M(theta) qdd + K q = L
tau`` with ``K = blockdiag(0, K(theta))``.  Its blocks are the connected
components of the coupling pattern of ``M(theta)`` and ``C_e(theta)``; every
coupling entry left out is proved zero by the exact trigonometric normal form.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from . import beams, trig
from .chain import BodyMass, Chain, build_chain, check_names, unit_vector
from .description import Description, DescriptionError

__all__ = ["Block", "ChainModel"]


@dataclass(frozen=True)
class Block:
    """A decoupled block of the linearisation (a subsystem)."""

    name: str
    indices: tuple[int, ...]  # into q, joints first
    n_joints: int
    configuration: tuple[str, ...]  # joint angles its M and K depend on
    moments: tuple[int, ...]  # rows of the root-moment table it owns


class ChainModel:
    """The symbolic model of one description.  Properties derive on first use."""

    def __init__(self, desc: Description) -> None:
        self.desc = desc
        self.chain: Chain = build_chain(desc)
        check_names(self.chain)
        ch = self.chain
        # (the joints' pairs, and those of the fixed rotations' constants: c^2 + s^2 = 1 each)
        self.pairs = ch.pairs + ch.fixed_angles.pairs
        self.p = [ch.params[p.name] for p in desc.parameters]
        self.joints = list(ch.joints)
        self.notes: list[str] = []
        for spr in ch.springs:
            if spr.symbol is None:
                self.notes.append(
                    f"joint {spr.joint}: its elastic deflection is condensed (no inertia between "
                    "it and the next flexible link: the two springs act in series)"
                )
        self._setup_coordinates()
        if not self.elastic:
            self.notes.append(
                "no elastic coordinates: a rigid robot (M_full, g_full and the rigid "
                "quantities only; the vibration analyses need a flexible link or joint)"
            )
        self.q = self.joints + self.elastic
        self.qd = [sp.Symbol(f"d{s}", real=True) for s in self.q]

    # -- coordinates ---------------------------------------------------------
    def simplify(self, e: sp.Expr) -> sp.Expr:
        return trig.normal(e, self.pairs)

    def normal_matrix(self, mat: sp.Matrix) -> sp.Matrix:
        """``mat.applyfunc(self.simplify)``: in the ring (``trig.PolyForm``) when it holds every entry.

        The same normal form either way (tests/test_derive.py); entries outside the
        rational polynomials (a ``1/EI``, a ``sqrt(3)``) take :meth:`simplify`.
        """
        entries = list(mat)
        if not entries:
            return mat
        try:
            pf = self._polyform(entries)
            out = [pf.expr(pf.reduce(pf.poly(e))) for e in entries]
        except ValueError:
            return mat.applyfunc(self.simplify)
        return sp.Matrix(mat.rows, mat.cols, out)

    def _compliance_normal(self):  # type: ignore[no-untyped-def]
        """:meth:`simplify` in the ring, for the compliance of the newer chains.

        The compliance is linear in the flexibilities ``1/EI``, ``1/GJ``, ``1/k``: each
        ``1/p`` of a parameter (or number) stands for a generator of its own, so every entry
        is a polynomial and its normal form is the ring's (``trig.PolyForm``), far cheaper
        than SymPy's ``expand`` of the same products. The same normal form; an entry outside
        the ring takes :meth:`simplify`. (The chains of the first format keep the expression
        path, and their generated modules stay byte for byte the same.)
        """
        ch = self.chain
        inverse = {1 / p: sp.Symbol(f"_inv_{p}", positive=True) for p in ch.params.values()}
        back = {v: k for k, v in inverse.items()}
        gens: set[sp.Symbol] = set(ch.params.values()) | set(inverse.values())
        for pr in self.pairs:
            gens |= {pr.c, pr.s}
        pf = trig.PolyForm(sorted(gens, key=str), self.pairs)

        def normal(e: sp.Expr) -> sp.Expr:
            try:
                poly = pf.poly(e.xreplace(inverse))  # (the ring expands: no SymPy expand)
            except (ValueError, TypeError, sp.PolificationFailed):
                return self.simplify(e)
            return pf.expr(pf.reduce(poly)).xreplace(back)

        return normal

    def _setup_coordinates(self) -> None:
        ch = self.chain
        generic = list(ch.generic)
        simplify = (
            self._compliance_normal()
            if (ch.rotation_frames or ch.fixed_angles.values)
            else self.simplify
        )
        Cg = beams.relative_compliance(ch, simplify) if generic else sp.zeros(0, 0)
        # (their entries are polynomials: normalised in the ring, as a whole matrix)
        moment_names, Wg = beams.root_moment_rows(ch, _as_is)
        Wg = self.normal_matrix(Wg)
        self.moment_table_names, Wt = beams.root_moment_table(ch, _as_is)
        Wt = self.normal_matrix(Wt)
        # coordinates whose compliance vanishes identically are not coordinates
        zero = [i for i in range(len(generic)) if Cg[i, i] == 0]
        if zero:
            names = ", ".join(str(generic[i]) for i in zero)
            self.notes.append(f"dropped coordinates with zero compliance: {names}")
        keep = [i for i in range(len(generic)) if i not in zero]
        self._zero_subs = {generic[i]: 0 for i in zero}
        generic = [generic[i] for i in keep]
        Cg = Cg.extract(keep, keep)
        Wg = Wg.extract(list(range(Wg.rows)), keep)
        Wt = Wt.extract(list(range(Wt.rows)), keep)
        # [coordinates]: e_user = P e_generic, generic g_r = (new - sum c_i g_i) / c_r
        names = [str(s) for s in generic]
        P = sp.eye(len(generic))
        subs: dict[sp.Symbol, sp.Expr] = {}
        current = list(generic)
        for rd in self.desc.redefinitions:
            cur_names = [str(s) for s in current]
            for nm, _ in rd.terms:
                if nm not in cur_names:
                    raise DescriptionError(
                        f"{self.desc.name}: [coordinates] {rd.name!r} uses {nm!r}, which is not an "
                        f"elastic coordinate (elastic: {', '.join(cur_names)})"
                    )
            r = cur_names.index(rd.replaces)
            coeffs = {nm: sp.Rational(repr(c)) for nm, c in rd.terms}
            if coeffs[rd.replaces] == 0:
                raise DescriptionError(
                    f"{self.desc.name}: [coordinates] {rd.name!r} has a zero coefficient "
                    f"on {rd.replaces!r}, the coordinate it replaces"
                )
            new = sp.Symbol(rd.name, real=True)
            old = current[r]
            expr = (
                new
                - sum(c * sp.Symbol(nm, real=True) for nm, c in coeffs.items() if nm != rd.replaces)
            ) / coeffs[rd.replaces]
            subs = {k: v.subs(old, expr) for k, v in subs.items()}
            subs[old] = expr
            row = sp.zeros(1, len(generic))
            for nm, c in coeffs.items():
                row += c * P[cur_names.index(nm), :]
            P[r, :] = row
            current[r] = new
        self.elastic: list[sp.Symbol] = current
        self._coord_subs = subs
        self.P = P
        self.moment_names = moment_names
        if not self.desc.redefinitions:  # P = I: no products of large symbolic matrices
            self.compliance, self.W, self.W_table = Cg, Wg, Wt
            self.generic_names = names
            return
        self.compliance = (P * Cg * P.T).applyfunc(self.simplify)
        self.W = (Wg * P.T).applyfunc(self.simplify) if Wg.rows else Wg
        #: every link's root moments (x-, y-bending, torsion) per unit coordinate force
        self.W_table = (Wt * P.T).applyfunc(self.simplify) if Wt.rows else Wt
        self.generic_names = names

    def positions(self) -> list[tuple[sp.Expr, sp.Matrix, str]]:
        """(mass, position in frame 1 as a function of q, label) of every mass."""
        out = []
        for mp in self.chain.masses:
            pos = mp.position.subs(self._zero_subs).subs(self._coord_subs)
            out.append((mp.mass, sp.expand(pos), mp.what))
        return out

    # -- energies ------------------------------------------------------------
    def diff(self, expr: sp.Expr, var: sp.Symbol) -> sp.Expr:
        return trig.derivative(expr, var, self.pairs)

    def jacobian(self, pos: sp.Matrix) -> sp.Matrix:
        free = pos.free_symbols
        cols = []
        for i, v in enumerate(self.q):
            if i == 0 and self.chain.first_joint_eliminated:
                axis = unit_vector(self.chain.joint_axes[0])
                cols.append(axis.cross(pos))
            elif not ({v} | self._angle_symbols.get(v, set())) & free:
                cols.append(sp.zeros(3, 1))  # pos does not depend on v
            else:
                cols.append(pos.applyfunc(lambda x, v=v: self.diff(x, v)))
        return sp.Matrix.hstack(*cols)

    @cached_property
    def _angle_symbols(self) -> dict[sp.Symbol, set[sp.Symbol]]:
        """The symbols ``c, s`` a joint angle enters through."""
        return {pr.angle: {pr.c, pr.s} for pr in self.pairs}

    @cached_property
    def factored(self) -> bool:
        """Whether ``M(q)`` is generated as its factors ``G^T W G + diag(Ia)``: a chain with
        bodies (their inertia makes the expanded entries of ``M(q)`` large) whose velocity
        rows are polynomials of the ring (not one with a fixed angle's ``sqrt(3)``)."""
        if not self.chain.bodies:
            return False
        try:
            _ = self.kinematics  # (its velocity rows, built once)
        except ValueError:
            return False
        return True

    @cached_property
    def kinematics(self) -> tuple[trig.PolyForm, list[list], dict[tuple[int, int], object]]:
        """``(pf, G, W)``: the velocity rows ``G`` and their inertia ``W`` in the ring.

        Every point mass gives the three rows of its position's Jacobian, weight ``m``;
        every body the twelve rows of ``[p, A]``'s Jacobian, weight its pseudo-inertia
        ``[[m, h^T], [h, S]]`` (x) ``I3``; ``M(q) = G^T W G + diag(Ia)`` exactly.
        """
        masses = self.positions()
        inertias = [self.chain.inertia(j) for j in self.desc.joints]
        bodies = self.body_maps()
        pf = self._polyform(
            [m for m, _, _ in masses]
            + [x for _, p, _ in masses for x in p]
            + inertias
            + [x for b in bodies for x in (*b.p, *b.A, *b.h, *b.S, b.mass)]
        )
        first = self.chain.first_joint_eliminated
        axis = tuple(pf.poly(x) for x in unit_vector(self.chain.joint_axes[0])) if first else None

        def jac(v: list) -> list[list]:
            """3 rows (the components of ``v``), one column per coordinate."""
            cols = []
            for i, c in enumerate(self.q):
                if i == 0 and axis is not None:
                    a = axis
                    cols.append([a[1] * v[2] - a[2] * v[1], a[2] * v[0] - a[0] * v[2],
                                 a[0] * v[1] - a[1] * v[0]])  # fmt: skip
                else:
                    cols.append([pf.derivative(x, c) for x in v])
            return [[cols[i][r] for i in range(len(self.q))] for r in range(3)]

        G: list[list] = []
        W: dict[tuple[int, int], object] = {}
        for mass, pos, _ in masses:
            r0 = len(G)
            G += jac([pf.poly(x) for x in pos])
            m = pf.poly(mass)
            for d in range(3):
                W[r0 + d, r0 + d] = m
        for b in bodies:
            r0 = len(G)
            G += jac([pf.poly(x) for x in b.p])
            for k in range(3):
                G += jac([pf.poly(b.A[r, k]) for r in range(3)])
            pseudo = [[b.mass, *b.h], *[[b.h[k], *b.S[k, :]] for k in range(3)]]
            for u in range(4):
                for w in range(4):
                    x = pf.poly(pseudo[u][w])
                    if x:
                        for d in range(3):
                            W[r0 + 3 * u + d, r0 + 3 * w + d] = x
        return pf, G, W

    def _M_from_kinematics(self, at_rest: bool) -> sp.Matrix:
        """``G^T W G + diag(Ia)`` normalised in the ring; at rest: at ``e = 0``."""
        pf, G, W = self.kinematics
        n = len(self.q)
        rows = G
        if at_rest:
            e_idx = [pf.gen[s] for s in self.elastic if s in pf.gen]

            def rest(x):
                kept = {m: c for m, c in x.iterterms() if not any(m[k] for k in e_idx)}
                return pf.ring(kept) if kept else pf.ring.zero

            rows = [[rest(x) for x in row] for row in G]
        zero = pf.ring.zero
        M = [[zero] * n for _ in range(n)]
        by_row: dict[int, list[tuple[int, object]]] = {}
        for (r, s_), w in W.items():
            by_row.setdefault(r, []).append((s_, w))
        for r, pairs in by_row.items():
            live_r = [i for i in range(n) if rows[r][i]]
            if not live_r:
                continue
            for s_, w in pairs:
                live_s = [j for j in range(n) if rows[s_][j]]
                for i in live_r:
                    wi = w * rows[r][i]
                    for j in live_s:
                        if j >= i:  # (W is symmetric: the upper triangle holds every term)
                            M[i][j] += wi * rows[s_][j]
        for i, j in enumerate(self.desc.joints):
            M[i][i] += pf.poly(self.chain.inertia(j))
        out = sp.zeros(n, n)
        for i in range(n):
            for j in range(i, n):
                if M[i][j]:
                    out[i, j] = out[j, i] = pf.expr(pf.reduce(M[i][j]))
        return out

    @cached_property
    def kinematic_factors(self) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        """``(G, W, diag(Ia))`` of :attr:`kinematics` as SymPy matrices (``M = G^T W G + Ia``)."""
        pf, G, W = self.kinematics
        Gm = sp.Matrix([[pf.expr(pf.reduce(x)) if x else 0 for x in row] for row in G])
        Wm = sp.zeros(len(G), len(G))
        for (r, c), w in W.items():
            Wm[r, c] = pf.expr(w)
        Ia = sp.diag(*[self.chain.inertia(j) for j in self.desc.joints], *([0] * len(self.elastic)))
        return Gm, Wm, Ia

    @cached_property
    def M_full(self) -> sp.Matrix:
        """Inertia matrix M(q), n x n."""
        try:  # G^T W G + diag(Ia) in exact polynomial arithmetic (the same normal form)
            return self._M_from_kinematics(at_rest=False)
        except ValueError:  # a term outside the rational polynomials (a fixed angle's sqrt(3))
            return self._M_full_as_expressions()

    def _M_full_as_expressions(self) -> sp.Matrix:
        """M(q) by SymPy expressions and :func:`trig.normal` (any chain)."""
        n = len(self.q)
        M = sp.zeros(n, n)
        for mass, pos, _ in self.positions():
            J = self.jacobian(pos)
            M += mass * (J.T * J)
        for b in self.body_maps():
            Jp = self.jacobian(b.p)
            JA = [self.jacobian(b.A[:, k]) for k in range(3)]
            M += b.mass * (Jp.T * Jp)
            for k in range(3):
                if b.h[k] != 0:
                    X = b.h[k] * (Jp.T * JA[k])
                    M += X + X.T
                for l in range(3):
                    if b.S[k, l] != 0:
                        M += b.S[k, l] * (JA[k].T * JA[l])
        # the sum is immutable when a Jacobian is (a chain that starts with a fixed rotation)
        M = M.as_mutable()
        for i, j in enumerate(self.desc.joints):
            M[i, i] += self.chain.inertia(j)
        return M.applyfunc(self.simplify)

    def _polyform(self, exprs: list[sp.Expr]) -> trig.PolyForm:
        """The polynomial ring of ``exprs`` (every free symbol a generator)."""
        syms: set[sp.Symbol] = set()
        for e in exprs:
            syms |= e.free_symbols
        if syms & (set(self.joints) - set(self.chain.prismatic)):
            raise ValueError("a joint angle outside its pair")
        return trig.PolyForm(sorted(syms, key=str), self.pairs)

    def body_maps(self) -> list[BodyMass]:
        """The bodies with their maps ``p``, ``A`` in the coordinates ``q``."""
        out = []
        for b in self.chain.bodies:
            p = sp.expand(b.p.subs(self._zero_subs).subs(self._coord_subs))
            A = sp.expand(b.A.subs(self._zero_subs).subs(self._coord_subs))
            out.append(BodyMass(b.name, b.mass, b.h, b.S, p, A))
        return out

    @cached_property
    def potential_gravity(self) -> sp.Expr:
        g0 = self.chain.gravity
        up = self.chain.gravity_dir
        V = sp.Integer(0)
        for mass, pos, _ in self.positions():
            V += mass * (up.T * pos)[0, 0]
        for b in self.body_maps():
            V += b.mass * (up.T * b.p)[0, 0] + (up.T * b.A * b.h)[0, 0]
        return sp.expand(g0 * V)

    @cached_property
    def g_full(self) -> sp.Matrix:
        """Gravity vector g(q) = dV/dq."""
        V = self.potential_gravity
        try:  # exact polynomial arithmetic when V is a rational polynomial (trig.PolyForm)
            pf = self._polyform([V])
            P = pf.poly(V)
            return sp.Matrix([pf.expr(pf.reduce(pf.derivative(P, v))) for v in self.q])
        except ValueError:
            return self._g_full_as_expressions()

    def _g_full_as_expressions(self) -> sp.Matrix:
        """g(q) = dV/dq by SymPy expressions and :func:`trig.normal` (any chain)."""
        V = self.potential_gravity
        return sp.Matrix([self.simplify(self.diff(V, v)) for v in self.q])

    @property
    def e_zero(self) -> dict[sp.Symbol, int]:
        return {s: 0 for s in self.elastic}

    @cached_property
    def M_lin(self) -> sp.Matrix:
        """M(theta) = M(q) at e = 0."""
        try:  # from the velocity rows at rest, in the ring (the same normal form)
            return self._M_from_kinematics(at_rest=True)
        except ValueError:
            return self.M_full.xreplace(self.e_zero).applyfunc(self.simplify)

    @cached_property
    def g_lin(self) -> sp.Matrix:
        return self.g_full.xreplace(self.e_zero).applyfunc(self.simplify)

    # -- blocks --------------------------------------------------------------
    def depends_on(self, exprs, joint: sp.Symbol) -> bool:
        pr = next((p for p in self.pairs if p.angle == joint), None)
        syms: set = set()
        for e in exprs:
            syms |= e.free_symbols
        return bool((({pr.c, pr.s} if pr is not None else set()) | {joint}) & syms)

    @cached_property
    def blocks(self) -> tuple[list[Block], list[int]]:
        """The named blocks with joints, and the indices of the uncoupled coordinates."""
        n, nj = len(self.q), len(self.joints)
        parent = list(range(n))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        def union(i: int, j: int) -> None:
            a, b = find(i), find(j)
            if a != b:
                parent[max(a, b)] = min(a, b)

        for i in range(n):
            for j in range(i + 1, n):
                if self.M_lin[i, j] != 0:
                    union(i, j)
        Ce = self.compliance
        for a in range(Ce.rows):
            for b in range(a + 1, Ce.rows):
                if Ce[a, b] != 0:
                    union(nj + a, nj + b)
        groups: dict[int, list[int]] = {}
        for i in range(n):
            groups.setdefault(find(i), []).append(i)
        declared = {frozenset(js): name for name, js in self.desc.subsystems}
        found: list[Block] = []
        uncoupled: list[int] = []
        jnames = [str(j) for j in self.joints]
        for members in groups.values():
            joints = [i for i in members if i < nj]
            if not joints:
                uncoupled += members
                continue
            key = frozenset(jnames[i] for i in joints)
            name = declared.pop(key, "_".join(jnames[i] for i in joints))
            idx = tuple(sorted(members))
            e_idx = [i - nj for i in idx if i >= nj]
            Mb = self.M_lin.extract(list(idx), list(idx))
            Cb = Ce.extract(e_idx, e_idx)
            config = tuple(
                jnames[k]
                for k, th in enumerate(self.joints)
                if self.depends_on(list(Mb) + list(Cb), th)
            )
            found.append(Block(name, idx, len(joints), config, ()))
        if declared:
            name, js = next((nm, js) for nm, js in self.desc.subsystems if nm in declared.values())
            where = {jn: next(b.name for b in found if jnames.index(jn) in b.indices) for jn in js}
            raise DescriptionError(
                f"{self.desc.name}: [subsystems] {name} = {list(js)} is not a decoupled block of "
                "the linearisation; its joints are in the blocks "
                + ", ".join(f"{j}: {b}" for j, b in where.items())
            )
        found.sort(key=lambda b: b.indices[0])
        # root-moment rows owned by each block: rows touching its coordinates only
        owned: dict[str, list[int]] = {b.name: [] for b in found}
        for r in range(self.W.rows):
            touched = {
                b.name for b in found for i in b.indices if i >= nj and self.W[r, i - nj] != 0
            }
            others = any(self.W[r, i - nj] != 0 for i in uncoupled)
            if len(touched) == 1 and not others:
                owned[touched.pop()].append(r)
        blocks = [
            Block(b.name, b.indices, b.n_joints, b.configuration, tuple(owned[b.name]))
            for b in found
        ]
        return blocks, sorted(uncoupled)

    def check_decoupling(self) -> None:
        """Symmetry of M; the blocks of :attr:`blocks` decouple M and C_e exactly."""
        M = self.M_lin if self.factored else self.M_full  # (G^T W G is symmetric as built)
        if M != M.T:
            raise DescriptionError(f"{self.desc.name}: M is not symmetric (derivation error)")
        if self.compliance != self.compliance.T:
            raise DescriptionError(f"{self.desc.name}: the compliance is not symmetric")
        blocks, unc = self.blocks
        nj = len(self.joints)
        sets = [set(b.indices) for b in blocks] + [set(unc)]
        for a, sa in enumerate(sets):
            for sb in sets[a + 1 :]:
                for i in sa:
                    for j in sb:
                        if self.M_lin[i, j] != 0:
                            raise DescriptionError("blocks coupled through M (derivation error)")
                        if i >= nj and j >= nj and self.compliance[i - nj, j - nj] != 0:
                            raise DescriptionError("blocks coupled through C_e (derivation error)")

    # -- per block -----------------------------------------------------------
    def block_matrices(self, b: Block) -> dict[str, sp.Matrix]:
        nj = len(self.joints)
        idx = list(b.indices)
        e_idx = [i - nj for i in idx if i >= nj]
        C = self.compliance.extract(e_idx, e_idx)
        g = self.g_lin.extract(idx, [0])
        # (Eq. (3), e0 = -K22^-1 g2 = -C_e g2, is formed in the generated code)
        W = self.W.extract(list(b.moments), e_idx) if b.moments else sp.zeros(0, len(e_idx))
        return {
            "M": self.M_lin.extract(idx, idx),
            "C": C,
            "g": g,
            "W": W,
        }

    @cached_property
    def node_positions(self) -> sp.Matrix:
        """Base-frame positions of the nodes (3 x n_nodes, chain order), with the deflection."""
        R1 = self.chain.frame1_to_base
        cols = []
        for nd in self.chain.nodes:
            mp = next(m for m in self.chain.masses if m.what == f"{nd.link} node {nd.k}")
            pos = mp.position.subs(self._zero_subs).subs(self._coord_subs)
            cols.append(R1 * pos)
        return self.normal_matrix(sp.Matrix.hstack(*cols))

    @cached_property
    def rigid_points(self) -> sp.Matrix:
        """Rigid (e = 0) base-frame positions of the nodes, 3 x n_nodes, and the chain end."""
        R1 = self.chain.frame1_to_base
        cols = [R1 * nd.rigid for nd in self.chain.nodes] + [R1 * self.chain.end_point]
        return self.normal_matrix(sp.Matrix.hstack(*cols))


def _as_is(e: sp.Expr) -> sp.Expr:
    """No simplification (the caller normalises the whole matrix)."""
    return e
