"""Independent reference: a 3D finite-element (frame) model of a flexmodel description.

This module is a cross-check for the project's model.  It is written from the
description format (docs/robots.md and the specification of the new elements:
bodies, offsets, rpy rotations, axis vectors, prismatic and elastic joints) and
from linear structural mechanics only
it shares no code or algorithm with
``derive/``, ``generated/``, ``flexmodel/`` or ``tests/independent/chain_reference.py``.
The project's model lumps the chain symbolically (Castigliano compliance, elastic
coordinates of the mass nodes)
this one is a plain assembled frame model:

Method
------
* Rigid geometry at the configuration ``q0`` (joint coordinates by name: rad for a
  revolute joint, m for a prismatic one
  elastic deformation zero).
* Nodes with 6 dofs each, ``(u_x, u_y, u_z, th_x, th_y, th_z)`` in BASE axes (small
  translations and small rotations): the base
  both sides of every joint (the
  upstream node and the downstream, link-side node)
  every segment end of every
  link
  the end point of every offset / rotation element.  Lumped masses and bodies
  sit on the current node.
* Extra scalar dofs per joint: its motor coordinate ``q`` and, for an elastic joint,
  its deflection ``delta``.  The link side moves by ``q + delta`` relative to the
  motor side: relative rotation ``a (q + delta)`` (revolute) or relative translation
  ``a (q + delta)`` (prismatic) with ``a`` the joint axis in base axes, everything
  else rigid.
* A link segment A -> B (length L, local axes ex, ey, t = columns of the current
  frame) is a 3D Euler-Bernoulli beam element.  Its six deformation measures are the
  motion of B relative to the rigid-body motion of A, in local axes:
  ``d = R^T (u_B - u_A - th_A x (L t))``, ``phi = R^T (th_B - th_A)``.  The exact
  stiffness of a massless end-loaded beam (identical to the cubic-Hermite element)
  is, per bending plane, ``EI/L^3 [[12, -6L], [-6L, 4L^2]]`` on
  ``(d_x, phi_y)`` with EIy (bending ABOUT y deflects along x) and on
  ``(d_y, -phi_x)`` with EIx, and ``GJ/L`` on ``phi_z``.  ``d_z = 0`` (axially
  rigid) and every measure of a direction without stiffness are CONSTRAINTS.
  A rigid link, an offset and a fixed rotation constrain all six measures.
* All constraints are collected in one matrix ``C`` (``C x = 0``) and eliminated
  exactly by its null space ``x = T z`` (SVD
  the dimension is checked against the
  count of independent constraints of the tree).  Clamped case: the base node and
  every motor coordinate are constrained to zero.  Free case: only the base node.
* Masses: a point mass m contributes ``m I3`` on its node's translations; a body
  the 6x6 rigid-body mass matrix ``m G^T G + diag(0, I_c)`` with
  ``G = [I3, -skew(c)]``, ``c = R com``, ``I_c = R I R^T``; a joint's ``inertia``
  (motor inertia, or actuator mass for a prismatic joint) sits on its motor
  coordinate only.  The mass matrix is kept as a square-root factor ``M = F^T F``.
* Massless dofs are condensed exactly: the SVD of ``F T`` splits ``z`` into the
  range of the mass (singular values above 1e-10 of the largest) and its null
  space, which is eliminated statically (``K_aa - K_ab K_bb^+ K_ba``
  a direction
  with neither mass nor stiffness drops out).  Mass-normalising the remaining
  coordinates gives a standard symmetric eigenproblem for ``omega^2``.
* FREE case: the joints' rigid-body modes have ``omega = 0``; their number is the
  rank of the mass on the motions of the chain made entirely rigid (one per joint
  that moves some mass)
  that many lowest eigenvalues are checked to be ~0 and
  dropped.
* No gravity in the stiffness.

API
---
``frequencies(toml_text, config, case="clamped", params=None)`` -> sorted nonzero
natural frequencies [rad/s] (numpy array).  ``mode_count(...)`` -> their number.
``analyse(...)`` -> a dict with the frequencies and the intermediate counts.
``_selfcheck()`` validates the model against closed forms derived by hand.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import scipy.linalg as sla

__all__ = ["frequencies", "mode_count", "analyse"]

MASS_RTOL = (
    1e-10  # relative singular value of the mass square-root factor below which a dof is massless
)
STIFF_RTOL = 1e-12  # relative eigenvalue of K_bb below which a massless direction has no stiffness
ZERO_RTOL = 1e-9  # |omega^2| of a free-case rigid-body mode relative to the largest omega^2

_JOINT_KEYS = {"joint", "axis", "type", "inertia", "servo_gain", "stiffness", "damping"}
_LINK_KEYS = {
    "link",
    "length",
    "EI",
    "GJ",
    "tip_mass",
    "mass_per_length",
    "segments",
    "coordinates",
}
_FIXED_KEYS = {"fixed", "angle_deg"}
_BODY_KEYS = {"body", "mass", "com", "inertia"}
_FRAME_KEYS = {"offset", "rpy_deg"}


# ----------------------------------------------------------------------------- geometry
def _skew(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _rot(axis, angle):
    """Right-handed rotation by `angle` about the unit vector `axis` (Rodrigues)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    S = _skew(a)
    return np.eye(3) + math.sin(angle) * S + (1.0 - math.cos(angle)) * (S @ S)


