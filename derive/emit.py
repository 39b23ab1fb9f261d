"""SymPy -> CasADi Python source printer.

Each :class:`FunctionSpec` becomes a factory ``def NAME() -> ca.Function`` in
the generated module: named SX inputs, one unpacking line per symbol that is
actually used, common subexpressions (``sympy.cse``) as local variables, and
the outputs assembled with their structural zeros left out.  Like PyDy's code
generators, it refuses to print an expression with a free symbol that is not
an input.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.str import StrPrinter

__all__ = ["Input", "Slice", "FunctionSpec", "CasadiPrinter", "emit_function", "emit_module"]


@dataclass(frozen=True)
class Input:
    """A vector input of a generated Function.

    ``symbols[i]`` is bound to ``name[i]``; ``derived`` maps auxiliary
    symbols (e.g. ``c2``) to their definition in terms of the input symbols
    (e.g. ``cos(theta2)``), printed once when used.
    """

    name: str
    symbols: tuple[sp.Symbol, ...]
    doc: str
    derived: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()


@dataclass(frozen=True)
class Slice:
    """Rows and columns of another matrix: printed as a slice of that matrix's builder."""

    parent: sp.Matrix
    rows: tuple[int, ...]
    cols: tuple[int, ...]
    #: the parent's builder is ``_<name>`` (when no plain Function names it first)
    name: str | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.rows), len(self.cols)


@dataclass(frozen=True)
class FunctionSpec:
    name: str
    doc: str
    inputs: tuple[Input, ...]
    outputs: tuple[tuple[str, sp.Matrix | Slice], ...]
    extra_doc: tuple[str, ...] = field(default=())
    #: CasADi source lines run after the SymPy outputs (``out_<name>``) are built
    post: tuple[str, ...] = field(default=())
    #: (output name, local variable, shape) returned instead of the SymPy outputs
    returns: tuple[tuple[str, str, str], ...] | None = None


#: A rational constant with a numerator or denominator beyond this is printed as the nearest
#: double (the constants a tilted axis or a non-right fixed rotation brings in are rationals
#: of double precision, and their products grow beyond what Python's casadi can take).
BIG_RATIONAL = 10**15


class CasadiPrinter(StrPrinter):
    """Print SymPy expressions as Python source over ``casadi`` SX values."""

    def doprint(self, expr):  # type: ignore[override]
        big = {
            r: sp.Float(r, 17)
            for r in getattr(expr, "atoms", lambda *_: ())(sp.Rational)
            if abs(r.p) > BIG_RATIONAL or r.q > BIG_RATIONAL
        }
        return super().doprint(expr.xreplace(big) if big else expr)

    _functions = {"sin", "cos", "tan", "exp", "log", "sqrt", "atan2", "fabs"}

    def _print_Function(self, expr: sp.Function) -> str:
        name = expr.func.__name__
        if name == "Abs":
            name = "fabs"
        if name not in self._functions:
            raise ValueError(f"no CasADi counterpart for the function {name!r}")
        return f"ca.{name}({', '.join(self._print(a) for a in expr.args)})"

    _print_Abs = _print_Function

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp == sp.Rational(1, 2):
            return f"ca.sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"1/ca.sqrt({self._print(base)})"
        return super()._print_Pow(expr, rational)

    def _print_Pi(self, expr: sp.Expr) -> str:
        return "ca.pi"

    def _print_Exp1(self, expr: sp.Expr) -> str:
        return "ca.exp(1)"

    def _print_Rational(self, expr: sp.Rational) -> str:
        if expr.q == 1:
            return str(expr.p)
        return f"({expr.p}/{expr.q})"

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))


def _indent(lines: Sequence[str], n: int = 4) -> list[str]:
    return [(" " * n + ln) if ln else "" for ln in lines]


@dataclass
class _Builder:
    """One matrix, printed once as a builder ``def NAME(inputs) -> ca.SX`` of the module."""

    name: str
    inputs: tuple[Input, ...]
    matrix: sp.Matrix
    source: str = ""


def _needed_inputs(mat: sp.Matrix, inputs: Sequence[Input]) -> tuple[Input, ...]:
    """The smallest inputs of a Function that ``mat``'s free symbols need, in its order.

    An input whose symbols begin another's (``theta`` of ``q = [theta, e]``) is
    preferred, so a builder of the joint angles serves Functions of ``q`` and of
    ``theta`` alike.
    """
    free = mat.free_symbols
    out = []
    for inp in inputs:
        own = set(inp.symbols) | {s for s, _ in inp.derived}
        if not free & own:
            continue
        out.append(inp)
    return tuple(out)


