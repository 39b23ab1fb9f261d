"""Independent closed-form references: cantilevers carrying a rigid tip body.

This module is a cross-check for the project's model.  It is written from
first principles (Lagrange's equations for the lumped models, Hamilton's
principle for the Euler-Bernoulli continuum) and shares no code with
``derive/``, ``generated/`` or ``flexmodel/``.  numpy / scipy only.

Geometry and sign conventions (used by every function)
------------------------------------------------------
Planar motion in the (x, y) plane, rotations about z (right-handed,
counter-clockwise positive).  No gravity, no damping, no axial load, no
rotary inertia or shear deformation of the beam itself (Euler-Bernoulli).

* The beam lies along +x from its root (x = 0) to its tip (x = l) in the frame
  attached to its root.  w(x) is the transverse deflection in +y of that frame.
* phi = dw/dx at the tip: the small rotation of the tip cross-section,
  positive counter-clockwise, i.e. a positive phi turns the beam's axis from +x
  towards +y.  (Both are measured relative to the root frame.)
* Tip body: rigidly fixed to the tip cross-section (so it rotates by phi),
  mass m, centre of mass (com) on the beam's axis extended beyond the tip, at
  the signed distance c from the tip: com at (l + c, 0) at rest.  c > 0: com
  outboard of the tip; c < 0: com inboard (towards the root); c = 0: at the tip.
  J is the body's rotary inertia about the axis through its com normal to the
  plane.  Linearised com displacement: y_com = w(l) + c phi (the x-component is
  second order).  Body kinetic energy T = 1/2 m (w_t + c phi_t)^2 + 1/2 J phi_t^2.
* Hub / joint angles theta are positive counter-clockwise; a point at radius r
  along the (rotated) beam axis moves by r theta in +y (linearised).
* Elastic joint: motor angle theta_m, joint deflection delta, link-side angle
  theta_l = theta_m + delta; joint spring torque k delta.

Units: SI (EI [N m^2], rho [kg/m], l, c [m], m [kg], J, J_hub [kg m^2],
k [N m/rad]); frequencies are returned in rad/s.

Dimensionless groups of the continuum (lam = beta l, beta^4 = rho omega^2 / EI):
    mu = m/(rho l),  gamma = c/l,  iota = J/(rho l^3),  eta = J_hub/(rho l^3),
    omega = lam^2 sqrt(EI/(rho l^4)).

Limitations: the continuum roots are found by a sign-change scan, so a double
root (measure-zero parameter sets, e.g. near the body with M proportional to
K_tip: c = -l/2, J = m l^2/12, as rho -> 0) cannot be resolved; every other
root is simple.  The hub models are linearised about rest (no spin: no
centrifugal stiffening/softening), hub radius 0 unless stated.

Run ``python -m tests.independent.tip_body`` (from the project root) or call
``_selfcheck()`` to run every special case; it prints the discrepancies.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

__all__ = [
    "cantilever_tip_stiffness",
    "tip_body_mass_matrix",
    "massless_cantilever_tip_body",
    "massless_cantilever_tip_body_hub_matrices",
    "massless_cantilever_tip_body_hub",
    "euler_bernoulli_tip_body_beta_l",
    "euler_bernoulli_tip_body",
    "euler_bernoulli_tip_body_hub_beta_l",
    "euler_bernoulli_tip_body_hub",
    "elastic_joint_rigid_link",
    "elastic_joint_flexible_link_matrices",
    "elastic_joint_flexible_link",
    "boundary_matrix_bounded",
    "characteristic_closed_form",
    "characteristic_hub_closed_form",
]

_RTOL_ROUTES = 1e-8  # agreement demanded between two routes inside a function
_SCAN_STEP = 0.005  # scan step in lam (uniform part) / relative step (geometric part)
_SERIES_BELOW = 1.0  # use Taylor series of cancelling combinations below this lam


# ==========================================================================
# small helpers
# ==========================================================================
def _nonneg(name, value):
    """float(value), which must be >= 0 (inf allowed)."""
    v = float(value)
    if not v >= 0.0:
        raise ValueError(f"{name} must be >= 0 (got {value})")
    return v


def _pos(name, value):
    """float(value), which must be > 0."""
    v = float(value)
    if not v > 0.0:
        raise ValueError(f"{name} must be > 0 (got {value})")
    return v


def _assert_same_omegas(a, b, what, rtol=_RTOL_ROUTES, atol_sq=0.0, huge=None):
    """Assert two ascending frequency lists agree; infinite entries must coincide.

    Entry-wise |a - b| <= rtol max(|a|, |b|), or, if ``atol_sq`` > 0, alternatively
    |a^2 - b^2| <= atol_sq * max finite omega^2 (absolute accuracy of an
    eigenvalue solver for an eigenvalue far below the largest one).  With ``huge``,
    entries above huge x (smallest positive finite entry) count as inf in both lists
    (the two eigen-solvers decide differently whether a very stiff mode is "inf").
    """
    a = np.array(a, dtype=float)
    b = np.array(b, dtype=float)
    if a.shape != b.shape:
        raise AssertionError(f"{what}: shapes differ {a.shape} vs {b.shape}")
    if huge is not None:
        fin = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
        if fin.size and fin.min() > 0:
            cut = huge * fin.min()
            a[a > cut] = np.inf
            b[b > cut] = np.inf
    ia, ib = ~np.isfinite(a), ~np.isfinite(b)
    if np.any(ia != ib):
        raise AssertionError(f"{what}: infinite entries differ: {a} vs {b}")
    fa, fb = a[~ia], b[~ib]
    if fa.size:
        scale = np.maximum(np.abs(fa), np.abs(fb))
        ok = np.abs(fa - fb) <= rtol * scale
        if atol_sq > 0.0:
            big = max(float(np.max(fa * fa)), float(np.max(fb * fb)))
            ok |= np.abs(fa * fa - fb * fb) <= atol_sq * big
        if not np.all(ok):
            err = np.max(np.abs(fa - fb) / np.where(scale > 0, scale, 1.0))
            raise AssertionError(f"{what}: routes disagree (rel {err:.3e}): {a} vs {b}")


def _omegas_qz(K, M, n_rigid=0, inf_ratio=1e12):
    """Frequencies of K q = omega^2 M q by the QZ algorithm (scipy.linalg.eig(K, M)).

    Works for singular M (massless coordinates give omega = inf) and singular K
    (rigid modes, omega = 0).  The coordinates are first equilibrated,
    q = D q' with D_i = M_ii^(-1/2) (massless coordinates: (K_ii / w_ref^2)^(-1/2),
    w_ref^2 = geometric mean of K_jj / M_jj), then K', M' are scaled to unit
    norm; an eigenvalue with |beta| <= |alpha| / inf_ratio is reported as inf.
    The ``n_rigid`` smallest eigenvalues are checked to be ~0 and dropped.
    Returns ascending omegas [rad/s].
    """
    K = np.asarray(K, dtype=float)
    M = np.asarray(M, dtype=float)
    mdiag, kdiag = np.diag(M).copy(), np.diag(K).copy()
    both = (mdiag > 1e-14 * mdiag.max()) & (kdiag > 0)
    wref2 = float(np.exp(np.mean(np.log(kdiag[both] / mdiag[both])))) if np.any(both) else 1.0
    scale = np.where(mdiag > 1e-14 * mdiag.max(), mdiag, kdiag / wref2)
    if np.any(scale <= 0):
        raise ValueError("a coordinate has neither mass nor stiffness")
    D = 1.0 / np.sqrt(scale)
    Ks, Ms = K * np.outer(D, D), M * np.outer(D, D)
    sk, sm = np.linalg.norm(Ks), np.linalg.norm(Ms)
    ab = sla.eig(Ks / sk, Ms / sm, right=False, homogeneous_eigvals=True)
    alpha, beta = ab[0], ab[1]
    lam = np.empty(len(alpha))
    for i, (a_, b_) in enumerate(zip(alpha, beta)):
        if abs(b_) <= abs(a_) / inf_ratio:
            lam[i] = np.inf
        else:
            v = a_ / b_
            if abs(v.imag) > 1e-6 * max(1.0, abs(v)):
                raise AssertionError(f"complex eigenvalue {v} of a conservative system")
            lam[i] = v.real
    lam.sort()
    fin = lam[np.isfinite(lam)]
    top = float(np.max(np.abs(fin))) if fin.size else 1.0
    if n_rigid:
        rigid, lam = lam[:n_rigid], lam[n_rigid:]
        if np.any(np.abs(rigid) > 1e-10 * top):
            raise AssertionError(
                f"expected {n_rigid} rigid mode(s), got eigenvalues {rigid} (largest {top})"
            )
    if np.any(lam < -1e-10 * top):
        raise AssertionError(f"negative omega^2: {lam}")
    lam = np.clip(lam, 0.0, None)
    return np.sqrt(lam * sk / sm)


def _omegas_flex(K, M):
    """Frequencies of K q = omega^2 M q for positive definite K (M >= 0 may be singular).

    Solves the symmetric-definite problem M q = nu K q (scipy.linalg.eigh(M, K),
    after the symmetric Jacobi scaling q = D q', D = diag(K)^(-1/2)),
    nu = 1/omega^2 >= 0; nu = 0 (massless direction) gives omega = inf.
    Returns ascending omegas.
    """
    K = np.asarray(K, float)
    D = 1.0 / np.sqrt(np.diag(K))  # Jacobi scaling (eigenvalues unchanged, conditioning improved)
    nu = sla.eigh(np.asarray(M, float) * np.outer(D, D), K * np.outer(D, D), eigvals_only=True)
    nmax = max(float(np.max(nu)), 0.0)
    out = np.full(len(nu), np.inf)
    keep = nu > 1e-13 * nmax
    out[keep] = 1.0 / np.sqrt(nu[keep])
    return np.sort(out)


def _quadratic_omegas(a, b, d):
    """Roots x = omega^2 of a x^2 - b x + d = 0 (a >= 0, b >= 0, d > 0), as ascending omegas.

    Cancellation-free: x1 = 2d / (b + sqrt(b^2 - 4ad)), x2 = (b + sqrt(.)) / (2a)
    (x2 = inf if a = 0; x1 = inf too if additionally b = 0).
    """
    disc = b * b - 4.0 * a * d
    if disc < 0.0:
        if disc < -1e-10 * b * b:
            raise AssertionError(f"negative discriminant {disc} (b^2 = {b * b})")
        disc = 0.0
    s = b + math.sqrt(disc)
    x1 = 2.0 * d / s if s > 0.0 else math.inf
    x2 = s / (2.0 * a) if a > 0.0 else math.inf
    return np.sqrt(np.array(sorted([x1, x2])))


# ==========================================================================
# 1. massless cantilever with a tip body (clamped)
# ==========================================================================
def cantilever_tip_stiffness(EI, l):
    """Tip stiffness of a massless clamped Euler-Bernoulli cantilever in (w, phi).

    Model: massless uniform beam, clamped at x = 0, tip load (force F in +y,
    moment Mt counter-clockwise) at x = l.  Formula (flexibility from the
    elastic line EI w'' = F (l - x) + Mt, w(0) = w'(0) = 0):

        [w  ]   l  [ l^2/3  l/2 ] [F ]             EI [ 12    -6 l  ]
        [phi] = -- [ l/2    1   ] [Mt],  K = F^-1 = -- [ -6 l   4 l^2 ].
                EI                                 l^3

    Source: standard beam theory (e.g. Gere & Timoshenko, Mechanics of
    Materials, cantilever tables; Przemieniecki, Theory of Matrix Structural
    Analysis, the Hermite beam element's tip block).
    """
    EI = _pos("EI", EI)
    l = _pos("l", l)
    return EI / l**3 * np.array([[12.0, -6.0 * l], [-6.0 * l, 4.0 * l * l]])


def tip_body_mass_matrix(m, c, J):
    """Mass matrix of the rigid tip body in the tip coordinates (w, phi).

    Model: body of mass m, com at signed distance c beyond the tip along the
    beam axis, rotary inertia J about its com.  Linearised com velocity
    v = w_t + c phi_t, body angular velocity phi_t, so

        T = 1/2 m (w_t + c phi_t)^2 + 1/2 J phi_t^2 = 1/2 q_t^T M q_t,
        M = [[m, m c], [m c, m c^2 + J]].

    Source: kinetic energy of a rigid body (Koenig's theorem) in linearised
    planar kinematics.
    """
    m = _nonneg("m", m)
    J = _nonneg("J", J)
    c = float(c)
    return np.array([[m, m * c], [m * c, m * c * c + J]])


def massless_cantilever_tip_body(EI, l, m, c, J):
    """Two clamped natural frequencies [rad/s] (ascending) of a massless cantilever with a tip body.

    Model: massless Euler-Bernoulli cantilever (EI, l) clamped at the root,
    rigid tip body (m, com offset c beyond the tip along the axis, rotary
    inertia J about its com); coordinates q = (w, phi) at the tip (module doc
    for signs).  Lagrange: M q_tt + K q = 0 with K = ``cantilever_tip_stiffness``
    and M = ``tip_body_mass_matrix``.

    Route 1: generalised eigenproblem K v = omega^2 M v (QZ).
    Route 2 (closed form): det(K - x M) = 0, x = omega^2, i.e.
        a x^2 - b x + d = 0,
        a = det M = m J,
        b = K11 M22 + K22 M11 - 2 K12 M12 = (EI/l^3) [12 J + 4 m (l^2 + 3 l c + 3 c^2)],
        d = det K = 12 EI^2 / l^4.
    The routes are asserted to agree.  J = 0 (or m = 0) makes M singular: the
    second frequency is then inf (J = 0: omega^2 = 3 EI / (m l (l^2 + 3 l c + 3 c^2)),
    the flexibility of the beam at the com; m = 0: omega^2 = EI / (J l)).
    With m = J = 0 both are inf.

    Source: Lagrange's equations; closed form = expansion of the 2x2 determinant.
    """
    K = cantilever_tip_stiffness(EI, l)
    M = tip_body_mass_matrix(m, c, J)
    EI, l, m, c, J = float(EI), float(l), float(m), float(c), float(J)
    if m == 0.0 and J == 0.0:
        return np.array([np.inf, np.inf])
    route1 = _omegas_qz(K, M)
    a = m * J
    b = EI / l**3 * (12.0 * J + 4.0 * m * (l * l + 3.0 * l * c + 3.0 * c * c))
    d = 12.0 * EI * EI / l**4
    route2 = _quadratic_omegas(a, b, d)
    _assert_same_omegas(
        route1, route2, "massless_cantilever_tip_body QZ vs closed form", atol_sq=1e-12
    )
    return route2


# ==========================================================================
# 2. massless cantilever with a tip body on a free hub
# ==========================================================================
def massless_cantilever_tip_body_hub_matrices(EI, l, m, c, J, J_hub, hub_radius=0.0):
    """(M, K) 3x3 of the hub + massless cantilever + tip body, coordinates q = (theta, w, phi).

    Model: rigid hub of inertia J_hub turning freely (zero joint torque, no
    gravity) about a fixed axis normal to the plane; the massless beam is clamped
    to the hub radially, its root at distance ``hub_radius`` (default 0: root on
    the axis) from the axis; w, phi are the tip deflection and slope relative to
    the rotated root frame.  Linearised about rest (no spin, so no centrifugal
    terms).  With d = hub_radius + l + c (com distance from the axis at rest):

        body com transverse velocity  v = d theta_t + w_t + c phi_t,
        body angular velocity         theta_t + phi_t,
        T = 1/2 J_hub theta_t^2 + 1/2 m v^2 + 1/2 J (theta_t + phi_t)^2,
        V = 1/2 [w phi] K_b [w phi]^T,  K_b = cantilever_tip_stiffness(EI, l).

    Hence, with a = (d, 1, c), g = (1, 0, 1), e1 = (1, 0, 0):
        M = J_hub e1 e1^T + m a a^T + J g g^T
          = [[J_hub + m d^2 + J, m d,   m d c + J  ],
             [m d,               m,     m c        ],
             [m d c + J,         m c,   m c^2 + J  ]],
        K = [[0, 0], [0, K_b]] (3x3).
    Source: Lagrange's equations, planar rigid-body kinematics.
    """
    Kb = cantilever_tip_stiffness(EI, l)
    m = _nonneg("m", m)
    J = _nonneg("J", J)
    J_hub = _nonneg("J_hub", J_hub)
    c = float(c)
    d = float(hub_radius) + float(l) + c
    a = np.array([d, 1.0, c])
    g = np.array([1.0, 0.0, 1.0])
    M = m * np.outer(a, a) + J * np.outer(g, g)
    M[0, 0] += J_hub
    K = np.zeros((3, 3))
    K[1:, 1:] = Kb
    return M, K


def massless_cantilever_tip_body_hub(EI, l, m, c, J, J_hub, hub_radius=0.0):
    """Two nonzero free frequencies [rad/s] (ascending) of the hub + massless cantilever + tip body.

    Model and matrices: ``massless_cantilever_tip_body_hub_matrices`` (theta,
    w, phi).  K has the rigid mode (theta, 0, 0) with omega = 0, which is dropped.

    Route 1: 3x3 generalised eigenproblem K v = omega^2 M v (QZ), rigid mode removed.
    Route 2 (closed form): the theta-equation, (M q_tt)_theta = 0, is the
    conservation of angular momentum; for omega != 0 it gives
    theta = -(M_te q_e)/M_tt, and substituting leaves the 2x2 problem
        K_b v = omega^2 M_c v,  M_c = M_ee - M_et M_te / M_tt,  M_tt = T = J_hub + m d^2 + J.
    Expanded without cancellation (L0 = hub_radius + l = d - c, the tip's distance from the axis):
        M_c = (1/T) [[m (J_hub + J),            m (c J_hub - L0 J)                 ],
                     [m (c J_hub - L0 J),       J_hub (m c^2 + J) + m J L0^2        ]],
        det M_c = m J J_hub / T   (det M = J_hub m J det[e1, a, g]^2, det[e1, a, g] = 1).
    Then a x^2 - b x + d0 = 0 (x = omega^2) with a = det M_c, d0 = det K_b = 12 EI^2/l^4,
        b = K11 M_c22 + K22 M_c11 - 2 K12 M_c12
          = EI/(l^3 T) [12 (J_hub (m c^2 + J) + m J L0^2) + 4 l^2 m (J_hub + J) + 12 l m (c J_hub - L0 J)],
    for hub_radius = 0:  b = EI/(l^3 T) [J_hub (12 J + 4 m (l^2 + 3 l c + 3 c^2)) + 4 m J l^2].
    Asserted to agree with route 1.  J_hub = inf gives ``massless_cantilever_tip_body``;
    b = 0 (e.g. J_hub = J = 0, or J_hub = m = 0: nothing resists a rigid rotation of
    the body with the massless hub) gives no finite frequency (inf, inf).

    Special cases (closed form, checked in _selfcheck):
      point mass (c = J = 0): omega^2 = 3 EI (J_hub + m L0^2) / (m l^3 J_hub)
        (the cantilever's 3 EI/l^3 with the reduced mass m J_hub / (J_hub + m L0^2));
      rotary inertia only (m = 0): omega^2 = (EI/l) (J_hub + J)/(J_hub J)
        (two inertias on the torsion spring EI/l of the beam under a pure end moment).
    Source: Lagrange's equations; static condensation of the cyclic coordinate.
    """
    M, K = massless_cantilever_tip_body_hub_matrices(EI, l, m, c, J, J_hub, hub_radius)
    if math.isinf(float(J_hub)):
        return massless_cantilever_tip_body(EI, l, m, c, J)
    EI, l, m, c, J, J_hub = (float(v) for v in (EI, l, m, c, J, J_hub))
    L0 = float(hub_radius) + l
    T = J_hub + m * (L0 + c) ** 2 + J
    if T <= 0.0:
        return np.array([np.inf, np.inf])
    a = m * J * J_hub / T
    b = (
        EI
        / (l**3 * T)
        * (
            12.0 * (J_hub * (m * c * c + J) + m * J * L0 * L0)
            + 4.0 * l * l * m * (J_hub + J)
            + 12.0 * l * m * (c * J_hub - L0 * J)
        )
    )
    d0 = 12.0 * EI * EI / l**4
    if b <= 0.0:
        return np.array([np.inf, np.inf])
    route2 = _quadratic_omegas(a, b, d0)
    route1 = _omegas_qz(K, M, n_rigid=1)
    _assert_same_omegas(
        route1,
        route2,
        "massless_cantilever_tip_body_hub QZ vs condensed closed form",
        rtol=1e-7,
        atol_sq=1e-10,
        huge=1e5,
    )
    return route2


# ==========================================================================
# 3./4. continuous Euler-Bernoulli cantilever with tip body (clamped / on a hub)
# ==========================================================================
def _sc_minus_cs(lam):
    """sin(lam) cosh(lam) - cos(lam) sinh(lam), cancellation-free.

    With z = (1+i) lam: sin z = sin cosh + i cos sinh, so the combination is
    Re sin z - Im sin z = sum_j (-1)^j 4^(j+1) lam^(4j+3)/(4j+3)!  (series for lam < 1).
    """
    lam = np.asarray(lam, dtype=float)
    out = np.empty_like(lam)
    small = lam < _SERIES_BELOW
    if np.any(small):
        x = lam[small]
        x4 = x**4
        acc = np.zeros_like(x)
        for j in reversed(range(12)):
            acc = acc * x4 + (-1) ** j * 4.0 ** (j + 1) / math.factorial(4 * j + 3)
        out[small] = acc * x**3
    big = ~small
    if np.any(big):
        x = lam[big]
        out[big] = np.sin(x) * np.cosh(x) - np.cos(x) * np.sinh(x)
    return out


def _one_minus_cch(lam):
    """1 - cos(lam) cosh(lam), cancellation-free.

    cos lam cosh lam = Re cos((1+i) lam) = sum_j (-1)^j 4^j lam^(4j)/(4j)!, hence
    1 - cos cosh = sum_{j>=1} (-1)^(j+1) 4^j lam^(4j)/(4j)!  (series for lam < 1).
    """
    lam = np.asarray(lam, dtype=float)
    out = np.empty_like(lam)
    small = lam < _SERIES_BELOW
    if np.any(small):
        x4 = lam[small] ** 4
        acc = np.zeros_like(x4)
        for j in reversed(range(1, 12)):
            acc = acc * x4 + (-1) ** (j + 1) * 4.0**j / math.factorial(4 * j)
        out[small] = acc * x4
    big = ~small
    if np.any(big):
        x = lam[big]
        out[big] = 1.0 - np.cos(x) * np.cosh(x)
    return out


def _coeffs(lam, mu, gamma, iota):
    """p = mu lam, q = mu gamma lam^2, s = (iota + mu gamma^2) lam^3, r = mu iota lam^4."""
    return mu * lam, mu * gamma * lam**2, (iota + mu * gamma * gamma) * lam**3, mu * iota * lam**4


def boundary_matrix_bounded(lam, mu, gamma, iota, eta=None):
    """4x4 boundary matrix(es) B(lam) in a bounded basis (rows scaled to O(1)).

    Field equation EI w'''' + rho w_tt = 0; W'''' = beta^4 W.  Basis (all bounded
    on [0, l] with their derivatives divided by beta^k):
        W(x) = a1 cos(bx) + a2 sin(bx) + a3 exp(-bx) + a4 exp(b(x - l)).
    Values of W^(k)/beta^k, k = 0..3 (E = exp(-lam), cs/sn = cos/sin lam):
        at x = 0:  cos (1, 0, -1, 0), sin (0, 1, 0, -1), exp- (1, -1, 1, -1), exp+ E (1, 1, 1, 1)
        at x = l:  cos (cs, -sn, -cs, sn), sin (sn, cs, -sn, -cs), exp- E (1, -1, 1, -1), exp+ (1, 1, 1, 1)
    Rows (each divided by a positive factor, which moves no root and adds no pole):
        clamped root (eta None or inf):  W0(0) = 0,  W1(0) = 0;
        hub root (eta finite):           W0(0) = 0,  [W2(0) + eta lam^3 W1(0)] / (1 + eta lam^3) = 0;
        tip:  [W3 + p W0 + q W1] / (1 + |p| + |q|) = 0,
              [W2 - s W1 - q W0] / (1 + |q| + s)   = 0,
    with Wk = W^(k)(l)/beta^k and p, q, s from ``_coeffs`` (derivation in
    ``euler_bernoulli_tip_body_beta_l`` and ``euler_bernoulli_tip_body_hub_beta_l``).
    The change of basis from (cosh, sinh, cos, sin) has determinant exp(lam)/2 != 0,
    so det B has the same positive roots as the classical determinant.
    Returns an array of shape lam.shape + (4, 4).
    """
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    cs, sn, E = np.cos(lam), np.sin(lam), np.exp(-lam)
    one, zero = np.ones_like(lam), np.zeros_like(lam)
    # tip values, one array per derivative order: columns (cos, sin, exp-, exp+)
    V0 = np.stack([cs, sn, E, one], -1)
    V1 = np.stack([-sn, cs, -E, one], -1)
    V2 = np.stack([-cs, -sn, E, one], -1)
    V3 = np.stack([sn, -cs, -E, one], -1)
    p, q, s, _ = _coeffs(lam, mu, gamma, iota)
    r3 = (V3 + p[..., None] * V0 + q[..., None] * V1) / (1.0 + np.abs(p) + np.abs(q))[..., None]
    r4 = (V2 - s[..., None] * V1 - q[..., None] * V0) / (1.0 + np.abs(q) + s)[..., None]
    r1 = np.stack([one, zero, one, E], -1)
    if eta is None or math.isinf(eta):
        r2 = np.stack([zero, one, -one, E], -1)
    else:
        k = eta * lam**3
        wp, wh = 1.0 / (1.0 + k), k / (1.0 + k)
        r2 = np.stack([-wp, wh, wp - wh, E], -1)
    return np.stack([r1, r2, r3, r4], -2)


def _det_bounded(lam, mu, gamma, iota, eta=None):
    """det of ``boundary_matrix_bounded`` (vectorised over lam): the scanned frequency function."""
    return np.linalg.det(boundary_matrix_bounded(lam, mu, gamma, iota, eta))


def characteristic_closed_form(lam, mu, gamma, iota):
    """Closed-form clamped frequency function F(lam)/cosh(lam) (bounded, no poles).

    F = 1 + cos cosh + mu lam (cos sinh - sin cosh)
          - (iota + mu gamma^2) lam^3 (cos sinh + sin cosh)
          - 2 mu gamma lam^2 sin sinh
          + mu iota lam^4 (1 - cos cosh)                    (cos = cos lam, ...).
    Derived in ``euler_bernoulli_tip_body_beta_l``.  Special cases: mu = iota = 0:
    1 + cos cosh; iota = 0, gamma = 0: the classical tip-mass equation;
    mu = 0: 1 + cos cosh - iota lam^3 (cos sinh + sin cosh) (tip rotary inertia).
    """
    lam = np.asarray(lam, dtype=float)
    p, q, s, r = _coeffs(lam, mu, gamma, iota)
    ch = np.cosh(lam)
    th = np.tanh(lam)
    cs, sn = np.cos(lam), np.sin(lam)
    return (
        1.0 / ch
        + cs
        - p * _sc_minus_cs(lam) / ch
        - s * (cs * th + sn)
        - 2.0 * q * sn * th
        + r * _one_minus_cch(lam) / ch
    )


def characteristic_hub_closed_form(lam, mu, gamma, iota, eta):
    """Closed-form hub frequency function [G - eta lam^3 F] / ((1 + eta lam^3) cosh lam).

    F as in ``characteristic_closed_form`` (clamped root) and G the pinned-root
    (zero root moment) determinant:
    G = (1 - mu iota lam^4)(cos sinh - sin cosh) - 2 (iota + mu gamma^2) lam^3 cos cosh
        - 2 mu gamma lam^2 (sin cosh + cos sinh) - 2 mu lam sin sinh.
    Derived in ``euler_bernoulli_tip_body_hub_beta_l``.  eta = inf gives -F/cosh.
    """
    lam = np.asarray(lam, dtype=float)
    p, q, s, r = _coeffs(lam, mu, gamma, iota)
    th = np.tanh(lam)
    cs, sn = np.cos(lam), np.sin(lam)
    Fc = characteristic_closed_form(lam, mu, gamma, iota)
    Gc = (
        -(1.0 - r) * _sc_minus_cs(lam) / np.cosh(lam)
        - 2.0 * s * cs
        - 2.0 * q * (sn + cs * th)
        - 2.0 * p * sn * th
    )
    if math.isinf(eta):
        return -Fc
    k = eta * lam**3
    return (Gc - k * Fc) / (1.0 + k)


def _dunkerley_lower_bound(mu, gamma, iota):
    """Rigorous lower bound of the first clamped root lam_1 (Dunkerley / trace bound).

    For the clamped system 1/omega_1^2 <= sum_k 1/omega_k^2 = trace(G M):
        int_0^l rho x^3/(3 EI) dx + trace(F_tip M_body)
      = rho l^4/(12 EI) + (l/EI) [m (l^2/3 + l c + c^2) + J]   (> 0 for every c),
    so lam_1^4 >= 1/(1/12 + mu (1/3 + gamma + gamma^2) + iota).  For the hub
    system the first nonzero root is >= lam_1 (clamping the hub is a constraint
    on a system whose lowest mode is the rigid one: Rayleigh's interlacing).
    """
    return (1.0 / (1.0 / 12.0 + mu * (1.0 / 3.0 + gamma + gamma * gamma) + iota)) ** 0.25


def _scan_roots(func, n, lam_lo, step=_SCAN_STEP):
    """First n sign changes of func on (lam_lo, ...), polished by brentq.

    Grid: geometric (ratio 1 + step) from lam_lo up to 1, uniform (step) above.
    Every root must be simple (a sign change); a double root (possible only on
    a measure-zero set of parameters, e.g. degenerate modes) would be missed.
    """
    n = int(n)
    if n < 1:
        raise ValueError("n_modes must be >= 1")
    pieces = []
    if lam_lo < 1.0:
        n_geo = max(16, int(math.ceil(math.log(1.0 / lam_lo) / math.log1p(step))))
        pieces.append(np.geomspace(lam_lo, 1.0, n_geo, endpoint=False))
        lo = 1.0
    else:
        lo = lam_lo
    # lam_k(tip body) <= lam_k(clamped-clamped) < (k + 1/2) pi + 0.01; hub: one index more
    hi = (n + 2.0) * math.pi
    pieces.append(np.arange(lo, hi + step, step))
    grid = np.concatenate(pieces)
    found = []
    for _ in range(20):
        vals = func(grid)
        if not np.all(np.isfinite(vals)):
            raise FloatingPointError("non-finite characteristic function on the scan grid")
        for i in range(len(grid) - 1):
            a, b = grid[i], grid[i + 1]
            fa, fb = vals[i], vals[i + 1]
            if fa == 0.0:
                root = a
            elif fa * fb < 0.0:
                root = brentq(
                    lambda x: float(func(np.array([x]))[0]),
                    a,
                    b,
                    xtol=1e-15,
                    rtol=4 * np.finfo(float).eps,
                    maxiter=300,
                )
            else:
                continue
            if not found or root - found[-1] > 1e-10 * max(1.0, root):
                found.append(float(root))
            if len(found) == n:
                return np.array(found)
        last = grid[-1]
        grid = np.arange(last, last + 4 * math.pi, step)
    raise RuntimeError("root scan did not find enough roots")


def euler_bernoulli_tip_body_beta_l(mu, gamma, iota, n_modes, step=_SCAN_STEP):
    """First n_modes roots lam = beta l of the clamped EB cantilever with a tip body.

    mu = m/(rho l), gamma = c/l, iota = J/(rho l^3) (mu, iota >= 0, finite).

    Derivation (Hamilton's principle).  T = 1/2 int rho w_t^2 dx
    + 1/2 m (w_t(l) + c w_xt(l))^2 + 1/2 J w_xt(l)^2,  V = 1/2 int EI w_xx^2 dx.
    Integrating delta V by parts twice, the boundary terms at x = l give
        delta w(l):    EI w_xxx(l) = m a,                   a = w_tt(l) + c w_xtt(l),
        delta w_x(l):  EI w_xx(l)  = -J w_xtt(l) - m c a
    (shear force = body's inertial force; bending moment = body's inertial
    moment about the tip, the offset coupling through a = com acceleration).
    Clamped root: W(0) = W'(0) = 0.  With w = W(x) e^{i omega t},
    m omega^2/(EI beta^3) = mu lam, etc., the tip conditions read
        W3 + p W0 + q W1 = 0,    W2 - s W1 - q W0 = 0,
        p = mu lam, q = mu gamma lam^2, s = (iota + mu gamma^2) lam^3,
    Wk = W^(k)(l)/beta^k.  The 4x4 determinant (root rows + tip rows) is solved in
    the bounded, row-scaled form ``boundary_matrix_bounded`` (scan + brentq,
    lower end = 0.95 x Dunkerley bound).

    Closed form (second route, asserted to agree): with W = A (cosh - cos) + B (sinh - sin)
    the 2x2 determinant of the tip rows is -2 F,
        F = 1 + cos cosh + mu lam (cos sinh - sin cosh) - s (cos sinh + sin cosh)
            - 2 q sin sinh + (p s - q^2)(1 - cos cosh),   p s - q^2 = mu iota lam^4.
    Checks: F(mu = iota = 0) = 1 + cos cosh (1.8751, 4.6941, 7.8548, 10.9955);
    iota = gamma = 0: 1 + cos cosh + mu lam (cos sinh - sin cosh) (classical tip
    mass, e.g. Blevins, Formulas for Natural Frequency and Mode Shape, beams with
    a tip mass; mu = 1 -> 1.2479); mu = 0: 1 + cos cosh - iota lam^3 (cos sinh + sin cosh);
    lam -> 0 expansion reproduces the quadratic of ``massless_cantilever_tip_body``.
    """
    mu = _nonneg("mu", mu)
    iota = _nonneg("iota", iota)
    gamma = float(gamma)
    lo = 0.95 * _dunkerley_lower_bound(mu, gamma, iota)
    r1 = _scan_roots(lambda x: _det_bounded(x, mu, gamma, iota), n_modes, lo, step)
    r2 = _scan_roots(lambda x: characteristic_closed_form(x, mu, gamma, iota), n_modes, lo, step)
    _assert_same_omegas(
        r1, r2, "euler_bernoulli_tip_body: 4x4 determinant vs closed form", rtol=1e-9
    )
    return r1


def euler_bernoulli_tip_body(EI, rho, l, m, c, J, n_modes, step=_SCAN_STEP):
    """First n_modes clamped natural frequencies [rad/s] of a uniform EB cantilever with a tip body.

    Model: uniform Euler-Bernoulli beam (EI, mass per length rho > 0, length l),
    clamped at x = 0, tip body (m, com offset c beyond the tip along the axis,
    rotary inertia J about its com) rigidly attached at x = l; no rotary
    inertia / shear of the beam, no gravity.  omega = lam^2 sqrt(EI/(rho l^4)),
    lam from ``euler_bernoulli_tip_body_beta_l`` (frequency equation, derivation
    and sources there).  rho -> 0 tends to ``massless_cantilever_tip_body``.
    """
    EI, rho, l = _pos("EI", EI), _pos("rho", rho), _pos("l", l)
    lam = euler_bernoulli_tip_body_beta_l(m / (rho * l), c / l, J / (rho * l**3), n_modes, step)
    return lam**2 * math.sqrt(EI / (rho * l**4))


def euler_bernoulli_tip_body_hub_beta_l(mu, gamma, iota, eta, n_modes, step=_SCAN_STEP):
    """First n_modes nonzero roots lam = beta l of the EB beam + tip body clamped to a free hub.

    eta = J_hub/(rho l^3) in [0, inf] (inf = clamped).  Model: rigid hub
    (radius 0, the beam root on the axis) of inertia J_hub turning freely, small
    motion, no gravity.  u(x, t) = x theta + w(x, t) is the inertial transverse
    displacement (w relative to the rotated root frame), EI u'''' + rho u_tt = 0,
        u(0) = 0,  u_x(0) = theta,  J_hub theta_tt = EI u_xx(0)
    (boundary term -EI u_xx delta u_x at x = 0 of delta V; the beam's root
    moment drives the hub), tip conditions as in the clamped case (the body's
    angle is theta + w_x(l) = u_x(l) and its com displacement u(l) + c u_x(l)).
    Harmonic, dimensionless: U0(0) = 0, U2(0) + eta lam^3 U1(0) = 0.

    Closed form (second route, asserted to agree): the root row is affine in eta,
    so the 4x4 determinant (basis cosh, sinh, cos, sin) is
        det[U0; U2; tip] + eta lam^3 det[U0; U1; tip] = 2 G - 2 eta lam^3 F,
    with F the clamped function and G the pinned-root one (basis W = A sinh + B sin):
        G = (1 - mu iota lam^4)(cos sinh - sin cosh) - 2 s cos cosh
            - 2 q (sin cosh + cos sinh) - 2 p sin sinh.
    Frequency equation: G - eta lam^3 F = 0.  Checks: eta = inf -> F = 0;
    eta = 0, no tip body -> tan lam = tanh lam (3.9266, 7.0686, 10.2102);
    the triple root lam = 0 (rigid rotation) is excluded by starting the scan
    at 0.95 x the clamped Dunkerley bound (the first nonzero hub root is above
    the first clamped root).
    """
    mu = _nonneg("mu", mu)
    iota = _nonneg("iota", iota)
    eta = _nonneg("eta", eta)
    gamma = float(gamma)
    lo = 0.95 * _dunkerley_lower_bound(mu, gamma, iota)
    r1 = _scan_roots(lambda x: _det_bounded(x, mu, gamma, iota, eta), n_modes, lo, step)
    r2 = _scan_roots(
        lambda x: characteristic_hub_closed_form(x, mu, gamma, iota, eta), n_modes, lo, step
    )
    _assert_same_omegas(
        r1, r2, "euler_bernoulli_tip_body_hub: 4x4 determinant vs closed form", rtol=1e-9
    )
    return r1


def euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, J_hub, n_modes, step=_SCAN_STEP):
    """First n_modes nonzero free frequencies [rad/s] of the EB beam + tip body on a free hub.

    Model: the beam of ``euler_bernoulli_tip_body`` clamped (root on the axis,
    hub radius 0) to a rigid hub of inertia J_hub (np.inf allowed = clamped) that
    turns freely (zero torque), small planar motion, no gravity.  Frequency
    equation and derivation: ``euler_bernoulli_tip_body_hub_beta_l``.
    rho -> 0 tends to ``massless_cantilever_tip_body_hub``; J_hub -> inf to
    ``euler_bernoulli_tip_body``.
    """
    EI, rho, l = _pos("EI", EI), _pos("rho", rho), _pos("l", l)
    eta = float(J_hub) / (rho * l**3)
    lam = euler_bernoulli_tip_body_hub_beta_l(
        m / (rho * l), c / l, J / (rho * l**3), eta, n_modes, step
    )
    return lam**2 * math.sqrt(EI / (rho * l**4))


# ==========================================================================
# 5. elastic joint, rigid link
# ==========================================================================
def elastic_joint_rigid_link(k, J_m, J_l):
    """(omega_clamped, omega_free) [rad/s] of a motor - torsion spring - rigid link chain.

    Model: motor inertia J_m (angle theta_m), torsion spring k, rigid link of
    inertia J_l about the joint axis (angle theta_l = theta_m + delta).
    T = 1/2 J_m theta_m_t^2 + 1/2 J_l theta_l_t^2, V = 1/2 k delta^2.
      motor locked:  J_l delta_tt + k delta = 0       ->  omega^2 = k / J_l;
      free:          two-inertia oscillator            ->  omega^2 = k (1/J_m + 1/J_l)
                     (plus the rigid mode omega = 0).
    J_m = inf gives the clamped value; J_m = 0 gives inf for the free one.
    Source: elementary two-mass torsional oscillator (e.g. Den Hartog,
    Mechanical Vibrations, multi-inertia torsional systems).
    """
    k = _pos("k", k)
    J_l = _pos("J_l", J_l)
    J_m = _nonneg("J_m", J_m)
    w_c = math.sqrt(k / J_l)
    w_f = math.inf if J_m == 0.0 else math.sqrt(k * (1.0 / J_m + 1.0 / J_l))
    return w_c, w_f


# ==========================================================================
# 6. elastic joint, hub body, massless cantilever with tip body
# ==========================================================================
def elastic_joint_flexible_link_matrices(k, J_m, J_body, EI, l, m, c, J):
    """(M, K) 4x4 of motor - spring - hub body - massless cantilever - tip body.

    Coordinates q = (theta_m, delta, w, phi): motor angle, joint deflection
    (link side theta_l = theta_m + delta), tip deflection and slope relative to
    the rotated root (root on the joint axis).  With d = l + c:
        T = 1/2 J_m theta_m_t^2 + 1/2 J_body theta_l_t^2
            + 1/2 m (d theta_l_t + w_t + c phi_t)^2 + 1/2 J (theta_l_t + phi_t)^2,
        V = 1/2 k delta^2 + 1/2 [w phi] K_b [w phi]^T.
    With e1 = (1,0,0,0), b = (1,1,0,0), a = (d,d,1,c), g = (1,1,0,1):
        M = J_m e1 e1^T + J_body b b^T + m a a^T + J g g^T,
        i.e. with J_L = J_body + m d^2 + J (link inertia about the joint):
        M = [[J_m + J_L, J_L,  m d,  m d c + J],
             [J_L,       J_L,  m d,  m d c + J],
             [m d,       m d,  m,    m c      ],
             [m d c + J, m d c + J, m c, m c^2 + J]],
        K = diag(0, k, K_b).
    Source: Lagrange's equations, planar rigid-body kinematics.
    """
    k = _nonneg("k", k)
    J_m = _nonneg("J_m", J_m)
    J_body = _nonneg("J_body", J_body)
    m = _nonneg("m", m)
    J = _nonneg("J", J)
    Kb = cantilever_tip_stiffness(EI, l)
    c = float(c)
    d = float(l) + c
    e1 = np.array([1.0, 0, 0, 0])
    b = np.array([1.0, 1, 0, 0])
    a = np.array([d, d, 1.0, c])
    g = np.array([1.0, 1, 0, 1])
    M = J_m * np.outer(e1, e1) + J_body * np.outer(b, b) + m * np.outer(a, a) + J * np.outer(g, g)
    K = np.zeros((4, 4))
    K[1, 1] = k
    K[2:, 2:] = Kb
    return M, K


def elastic_joint_flexible_link(k, J_m, J_body, EI, l, m, c, J):
    """(omega_clamped[3], omega_free[3]) [rad/s], ascending, of the elastic-joint flexible link.

    Model and matrices: ``elastic_joint_flexible_link_matrices`` (k > 0).
      clamped (motor locked, theta_m = 0): K_ee v = omega^2 M_ee v on e = (delta, w, phi);
      free (zero motor torque): the 4x4 problem minus its rigid mode (theta_m = 1, rest 0).
    Route 1: QZ on the full matrices.  Route 2: K_ee positive definite ->
    symmetric-definite problem M v = nu K v, nu = 1/omega^2 (clamped); for the
    free case the cyclic theta_m is condensed first (angular momentum):
    M_c = M_ee - M_em M_me / M_mm with M_mm = J_m + J_L.  Asserted to agree.
    Limits (checked in _selfcheck): k -> inf: clamped -> ``massless_cantilever_tip_body``
    (+ inf), free -> ``massless_cantilever_tip_body_hub`` with J_hub = J_m + J_body (+ inf);
    EI -> inf: ``elastic_joint_rigid_link`` with J_l = J_body + m (l + c)^2 + J (+ 2 inf);
    k -> 0: both -> {0, hub model with J_hub = J_body}; J_m -> inf: free -> clamped;
    J_m -> 0: free -> {hub model with J_hub = J_body, inf}; J_m = 0 exactly is
    evaluated as that limit (the spring's motor end is then torque-free).
    Source: Lagrange's equations.
    """
    M, K = elastic_joint_flexible_link_matrices(k, J_m, J_body, EI, l, m, c, J)
    _pos("k", k)
    Mee, Kee = M[1:, 1:], K[1:, 1:]
    clamped2 = _omegas_flex(Kee, Mee)
    clamped1 = _omegas_qz(Kee, Mee)
    _assert_same_omegas(
        clamped1,
        clamped2,
        "elastic_joint_flexible_link clamped: QZ vs eigh",
        rtol=1e-7,
        atol_sq=1e-10,
        huge=1e5,
    )
    if float(J_m) == 0.0:
        # massless motor: the spring's motor end is force-free -> the spring carries no torque
        free2 = np.sort(
            np.concatenate([massless_cantilever_tip_body_hub(EI, l, m, c, J, J_body), [np.inf]])
        )
        return clamped2, free2
    Mmm = M[0, 0]
    Mc = Mee - np.outer(M[1:, 0], M[0, 1:]) / Mmm
    free2 = _omegas_flex(Kee, Mc)
    free1 = _omegas_qz(K, M, n_rigid=1)
    _assert_same_omegas(
        free1,
        free2,
        "elastic_joint_flexible_link free: QZ vs condensed eigh",
        rtol=1e-7,
        atol_sq=1e-10,
        huge=1e5,
    )
    return clamped2, free2


# ==========================================================================
# independent numerical cross-checks used by _selfcheck
# ==========================================================================
def _rot(a):
    """Planar rotation matrix by the angle a (counter-clockwise)."""
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _kinematic_mass_matrix(point_positions, masses, nq, extra_diag=None, h=1e-6):
    """M = sum_i m_i J_i^T J_i at q = 0, J_i = d r_i/dq by central differences (exact kinematics).

    Source: T = 1/2 sum_i m_i |r_i_t|^2 = 1/2 q_t^T (sum_i m_i J_i^T J_i) q_t (definition of
    the mass matrix of a holonomic system of point masses).  Independent of the
    hand-derived matrices: the positions r_i(q) are the exact nonlinear planar maps.
    """
    M = np.zeros((nq, nq))
    for pos, mi in zip(point_positions, masses):
        Jac = np.zeros((2, nq))
        for j in range(nq):
            dq = np.zeros(nq)
            dq[j] = h
            Jac[:, j] = (pos(dq) - pos(-dq)) / (2 * h)
        M += mi * Jac.T @ Jac
    if extra_diag is not None:
        M += extra_diag
    return M


def _body_points(m, J):
    """Replace the body by two point masses m/2 at +-h (h = sqrt(J/m)) normal to its axis.

    Same mass m, same com, same rotary inertia 2 (m/2) h^2 = J about the com.
    """
    hh = math.sqrt(J / m)
    return [(m / 2, hh), (m / 2, -hh)]


def _kinematic_hub_M(l, m, c, J, J_hub, r=0.0):
    """Mass matrix of model 2 from the exact nonlinear planar kinematics of two point masses."""
    pts = []
    for mi, hh in _body_points(m, J):

        def pos(q, hh=hh):
            th, w, ph = q
            local = np.array([r + l, w]) + _rot(ph) @ np.array([c, hh])
            return _rot(th) @ local

        pts.append((pos, mi))
    return _kinematic_mass_matrix(
        [p for p, _ in pts], [mi for _, mi in pts], 3, np.diag([J_hub, 0.0, 0.0])
    )


def _kinematic_joint_M(J_m, J_body, l, m, c, J):
    """Mass matrix of model 6 from the exact nonlinear planar kinematics of two point masses."""
    pts = []
    for mi, hh in _body_points(m, J):

        def pos(q, hh=hh):
            thm, de, w, ph = q
            local = np.array([l, w]) + _rot(ph) @ np.array([c, hh])
            return _rot(thm + de) @ local

        pts.append((pos, mi))
    M = _kinematic_mass_matrix([p for p, _ in pts], [mi for _, mi in pts], 4)
    M[0, 0] += J_m
    M[:2, :2] += J_body  # hub body turns with theta_m + delta
    return M


def _fe_frequencies(EI, rho, l, m, c, J, J_hub=None, n_el=100, n_modes=4):
    """Hermite-cubic finite-element model (consistent mass) of the beam + tip body (+ hub).

    Element (length h, DOFs w1, th1, w2, th2 with th = dw/dx):
      K_e = EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], [-12, -6h, 12, -6h], [6h, 2h^2, -6h, 4h^2]],
      M_e = rho h/420 [[156, 22h, 54, -13h], [22h, 4h^2, 13h, -3h^2], [54, 13h, 156, -22h],
                       [-13h, -3h^2, -22h, 4h^2]].
    Tip body: ``tip_body_mass_matrix`` added to the last node.  Clamped: w0 = th0 = 0.
    Hub (absolute displacement): w0 = 0, th0 = hub angle with J_hub added to it.
    """
    h = l / n_el
    Ke = (
        EI
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    Me = (
        rho
        * h
        / 420
        * np.array(
            [
                [156, 22 * h, 54, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54, 13 * h, 156, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    nd = 2 * (n_el + 1)
    K = np.zeros((nd, nd))
    M = np.zeros((nd, nd))
    for e in range(n_el):
        sl = slice(2 * e, 2 * e + 4)
        K[sl, sl] += Ke
        M[sl, sl] += Me
    M[-2:, -2:] += tip_body_mass_matrix(m, c, J)
    if J_hub is None:
        keep = np.arange(2, nd)
        n_rigid = 0
    else:
        M[1, 1] += J_hub
        keep = np.arange(1, nd)
        n_rigid = 1
    # inverse iteration form M v = nu (K + sigma M) v, nu = 1/(omega^2 + sigma): the lowest
    # modes are the dominant nu, computed to relative accuracy ~eps (K + sigma M is positive definite)
    sigma = EI / (rho * l**4)
    Kk, Mk = K[np.ix_(keep, keep)], M[np.ix_(keep, keep)]
    nk = len(keep)
    nu = sla.eigh(
        Mk, Kk + sigma * Mk, eigvals_only=True, subset_by_index=[nk - (n_modes + n_rigid), nk - 1]
    )[::-1]
    om2 = 1.0 / nu - sigma
    return np.sqrt(np.clip(om2[n_rigid:], 0, None))


def _classical_tip_mass_roots(mu, n):
    """Roots of 1 + cos cosh + mu lam (cos sinh - sin cosh) = 0 (scaled by 1/cosh)."""
    f = lambda x: 1 / np.cosh(x) + np.cos(x) - mu * x * _sc_minus_cs(x) / np.cosh(x)
    return _scan_roots(f, n, 0.9 * (1 / (1 / 12 + mu / 3)) ** 0.25)


def _classical_tip_inertia_roots(iota, n):
    """Roots of 1 + cos cosh - iota lam^3 (cos sinh + sin cosh) = 0 (scaled by 1/cosh)."""
    f = lambda x: 1 / np.cosh(x) + np.cos(x) - iota * x**3 * (np.cos(x) * np.tanh(x) + np.sin(x))
    return _scan_roots(f, n, 0.9 * (1 / (1 / 12 + iota)) ** 0.25)


def _degenerate(l, m, c, J):
    """True for the body with M proportional to K (c = -l/2, J = m l^2/12): double root of model 1."""
    return m > 0 and abs(c + l / 2) < 1e-12 * l and abs(J - m * l * l / 12) < 1e-12 * m * l * l


def _cos_cosh_roots(n):
    """Roots of 1 + cos t cosh t = 0 to full double accuracy.

    t = (k - 1/2) pi + e with cos t = (-1)^k sin e, so (-1)^(k+1) sin e = sech t, solved for
    the small unknown e (bracket: sign of (-1)^(k+1)).
    """
    out = []
    for k in range(1, n + 1):
        a, sg = (k - 0.5) * math.pi, (-1) ** (k + 1)
        f = lambda e, a=a, sg=sg: sg * math.sin(e) - 1.0 / math.cosh(a + e)
        lo, hi = (0.0, 0.5) if sg > 0 else (-0.5, 0.0)
        out.append(a + brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps))
    return np.array(out)


def _tan_tanh_roots(n):
    """Positive roots of tan t = tanh t: t = (k + 1/4) pi - e, tan(pi/4 - e) = tanh t (small e > 0)."""
    out = []
    for k in range(1, n + 1):
        a = (k + 0.25) * math.pi
        f = lambda e, a=a: (1 - math.tan(e)) / (1 + math.tan(e)) - math.tanh(a - e)
        out.append(a - brentq(f, 0.0, 0.5, xtol=1e-300, rtol=4 * np.finfo(float).eps))
    return np.array(out)


def _rel(a, b):
    """Largest relative discrepancy of finite entries (infs must coincide, huge counts as inf)."""
    a = np.atleast_1d(np.asarray(a, float))
    b = np.atleast_1d(np.asarray(b, float))
    fa, fb = np.isfinite(a), np.isfinite(b)
    if np.any(fa != fb):
        return np.inf
    if not np.any(fa):
        return 0.0
    return float(np.max(np.abs(a[fa] - b[fb]) / np.maximum(np.abs(b[fb]), 1e-300)))


def _selfcheck(verbose=True):
    """Run every special case; print each discrepancy; raise AssertionError on failure.

    Returns {case name: (discrepancy, tolerance)}.
    """
    results = {}

    def check(name, disc, tol):
        results[name] = (disc, tol)
        if verbose:
            flag = "ok  " if disc <= tol else "FAIL"
            print(f"{flag} {disc:10.3e} (tol {tol:.0e})  {name}")

    EI, l, rho = 2.3, 0.7, 0.9
    bodies = [
        (0.8, 0.1, 0.02),
        (0.8, -0.25, 0.02),
        (1.3, 0.0, 0.0),
        (0.0, 0.3, 0.05),
        (0.5, 0.4, 0.0),
        (2.0, -0.35, 2.0 / 12 * 0.7**2),
    ]  # last: near-degenerate (K ~ M) body

    # ---- model 1 -----------------------------------------------------------
    for m, c, J in bodies:
        w = massless_cantilever_tip_body(EI, l, m, c, J)
        F = l / EI * np.array([[l * l / 3, l / 2], [l / 2, 1.0]])  # flexibility, independent of K
        nu = np.sort(np.linalg.eigvals(F @ tip_body_mass_matrix(m, c, J)).real)[::-1]
        wf = np.array([1 / math.sqrt(v) if v > 1e-14 * nu[0] else np.inf for v in nu])
        check(f"1: flexibility route m={m} c={c} J={J}", _rel(w, wf), 1e-9)
    m, c = 0.8, 0.15
    w = massless_cantilever_tip_body(EI, l, m, c, 0.0)
    check(
        "1: J=0 -> omega^2 = 3EI/(m l (l^2+3lc+3c^2)), 2nd inf",
        _rel(w, [math.sqrt(3 * EI / (m * l * (l * l + 3 * l * c + 3 * c * c))), np.inf]),
        1e-12,
    )
    m = 2.0
    w = massless_cantilever_tip_body(EI, l, m, -l / 2, m * l * l / 12)
    check(
        "1: body with M = (m/12) K l^3/EI (c = -l/2, J = m l^2/12): double root 12EI/(m l^3)",
        _rel(w, [math.sqrt(12 * EI / (m * l**3))] * 2),
        1e-7,
    )
    w = massless_cantilever_tip_body(EI, l, 0.0, 0.2, 0.03)
    check(
        "1: m=0 -> omega^2 = EI/(J l), 2nd inf",
        _rel(w, [math.sqrt(EI / (0.03 * l)), np.inf]),
        1e-12,
    )

    # ---- model 2 -----------------------------------------------------------
    for m, c, J in bodies:
        if m > 0 and J > 0:
            for r in (0.0, 0.12):
                Ma, _ = massless_cantilever_tip_body_hub_matrices(
                    EI, l, m, c, J, 0.37, hub_radius=r
                )
                Mk = _kinematic_hub_M(l, m, c, J, 0.37, r)
                check(
                    f"2: M vs exact point-mass kinematics m={m} c={c} J={J} r={r}",
                    float(np.max(np.abs(Ma - Mk)) / np.max(np.abs(Ma))),
                    1e-8,
                )
        w_inf = massless_cantilever_tip_body_hub(EI, l, m, c, J, 1e12)
        check(
            f"2: J_hub -> inf vs model 1, m={m} c={c} J={J}",
            _rel(w_inf, massless_cantilever_tip_body(EI, l, m, c, J)),
            1e-9,
        )
    m, Jh = 0.8, 0.37
    check(
        "2: point mass: omega^2 = 3EI (J_hub + m l^2)/(m l^3 J_hub)",
        _rel(
            massless_cantilever_tip_body_hub(EI, l, m, 0.0, 0.0, Jh)[0],
            math.sqrt(3 * EI * (Jh + m * l * l) / (m * l**3 * Jh)),
        ),
        1e-12,
    )
    J = 0.05
    check(
        "2: rotary only: omega^2 = (EI/l)(J_hub+J)/(J_hub J)",
        _rel(
            massless_cantilever_tip_body_hub(EI, l, 0.0, 0.3, J, Jh)[0],
            math.sqrt(EI / l * (Jh + J) / (Jh * J)),
        ),
        1e-12,
    )

    # ---- model 3 -----------------------------------------------------------
    bare = euler_bernoulli_tip_body_beta_l(0, 0, 0, 4)
    exact = _cos_cosh_roots(4)
    check(
        "3: no tip body vs 1.8751, 4.6941, 7.8548, 10.9955 (4 dp)",
        float(np.max(np.abs(bare - [1.8751, 4.6941, 7.8548, 10.9955]))),
        5e-5,
    )
    check("3: no tip body vs 1+cos cosh=0 roots (16 digits)", _rel(bare, exact), 1e-12)
    r1 = euler_bernoulli_tip_body_beta_l(1.0, 0, 0, 1)[0]
    check("3: tip mass mu=1 -> 1.2479 (abs, 4 dp)", abs(r1 - 1.2479), 5e-5)
    for mu in (0.1, 1.0, 5.0, 100.0):
        check(
            f"3: tip mass only mu={mu} vs classical equation",
            _rel(euler_bernoulli_tip_body_beta_l(mu, 0, 0, 4), _classical_tip_mass_roots(mu, 4)),
            1e-12,
        )
    for io in (0.01, 0.1, 1.0):
        check(
            f"3: tip rotary inertia only iota={io} vs classical equation",
            _rel(
                euler_bernoulli_tip_body_beta_l(0, 0.0, io, 4), _classical_tip_inertia_roots(io, 4)
            ),
            1e-12,
        )
    for m, c, J in bodies:
        w_fe = _fe_frequencies(EI, rho, l, m, c, J, n_el=100)
        check(
            f"3: vs Hermite FE (100 el, 4 modes) m={m} c={c} J={J}",
            _rel(euler_bernoulli_tip_body(EI, rho, l, m, c, J, 4), w_fe),
            1e-6,
        )
        w_fine = euler_bernoulli_tip_body(EI, rho, l, m, c, J, 6, step=_SCAN_STEP / 5)
        check(
            f"3: 5x finer scan finds the same 6 roots m={m} c={c} J={J}",
            _rel(euler_bernoulli_tip_body(EI, rho, l, m, c, J, 6), w_fine),
            1e-12,
        )
        if (m > 0 or J > 0) and not _degenerate(l, m, c, J):
            # (skipped for the K ~ M body: model 1 has a double root there, which the
            #  continuum splits by O(rho); a sign-change scan cannot resolve that split)
            rho0 = 1e-9 * max(m, J) / l
            n0 = 2 if (m > 0 and J > 0) else 1
            check(
                f"3: rho -> 0 (rho l/m ~ 1e-9) vs model 1, m={m} c={c} J={J}",
                _rel(
                    euler_bernoulli_tip_body(EI, rho0, l, m, c, J, n0),
                    massless_cantilever_tip_body(EI, l, m, c, J)[:n0],
                ),
                1e-7,
            )
    try:  # sibling independent reference (tip point mass only), if importable
        from tests.independent import euler_bernoulli as _eb

        for mu in (0.0, 0.7, 3.0):
            check(
                f"3: vs sibling euler_bernoulli.clamped_free_beta_L mu={mu}",
                _rel(euler_bernoulli_tip_body_beta_l(mu, 0, 0, 4), _eb.clamped_free_beta_L(mu, 4)),
                1e-11,
            )
            check(
                f"4: vs sibling euler_bernoulli.hub_free_beta_L eta=0.4 mu={mu}",
                _rel(
                    euler_bernoulli_tip_body_hub_beta_l(mu, 0, 0, 0.4, 4),
                    _eb.hub_free_beta_L(0.4, mu, 4),
                ),
                1e-11,
            )
    except ImportError:
        if verbose:
            print("skip sibling module tests.independent.euler_bernoulli (not importable)")

    # ---- model 4 -----------------------------------------------------------
    pinned = _tan_tanh_roots(4)
    check(
        "4: J_hub=0, no tip body vs tan = tanh roots",
        _rel(euler_bernoulli_tip_body_hub_beta_l(0, 0, 0, 0.0, 4), pinned),
        1e-12,
    )
    Jh = 0.37
    for m, c, J in bodies:
        wc = euler_bernoulli_tip_body(EI, rho, l, m, c, J, 5)
        check(
            f"4: J_hub = inf (exact) vs model 3, m={m} c={c} J={J}",
            _rel(euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, np.inf, 5), wc),
            1e-12,
        )
        check(
            f"4: J_hub -> inf (eta=1e12) vs model 3, m={m} c={c} J={J}",
            _rel(euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, 1e12 * rho * l**3, 5), wc),
            1e-9,
        )
        wh = euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, Jh, 5)
        inter = bool(
            np.all(wc[:4] <= wh[:4] * (1 + 1e-12)) and np.all(wh[:4] <= wc[1:5] * (1 + 1e-12))
        )
        check(
            f"4: interlacing clamped_k <= hub_k <= clamped_k+1, m={m} c={c} J={J}",
            0.0 if inter else 1.0,
            0.0,
        )
        w_fe = _fe_frequencies(EI, rho, l, m, c, J, J_hub=Jh, n_el=100)
        check(
            f"4: vs Hermite FE (100 el, 4 modes) J_hub={Jh} m={m} c={c} J={J}",
            _rel(euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, Jh, 4), w_fe),
            1e-6,
        )
        check(
            f"4: J_hub=0 vs Hermite FE (100 el, 4 modes), m={m} c={c} J={J}",
            _rel(
                euler_bernoulli_tip_body_hub(EI, rho, l, m, c, J, 0.0, 4),
                _fe_frequencies(EI, rho, l, m, c, J, J_hub=0.0, n_el=100),
            ),
            1e-6,
        )
        for Jh0 in (Jh, 0.0):
            m2 = massless_cantilever_tip_body_hub(EI, l, m, c, J, Jh0)
            n0 = int(np.sum(np.isfinite(m2)))
            if n0 == 0:
                continue
            rho0 = 1e-9 * max(m, J) / l
            check(
                f"4: rho -> 0 (rho l/m ~ 1e-9) vs model 2 ({n0} finite), J_hub={Jh0} m={m} c={c} J={J}",
                _rel(euler_bernoulli_tip_body_hub(EI, rho0, l, m, c, J, Jh0, n0), m2[:n0]),
                1e-7,
            )

    # ---- model 5 -----------------------------------------------------------
    k, Jm, Jl = 40.0, 0.02, 0.3
    wc, wf = elastic_joint_rigid_link(k, Jm, Jl)
    Mr = np.array([[Jm + Jl, Jl], [Jl, Jl]])  # (theta_m, delta)
    Kr = np.diag([0.0, k])
    check("5: clamped vs 1x1 eigenproblem", _rel(wc, math.sqrt(k / Jl)), 1e-14)
    check("5: free vs 2x2 QZ", _rel(wf, _omegas_qz(Kr, Mr, n_rigid=1)[0]), 1e-10)
    check(
        "5: J_m -> inf: free -> clamped", _rel(elastic_joint_rigid_link(k, 1e14, Jl)[1], wc), 1e-12
    )

    # ---- model 6 -----------------------------------------------------------
    k, Jm, Jb = 40.0, 0.02, 0.05
    for m, c, J in bodies:
        Jl = Jb + m * (l + c) ** 2 + J
        if m > 0 and J > 0:
            Ma, _ = elastic_joint_flexible_link_matrices(k, Jm, Jb, EI, l, m, c, J)
            check(
                f"6: M vs exact point-mass kinematics m={m} c={c} J={J}",
                float(
                    np.max(np.abs(Ma - _kinematic_joint_M(Jm, Jb, l, m, c, J))) / np.max(np.abs(Ma))
                ),
                1e-8,
            )
        # k -> inf
        wc6, wf6 = elastic_joint_flexible_link(1e10, Jm, Jb, EI, l, m, c, J)
        m1 = massless_cantilever_tip_body(EI, l, m, c, J)
        m2 = massless_cantilever_tip_body_hub(EI, l, m, c, J, Jm + Jb)
        nf = int(np.sum(np.isfinite(m1)))
        check(f"6: k -> inf clamped vs model 1, m={m} c={c} J={J}", _rel(wc6[:nf], m1[:nf]), 1e-7)
        nf2 = int(np.sum(np.isfinite(m2)))
        check(
            f"6: k -> inf free vs model 2 (J_hub = J_m + J_body), m={m} c={c} J={J}",
            _rel(wf6[:nf2], m2[:nf2]),
            1e-7,
        )
        # EI -> inf
        wc6, wf6 = elastic_joint_flexible_link(k, Jm, Jb, 1e12, l, m, c, J)
        r5 = elastic_joint_rigid_link(k, Jm, Jl)
        check(
            f"6: EI -> inf vs model 5 (J_l = J_body + m d^2 + J), m={m} c={c} J={J}",
            max(_rel(wc6[0], r5[0]), _rel(wf6[0], r5[1])),
            1e-9,
        )
        # k -> 0
        wc6, wf6 = elastic_joint_flexible_link(1e-10, Jm, Jb, EI, l, m, c, J)
        m2b = massless_cantilever_tip_body_hub(EI, l, m, c, J, Jb)
        nb = int(np.sum(np.isfinite(m2b)))
        check(
            f"6: k -> 0 clamped -> (sqrt(k/J_L), model 2 with J_hub = J_body), m={m} c={c} J={J}",
            max(_rel(wc6[0], math.sqrt(1e-10 / Jl)), _rel(wc6[1 : 1 + nb], m2b[:nb])),
            1e-7,
        )
        check(
            f"6: k -> 0 free -> (sqrt(k(1/J_m + 1/J_L)), model 2 with J_hub = J_body), m={m} c={c} J={J}",
            max(
                _rel(wf6[0], math.sqrt(1e-10 * (1 / Jm + 1 / Jl))), _rel(wf6[1 : 1 + nb], m2b[:nb])
            ),
            1e-7,
        )
        # J_m -> inf, J_m -> 0
        wc6, wf6 = elastic_joint_flexible_link(k, 1e12, Jb, EI, l, m, c, J)
        check(f"6: J_m -> inf: free -> clamped, m={m} c={c} J={J}", _rel(wf6, wc6), 1e-9)
        wc6, wf6 = elastic_joint_flexible_link(k, 1e-12, Jb, EI, l, m, c, J)
        wc7, wf7 = elastic_joint_flexible_link(k, 0.0, Jb, EI, l, m, c, J)
        check(
            f"6: J_m -> 0: free -> (model 2 with J_hub = J_body, inf), m={m} c={c} J={J}",
            _rel(wf6[:nb], m2b[:nb]),
            1e-6,
        )
        check(
            f"6: J_m = 0 exact branch vs J_m = 1e-12, m={m} c={c} J={J}",
            _rel(wf7[:nb], wf6[:nb]),
            1e-6,
        )

    bad = {k_: v for k_, v in results.items() if not v[0] <= v[1]}
    worst = max(results.items(), key=lambda kv: kv[1][0] / kv[1][1] if kv[1][1] > 0 else kv[1][0])
    if verbose:
        print(
            f"{len(results)} checks, {len(bad)} failed; worst relative to tolerance: {worst[0]} "
            f"({worst[1][0]:.3e} / {worst[1][1]:.0e})"
        )
    if bad:
        raise AssertionError(f"tip_body self-check failed: {bad}")
    return results


if __name__ == "__main__":
    _selfcheck()