_UNIT = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


# ----------------------------------------------------------------------------- description
class _Values:
    def __init__(self, table, overrides):
        self.table = {}
        for name, entry in table.items():
            self.table[name] = float(entry["value"] if isinstance(entry, dict) else entry)
        for name, value in (overrides or {}).items():
            if name not in self.table:
                raise KeyError(f"unknown parameter {name!r}")
            self.table[name] = float(value)

    def __call__(self, v):
        if isinstance(v, bool):
            raise TypeError(f"not a quantity: {v!r}")
        if isinstance(v, (int, float)):
            return float(v)
        if isinstance(v, str):
            s = v.strip()
            if s in self.table:
                return self.table[s]
            if s.startswith("-") and s[1:].strip() in self.table:
                return -self.table[s[1:].strip()]
            try:
                return float(s)
            except ValueError:
                raise KeyError(f"unknown parameter {v!r}") from None
        raise TypeError(f"not a quantity: {v!r}")

    def vec(self, v, n):
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise ValueError(f"expected a list of {n} values, got {v!r}")
        return np.array([self(x) for x in v], float)


def _axis(spec, val):
    if isinstance(spec, str):
        if spec not in _UNIT:
            raise ValueError(f"axis {spec!r}")
        return np.array(_UNIT[spec])
    a = val.vec(spec, 3)
    n = np.linalg.norm(a)
    if not n > 0:
        raise ValueError(f"zero axis {spec!r}")
    return a / n


# ----------------------------------------------------------------------------- assembly
class _Frame:
    """The assembled frame model (full dofs, constraints, stiffness, mass factor)."""

    def __init__(self):
        self.ndof = 0
        self.node_pos = []  # base-frame position of each node
        self.node_dof = []  # first dof index of each node (6 consecutive)
        self.C = []  # constraint rows: dict index -> coefficient
        self.Kterms = []  # (rows: list of dicts, k matrix)
        self.Frows = []  # mass square-root rows: dict index -> coefficient
        self.deform = []  # deformation measures (rows) that a rigid chain would lock
        self.joints = []  # names of joints
        self.n_expected_constraints = 0

    # dofs --------------------------------------------------------------------
    def node(self, pos):
        self.node_pos.append(np.array(pos, float))
        self.node_dof.append(self.ndof)
        self.ndof += 6
        return len(self.node_pos) - 1

    def scalar(self):
        self.ndof += 1
        return self.ndof - 1

    def u(self, n, i):
        return self.node_dof[n] + i

    def th(self, n, i):
        return self.node_dof[n] + 3 + i

    # rows --------------------------------------------------------------------
    @staticmethod
    def _add(row, idx, c):
        if c != 0.0:
            row[idx] = row.get(idx, 0.0) + c

    def relative(self, A, B):
        """Rows (base axes) of d = u_B - u_A - th_A x r and phi = th_B - th_A, r = p_B - p_A."""
        r = self.node_pos[B] - self.node_pos[A]
        Sr = _skew(r)  # -th x r = r x th = Sr th
        d, p = [], []
        for i in range(3):
            row = {}
            self._add(row, self.u(B, i), 1.0)
            self._add(row, self.u(A, i), -1.0)
            for j in range(3):
                self._add(row, self.th(A, j), Sr[i, j])
            d.append(row)
            row = {}
            self._add(row, self.th(B, i), 1.0)
            self._add(row, self.th(A, i), -1.0)
            p.append(row)
        return d, p

    @staticmethod
    def combine(rows, coeffs):
        out = {}
        for row, c in zip(rows, coeffs):
            if c == 0.0:
                continue
            for k, v in row.items():
                out[k] = out.get(k, 0.0) + c * v
        return out

    def constrain(self, row):
        self.C.append(row)
        self.n_expected_constraints += 1

    def rigid(self, A, B):
        d, p = self.relative(A, B)
        for row in d + p:
            self.constrain(row)

    def beam(self, A, B, R, L, EIx, EIy, GJ):
        d, p = self.relative(A, B)
        dl = [self.combine(d, R[:, i]) for i in range(3)]  # local components
        pl = [self.combine(p, R[:, i]) for i in range(3)]
        self.constrain(dl[2])  # axially rigid
        kb = lambda EI: EI / L**3 * np.array([[12.0, -6.0 * L], [-6.0 * L, 4.0 * L * L]])
        # bending about local y (EIy): deflection along x, slope +phi_y
        if EIy is None:
            self.constrain(dl[0])
            self.constrain(pl[1])
        else:
            self.Kterms.append(([dl[0], pl[1]], kb(EIy)))
            self.deform += [dl[0], pl[1]]
        # bending about local x (EIx): deflection along y, slope -phi_x
        if EIx is None:
            self.constrain(dl[1])
            self.constrain(pl[0])
        else:
            self.Kterms.append(([dl[1], {k: -v for k, v in pl[0].items()}], kb(EIx)))
            self.deform += [dl[1], pl[0]]
        if GJ is None:
            self.constrain(pl[2])
        else:
            self.Kterms.append(([pl[2]], np.array([[GJ / L]])))
            self.deform += [pl[2]]

    def joint(self, name, U, D, a_base, prismatic, inertia, stiffness, clamped):
        q = self.scalar()
        dofs = [q]
        if stiffness is not None:
            dl = self.scalar()
            dofs.append(dl)
            self.Kterms.append(([{dl: 1.0}], np.array([[stiffness]])))
            self.deform.append({dl: 1.0})
        d, p = self.relative(U, D)
        for i in range(3):
            for rows, active in ((d, prismatic), (p, not prismatic)):
                row = dict(rows[i])
                if active:
                    for s in dofs:
                        self._add(row, s, -a_base[i])
                self.constrain(row)
        if clamped:
            self.constrain({q: 1.0})
        if inertia:
            self.Frows.append({q: math.sqrt(inertia)})
        self.joints.append(name)

    def point_mass(self, n, m):
        if m:
            s = math.sqrt(m)
            for i in range(3):
                self.Frows.append({self.u(n, i): s})

    def body(self, n, m, c, Ic):
        # v_com = u' + th' x c = u' - skew(c) th'
        s = math.sqrt(m)
        Sc = _skew(c)
        for i in range(3):
            row = {self.u(n, i): s}
            for j in range(3):
                self._add(row, self.th(n, j), -s * Sc[i, j])
            self.Frows.append(row)
        Ic = 0.5 * (Ic + Ic.T)
        lam, Q = np.linalg.eigh(Ic)
        scale = max(float(np.max(np.abs(lam))), 0.0)
        if np.any(lam < -1e-12 * max(scale, 1e-300)):
            raise ValueError(f"body inertia is not positive semi-definite: eigenvalues {lam}")
        for k in range(3):
            if lam[k] > 0.0:
                r = math.sqrt(lam[k]) * Q[:, k]
                row = {}
                for j in range(3):
                    self._add(row, self.th(n, j), r[j])
                self.Frows.append(row)

    # dense matrices ------------------------------------------------------------
    def dense(self, rows):
        A = np.zeros((len(rows), self.ndof))
        for i, row in enumerate(rows):
            for k, v in row.items():
                A[i, k] += v
        return A

    def stiffness(self):
        K = np.zeros((self.ndof, self.ndof))
        for rows, k in self.Kterms:
            B = self.dense(rows)
            K += B.T @ k @ B
        return K


