"""Independent numeric reference for any serial flexible arm described in TOML.

Written as a cross-check for the project's symbolic derivation.  It uses only
the description format of ``docs/robots.md`` and textbook mechanics; it shares
no code with ``derive/``, ``generated/`` or ``flexmodel/`` and uses numpy and
scipy only (no SymPy, no CasADi).

Model (docs/robots.md, "Conventions")
-------------------------------------
* Frames: the current frame ``R`` (columns: local x, y, z in world
  coordinates) starts as the identity at the origin.  A joint or a fixed
  rotation about local axis ``k`` by ``a`` replaces ``R`` by ``R @ Rot_k(a)``
  (``Rot_y(a) z = (sin a, 0, cos a)``).  A link runs from the current point
  along ``R[:, 2]``; the current point moves to its tip.  A joint sits at the
  current point (the tip of the preceding link).
* Masses: a link of length ``l`` with ``segments = N`` has nodes at
  ``s = k l / N`` (k = 1..N); node ``k < N`` carries ``rho l / N``, node ``N``
  ``rho l / (2N) + tip_mass``; ``rho l / (2N)`` sits at the link's root (a
  "root mass": it moves with the root and has no coordinates).  Masses are
  listed in chain order, a link's root mass before its nodes.
* Elastic coordinates: node ``k`` of link ``L`` has ``x_k, y_k``, its
  displacement along the local x, y axes of the undeformed link relative to
  the translation of the link's root, which is the (total) translation of the
  node before it in the chain (zero at the base).  So, exactly,

      p_k(q) = P_k(theta) + sum_{j in anc(k)} (x_j ex_j(theta) + y_j ey_j(theta)),

  ``P_k`` the rigid position, ``anc(k)`` = k, the node before k's link, the node
  before that one's link, ... (for a root mass: starting at the node before
  its link -- taken literally from the docs even when a massless flexible link
  lies between that node and the root).  The positions are linear in the elastic coordinates; the
  slopes and twists are not coordinates (condensed statically).
* Kinetic energy ``1/2 sum m_k |dp_k/dt|^2 + 1/2 sum Ia_i dtheta_i^2``, so
  ``M(q) = sum m_k J_k^T J_k + diag(Ia)`` with the exact Jacobian
  ``dp_k/dtheta_i = a_i x (P_k - o_i) + a_i x (elastic vectors of links after
  joint i)`` (``a_i`` the joint's world axis through its rigid point ``o_i``)
  and ``dp_k/dx_j = ex_j`` for ``j in anc(k)``.
* Compliance (joints locked, unit-load method / Maxwell-Mohr): the chain is a
  cantilever clamped at the base.  Every link is cut into its ``N`` pieces
  (one piece for a link without nodes); a piece with root ``r``, unit axis
  ``t`` and length ``h`` carries every node at or after its end in the chain.
  The internal moment at ``r + s t`` of a unit force along ``a`` at node ``p``
  is ``(p - r - s t) x a = m0 + s m1``, ``m0 = skew(p - r) a``,
  ``m1 = -skew(t) a``; the physical flexibility between load components is

      C_phys = sum_pieces h m0^T F m0 + h^2/2 (m0^T F m1 + m1^T F m0) + h^3/3 m1^T F m1,

  ``F = ex ex^T / EIx + ey ey^T / EIy + t t^T / GJ`` (terms of rigid
  directions dropped) -- exact for the quadratic integrand.  ``EI = [EIx, EIy]``
  are the stiffnesses for bending ABOUT local x and y (docs/robots.md), so
  ``EIx`` governs the deflection along local ``y`` and ``EIy`` the one along
  local ``x`` (FLEBOT II has equal values, so its numbers cannot tell).  The raw elastic
  coordinates are ``e = L u`` with ``L`` the projection rows of the
  definition above (``+ex`` at the node, ``-ex`` at the node before its link),
  so ``C_e = L C_phys L^T`` (the loads ``F = L^T Q`` realise the generalised
  forces ``Q`` because ``L G = I``, ``u = G e``).  Axial rigidity,
  ``u = G L u`` for every load, is checked (``C_phys = G C_e G^T``) at random
  configurations; a violation is an error naming the link.
* Dropped coordinates: a raw coordinate whose compliance is zero at every
  one of a few random configurations (relative to the bound obtained with
  ``F`` replaced by ``trace(F) I``, tolerance 1e-12) is dropped.  Dropping is
  done before the ``[coordinates]`` re-definitions (which then may not mention
  a dropped name).
* ``[coordinates]``: ``NEW = EXPR`` replaces the last coordinate (in q order)
  that EXPR mentions (or ``replaces``); with ``e_new = T e_raw`` the compliance
  is ``T C T^T`` and ``J_e,new = J_e,raw T^-1``.
* Blocks: connected components of the union of the patterns of ``M`` (at
  ``e = 0``) and of the elastic compliance at a few random joint angles,
  ``|A_ij| > 1e-12 sqrt(|A_ii A_jj|)``.  A component with joints is named by
  ``[subsystems]`` if its joint set matches exactly, else by its joints joined
  by ``_``; all components without joints form ``uncoupled``.
* State space (Eq. 9) of a block: ``z = [de; e]``, ``A = [[0, -S K22], [I, 0]]``,
  ``B = [P; 0]``, ``S = (M^-1)_22``, ``P = (M^-1)_21`` (block M at e = 0,
  joints first).

Public API: ``ChainReference`` and ``singular_points_scan``.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

__all__ = ["ChainReference", "singular_points_scan"]

_AXES = {"x": 0, "y": 1, "z": 2}
# ("bryson" holds the scales of the LQ weights: read by no part of the mechanics)
_TOP_KEYS = {
    "name", "title", "gravity", "parameters", "chain", "coordinates", "subsystems", "bryson",
}  # fmt: skip
_JOINT_KEYS = {"joint", "axis", "inertia", "servo_gain"}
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
_PARAM_KEYS = {"value", "unit", "doc", "allow_zero"}
_DROP_TOL = 1e-12
_PATTERN_TOL = 1e-12
_AXIAL_TOL = 1e-9
_N_RANDOM = 4
_SEED = 20240917


def _rot(axis: int, ang):
    """Rotation about local axis ``axis`` by ``ang`` (works for complex ``ang``)."""
    c, s = np.cos(ang), np.sin(ang)
    one = np.ones_like(c)
    zero = np.zeros_like(c)
    if axis == 0:
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == 1:
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.array(rows)


def _skew(w):
    """skew(w) @ a == cross(w, a)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


