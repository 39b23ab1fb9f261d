"""Compliance of a chain of massless, axially rigid beams carrying point masses.

This is the Holzer-style step of Section 4.2: the links are massless, so the
only loads they carry are the point forces applied at the lumped masses, and
their massless tip rotations (slopes, twist) can be condensed statically.

The derivation uses Castigliano's second theorem on the complementary energy
of the whole chain instead of a typed-in stiffness matrix:

* the internal moment at a section ``r(s) = root + s t`` of a beam is the
  moment of every force applied downstream of it,
  ``M(s) = sum_k (p_k - r(s)) x f_k``;
* an Euler-Bernoulli beam, rigid in shear and in extension, stores
  ``U* = 1/2 int_0^l M(s)^T F M(s) ds`` with
  ``F = t t^T / GJ + (I - t t^T) / EI`` (equal bending stiffness in both
  planes, torsion about the axis ``t``);
* the displacements of the load points are ``d = dU*/df``, so the flexibility
  of the chain with the joints locked is ``C = d^2 U* / df^2``.

The lumped masses can only move in the directions the beams allow (the links
are axially rigid).  Writing the admissible displacements as ``d = D e`` with
``e`` the elastic coordinates, the generalised forces are ``D^T f`` and the
flexibility in ``e`` is ``C_e = D^+ C D^+^T`` with ``D^+ = (D^T D)^-1 D^T``.
:func:`condense` checks the consistency condition ``C = D C_e D^T`` (every
deformation the loads can produce is admissible) before returning.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sp

__all__ = [
    "Beam",
    "section_moment",
    "complementary_energy",
    "flexibility",
    "condense",
]


@dataclass(frozen=True)
class Beam:
    """A massless straight beam of the chain.

    Attributes
    ----------
    root : sympy.Matrix
        Position of the clamped root (3x1), in any frame fixed to the arm.
    axis : sympy.Matrix
        Unit vector along the beam (3x1), from root to tip.
    length : sympy.Expr
        Length [m].
    EI : sympy.Expr
        Bending stiffness, the same in both bending planes [N m^2].
    GJ : sympy.Expr
        Torsional stiffness about ``axis`` [N m^2].
    loads : tuple of int
        Indices of the load points carried by this beam (those at or beyond
        its tip along the chain).
    """

    root: sp.Matrix
    axis: sp.Matrix
    length: sp.Expr
    EI: sp.Expr
    GJ: sp.Expr
    loads: tuple[int, ...]


def section_moment(
    beam: Beam, s: sp.Symbol, points: Sequence[sp.Matrix], forces: Sequence[sp.Matrix]
) -> sp.Matrix:
    """Internal moment (3x1) at arc length ``s`` of ``beam``.

    The moment about the section centre of every force the beam carries.
    """
    r = beam.root + s * beam.axis
    m = sp.zeros(3, 1)
    for k in beam.loads:
        m += (points[k] - r).cross(forces[k])
    return m


def complementary_energy(
    beams: Sequence[Beam], points: Sequence[sp.Matrix], forces: Sequence[sp.Matrix]
) -> sp.Expr:
    """Complementary energy ``U*`` of the chain under the point ``forces``."""
    s = sp.Symbol("s", nonnegative=True)
    total = sp.Integer(0)
    for beam in beams:
        t = beam.axis
        tt = t * t.T
        F = tt / beam.GJ + (sp.eye(3) - tt) / beam.EI
        m = section_moment(beam, s, points, forces)
        density = sp.expand((m.T * F * m)[0, 0])
        total += sp.integrate(density, (s, 0, beam.length)) / 2
    return total


def flexibility(beams: Sequence[Beam], points: Sequence[sp.Matrix]) -> sp.Matrix:
    """Flexibility matrix ``C`` (3N x 3N) of the load points, joints locked.

    ``C[3i + a, 3j + b]`` is the displacement of point ``i`` in direction
    ``a`` per unit force at point ``j`` in direction ``b`` [m/N].
    """
    n = len(points)
    fsym = sp.symbols(f"f0:{3 * n}")
    forces = [sp.Matrix(fsym[3 * k : 3 * k + 3]) for k in range(n)]
    energy = sp.expand(complementary_energy(beams, points, forces))
    return sp.hessian(energy, fsym)


def condense(
    C: sp.Matrix, D: sp.Matrix, simplify: Callable[[sp.Expr], sp.Expr] = sp.cancel
) -> sp.Matrix:
    """Flexibility in the elastic coordinates ``e`` where ``d = D e``.

    Parameters
    ----------
    C : sympy.Matrix
        Flexibility of the load points (3N x 3N), from :func:`flexibility`.
    D : sympy.Matrix
        Admissible displacements of the load points per unit elastic
        coordinate (3N x m), full column rank.

    Returns
    -------
    sympy.Matrix
        ``C_e`` (m x m) with ``C = D C_e D^T``; its inverse is the stiffness.

    Raises
    ------
    ValueError
        If the loads can produce a deformation that ``D`` cannot represent.
    """
    DtD = (D.T * D).applyfunc(simplify)
    Dplus = (DtD.inv() * D.T).applyfunc(simplify)
    Ce = (Dplus * C * Dplus.T).applyfunc(simplify)
    residual = (C - D * Ce * D.T).applyfunc(simplify)
    if residual != sp.zeros(*C.shape):
        raise ValueError(
            "the elastic coordinates do not span the deformations of the chain: "
            "C - D C_e D^T is not zero"
        )
    return Ce