def _build(desc, config, case, params):
    if case not in ("clamped", "free"):
        raise ValueError(f"case must be 'clamped' or 'free', not {case!r}")
    clamped = case == "clamped"
    val = _Values(desc.get("parameters", {}), params)
    chain = desc.get("chain")
    if not chain:
        raise ValueError("the description has no [[chain]]")
    config = dict(config or {})
    joint_names = [el["joint"] for el in chain if "joint" in el]
    unknown = set(config) - set(joint_names)
    if unknown:
        raise KeyError(f"unknown joint coordinates in config: {sorted(unknown)}")

    fr = _Frame()
    o = np.zeros(3)
    R = np.eye(3)
    cur = fr.node(o)
    for i in range(6):  # the base is clamped
        fr.constrain({fr.u(cur, i) if i < 3 else fr.th(cur, i - 3): 1.0})

    for el in chain:
        keys = set(el)
        if "joint" in el:
            _check(keys, _JOINT_KEYS, el)
            if "axis" not in el:
                raise ValueError(f"joint {el['joint']!r} has no axis")
            a = R @ _axis(el["axis"], val)
            kind = el.get("type", "revolute")
            if kind not in ("revolute", "prismatic"):
                raise ValueError(f"joint type {kind!r}")
            prismatic = kind == "prismatic"
            q0 = float(config.get(el["joint"], 0.0))
            inertia = val(el["inertia"]) if "inertia" in el else 0.0
            stiffness = val(el["stiffness"]) if "stiffness" in el else None
            if prismatic:
                o = o + a * q0
            else:
                R = _rot(a, q0) @ R  # = R @ Rot(axis_local, q0)
            D = fr.node(o)
            fr.joint(el["joint"], cur, D, a, prismatic, inertia, stiffness, clamped)
            cur = D
        elif "link" in el:
            _check(keys, _LINK_KEYS, el)
            L = val(el["length"])
            EI = el.get("EI")
            if EI is None:
                EIx = EIy = None
            elif isinstance(EI, (list, tuple)):
                if len(EI) != 2:
                    raise ValueError(f"EI of {el['link']!r}: one value or two")
                EIx, EIy = val(EI[0]), val(EI[1])
            else:
                EIx = EIy = val(EI)
            GJ = val(el["GJ"]) if "GJ" in el else None
            N = int(el.get("segments", 1))
            if N < 1:
                raise ValueError("segments >= 1")
            rho = val(el["mass_per_length"]) if "mass_per_length" in el else 0.0
            tip = val(el["tip_mass"]) if "tip_mass" in el else 0.0
            fr.point_mass(cur, rho * L / (2 * N))  # root half-segment, on the root point
            t = R[:, 2]
            for k in range(1, N + 1):
                B = fr.node(o + t * (k * L / N))
                fr.beam(cur, B, R, L / N, EIx, EIy, GJ)
                fr.point_mass(B, rho * L / N if k < N else rho * L / (2 * N) + tip)
                cur = B
            o = o + t * L
        elif "fixed" in el:
            _check(keys, _FIXED_KEYS, el)
            R = R @ _rot(_axis(el["fixed"], val), math.radians(val(el["angle_deg"])))
            B = fr.node(o)
            fr.rigid(cur, B)
            cur = B
        elif "body" in el:
            _check(keys, _BODY_KEYS, el)
            m = val(el["mass"])
            com = val.vec(el["com"], 3) if "com" in el else np.zeros(3)
            I6 = val.vec(el["inertia"], 6) if "inertia" in el else np.zeros(6)
            Ixx, Iyy, Izz, Ixy, Ixz, Iyz = I6
            I_loc = np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])
            fr.body(cur, m, R @ com, R @ I_loc @ R.T)
        elif keys & _FRAME_KEYS:
            _check(keys, _FRAME_KEYS, el)
            if "offset" in el:
                o = o + R @ val.vec(el["offset"], 3)
            if "rpy_deg" in el:
                roll, pitch, yaw = (math.radians(x) for x in val.vec(el["rpy_deg"], 3))
                R = R @ _rot(_UNIT["z"], yaw) @ _rot(_UNIT["y"], pitch) @ _rot(_UNIT["x"], roll)
            B = fr.node(o)
            fr.rigid(cur, B)
            cur = B
        else:
            raise ValueError(f"unknown chain element {el!r}")
    return fr