_TERM = re.compile(
    r"\s*([+-])?\s*(?:(\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)\s*\*\s*)?"
    r"([A-Za-z_][A-Za-z0-9_]*)(?:\s*\*\s*(\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?))?\s*"
)


def _parse_linear(expr: str) -> dict[str, float]:
    """'0.5*a - b + 2*c' -> {'a': 0.5, 'b': -1.0, 'c': 2.0} (repeated names add up)."""
    out: dict[str, float] = {}
    pos = 0
    first = True
    expr = expr.strip()
    if not expr:
        raise ValueError("empty coordinate expression")
    while pos < len(expr):
        m = _TERM.match(expr, pos)
        if m is None or m.end() == pos:
            raise ValueError(f"cannot parse coordinate expression {expr!r} at {expr[pos:]!r}")
        sign, c1, name, c2 = m.groups()
        if sign is None and not first:
            raise ValueError(f"missing + or - in coordinate expression {expr!r}")
        c = -1.0 if sign == "-" else 1.0
        if c1 is not None:
            c *= float(c1)
        if c2 is not None:
            c *= float(c2)
        out[name] = out.get(name, 0.0) + c
        pos = m.end()
        first = False
    return out


def _as_dict(x) -> dict:
    if isinstance(x, dict):
        return x
    raise ValueError(f"expected a table, got {x!r}")


def _inv_compliance(C):
    if C.size and np.linalg.cond(C) > 1e13:
        raise np.linalg.LinAlgError(
            "the elastic compliance is singular (linearly dependent elastic coordinates, "
            "e.g. several nodes on a rigid link behind a flexible one)"
        )
    K = np.linalg.inv(C)
    return 0.5 * (K + K.T)


