"""Exact sensitivities of the closed-loop LQR poles to the robot parameters.

A simple closed-loop pole of the LQR is an eigenvalue of the Hamiltonian
``H = [[A, -B R^-1 B^T], [-Q, -A^T]]`` of the design plant
(:mod:`flexmodel.control.plant`), so ``d s = y^H dH x / (y^H x)`` with its
right and left eigenvectors (no derivative of the Riccati solution is needed),
``dH`` from exact CasADi Jacobians of ``A`` and ``B`` with respect to the
parameter vector ``p``.  Smooth only away from repeated poles and from the
singular lines (where the pole is not moved by any gain and the plant is not
stabilisable).  The sensitivities of the singular lines and of the
frequencies are in :mod:`flexmodel.analysis.sensitivity`.

Derivatives are per unit of each parameter in SI units.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
import scipy.linalg

from flexmodel.control.assignment import assign_modes, mode_scores
from flexmodel.control.plant import plant_function
from flexmodel.control.weights import Weights, default_weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Config, Subsystem
from flexmodel.core.params import Parameters

__all__ = ["closed_loop_sensitivities"]


@cache
def _mk_hamiltonian(sub: Subsystem) -> ca.Function:
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    A, B = plant_function(sub)(theta, p)
    return ca.Function(
        "AB_jac",
        [theta, p],
        [ca.densify(A), ca.densify(B), ca.densify(ca.jacobian(ca.vec(A), p)),
         ca.densify(ca.jacobian(ca.vec(B), p))],
    )  # fmt: skip


def closed_loop_sensitivities(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    weights: Weights | None = None,
) -> dict[str, object]:
    """d Re(s_i) / d p of each vibration mode's LQR closed-loop pole [1/s per unit].

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).

    Returns
    -------
    dict
        ``real``: the real part of each mode's pole [1/s]; ``dreal``: ``{param: d Re(s_i)/d p}``
        per mode [1/s per SI unit].

    Raises
    ------
    ConfigurationError
        If the loop is at a singular line (the lost pair is not differentiable
        as a closed-loop pole: no gain moves it).
    """
    theta, p = sub.arguments(config, params)
    w = default_weights(sub, params) if weights is None else weights
    A, B, dA, dB = (np.array(x) for x in _mk_hamiltonian(sub)(theta, p))
    n, nj = A.shape[0], B.shape[1]
    Rinv = np.linalg.inv(w.R)
    G = B @ Rinv @ B.T
    H = np.block([[A, -G], [-w.Q, -A.T]])
    lam, Vl, Vr = scipy.linalg.eig(H, left=True, right=True)
    stable = np.argsort(lam.real)[:n]
    poles = lam[stable]
    # which stable poles are the vibration modes (the energy score of control.assignment)
    mats = sub.matrices(theta, params)
    modes = sub.modes(theta, params)
    X1 = Vr[:n, stable]
    score = mode_scores(
        poles[None], X1[None], mats["M"][None], mats["K22"][None],
        modes.clamped_shapes[None], (modes.clamped_rad_s**2)[None], nj,
    )  # fmt: skip
    a = assign_modes(poles[None], score)
    names = sub.model.Params.NAMES
    out: dict[str, list[float]] = {nm: [] for nm in names}
    reals = []
    for i in range(sub.n_elastic):
        target = complex(a["real"][0, i], a["imag"][0, i])
        k = int(np.argmin(np.abs(poles - target)))
        if abs(poles[k].real) < 1e-9 * abs(poles[k]):
            raise ConfigurationError(
                "a vibration pole is on the imaginary axis (a singular line): not differentiable"
            )
        x = Vr[:, stable[k]]
        y = Vl[:, stable[k]]
        yx = np.conj(y) @ x
        reals.append(float(poles[k].real))
        for j, nm in enumerate(names):
            dAj = dA[:, j].reshape(n, n, order="F")
            dBj = dB[:, j].reshape(n, nj, order="F")
            dG = dBj @ Rinv @ B.T + B @ Rinv @ dBj.T
            dH = np.block([[dAj, -dG], [np.zeros((n, n)), -dAj.T]])
            ds = (np.conj(y) @ dH @ x) / yx
            out[nm].append(float(ds.real))
    return {"real": reals, "dreal": {nm: np.array(v) for nm, v in out.items()}}