def _check(keys, allowed, el):
    bad = keys - allowed
    if bad:
        raise ValueError(f"unknown keys {sorted(bad)} in chain element {el!r}")


# ----------------------------------------------------------------------------- solution
def _nullspace(C, ndof, expected_rank):
    if C.shape[0] == 0:
        return np.eye(ndof)
    U, s, Vh = np.linalg.svd(C)
    rank = int(np.sum(s > 1e-10 * s[0]))
    if rank != expected_rank:
        raise AssertionError(
            f"constraint rank {rank}, expected {expected_rank} (dependent constraints)"
        )
    if rank < len(s) and s[rank] > 1e-12 * s[0]:
        raise AssertionError("constraint rank is not clean")
    return Vh[rank:].T


def _psd_pinv(A, rtol):
    if A.size == 0:
        return A.copy()
    A = 0.5 * (A + A.T)
    w, Q = np.linalg.eigh(A)
    top = max(float(np.max(np.abs(w))), 0.0)
    if top == 0.0:
        return np.zeros_like(A)
    if np.min(w) < -1e-9 * top:
        raise AssertionError("stiffness on the massless dofs is not positive semi-definite")
    keep = w > rtol * top
    return (Q[:, keep] / w[keep]) @ Q[:, keep].T


def _massive_basis(F, T):
    """SVD of the mass square-root factor on the coordinates z: (V_mass, s, V_massless)."""
    A = F @ T
    if A.shape[0] == 0:
        n = T.shape[1]
        return np.zeros((n, 0)), np.zeros(0), np.eye(n)
    U, s, Vh = np.linalg.svd(A, full_matrices=True)
    smax = s[0] if s.size else 0.0
    r = int(np.sum(s > MASS_RTOL * smax)) if smax > 0 else 0
    V = Vh.T
    return V[:, :r], s[:r], V[:, r:]


def analyse(toml_text, config, case="clamped", params=None):
    """The full analysis: a dict with 'frequencies' [rad/s] and the intermediate counts."""
    desc = tomllib.loads(toml_text) if isinstance(toml_text, str) else dict(toml_text)
    fr = _build(desc, config, case, params)
    C = fr.dense(fr.C)
    T = _nullspace(C, fr.ndof, fr.n_expected_constraints)
    K = fr.stiffness()
    F = fr.dense(fr.Frows)
    Kz = T.T @ K @ T
    Va, s, Vb = _massive_basis(F, T)
    Kaa = Va.T @ Kz @ Va
    Kab = Va.T @ Kz @ Vb
    Kbb = Vb.T @ Kz @ Vb
    Kc = Kaa - Kab @ _psd_pinv(Kbb, STIFF_RTOL) @ Kab.T
    Ky = Kc / s[:, None] / s[None, :]
    w2 = np.sort(np.linalg.eigvalsh(0.5 * (Ky + Ky.T))) if s.size else np.zeros(0)

    # rigid-body modes expected in the free case: the motions of the chain made rigid
    n_zero = 0
    if case == "free" and w2.size:
        Cr = fr.dense(fr.C + fr.deform)
        Tr = _nullspace(Cr, fr.ndof, fr.n_expected_constraints + len(fr.deform))
        if Tr.shape[1]:
            sr = np.linalg.svd(F @ Tr, compute_uv=False)
            n_zero = int(np.sum(sr > MASS_RTOL * sr[0])) if sr.size and sr[0] > 0 else 0
    top = float(np.max(np.abs(w2))) if w2.size else 0.0
    if n_zero:
        zeros = w2[:n_zero]
        if np.any(np.abs(zeros) > ZERO_RTOL * top):
            raise AssertionError(
                f"free case: the {n_zero} rigid-body modes are not ~0: omega^2 = {zeros}"
            )
    rest = w2[n_zero:]
    if rest.size and rest[0] <= ZERO_RTOL * top:
        raise AssertionError(
            f"unexpected zero / negative omega^2 {rest[0]} (a mechanism or an indefinite model)"
        )
    return {
        "frequencies": np.sqrt(rest),
        "n_zero_modes": n_zero,
        "zero_omega2": w2[:n_zero],
        "n_joints": len(fr.joints),
        "n_nodes": len(fr.node_pos),
        "n_dofs": fr.ndof,
        "n_constraints": fr.n_expected_constraints,
        "n_independent": T.shape[1],
        "n_massive": s.size,
    }


