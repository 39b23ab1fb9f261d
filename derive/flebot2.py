"""FLEBOT II: the Holzer-style lumped-mass model of Section 4.2, in SymPy.

Coordinates (Eq. 1-2), metres and radians::

    q = [theta1, theta2, theta3, v2, w2, v3, w3]

* ``theta1`` rotates the arm about the vertical axis; ``theta2`` is the
  shoulder angle measured from the vertical (0 = link 2 upright); ``theta3``
  the elbow angle relative to link 2, positive in the same sense.
* In the vertical plane set by ``theta1`` (``x`` radial, ``z`` up) the link
  directions are ``t2 = (sin th2, cos th2)``, ``t3 = (sin(th2+th3),
  cos(th2+th3))`` and their in-plane normals ``n_k = d t_k / d angle``;
  ``b = z x x`` is the normal of the vertical plane (the axis of joints 2, 3).
* ``w2``, ``w3`` (the paper's dz2, dz3) are the displacements of m2 and m3
  along ``b``; ``v2`` (dy2) is the displacement of m2 along ``n2``, and the
  in-plane displacement of m3 is ``v2 n2 + v3 n3`` (dy3 = v3).

The mass positions are the rigid positions plus these displacements (small
deflections, axial shortening neglected).  The elastic energy comes from
:mod:`derive.beams` (static condensation of the massless tip rotations); the
kinetic energy adds ``1/2 sum Ia_i dtheta_i^2`` for the link-side actuator
inertias.  Gravity acts along ``-z``.

Everything is computed in the frame of link 2, ``(t2, n2, b)``, where the
mass positions do not depend on ``theta1`` or ``theta2``; the angular
velocity of that frame is ``dtheta1 z + dtheta2 b``.  Trigonometric functions
are carried as the polynomial symbols ``c_k = cos theta_k``, ``s_k = sin
theta_k`` and every entry is brought to the unique normal form modulo
``c_k^2 + s_k^2 - 1`` (:func:`trig_normal`), so that zero tests are exact and
fast.  :func:`to_trig` maps the result back to ``cos``/``sin``.

The horizontal subsystem (Eq. 15) is ``q_h = [theta1, w2, w3]``, the vertical
one (Eq. 16) ``q_v = [theta2, theta3, v2, v3]``; both are *extracted* from the
linearisation of the full model, whose coupling blocks are checked to vanish.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from . import beams

__all__ = [
    "PARAM_NAMES",
    "PARAM_UNITS",
    "COORDINATE_NAMES",
    "SUBSYSTEM_INDICES",
    "SUBSYSTEM_JOINTS",
    "Flebot2",
    "trig_normal",
]

#: Order of the parameter vector ``p`` of every generated Function.
PARAM_NAMES: tuple[str, ...] = (
    "l2", "l3", "EI2", "EI3", "GJ2", "GJ3", "m2", "m3",
    "R1", "R2", "R3", "Ia1", "Ia2", "Ia3",
    "Lambda1", "Lambda2", "Lambda3", "g",
)  # fmt: skip

PARAM_UNITS: dict[str, str] = {
    "l2": "m", "l3": "m", "EI2": "N m^2", "EI3": "N m^2",
    "GJ2": "N m^2", "GJ3": "N m^2", "m2": "kg", "m3": "kg",
    "R1": "-", "R2": "-", "R3": "-",
    "Ia1": "kg m^2", "Ia2": "kg m^2", "Ia3": "kg m^2",
    "Lambda1": "N m s/rad", "Lambda2": "N m s/rad", "Lambda3": "N m s/rad",
    "g": "m/s^2",
}  # fmt: skip

COORDINATE_NAMES = ("theta1", "theta2", "theta3", "v2", "w2", "v3", "w3")

#: Indices of each subsystem's coordinates in ``q`` (joints first).
SUBSYSTEM_INDICES: dict[str, tuple[int, ...]] = {
    "horizontal": (0, 4, 6),
    "vertical": (1, 2, 3, 5),
}
#: Number of joint coordinates (inputs) of each subsystem.
SUBSYSTEM_JOINTS: dict[str, int] = {"horizontal": 1, "vertical": 2}

# Polynomial stand-ins for cos/sin of theta2, theta3.
C2, S2, C3, S3 = sp.symbols("c2 s2 c3 s3", real=True)
_TRIG = ((C2, S2), (C3, S3))


def trig_normal(expr: sp.Expr) -> sp.Expr:
    """Unique normal form of a rational function of ``c_k, s_k``.

    Numerator and denominator are reduced modulo ``s_k^2 + c_k^2 - 1``
    (a Groebner basis, the variables being disjoint), so the result is
    ``0`` exactly when ``expr`` vanishes identically in the angles.
    """
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    ideal = [s**2 + c**2 - 1 for c, s in _TRIG]
    gens = (S2, S3, C2, C3)

    def nf(poly: sp.Expr) -> sp.Expr:
        if not poly.free_symbols & set(gens):
            return sp.expand(poly)
        _, r = sp.reduced(sp.expand(poly), ideal, *gens, order="lex")
        return r

    num, den = nf(num), nf(den)
    if num == 0:
        return sp.Integer(0)
    return sp.factor(sp.cancel(num / den))


def to_trig(expr: sp.Expr, theta2: sp.Symbol, theta3: sp.Symbol) -> sp.Expr:
    """Replace ``c_k, s_k`` by ``cos(theta_k), sin(theta_k)``."""
    return expr.subs(
        {C2: sp.cos(theta2), S2: sp.sin(theta2), C3: sp.cos(theta3), S3: sp.sin(theta3)}
    )


@dataclass(frozen=True)
class Symbols:
    """The SymPy symbols of the model (kept apart from numbers)."""

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    p: tuple[sp.Symbol, ...]

    def param(self, name: str) -> sp.Symbol:
        return self.p[PARAM_NAMES.index(name)]


def _symbols() -> Symbols:
    q = sp.symbols(" ".join(COORDINATE_NAMES), real=True)
    qd = sp.symbols(" ".join("d" + n for n in COORDINATE_NAMES), real=True)
    p = sp.symbols(" ".join(PARAM_NAMES), positive=True)
    return Symbols(tuple(q), tuple(qd), tuple(p))


def _vec(*xs: sp.Expr) -> sp.Matrix:
    return sp.Matrix(xs)


class Flebot2:
    """Symbolic model of FLEBOT II.  Every property is derived on first use."""

    def __init__(self) -> None:
        self.sym = _symbols()
        _, _, _, v2, w2, v3, w3 = self.sym.q
        P = self.sym.param
        self.l2, self.l3 = P("l2"), P("l3")
        # Link-2 frame (t2, n2, b): components of the vectors of the arm.
        self.t2, self.n2, self.b = _vec(1, 0, 0), _vec(0, 1, 0), _vec(0, 0, 1)
        self.t3, self.n3 = _vec(C3, S3, 0), _vec(-S3, C3, 0)
        self.z_up = _vec(C2, -S2, 0)  # world vertical in the link-2 frame
        self.elbow = self.l2 * self.t2
        self.tip = self.elbow + self.l3 * self.t3
        self.p2 = self.elbow + v2 * self.n2 + w2 * self.b
        self.p3 = self.tip + v2 * self.n2 + v3 * self.n3 + w3 * self.b

    # -- helpers -----------------------------------------------------------
    @property
    def q(self) -> sp.Matrix:
        return sp.Matrix(self.sym.q)

    @property
    def qd(self) -> sp.Matrix:
        return sp.Matrix(self.sym.qd)

    @property
    def e_zero(self) -> dict[sp.Symbol, int]:
        """Substitution e = 0."""
        return {s: 0 for s in self.sym.q[3:]}

    def diff(self, expr: sp.Expr, k: int) -> sp.Expr:
        """Partial derivative with respect to ``q[k]`` (chain rule on c, s)."""
        qk = self.sym.q[k]
        d = sp.diff(expr, qk)
        if k == 1:
            d += -S2 * sp.diff(expr, C2) + C2 * sp.diff(expr, S2)
        elif k == 2:
            d += -S3 * sp.diff(expr, C3) + C3 * sp.diff(expr, S3)
        return d

    def velocity(self, pos: sp.Matrix) -> sp.Matrix:
        """Inertial velocity of a point fixed in the link-2 frame coordinates."""
        qd = self.sym.qd
        omega = qd[0] * self.z_up + qd[1] * self.b
        rel = sp.zeros(3, 1)
        for k in range(7):
            rel += pos.applyfunc(lambda x, k=k: self.diff(x, k)) * qd[k]
        return rel + omega.cross(pos)

    def to_trig(self, mat: sp.Matrix) -> sp.Matrix:
        return mat.applyfunc(lambda x: to_trig(x, self.sym.q[1], self.sym.q[2]))

    # -- kinetic energy ----------------------------------------------------
    @cached_property
    def kinetic_energy(self) -> sp.Expr:
        P, qd = self.sym.param, self.sym.qd
        T = sum(
            (Ia * qd[i] ** 2 for i, Ia in enumerate((P("Ia1"), P("Ia2"), P("Ia3")))),
            sp.Integer(0),
        )
        for mass, pos in ((P("m2"), self.p2), (P("m3"), self.p3)):
            v = self.velocity(pos)
            T += mass * (v.T * v)[0, 0]
        return sp.expand(T / 2)

    @cached_property
    def M_full(self) -> sp.Matrix:
        """Inertia matrix M(q) of Eq. (2), 7x7 (in c, s form)."""
        H = sp.hessian(self.kinetic_energy, self.sym.qd)
        return H.applyfunc(trig_normal)

    @cached_property
    def h_full(self) -> sp.Matrix:
        """Coriolis/centrifugal vector h(q, qdot) of Eq. (2), Christoffel form.

        ``h_i = sum_jk Gamma_ijk qd_j qd_k`` with
        ``Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2``.
        """
        M, qd = self.M_full, self.sym.qd
        dM = [M.applyfunc(lambda x, k=k: self.diff(x, k)) for k in range(7)]
        h = sp.zeros(7, 1)
        for i in range(7):
            acc = sp.Integer(0)
            for j in range(7):
                for k in range(7):
                    acc += (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[j] * qd[k] / 2
            h[i] = trig_normal(acc)
        return h

    # -- potential energies ------------------------------------------------
    @cached_property
    def gravity_full(self) -> sp.Matrix:
        """Gravity vector g(q) = dV_g/dq of Eq. (2), 7x1 [N m or N]."""
        P = self.sym.param
        height = lambda pos: (pos.T * self.z_up)[0, 0]  # noqa: E731
        V = P("g") * (P("m2") * height(self.p2) + P("m3") * height(self.p3))
        return sp.Matrix([trig_normal(self.diff(V, k)) for k in range(7)])

    @cached_property
    def _compliance(self) -> tuple[sp.Matrix, sp.Matrix]:
        """Flexibility of e = (v2, w2, v3, w3) and the admissible-motion matrix D."""
        P = self.sym.param
        link2 = beams.Beam(sp.zeros(3, 1), self.t2, self.l2, P("EI2"), P("GJ2"), (0, 1))
        link3 = beams.Beam(self.elbow, self.t3, self.l3, P("EI3"), P("GJ3"), (1,))
        C = beams.flexibility([link2, link3], [self.elbow, self.tip])
        z = sp.zeros(3, 1)
        # rows: displacement of m2, of m3; columns: v2, w2, v3, w3
        D = sp.Matrix.vstack(
            sp.Matrix.hstack(self.n2, self.b, z, z),
            sp.Matrix.hstack(self.n2, z, self.n3, self.b),
        )
        return beams.condense(C, D, simplify=trig_normal), D

    @cached_property
    def compliance(self) -> sp.Matrix:
        """Flexibility of e = (v2, w2, v3, w3), joints locked, 4x4 [m/N]."""
        return self._compliance[0]

    @cached_property
    def K_elastic(self) -> sp.Matrix:
        """Stiffness of e = (v2, w2, v3, w3) after static condensation [N/m]."""
        Ce = self.compliance
        K = sp.zeros(4, 4)
        for block in ((0, 2), (1, 3)):  # in-plane (v) and out-of-plane (w)
            others = [j for j in range(4) if j not in block]
            if any(Ce[i, j] != 0 for i in block for j in others):
                raise ValueError("in-plane and out-of-plane compliance are coupled")
            Kb = Ce.extract(list(block), list(block)).inv().applyfunc(trig_normal)
            for a, i in enumerate(block):
                for c, j in enumerate(block):
                    K[i, j] = Kb[a, c]
        return K

    @cached_property
    def elastic_force(self) -> sp.Matrix:
        """Exact elastic generalised force dU/dq, 7x1 (K depends on theta3)."""
        e = sp.Matrix(self.sym.q[3:])
        U = (e.T * self.K_elastic * e)[0, 0] / 2
        return sp.Matrix([trig_normal(self.diff(U, k)) for k in range(7)])

    @cached_property
    def L_full(self) -> sp.Matrix:
        """Input matrix L = [I_3; 0] of Eq. (2)."""
        return sp.Matrix.vstack(sp.eye(3), sp.zeros(4, 3))

    # -- linearisation, Eq. (4)-(5) ----------------------------------------
    @cached_property
    def M_lin(self) -> sp.Matrix:
        """M(theta) = M(q) at e = 0 (second assumption of Section 2)."""
        return self.M_full.subs(self.e_zero).applyfunc(trig_normal)

    @cached_property
    def K_lin(self) -> sp.Matrix:
        """Stiffness of Eq. (4): d(elastic force)/dq at e = 0."""
        f = self.elastic_force
        J = sp.Matrix(7, 7, lambda i, k: self.diff(f[i], k))
        return J.subs(self.e_zero).applyfunc(trig_normal)

    @cached_property
    def h_lin_jacobian(self) -> tuple[sp.Matrix, sp.Matrix]:
        """dh/dq and dh/dqdot at qdot = 0 (both must vanish: Eq. 4 has no h)."""
        zero = {s: 0 for s in self.sym.qd}
        h = self.h_full
        dq = sp.Matrix(7, 7, lambda i, k: self.diff(h[i], k))
        return dq.subs(zero), h.jacobian(self.qd).subs(zero)

    def check_decoupling(self) -> None:
        """Raise unless Eq. (5) splits exactly into Eq. (15) and (16)."""
        H, V = SUBSYSTEM_INDICES["horizontal"], SUBSYSTEM_INDICES["vertical"]
        for name, mat in (("M", self.M_lin), ("K", self.K_lin)):
            if mat.extract(list(H), list(V)).applyfunc(trig_normal) != sp.zeros(3, 4):
                raise ValueError(f"{name} couples the horizontal and vertical subsystems")
            if mat != mat.T:
                raise ValueError(f"{name} is not symmetric")
        for name, mat in zip(("dh/dq", "dh/dqdot"), self.h_lin_jacobian):
            if mat.applyfunc(trig_normal) != sp.zeros(7, 7):
                raise ValueError(f"{name} does not vanish at qdot = 0")
        if self.K_lin[:3, :] != sp.zeros(3, 7):
            raise ValueError("K has non-zero joint rows")

    def subsystem(self, name: str) -> dict[str, sp.Matrix]:
        """M, K, L, g, e0 and the root-moment map of one subsystem."""
        idx = list(SUBSYSTEM_INDICES[name])
        nj = SUBSYSTEM_JOINTS[name]
        M = self.M_lin.extract(idx, idx)
        K = self.K_lin.extract(idx, idx)
        L = self.L_full.extract(idx, [i for i in idx if i < 3])
        g = self.gravity_full.subs(self.e_zero).applyfunc(trig_normal).extract(idx, [0])
        K22, g2 = K[nj:, nj:], g[nj:, :]
        # Eq. (3) with g(q) ~ g(theta): e0 = -K22^-1 g2(theta)
        e0 = (-(K22.inv() * g2)).applyfunc(trig_normal)
        return {"M": M, "K": K, "L": L, "g": g, "e0": e0, "Y": self.root_moment_map(name)}

    def root_moment_map(self, name: str) -> sp.Matrix:
        """Root bending moments of links 2 and 3 per unit elastic coordinate.

        Rows: link 2 at the shoulder, link 3 at the elbow [N m / m].  The
        bending moment is the moment of the elastic loads beyond the root; its
        component along ``t_k x b = -n_k`` (horizontal subsystem: out-of-plane
        bending) or along ``b = t_k x n_k`` (vertical subsystem: in-plane
        bending), so that a load along ``+b`` or ``+n`` at a mass gives a
        positive moment at every root it loads.  Loads in the
        null space of ``D^T`` bend nothing, so any load system with the
        generalised forces ``K e`` gives the same moments.
        """
        _, D = self._compliance
        e = sp.Matrix(self.sym.q[3:])
        DtD = (D.T * D).applyfunc(trig_normal)
        f = D * DtD.inv() * (self.K_elastic * e)
        f2, f3 = f[0:3, :], f[3:6, :]
        m_shoulder = self.elbow.cross(f2) + self.tip.cross(f3)
        m_elbow = (self.tip - self.elbow).cross(f3)
        if name == "horizontal":
            rows = [-(m_shoulder.T * self.n2)[0, 0], -(m_elbow.T * self.n3)[0, 0]]
        else:
            rows = [(m_shoulder.T * self.b)[0, 0], (m_elbow.T * self.b)[0, 0]]
        nj = SUBSYSTEM_JOINTS[name]
        ecoords = [self.sym.q[i] for i in SUBSYSTEM_INDICES[name][nj:]]
        others = [s for s in self.sym.q[3:] if s not in ecoords]
        Y = sp.Matrix([[trig_normal(sp.diff(r, x)) for x in ecoords] for r in rows])
        for r in rows:  # the other subsystem's deflections must not contribute
            if any(trig_normal(sp.diff(r, x)) != 0 for x in others):
                raise ValueError(f"root moments of the {name} subsystem are coupled")
        return Y