def _builder_source(b: _Builder, printer: CasadiPrinter) -> str:
    """Source of a builder: unpack the used symbols, the common subexpressions, the entries."""
    r, c = b.matrix.shape
    symmetric = r == c and all(b.matrix[i, j] == b.matrix[j, i] for i in range(r) for j in range(i))
    # a symmetric matrix: its upper triangle, mirrored (half the expressions to print)
    cells = [(i, j) for i in range(r) for j in range(i if symmetric else 0, c)]
    flat = [b.matrix[i, j] for i, j in cells]
    replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("x"), order="canonical")
    allowed: set[sp.Symbol] = set()
    derived: dict[sp.Symbol, sp.Expr] = {}
    for inp in b.inputs:
        allowed.update(inp.symbols)
        derived.update(dict(inp.derived))
    used: set[sp.Symbol] = set()
    defined: set[sp.Symbol] = set()
    for sym, expr in replacements:
        used |= expr.free_symbols - defined
        defined.add(sym)
    for expr in reduced:
        used |= expr.free_symbols - defined
    used_derived = {s for s in used if s in derived}
    for s in used_derived:
        used |= derived[s].free_symbols
    missing = used - allowed - set(derived)
    if missing:
        names = ", ".join(sorted(map(str, missing)))
        raise ValueError(f"{b.name}: free symbols not among the inputs: {names}")
    body: list[str] = []
    for inp in b.inputs:
        for i, s in enumerate(inp.symbols):
            if s in used:
                body.append(f"{s} = {inp.name}[{i}]")
        for s, d in inp.derived:
            if s in used_derived:
                body.append(f"{s} = {printer.doprint(d)}")
    for sym, expr in replacements:
        body.append(f"{sym} = {printer.doprint(expr)}")
    body.append(f"out = ca.SX({r}, {c})")
    for (i, j), e in zip(cells, reduced):
        if e != 0:
            body.append(f"out[{i}, {j}] = {printer.doprint(e)}")
            if symmetric and i != j:
                body.append(f"out[{j}, {i}] = out[{i}, {j}]")
    body.append("return out")
    args = ", ".join(f"{inp.name}: ca.SX" for inp in b.inputs)
    lines = [f"def {b.name}({args}) -> ca.SX:"]
    lines += _indent(
        [f'"""The {r}x{c} matrix of {b.name[1:]} (its common subexpressions x0, ...)."""']
    )
    lines += _indent(body)
    return "\n".join(lines) + "\n"


def _call(b: _Builder, inputs: Sequence[Input]) -> str:
    """The call of builder ``b`` from a Function of ``inputs`` (a prefix of an input is sliced)."""
    args = []
    for need in b.inputs:
        for inp in inputs:
            if inp.symbols == need.symbols:
                args.append(inp.name)
                break
            if inp.symbols[: len(need.symbols)] == need.symbols:
                args.append(f"{inp.name}[:{len(need.symbols)}]")
                break
        else:  # pragma: no cover - the builder's inputs come from the Function's
            raise ValueError(f"{b.name}: no input of the Function carries {need.name}")
    return f"{b.name}({', '.join(args)})"


class _Builders:
    """The matrices of a module's Functions, each distinct one printed once."""

    def __init__(self, inputs: Sequence[Input]) -> None:
        #: every input any Function has, narrowest first (``theta`` before ``q``)
        self.inputs = sorted(dict.fromkeys(inputs), key=lambda i: len(i.symbols))
        self.by_key: dict[sp.ImmutableMatrix, _Builder] = {}
        self.names: set[str] = set()

    def get(
        self, spec: FunctionSpec, out_name: str, mat: sp.Matrix, name: str | None = None
    ) -> _Builder:
        key = sp.ImmutableMatrix(mat)
        if key in self.by_key:
            return self.by_key[key]
        inputs = self._inputs(mat, spec)
        name = f"_{name or f'{spec.name}_{out_name}'}"
        while name in self.names:
            name += "_"
        self.names.add(name)
        b = _Builder(name, inputs, mat)
        self.by_key[key] = b
        return b

    def _inputs(self, mat: sp.Matrix, spec: FunctionSpec) -> tuple[Input, ...]:
        need = _needed_inputs(mat, spec.inputs)
        out = []
        for inp in need:
            # the narrowest input whose symbols begin this one's and hold what mat uses
            free = mat.free_symbols
            for cand in self.inputs:
                own = set(cand.symbols) | {s for s, _ in cand.derived}
                if (
                    inp.symbols[: len(cand.symbols)] == cand.symbols
                    and (free & (set(inp.symbols) | {s for s, _ in inp.derived})) <= own
                ):
                    out.append(cand)
                    break
            else:  # pragma: no cover
                out.append(inp)
        return tuple(dict.fromkeys(out))