class ChainReference:
    """Numeric lumped-mass model of a serial flexible arm (see module docstring)."""

    # ------------------------------------------------------------------ parsing
    def __init__(self, description, params=None):
        if isinstance(description, (str, Path)):
            with open(description, "rb") as fh:
                description = tomllib.load(fh)
        desc = _as_dict(description)
        unknown = set(desc) - _TOP_KEYS
        if unknown:
            raise ValueError(f"unknown top-level keys {sorted(unknown)}")
        for key in ("name", "parameters", "chain"):
            if key not in desc:
                raise ValueError(f"missing top-level key {key!r}")
        self.name = desc["name"]
        self.title = desc.get("title", "")

        # parameters
        self.parameter_names: list[str] = []
        self.params: dict[str, float] = {}
        zero_ok: dict[str, bool] = {}
        for pname, entry in _as_dict(desc["parameters"]).items():
            entry = _as_dict(entry)
            bad = set(entry) - _PARAM_KEYS
            if bad:
                raise ValueError(f"parameter {pname!r}: unknown keys {sorted(bad)}")
            self.parameter_names.append(pname)
            self.params[pname] = float(entry["value"])
            zero_ok[pname] = bool(entry.get("allow_zero", False))
        for pname, value in dict(params or {}).items():
            if pname not in self.params:
                raise KeyError(f"unknown parameter {pname!r}")
            self.params[pname] = float(value)
        for pname, value in self.params.items():
            if not math.isfinite(value) or value < 0 or (value == 0 and not zero_ok[pname]):
                raise ValueError(f"parameter {pname} = {value}: must be finite and > 0")

        self.gravity = self._val(desc.get("gravity", 0.0))

        # chain
        self._elements: list[dict] = []
        self.joints: list[str] = []
        self._inertia: list[float] = []
        self.servo_gains: dict[str, float] = {}
        self._links: list[dict] = []
        self._masses: list[dict] = []  # value, kind, link, s, parent node (mass idx), coords
        raw_names: list[str] = []
        raw_info: list[tuple[int, int]] = []  # (mass index of node, direction 0/1)
        last_node: int | None = None
        seen_names: set[str] = set()

        def _claim(name):
            if not isinstance(name, str) or not name.isidentifier():
                raise ValueError(f"bad coordinate name {name!r}")
            if name in seen_names:
                raise ValueError(f"duplicate coordinate name {name!r}")
            seen_names.add(name)

        for idx, el in enumerate(desc["chain"]):
            el = _as_dict(el)
            kinds = [k for k in ("joint", "link", "fixed") if k in el]
            if len(kinds) != 1:
                raise ValueError(f"chain element {idx}: exactly one of joint/link/fixed required")
            kind = kinds[0]
            allowed = {"joint": _JOINT_KEYS, "link": _LINK_KEYS, "fixed": _FIXED_KEYS}[kind]
            bad = set(el) - allowed
            if bad:
                raise ValueError(f"chain element {idx} ({kind}): unknown keys {sorted(bad)}")
            if kind == "joint":
                name = el["joint"]
                _claim(name)
                axis = _AXES[el["axis"]]
                self._elements.append({"kind": "joint", "axis": axis, "index": len(self.joints)})
                self.joints.append(name)
                self._inertia.append(self._val(el.get("inertia", 0.0)))
                if "servo_gain" in el:
                    self.servo_gains[name] = self._val(el["servo_gain"])
            elif kind == "fixed":
                axis = _AXES[el["fixed"]]
                self._elements.append(
                    {"kind": "fixed", "axis": axis, "angle": math.radians(float(el["angle_deg"]))}
                )
            else:
                lname = el["link"]
                length = self._val(el["length"])
                if "EI" in el:
                    ei = el["EI"]
                    if isinstance(ei, list):
                        if len(ei) == 1:
                            ei = [ei[0], ei[0]]
                        if len(ei) != 2:
                            raise ValueError(f"link {lname}: EI must have one or two values")
                        EIx, EIy = self._val(ei[0]), self._val(ei[1])
                    else:
                        EIx = EIy = self._val(ei)
                else:
                    EIx = EIy = None
                GJ = self._val(el["GJ"]) if "GJ" in el else None
                tip = self._val(el["tip_mass"]) if "tip_mass" in el else None
                rho = self._val(el["mass_per_length"]) if "mass_per_length" in el else None
                nseg = int(el.get("segments", 1))
                if nseg < 1:
                    raise ValueError(f"link {lname}: segments must be >= 1")
                if nseg > 1 and rho is None:
                    raise ValueError(f"link {lname}: segments > 1 needs mass_per_length")
                has_nodes = tip is not None or rho is not None
                n_nodes = nseg if has_nodes else 0
                if "coordinates" in el:
                    names = list(el["coordinates"])
                    if len(names) != 2 * n_nodes:
                        raise ValueError(
                            f"link {lname}: {len(names)} coordinate names for {n_nodes} nodes"
                        )
                else:
                    names = [f"{lname}_{d}{k}" for k in range(1, n_nodes + 1) for d in ("x", "y")]
                link = {
                    "name": lname,
                    "length": length,
                    "EI": (EIx, EIy),
                    "GJ": GJ,
                    "nseg": nseg,
                    "n_nodes": n_nodes,
                    "nodes": [],
                    "root_mass": None,
                    "nj_before": len(self.joints),
                    "element": len(self._elements),
                }
                li = len(self._links)
                self._links.append(link)
                self._elements.append({"kind": "link", "index": li})
                if rho is not None:
                    self._masses.append(
                        {
                            "value": rho * length / (2 * nseg),
                            "kind": "root",
                            "link": li,
                            "s": 0.0,
                            "parent": last_node,
                            "coords": None,
                        }
                    )
                    link["root_mass"] = len(self._masses) - 1
                parent = last_node
                for k in range(1, n_nodes + 1):
                    mval = 0.0
                    if rho is not None:
                        mval += rho * length / nseg if k < nseg else rho * length / (2 * nseg)
                    if k == n_nodes and tip is not None:
                        mval += tip
                    mi = len(self._masses)
                    cidx = []
                    for d in (0, 1):
                        cname = names[2 * (k - 1) + d]
                        _claim(cname)
                        cidx.append(len(raw_names))
                        raw_names.append(cname)
                        raw_info.append((mi, d))
                    self._masses.append(
                        {
                            "value": mval,
                            "kind": "node",
                            "link": li,
                            "s": k * length / nseg,
                            "piece": k,  # node k sits at the end of piece k
                            "parent": parent,
                            "coords": cidx,
                        }
                    )
                    link["nodes"].append(mi)
                if n_nodes:
                    last_node = len(self._masses) - 1

        self.inertias: dict[str, float] = dict(zip(self.joints, self._inertia))
        self._nm = len(self._masses)
        self._mass_values = np.array([m["value"] for m in self._masses], dtype=float)
        self._node_ids = [i for i, m in enumerate(self._masses) if m["kind"] == "node"]
        self._node_pos = {mi: n for n, mi in enumerate(self._node_ids)}  # mass idx -> load idx
        self._raw_names = raw_names
        self._raw_info = raw_info
        # ancestors (node mass indices) of every mass, the mass itself first if a node
        self._anc: list[list[int]] = []
        for k, m in enumerate(self._masses):
            chain = []
            j = k if m["kind"] == "node" else m["parent"]
            while j is not None:
                chain.append(j)
                j = self._masses[j]["parent"]
            self._anc.append(chain)
        self._rng_thetas = np.random.default_rng(_SEED).uniform(
            -np.pi, np.pi, size=(_N_RANDOM, len(self.joints))
        )

        # dropped raw coordinates
        nraw = len(raw_names)
        alive = np.zeros(nraw, dtype=bool)
        for th in self._rng_thetas:
            C, Cb = self._raw_compliance(th, bound=True)
            d, db = np.diag(C), np.diag(Cb)
            alive |= np.abs(d) > _DROP_TOL * db
        self.dropped = [raw_names[i] for i in range(nraw) if not alive[i]]
        self._kept = np.flatnonzero(alive)
        kept_names = [raw_names[i] for i in self._kept]

        # axial-rigidity check: C_phys == G C_e G^T
        for th in self._rng_thetas:
            self._check_axial(th)

        # [coordinates] re-definitions: e_cur = T e_kept
        names = list(kept_names)
        T = np.eye(len(names))
        for new, spec in _as_dict(desc.get("coordinates", {})).items():
            if isinstance(spec, str):
                expr, replaces = spec, None
            else:
                spec = _as_dict(spec)
                bad = set(spec) - {"expr", "replaces"}
                if bad:
                    raise ValueError(f"[coordinates] {new}: unknown keys {sorted(bad)}")
                expr, replaces = spec["expr"], spec.get("replaces")
            coeffs = _parse_linear(expr)
            for nm in coeffs:
                if nm not in names:
                    where = "dropped" if nm in self.dropped else "not an elastic coordinate"
                    raise ValueError(f"[coordinates] {new}: {nm!r} is {where}")
            if replaces is None:
                replaces = max(coeffs, key=names.index)
            if replaces not in coeffs or coeffs[replaces] == 0.0:
                raise ValueError(
                    f"[coordinates] {new}: {replaces!r} has no coefficient in {expr!r}"
                )
            if new != replaces and (new in names or new in self.joints):
                raise ValueError(f"[coordinates] {new}: name already used")
            row = sum(c * T[names.index(nm)] for nm, c in coeffs.items())
            r = names.index(replaces)
            T[r] = row
            names[r] = new
        self._T = T
        self._Tinv = np.linalg.inv(T)
        self.elastic: list[str] = names
        self.coordinates: list[str] = self.joints + self.elastic
        self._nj = len(self.joints)
        self._ne = len(self.elastic)

        self._subsystems = {k: list(v) for k, v in _as_dict(desc.get("subsystems", {})).items()}
        for sname, js in self._subsystems.items():
            for j in js:
                if j not in self.joints:
                    raise ValueError(f"[subsystems] {sname}: {j!r} is not a joint")
        self._generic_blocks = self.blocks(None)

    def _val(self, x) -> float:
        if isinstance(x, str):
            if x not in self.params:
                raise KeyError(f"parameter {x!r} is not listed in [parameters]")
            return self.params[x]
        if isinstance(x, bool):
            raise ValueError(f"bad quantity {x!r}")
        return float(x)

    # ------------------------------------------------------------- arguments
    def _theta(self, theta) -> np.ndarray:
        if theta is None:
            return np.zeros(len(self.joints))
        if isinstance(theta, dict):
            out = np.zeros(len(self.joints))
            for k, v in theta.items():
                out[self.joints.index(k)] = v
            return out
        th = np.asarray(theta)
        if th.shape != (len(self.joints),):
            raise ValueError(f"theta must have {len(self.joints)} entries")
        return th

    def _q(self, q) -> np.ndarray:
        if isinstance(q, dict):
            out = np.zeros(len(self.coordinates), dtype=np.result_type(*q.values(), float))
            for k, v in q.items():
                out[self.coordinates.index(k)] = v
            return out
        q = np.asarray(q)
        if q.shape != (len(self.coordinates),):
            raise ValueError(f"q must have {len(self.coordinates)} entries")
        return q

    # ------------------------------------------------------------ kinematics
    def _geometry(self, theta):
        """Rigid geometry: joint axes/points, link frames/roots, rigid mass positions."""
        dtype = np.result_type(theta, float)
        R = np.eye(3, dtype=dtype)
        o = np.zeros(3, dtype=dtype)
        axes, points, frames, roots = [], [], [], []
        for el in self._elements:
            if el["kind"] == "joint":
                axes.append(R[:, el["axis"]].copy())
                points.append(o.copy())
                R = R @ _rot(el["axis"], theta[el["index"]])
            elif el["kind"] == "fixed":
                R = R @ _rot(el["axis"], el["angle"])
            else:
                link = self._links[el["index"]]
                frames.append(R.copy())
                roots.append(o.copy())
                o = o + link["length"] * R[:, 2]
        P = np.zeros((self._nm, 3), dtype=dtype)
        for k, m in enumerate(self._masses):
            li = m["link"]
            P[k] = roots[li] + m["s"] * frames[li][:, 2]
        return axes, points, frames, roots, P

    def _split(self, q):
        q = self._q(q)
        theta = q[: self._nj]
        e_new = q[self._nj :]
        e_kept = self._Tinv @ e_new
        e_raw = np.zeros(len(self._raw_names), dtype=e_kept.dtype)
        e_raw[self._kept] = e_kept
        return theta, e_raw

    def _elastic_vectors(self, frames, e_raw):
        """d_j = x_j ex + y_j ey of every node (dict: mass index -> 3-vector)."""
        d = {}
        for mi in self._node_ids:
            m = self._masses[mi]
            R = frames[m["link"]]
            ix, iy = m["coords"]
            d[mi] = e_raw[ix] * R[:, 0] + e_raw[iy] * R[:, 1]
        return d

    def positions(self, q) -> np.ndarray:
        """(n_masses, 3) world positions of every lumped mass (root masses included)."""
        theta, e_raw = self._split(q)
        _, _, frames, _, P = self._geometry(theta)
        d = self._elastic_vectors(frames, e_raw)
        out = P.astype(np.result_type(P, e_raw))
        for k in range(self._nm):
            for j in self._anc[k]:
                out[k] = out[k] + d[j]
        return out

    def masses(self) -> np.ndarray:
        return self._mass_values.copy()

    def jacobian(self, q) -> np.ndarray:
        """(n_masses, 3, n) exact Jacobian d p_k / d q."""
        theta, e_raw = self._split(q)
        axes, points, frames, _, P = self._geometry(theta)
        d = self._elastic_vectors(frames, e_raw)
        nraw = len(self._raw_names)
        Jth = np.zeros((self._nm, 3, self._nj))
        Jraw = np.zeros((self._nm, 3, nraw))
        for k, m in enumerate(self._masses):
            nj_k = self._links[m["link"]]["nj_before"]
            for i in range(nj_k):
                w = P[k] - points[i]
                for j in self._anc[k]:
                    if self._links[self._masses[j]["link"]]["nj_before"] > i:
                        w = w + d[j]
                Jth[k, :, i] = np.cross(axes[i], w)
            for j in self._anc[k]:
                R = frames[self._masses[j]["link"]]
                ix, iy = self._masses[j]["coords"]
                Jraw[k, :, ix] = R[:, 0]
                Jraw[k, :, iy] = R[:, 1]
        Je = Jraw[:, :, self._kept] @ self._Tinv
        return np.concatenate([Jth, Je], axis=2)

    def mass_matrix(self, q) -> np.ndarray:
        """Full M(q), actuator inertias on the joint diagonals."""
        J = self.jacobian(q)
        M = np.einsum("k,kai,kaj->ij", self._mass_values, J, J)
        M[: self._nj, : self._nj] += np.diag(self._inertia)
        return 0.5 * (M + M.T)

    def kinetic_energy(self, q, qd) -> float:
        qd = self._q(qd)
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def gravity_potential(self, q) -> float:
        p = self.positions(q)
        return float(self.gravity * np.sum(self._mass_values * p[:, 2]))

    # ------------------------------------------------------------ compliance
    def _physical_compliance(self, theta, bound=False):
        """3N x 3N flexibility of the node displacements (world components)."""
        _, _, frames, roots, P = self._geometry(np.asarray(theta, dtype=float))
        nodes = self._node_ids
        nn = len(nodes)
        C = np.zeros((3 * nn, 3 * nn))
        Cb = np.zeros((3 * nn, 3 * nn)) if bound else None
        for li, link in enumerate(self._links):
            R = frames[li]
            ex, ey, t = R[:, 0], R[:, 1], R[:, 2]
            F = np.zeros((3, 3))
            tr = 0.0
            EIx, EIy = link["EI"]
            if EIx is not None:
                F += np.outer(ex, ex) / EIx + np.outer(ey, ey) / EIy
                tr += 1.0 / EIx + 1.0 / EIy
            if link["GJ"] is not None:
                F += np.outer(t, t) / link["GJ"]
                tr += 1.0 / link["GJ"]
            if tr == 0.0:
                continue
            npieces = link["nseg"]
            h = link["length"] / npieces
            for piece in range(1, npieces + 1):
                r = roots[li] + (piece - 1) * h * t
                A0 = np.zeros((3, 3 * nn))
                A1 = np.zeros((3, 3 * nn))
                for n, mi in enumerate(nodes):
                    m = self._masses[mi]
                    downstream = m["link"] > li or (m["link"] == li and m["piece"] >= piece)
                    if downstream:
                        A0[:, 3 * n : 3 * n + 3] = _skew(P[mi] - r)
                        A1[:, 3 * n : 3 * n + 3] = -_skew(t)
                for FF, out in ((F, C), (tr * np.eye(3), Cb)):
                    if out is None:
                        continue
                    X = A0.T @ FF @ A1
                    out += h * (A0.T @ FF @ A0) + h**2 / 2 * (X + X.T) + h**3 / 3 * (A1.T @ FF @ A1)
        return (C, Cb, frames) if bound else (C, None, frames)

    def _projection(self, frames):
        """L (n_raw x 3N): raw coordinate = ex . (u_node - u_parent)."""
        nn = len(self._node_ids)
        L = np.zeros((len(self._raw_names), 3 * nn))
        for c, (mi, d) in enumerate(self._raw_info):
            m = self._masses[mi]
            v = frames[m["link"]][:, d]
            n = self._node_pos[mi]
            L[c, 3 * n : 3 * n + 3] += v
            if m["parent"] is not None:
                p = self._node_pos[m["parent"]]
                L[c, 3 * p : 3 * p + 3] -= v
        return L

    def _raw_compliance(self, theta, bound=False):
        C, Cb, frames = self._physical_compliance(theta, bound=bound)
        L = self._projection(frames)
        Ce = L @ C @ L.T
        if bound:
            return Ce, L @ Cb @ L.T
        return Ce

    def _check_axial(self, theta):
        C, _, frames = self._physical_compliance(theta)
        if not C.size:
            return
        L = self._projection(frames)
        Ck = (L @ C @ L.T)[np.ix_(self._kept, self._kept)]
        # G: node displacement per kept raw coordinate (at e = 0 from the Jacobian rows)
        nn = len(self._node_ids)
        G = np.zeros((3 * nn, len(self._raw_names)))
        for n, mi in enumerate(self._node_ids):
            for j in self._anc[mi]:
                R = frames[self._masses[j]["link"]]
                ix, iy = self._masses[j]["coords"]
                G[3 * n : 3 * n + 3, ix] = R[:, 0]
                G[3 * n : 3 * n + 3, iy] = R[:, 1]
        G = G[:, self._kept]
        res = C - G @ Ck @ G.T
        scale = np.max(np.abs(C))
        if scale == 0.0:
            return
        if np.abs(res).max() > _AXIAL_TOL * scale:
            # the offending node: the largest residual in its own diagonal block
            nn = len(self._node_ids)
            diag = [np.abs(res[3 * k : 3 * k + 3, 3 * k : 3 * k + 3]).max() for k in range(nn)]
            n = int(np.argmax(diag))
            node = self._masses[self._node_ids[n]]
            li = node["link"]
            lo = -1 if node["parent"] is None else self._masses[node["parent"]]["link"]
            between = [
                self._links[k]["name"] for k in range(lo + 1, li) if self._links[k]["n_nodes"] == 0
            ]
            raise ValueError(
                f"axial rigidity violated: the nodes of link {self._links[li]['name']!r} move "
                "along its axis relative to the link's root"
                + (
                    f" (massless links in between: {between}; put a mass at the joint)"
                    if between
                    else ""
                )
            )

    def compliance(self, theta) -> np.ndarray:
        """Flexibility of the elastic coordinates (joints locked), m x m [m/N]."""
        th = self._theta(theta)
        Ck = self._raw_compliance(th)[np.ix_(self._kept, self._kept)]
        C = self._T @ Ck @ self._T.T
        return 0.5 * (C + C.T)

    def stiffness(self, theta) -> np.ndarray:
        return _inv_compliance(self.compliance(theta))

    # ---------------------------------------------------------------- blocks
    def _pattern(self, th):
        n = len(self.coordinates)
        M = self.mass_matrix(np.concatenate([th, np.zeros(self._ne)]))
        C = np.zeros((n, n))
        C[self._nj :, self._nj :] = self.compliance(th)
        adj = np.zeros((n, n), dtype=bool)
        for A in (M, C):
            dg = np.sqrt(np.abs(np.outer(np.diag(A), np.diag(A))))
            adj |= np.abs(A) > _PATTERN_TOL * dg
        return adj

    def blocks(self, theta=None) -> dict[str, list[str]]:
        """Decoupled blocks of the linearisation at e = 0.

        ``theta=None``: union of the patterns at a few random configurations
        (the generic blocks; a ``[subsystems]`` entry that matches no block is
        an error).  Otherwise the pattern at that configuration only (names
        from ``[subsystems]`` where the joint set matches, no error).
        """
        n = len(self.coordinates)
        if theta is None:
            adj = np.zeros((n, n), dtype=bool)
            for th in self._rng_thetas:
                adj |= self._pattern(th)
        else:
            adj = self._pattern(self._theta(theta).astype(float))
        seen = np.zeros(n, dtype=bool)
        comps = []
        for s in range(n):
            if seen[s]:
                continue
            stack, comp = [s], []
            seen[s] = True
            while stack:
                i = stack.pop()
                comp.append(i)
                for j in np.flatnonzero(adj[i]):
                    if not seen[j]:
                        seen[j] = True
                        stack.append(j)
            comps.append(sorted(comp))
        out: dict[str, list[str]] = {}
        uncoupled: list[int] = []
        by_joints = {frozenset(v): k for k, v in self._subsystems.items()}
        for comp in comps:
            js = [self.coordinates[i] for i in comp if i < self._nj]
            if not js:
                uncoupled.extend(comp)
                continue
            name = by_joints.get(frozenset(js), "_".join(js))
            out[name] = [self.coordinates[i] for i in comp]
        if uncoupled:
            out["uncoupled"] = [self.coordinates[i] for i in sorted(uncoupled)]
        if theta is None:
            for sname, js in self._subsystems.items():
                if sname not in out or sorted(js) != sorted(
                    c for c in out[sname] if c in self.joints
                ):
                    where = {j: next(b for b, cs in out.items() if j in cs) for j in js}
                    raise ValueError(
                        f"[subsystems] {sname} = {js} matches no block; its joints are in {where}"
                    )
        return out

    def _block(self, block):
        if isinstance(block, str):
            cs = self._generic_blocks[block]
        else:
            cs = list(block)
        idx = [self.coordinates.index(c) for c in cs]
        nj = sum(1 for i in idx if i < self._nj)
        if any(i >= self._nj for i in idx[:nj]):
            raise ValueError("block coordinates must list joints first")
        return idx, nj

    def configuration_variables(self, block) -> list[str]:
        """Joints whose angle changes the block's M or K22 (numerically)."""
        out = []
        for j, jn in enumerate(self.joints):
            for th in self._rng_thetas[:2]:
                a = self.block_matrices(th, block)
                th2 = th.copy()
                th2[j] += 0.7
                b = self.block_matrices(th2, block)
                if any(
                    np.max(np.abs(a[k] - b[k])) > 1e-10 * max(np.max(np.abs(a[k])), 1e-300)
                    for k in ("M", "K22")
                ):
                    out.append(jn)
                    break
        return out

    def block_matrices(self, theta, block) -> dict:
        idx, nj = self._block(block)
        th = self._theta(theta).astype(float)
        M = self.mass_matrix(np.concatenate([th, np.zeros(self._ne)]))[np.ix_(idx, idx)]
        eidx = [i - self._nj for i in idx[nj:]]
        C = self.compliance(th)[np.ix_(eidx, eidx)]
        K22 = _inv_compliance(C)
        Minv = np.linalg.inv(M)
        Minv = 0.5 * (Minv + Minv.T)
        return {
            "coordinates": [self.coordinates[i] for i in idx],
            "M": M,
            "K22": K22,
            "C22": C,
            "M11": M[:nj, :nj],
            "M12": M[:nj, nj:],
            "M22": M[nj:, nj:],
            "S": Minv[nj:, nj:],
            "P": Minv[nj:, :nj],
        }

    def clamped_frequencies(self, theta, block) -> np.ndarray:
        b = self.block_matrices(theta, block)
        lam = sla.eigh(b["K22"], b["M22"], eigvals_only=True)
        return np.sqrt(np.sort(lam))

    def free_frequencies(self, theta, block) -> np.ndarray:
        b = self.block_matrices(theta, block)
        # S K v = lam v  <=>  K v = lam S^-1 v, S^-1 = M22 - M21 M11^-1 M12
        nj = b["M11"].shape[0]
        if nj:
            Sinv = b["M22"] - b["M12"].T @ np.linalg.solve(b["M11"], b["M12"])
        else:
            Sinv = b["M22"]
        Sinv = 0.5 * (Sinv + Sinv.T)
        lam = sla.eigh(b["K22"], Sinv, eigvals_only=True)
        return np.sqrt(np.sort(lam))

    def state_space(self, theta, block):
        """A = [[0, -S K22], [I, 0]], B = [P; 0] (z = [de; e])."""
        b = self.block_matrices(theta, block)
        m = b["K22"].shape[0]
        SK = b["S"] @ b["K22"]
        A = np.block([[np.zeros((m, m)), -SK], [np.eye(m), np.zeros((m, m))]])
        B = np.vstack([b["P"], np.zeros_like(b["P"])])
        return A, B

    def c2_matrix(self, theta, block) -> np.ndarray:
        """C2 = [P, -S K22 P, (S K22)^2 P, ...] (m x m) of a single-input block."""
        b = self.block_matrices(theta, block)
        if b["P"].shape[1] != 1:
            raise ValueError("C2 needs a single-input block")
        SK = b["S"] @ b["K22"]
        m = SK.shape[0]
        cols = [b["P"][:, 0]]
        for _ in range(m - 1):
            cols.append(-SK @ cols[-1])
        return np.column_stack(cols)

    def det_c2(self, theta, block) -> float:
        return float(np.linalg.det(self.c2_matrix(theta, block)))

    def controllability_matrix(self, theta, block) -> np.ndarray:
        A, B = self.state_space(theta, block)
        cols = [B]
        for _ in range(A.shape[0] - 1):
            cols.append(A @ cols[-1])
        return np.hstack(cols)

    def sigma_ratio(self, theta, block) -> float:
        s = np.linalg.svd(self.controllability_matrix(theta, block), compute_uv=False)
        return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def singular_points_scan(ref: ChainReference, block, vary: str, fixed=None, n: int = 3601):
    """Roots of det C2 over ``vary`` in (-pi, pi] (single-input block), sorted [rad].

    ``fixed``: dict joint -> angle [rad] for the other joints (missing: 0).
    ``n`` grid points on [-pi, pi] (both ends: the circle is closed).  Grid
    points where B = 0 (``|P| <= 1e-12 max |P|``: det C2 vanishes there
    trivially) are skipped, an exact zero of det C2 with B != 0 is a root, and
    every sign change between consecutive remaining samples is refined by
    brentq on det C2.  B = 0 on the whole grid gives no roots; det C2 = 0 on the
    whole grid with B != 0 (Hadamard-normalised |det| < 1e-10) is an error.
    """
    fixed = dict(fixed or {})
    if vary in fixed:
        raise ValueError(f"{vary!r} is both varied and fixed")
    j = ref.joints.index(vary)
    base = ref._theta(fixed).astype(float)

    def theta_at(x):
        th = base.copy()
        th[j] = x
        return th

    def f(x):
        return ref.det_c2(theta_at(x), block)

    xs = np.linspace(-np.pi, np.pi, n)
    vals = np.empty(n)
    pnorm = np.empty(n)
    hadamard = np.empty(n)
    for i, x in enumerate(xs):
        C2 = ref.c2_matrix(theta_at(x), block)
        vals[i] = np.linalg.det(C2)
        pnorm[i] = np.linalg.norm(C2[:, 0])
        cn = np.prod(np.linalg.norm(C2, axis=0))
        hadamard[i] = abs(vals[i]) / cn if cn > 0 else 0.0
    if not pnorm.max() > 0:
        return []
    live = pnorm > 1e-12 * pnorm.max()
    if hadamard[live].max() < 1e-10:
        raise ValueError("det C2 vanishes on the whole scan (uncontrollable everywhere)")
    roots = []
    prev = None
    for x, v, ok in zip(xs, vals, live):
        if not ok:
            continue
        if v == 0.0:
            roots.append(float(x))
            continue
        if prev is not None and np.sign(prev[1]) != np.sign(v):
            r = brentq(f, prev[0], x, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
            roots.append(float(r))
        prev = (x, v)
    # wrap to (-pi, pi] and de-duplicate (-pi == pi)
    out: list[float] = []
    for r in roots:
        w = math.remainder(r, 2 * math.pi)
        if w <= -math.pi:
            w += 2 * math.pi
        if not any(abs(math.remainder(w - o, 2 * math.pi)) < 1e-12 for o in out):
            out.append(w)
    return sorted(out)
