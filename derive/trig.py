"""Exact normal form of polynomials in the cosines and sines of joint angles.

Every joint angle ``theta_k`` is carried as the pair of polynomial symbols
``c_k = cos theta_k``, ``s_k = sin theta_k``.  An expression that is
polynomial in those pairs (with any rational dependence on the parameters)
has a unique representative modulo the ideal ``(s_k^2 + c_k^2 - 1)``: expand,
then rewrite every ``s_k^a`` as ``s_k^(a mod 2) (1 - c_k^2)^(a div 2)``.  The
leading terms ``s_k^2`` are coprime, so these generators are a Groebner basis
and the result is ``0`` exactly when the expression vanishes identically in
the angles: zero tests (the decoupling proofs) are exact.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import sympy as sp
from sympy.polys.domains import QQ
from sympy.polys.rings import PolyElement, PolyRing

__all__ = ["TrigPair", "PolyForm", "normal", "derivative", "to_trig"]


@dataclass(frozen=True)
class TrigPair:
    """The symbols standing for ``cos`` and ``sin`` of one angle."""

    angle: sp.Symbol
    c: sp.Symbol
    s: sp.Symbol


def normal(expr: sp.Expr, pairs: Sequence[TrigPair]) -> sp.Expr:
    """The unique normal form of ``expr`` modulo ``c^2 + s^2 - 1`` per pair."""
    expr = sp.expand(expr)
    if expr == 0:
        return sp.Integer(0)
    present = expr.free_symbols
    subs = {}
    for pr in pairs:
        if pr.s in present:
            subs[pr.s] = pr
    if not subs:
        return expr
    gens = list(subs)
    poly = sp.Poly(expr, *gens)
    total = []
    for monom, coeff in poly.terms():
        term = coeff
        for g, a in zip(gens, monom):
            if a:
                pr = subs[g]
                term = term * g ** (a % 2) * (1 - pr.c**2) ** (a // 2)
        total.append(term)
    return sp.expand(sp.Add(*total))


def derivative(expr: sp.Expr, var: sp.Symbol, pairs: Sequence[TrigPair]) -> sp.Expr:
    """d expr / d var, where a joint angle enters through its pair ``(c, s)``."""
    d = sp.diff(expr, var)
    for pr in pairs:
        if pr.angle == var:
            d += -pr.s * sp.diff(expr, pr.c) + pr.c * sp.diff(expr, pr.s)
    return d


def to_trig(expr: sp.Expr, pairs: Sequence[TrigPair]) -> sp.Expr:
    """Replace ``c_k, s_k`` by ``cos(theta_k), sin(theta_k)``."""
    return expr.subs(
        {x: f for pr in pairs for x, f in ((pr.c, sp.cos(pr.angle)), (pr.s, sp.sin(pr.angle)))}
    )


class PolyForm:
    """The same normal form in exact sparse polynomial arithmetic (``sympy.polys.rings``).

    For expressions that are polynomials over the rationals in ``symbols`` (the
    inertia and gravity terms: masses and lengths, the pairs ``c, s``, the
    coordinates), products and sums in the ring cost a fraction of SymPy's
    ``expand`` of the same products; :meth:`reduce` applies
    ``s^2 = 1 - c^2`` and :meth:`expr` gives the SymPy expression, the same
    one :func:`normal` gives.  :meth:`poly` raises ``ValueError`` for an
    expression outside the ring (a ``1/EI``, an irrational constant): the
    caller then uses :func:`normal`.
    """

    def __init__(self, symbols: Iterable[sp.Symbol], pairs: Sequence[TrigPair]) -> None:
        self.ring = PolyRing(tuple(symbols), QQ)
        index = {g: i for i, g in enumerate(self.ring.symbols)}
        self.pairs = [
            (index[pr.s], index[pr.c], self.ring.gens[index[pr.c]])
            for pr in pairs
            if pr.s in index and pr.c in index
        ]
        # the generators and their indices: ``diff`` by an index, not by a generator
        # (the ring looks a generator up by comparing it with each one in turn)
        self.angle = {
            pr.angle: (
                self.ring.gens[index[pr.c]],
                index[pr.c],
                self.ring.gens[index[pr.s]],
                index[pr.s],
            )
            for pr in pairs
            if pr.s in index and pr.c in index
        }
        self.gen = index

    def poly(self, expr: sp.Expr) -> PolyElement:
        """``expr`` as an element of the ring (``ValueError`` when it is not one)."""
        return self.ring.from_expr(expr)

    def derivative(self, p: PolyElement, var: sp.Symbol) -> PolyElement:
        """d p / d var, a joint angle through its pair (as :func:`derivative`)."""
        if var in self.angle:
            c, ic, s, is_ = self.angle[var]
            return -s * p.diff(ic) + c * p.diff(is_)
        if var in self.gen:
            return p.diff(self.gen[var])
        return self.ring.zero

    def reduce(self, p: PolyElement) -> PolyElement:
        """The representative with every ``s_k`` of degree at most one.

        Term by term: ``s^a = s^(a mod 2) (1 - c^2)^(a div 2)``, the binomial expansion
        of the power written out on the exponents (no products of polynomials).
        """
        if not any(m[i] >= 2 for m in p.itermonoms() for i, _, _ in self.pairs):
            return p
        terms = dict(p.iterterms())
        for i_s, i_c, _ in self.pairs:
            if not any(m[i_s] >= 2 for m in terms):
                continue
            out: dict = {}
            for monom, coeff in terms.items():
                a = monom[i_s]
                if a < 2:
                    out[monom] = out.get(monom, 0) + coeff
                    continue
                half, rest = divmod(a, 2)
                base = list(monom)
                base[i_s] = rest
                binom = 1
                for k in range(half + 1):
                    m = list(base)
                    m[i_c] += 2 * k
                    key = tuple(m)
                    term = coeff * binom if k % 2 == 0 else -coeff * binom
                    out[key] = out.get(key, 0) + term
                    binom = binom * (half - k) // (k + 1)
            terms = {m: v for m, v in out.items() if v}
        return self.ring(terms) if terms else self.ring.zero

    def expr(self, p: PolyElement) -> sp.Expr:
        """The SymPy expression of a reduced ring element."""
        return p.as_expr()