def frequencies(toml_text, config, case="clamped", params=None):
    """Sorted nonzero natural frequencies [rad/s] of the linear model at `config`.

    `config` maps joint coordinate names to values (rad / m
    missing joints are 0);
    `case` is "clamped" (motor coordinates locked) or "free" (joint coordinates free,
    motor inertias included, the zero-frequency rigid-body modes dropped)
    `params`
    overrides parameter values by name.
    """
    return analyse(toml_text, config, case, params)["frequencies"]


def mode_count(toml_text, config, case="clamped", params=None):
    """The number of nonzero natural frequencies."""
    return int(frequencies(toml_text, config, case, params).size)


# ----------------------------------------------------------------------------- self-check
def _toml(params, chain):
    lines = ['name = "selfcheck"', "", "[parameters]"]
    for k, v in params.items():
        lines.append(f'{k} = {{ value = {v!r}, unit = "-", doc = "" }}')
    for el in chain:
        lines += ["", "[[chain]]"]
        for k, v in el.items():
            lines.append(f"{k} = {_tv(v)}")
    return "\n".join(lines) + "\n"


def _tv(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_tv(x) for x in v) + "]"
    return repr(float(v))


def _gen_eig(K, M):
    return np.sort(np.sqrt(sla.eigh(np.asarray(K, float), np.asarray(M, float), eigvals_only=True)))