def _factory_source(spec: FunctionSpec, builders: _Builders) -> str:
    """Source of the factory function of one Function (its matrices from the builders)."""
    allowed = {str(s) for inp in spec.inputs for s in inp.symbols}
    allowed |= {str(s) for inp in spec.inputs for s, _ in inp.derived}
    body: list[str] = []
    for inp in spec.inputs:
        body.append(f'{inp.name} = ca.SX.sym("{inp.name}", {len(inp.symbols)})')
    out_names = []
    shapes = []
    for name, mat in spec.outputs:
        local = f"out_{name}"
        if local in allowed:
            raise ValueError(f"{spec.name}: output variable {local} shadows a symbol")
        out_names.append(local)
        shapes.append(mat.shape)
        if isinstance(mat, Slice):
            call = _call(builders.get(spec, name, mat.parent, mat.name), spec.inputs)
            if (mat.rows, mat.cols) != tuple(tuple(range(k)) for k in mat.parent.shape):
                call += f"[{list(mat.rows)!r}, {list(mat.cols)!r}]"
        else:
            call = _call(builders.get(spec, name, mat), spec.inputs)
        body.append(f"{local} = {call}")
    body.extend(spec.post)
    in_list = ", ".join(i.name for i in spec.inputs)
    in_names = ", ".join(f'"{i.name}"' for i in spec.inputs)
    if spec.returns is None:
        out_list = ", ".join(out_names)
        out_str = ", ".join(f'"{n}"' for n, _ in spec.outputs)
        out_doc = [f"    {name} ({r}x{c})" for (name, _), (r, c) in zip(spec.outputs, shapes)]
    else:
        out_list = ", ".join(local for _, local, _ in spec.returns)
        out_str = ", ".join(f'"{n}"' for n, _, _ in spec.returns)
        out_doc = [f"    {n} ({shape})" for n, _, shape in spec.returns]
    body.append(
        f'return ca.Function("{spec.name}", [{in_list}], [{out_list}], [{in_names}], [{out_str}])'
    )
    doc = [f'"""{spec.doc}', ""]
    doc.append("Inputs:")
    for inp in spec.inputs:
        doc.append(f"    {inp.name} ({len(inp.symbols)}): {inp.doc}")
    doc.append("Outputs:")
    doc.extend(out_doc)
    doc.extend(spec.extra_doc)
    doc.append('"""')
    lines = [f"def {spec.name}() -> ca.Function:"]
    lines += _indent(doc)
    lines += _indent(body)
    return "\n".join(lines) + "\n"


def emit_function(spec: FunctionSpec) -> str:
    """Source of the factory of one Function with the builders of its matrices before it."""
    builders = _Builders([i for i in spec.inputs])
    factory = _factory_source(spec, builders)
    printer = CasadiPrinter()
    parts = [_builder_source(b, printer) for b in builders.by_key.values()]
    return "\n\n".join([*parts, factory])


def emit_module(header: str, preamble: str, specs: Sequence[FunctionSpec]) -> str:
    """A whole generated module: header docstring, preamble, the builders, the factories.

    Each distinct matrix of the Functions (``M(q)`` serves five of them, the
    compliance eight) is common-subexpression-eliminated and printed once, as a
    builder ``_NAME(inputs) -> ca.SX`` that the factories call: the module's
    size and its derivation grow with the matrices, not with the Functions.
    """
    builders = _Builders([i for s in specs for i in s.inputs])
    # a matrix that is all of a plain Function (one output, nothing after) is named after it
    for s in specs:
        if s.returns is None and not s.post and len(s.outputs) == 1:
            out_name, mat = s.outputs[0]
            if not isinstance(mat, Slice):
                builders.get(s, out_name, mat, s.name)
    factories = [_factory_source(s, builders) for s in specs]
    printer = CasadiPrinter()
    parts = [header.rstrip() + "\n", preamble.rstrip() + "\n"]
    parts += [_builder_source(b, printer) for b in builders.by_key.values()]
    parts += factories
    return "\n\n".join(parts)