def _selfcheck(verbose=True):
    """Compare with closed forms derived by hand; return {case: worst relative discrepancy}."""
    results = {}

    def compare(label, got, want, rtol=1e-9):
        got = np.sort(np.asarray(got, float))
        want = np.sort(np.asarray(want, float))
        if got.shape != want.shape:
            raise AssertionError(
                f"{label}: {got.size} frequencies, expected {want.size}: {got} vs {want}"
            )
        err = float(np.max(np.abs(got - want) / np.abs(want))) if want.size else 0.0
        results[label] = err
        if verbose:
            print(f"{label:70s} {err:.2e}  {np.array2string(got, precision=6)}")
        if not err <= rtol:
            raise AssertionError(f"{label}: {got} vs {want} (rel {err:.3e})")

    # 1. massless cantilever with a tip mass: omega^2 = 3 EI / (m l^3), per bending plane;
    #    axially rigid and torsion massless -> exactly two frequencies, at any orientation.
    l, EIx, EIy, m = 0.7, 30.0, 12.0, 1.3
    p = dict(l=l, EIx=EIx, EIy=EIy, m=m, GJ=20.0, J=0.5)
    ch = [dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ", tip_mass="m")]
    want = np.sqrt([3 * EIx / (m * l**3), 3 * EIy / (m * l**3)])
    compare("1 cantilever + tip mass", frequencies(_toml(p, ch), {}), want)
    ch2 = [
        dict(joint="q1", axis=[0.3, -0.5, 0.8], inertia="J"),
        dict(offset=[0.1, 0.2, -0.3], rpy_deg=[20.0, -35.0, 50.0]),
        dict(fixed="x", angle_deg=17.0),
    ] + ch
    compare(
        "1b same, behind a locked joint, an offset and rotations",
        frequencies(_toml(p, ch2), {"q1": 0.77}),
        want,
    )
    # with 'segments' but no distributed mass: the same
    ch3 = [dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ", tip_mass="m", segments=3)]
    compare("1c same, 3 massless segments", frequencies(_toml(p, ch3), {}), want)

    # 2. bending-torsion coupling: tip mass m at P = tip + e ex (rigid offset).  Tip loads
    #    from a force F at P: Mx = 0, My = -e Fz, Mz = e Fy.  Cantilever flexibility:
    #    [d_x, phi_y] = [[l^3/3, l^2/2], [l^2/2, l]] [Fx, My] / EIy, phi_z = Mz l / GJ,
    #    d_y = Fy l^3 / (3 EIx), d_z = 0.  u_P = d + phi x (e ex) = d + e (0, phi_z, -phi_y):
    #    P_y = Fy (l^3/(3 EIx) + e^2 l / GJ); [P_x, P_z] = [[l^3/3, -e l^2/2], [-e l^2/2, e^2 l]] [Fx, Fz] / EIy.
    e, GJ = 0.15, 8.0
    p = dict(l=l, EIx=EIx, EIy=EIy, m=m, GJ=GJ, e=e)
    ch = [
        dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ"),
        dict(offset=["e", 0.0, 0.0]),
        dict(body="tip", mass="m"),
    ]
    cxz = np.array([[l**3 / 3, -e * l**2 / 2], [-e * l**2 / 2, e * e * l]]) / EIy
    want = np.concatenate(
        [
            [1 / math.sqrt(m * (l**3 / (3 * EIx) + e * e * l / GJ))],
            np.sqrt(np.linalg.eigvalsh(np.linalg.inv(cxz) / m)),
        ]
    )
    compare("2 cantilever + offset tip mass (bending-torsion)", frequencies(_toml(p, ch), {}), want)

    # 3. tip body: mass m, com at c along the axis, inertia diag(Jx, Jy, Jz) about the com.
    #    x-z plane (EIy): dofs (d_x, phi_y), x_c = d_x + c phi_y:
    #       M = [[m, m c], [m c, m c^2 + Jy]], K = EIy/l^3 [[12, -6l], [-6l, 4l^2]];
    #    y-z plane (EIx): dofs (d_y, s = -phi_x), y_c = d_y + c s: the same with Jx, EIx;
    #    torsion: omega^2 = GJ / (l Jz).
    c, Jx, Jy, Jz = 0.12, 0.011, 0.02, 0.007
    p = dict(l=l, EIx=EIx, EIy=EIy, m=m, GJ=GJ, c=c, Jx=Jx, Jy=Jy, Jz=Jz)
    ch = [
        dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ"),
        dict(body="tip", mass="m", com=[0.0, 0.0, "c"], inertia=["Jx", "Jy", "Jz", 0.0, 0.0, 0.0]),
    ]
    kb = lambda EI: EI / l**3 * np.array([[12, -6 * l], [-6 * l, 4 * l * l]])
    Mb = lambda J: np.array([[m, m * c], [m * c, m * c * c + J]])
    want = np.concatenate(
        [_gen_eig(kb(EIy), Mb(Jy)), _gen_eig(kb(EIx), Mb(Jx)), [math.sqrt(GJ / (l * Jz))]]
    )
    compare(
        "3 cantilever + tip body (rotary inertia, com offset)", frequencies(_toml(p, ch), {}), want
    )
    # the same body described in a rotated frame (rpy), com and tensor transformed by hand
    # back: in the rotated frame R' = Rz(yaw) Ry(pitch) Rx(roll), com' = R'^T com, I' = R'^T I R'.
    rpy = (25.0, -40.0, 70.0)
    Rp = (
        _rot(_UNIT["z"], math.radians(rpy[2]))
        @ _rot(_UNIT["y"], math.radians(rpy[1]))
        @ _rot(_UNIT["x"], math.radians(rpy[0]))
    )
    comp = Rp.T @ np.array([0.0, 0.0, c])
    Ip = Rp.T @ np.diag([Jx, Jy, Jz]) @ Rp
    ch = [
        dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ"),
        dict(rpy_deg=list(rpy)),
        dict(
            body="tip",
            mass="m",
            com=list(comp),
            inertia=[Ip[0, 0], Ip[1, 1], Ip[2, 2], Ip[0, 1], Ip[0, 2], Ip[1, 2]],
        ),
    ]
    compare("3b same body given in an rpy-rotated frame", frequencies(_toml(p, ch), {}), want)

    # 4. motor J_m - spring k - rigid body J_l (elastic revolute joint):
    #    clamped omega^2 = k / J_l, free omega^2 = k (1/J_m + 1/J_l).
    #    The body: mass mb at com r ex from the joint point, Izz_b: J_l = Izz_b + mb r^2.
    Jm, k, mb, r, Izb = 0.3, 450.0, 2.0, 0.25, 0.04
    Jl = Izb + mb * r * r
    p = dict(Jm=Jm, k=k, mb=mb, r=r, Izb=Izb)
    ch = [
        dict(joint="q1", axis="z", inertia="Jm", stiffness="k"),
        dict(
            body="load", mass="mb", com=["r", 0.0, 0.0], inertia=[0.01, 0.02, "Izb", 0.0, 0.0, 0.0]
        ),
    ]
    compare("4 elastic joint, clamped", frequencies(_toml(p, ch), {"q1": 0.4}), [math.sqrt(k / Jl)])
    a4 = analyse(_toml(p, ch), {"q1": 0.4}, "free")
    if a4["n_zero_modes"] != 1:
        raise AssertionError("4: one rigid-body mode expected")
    compare("4 elastic joint, free", a4["frequencies"], [math.sqrt(k * (1 / Jm + 1 / Jl))])
    # same about a skew axis vector, after an offset and a rotation (the load's inertia about
    # that axis, with the load given in the joint frame: J_l = a^T I a + mb |a x com|^2 ... choose
    # the com on a line through the joint point normal to a and I isotropic: J_l = I0 + mb r^2)
    ax = np.array([1.0, 2.0, -2.0]) / 3.0
    nrm = np.cross(ax, [0.0, 0.0, 1.0])
    nrm /= np.linalg.norm(nrm)
    I0 = 0.03
    p = dict(Jm=Jm, k=k, mb=mb, I0=I0)
    ch = [
        dict(offset=[0.2, -0.1, 0.5], rpy_deg=[10.0, 20.0, 30.0]),
        dict(joint="q1", axis=list(ax * 2.0), inertia="Jm", stiffness="k"),
        dict(body="load", mass="mb", com=list(nrm * r), inertia=["I0", "I0", "I0", 0.0, 0.0, 0.0]),
    ]
    Jl = I0 + mb * r * r
    compare(
        "4b elastic joint about an axis vector, clamped",
        frequencies(_toml(p, ch), {"q1": -1.1}),
        [math.sqrt(k / Jl)],
    )
    compare(
        "4b elastic joint about an axis vector, free",
        frequencies(_toml(p, ch), {"q1": -1.1}, "free"),
        [math.sqrt(k * (1 / Jm + 1 / Jl))],
    )

    # 5. hub J_h about z carrying a cantilever along base x (fixed y 90 deg) with a tip mass m.
    #    In-plane: tip y = l theta + w, T = 1/2 J_h theta'^2 + 1/2 m (l theta' + w')^2,
    #    V = 1/2 kb w^2, kb = 3 EI/l^3 with EI = EIx (the in-plane deflection is along local y).
    #    clamped omega^2 = kb/m; free omega^2 = kb (J_h + m l^2) / (m J_h).  Out of plane (along
    #    the hub axis, EIy): 3 EIy/(m l^3) in both cases.
    Jh = 0.4
    p = dict(l=l, EIx=EIx, EIy=EIy, m=m, GJ=GJ, Jh=Jh)
    ch = [
        dict(joint="q1", axis="z", inertia="Jh"),
        dict(fixed="y", angle_deg=90.0),
        dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ", tip_mass="m"),
    ]
    kbx, kby = 3 * EIx / l**3, 3 * EIy / l**3
    compare(
        "5 hub + cantilever + tip mass, clamped",
        frequencies(_toml(p, ch), {"q1": 0.3}),
        np.sqrt([kbx / m, kby / m]),
    )
    M5 = np.array([[Jh + m * l * l, m * l], [m * l, m]])
    K5 = np.diag([0.0, kbx])
    # 2-dof closed form: det(K - w^2 M) = 0 -> w^2 = kb (J_h + m l^2) / (m J_h) (and 0)
    w2 = kbx * (Jh + m * l * l) / (m * Jh)
    chk = np.linalg.det(K5 - w2 * M5) / (kbx * Jh)
    if abs(chk) > 1e-12:
        raise AssertionError("5: closed form does not solve the 2-dof determinant")
    compare(
        "5 hub + cantilever + tip mass, free",
        frequencies(_toml(p, ch), {"q1": 0.3}, "free"),
        np.sqrt([w2, kby / m]),
    )
    # 5a: a trailing joint with no inertia and no mass beyond it is a massless, stiffness-free
    #     dof: it adds no rigid-body mode and changes nothing (free case)
    a5 = analyse(
        _toml(p, ch + [dict(joint="q9", axis="x"), dict(link="stub", length=0.2, EI="EIx")]),
        {"q1": 0.3},
        "free",
    )
    if (a5["n_joints"], a5["n_zero_modes"]) != (2, 1):
        raise AssertionError(
            f"5a: {a5['n_joints']} joints, {a5['n_zero_modes']} rigid-body modes, expected 2, 1"
        )
    compare(
        "5a same + a trailing massless joint and link, free",
        a5["frequencies"],
        np.sqrt([w2, kby / m]),
    )
    # 5b: the hub elastic (k, motor inertia Jh): in-plane, the joint spring (k / l^2 at the tip)
    #     in series with the beam (kb): k_eff = 1 / (l^2/k + 1/kb); clamped omega^2 = k_eff / m,
    #     free: motor (mass Jh / l^2 at the lever) - k_eff - m: omega^2 = k_eff (1/m + l^2/Jh).
    p["k"] = k
    ch[0] = dict(joint="q1", axis="z", inertia="Jh", stiffness="k")
    keff = 1 / (l * l / k + 1 / kbx)
    compare(
        "5b elastic hub + cantilever, clamped",
        frequencies(_toml(p, ch), {"q1": 0.3}),
        np.sqrt([keff / m, kby / m]),
    )
    compare(
        "5b elastic hub + cantilever, free",
        frequencies(_toml(p, ch), {"q1": 0.3}, "free"),
        np.sqrt([keff * (1 / m + l * l / Jh), kby / m]),
    )

    # 6. prismatic joint (actuator mass m_a) carrying a mass m on a spring k:
    #    clamped omega^2 = k/m; free omega^2 = k (1/m_a + 1/m).
    ma, ms, kp = 3.0, 1.2, 2.0e3
    p = dict(ma=ma, ms=ms, kp=kp)
    ch = [
        dict(fixed="x", angle_deg=-30.0),
        dict(joint="s", type="prismatic", axis=[1.0, 1.0, 0.0], inertia="ma", stiffness="kp"),
        dict(body="load", mass="ms", com=[0.1, 0.2, 0.3], inertia=[0.1, 0.2, 0.3, 0.01, 0.0, 0.02]),
    ]
    compare(
        "6 prismatic elastic joint + mass, clamped",
        frequencies(_toml(p, ch), {"s": 0.35}),
        [math.sqrt(kp / ms)],
    )
    compare(
        "6 prismatic elastic joint + mass, free",
        frequencies(_toml(p, ch), {"s": 0.35}, "free"),
        [math.sqrt(kp * (1 / ma + 1 / ms))],
    )
    # 6b: rigid prismatic joint along x (actuator mass m_a) carrying a vertical cantilever with
    #     a tip mass: the x-bending (EIy) is a spring kb between m_a and m, y-bending (EIx) not coupled.
    p = dict(ma=ma, m=m, l=l, EIx=EIx, EIy=EIy)
    ch = [
        dict(joint="s", type="prismatic", axis="x", inertia="ma"),
        dict(link="b", length="l", EI=["EIx", "EIy"], tip_mass="m"),
    ]
    compare(
        "6b prismatic joint + cantilever, clamped",
        frequencies(_toml(p, ch), {"s": -0.2}),
        np.sqrt([kbx / m, kby / m]),
    )
    compare(
        "6b prismatic joint + cantilever, free",
        frequencies(_toml(p, ch), {"s": -0.2}, "free"),
        np.sqrt([kby * (1 / m + 1 / ma), kbx / m]),
    )

    # 7. cantilever with two lumped segments (mass_per_length rho, tip mass): nodes at l/2
    #    (rho l/2) and l (rho l/4 + m_t), root rho l/4 on the clamp.  Maxwell influence
    #    coefficients of a cantilever: a_ij = x_i^2 (3 x_j - x_i) / (6 EI), x_i <= x_j.
    rho, mt = 2.0, 0.5
    p = dict(l=l, EI=EIx, rho=rho, mt=mt, GJ=GJ)
    ch = [
        dict(
            link="b", length="l", EI="EI", GJ="GJ", mass_per_length="rho", tip_mass="mt", segments=2
        )
    ]
    xs = np.array([l / 2, l])
    A = np.array(
        [[min(a, b) ** 2 * (3 * max(a, b) - min(a, b)) / (6 * EIx) for b in xs] for a in xs]
    )
    Mm = np.diag([rho * l / 2, rho * l / 4 + mt])
    w = np.sort(np.sqrt(1 / np.linalg.eigvals(A @ Mm).real))
    compare(
        "7 cantilever, 2 lumped segments", frequencies(_toml(p, ch), {}), np.concatenate([w, w])
    )

    # 8. configuration dependence, flexibility method: a vertical cantilever (EIx, EIy, GJ)
    #    then a locked joint about y at angle q and a rigid arm of length a with a tip mass:
    #    P = tip + r, r = a (sin q, 0, cos q).  Tip flexibility (F, M) -> (d, phi) of the
    #    cantilever: Fx,My -> d_x,phi_y via [[l^3/3, l^2/2],[l^2/2, l]]/EIy, Fy,-Mx -> d_y,-phi_x
    #    with EIx, Mz -> phi_z with l/GJ; axial rigid.  C_P = G C G^T, G = [I, -skew(r)].
    aa, q = 0.3, 0.6
    p = dict(l=l, EIx=EIx, EIy=EIy, GJ=GJ, m=m, aa=aa, J2=0.1)
    ch = [
        dict(link="b", length="l", EI=["EIx", "EIy"], GJ="GJ"),
        dict(joint="q2", axis="y", inertia="J2"),
        dict(link="arm", length="aa", tip_mass="m"),
    ]
    Ct = np.zeros((6, 6))  # (d; phi) = Ct (F; M)
    fy = np.array([[l**3 / 3, l**2 / 2], [l**2 / 2, l]]) / EIy
    fx = np.array([[l**3 / 3, l**2 / 2], [l**2 / 2, l]]) / EIx
    Ct[np.ix_([0, 4], [0, 4])] = fy
    sgn = np.diag([1.0, -1.0])
    Ct[np.ix_([1, 3], [1, 3])] = sgn @ fx @ sgn
    Ct[5, 5] = l / GJ
    rv = aa * np.array([math.sin(q), 0.0, math.cos(q)])
    G = np.hstack([np.eye(3), -_skew(rv)])
    CP = G @ Ct @ G.T
    want = np.sqrt(np.linalg.eigvalsh(np.linalg.inv(CP)) / m)
    compare(
        "8 cantilever + locked joint at q + rigid arm (flexibility)",
        frequencies(_toml(p, ch), {"q2": q}),
        want,
    )

    if verbose:
        print(f"worst relative discrepancy: {max(results.values()):.2e}")
    return results


if __name__ == "__main__":
    _selfcheck()
