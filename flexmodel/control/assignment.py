"""Which closed-loop pole belongs to which vibration mode.

:func:`mode_scores` scores every closed-loop pole for every clamped vibration
mode by the strain-energy share of that mode in the pole's right eigenvector;
:func:`assign_modes` picks the vibration poles and labels them (both batched
over configurations, used by the pole maps of
:mod:`flexmodel.control.pole_maps` and the sensitivities of
:mod:`flexmodel.control.sensitivity`); :func:`closed_loop_modes` does both for
one closed-loop matrix and returns :class:`ModePole` per mode.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations

import numpy as np

from flexmodel.core.model import Config, Subsystem
from flexmodel.core.params import Parameters

__all__ = ["ModePole", "mode_scores", "assign_modes", "closed_loop_modes"]


@dataclass(frozen=True)
class ModePole:
    """The closed-loop pole pair of vibration mode ``mode`` (i-th clamped mode).

    Parameters
    ----------
    mode : int
        The vibration mode (1-based).
    real : float
        The pole's real part [1/s].
    imag : float
        Its imaginary part, >= 0 [rad/s].
    zeta : float
        Its damping ratio [-].
    """

    mode: int
    real: float
    imag: float  # >= 0; 0 for an overdamped mode (then ``real`` is the slower pole)
    zeta: float  # -real / |pole|

    @property
    def pole(self) -> complex:
        return complex(self.real, self.imag)


def mode_scores(
    poles: np.ndarray,
    vectors: np.ndarray,
    M: np.ndarray,
    K22: np.ndarray,
    phi: np.ndarray,
    lam_c: np.ndarray,
    nj: int,
) -> np.ndarray:
    """Batched scores ``(N, m, n)`` of each closed-loop pole for each vibration mode.

    ``poles`` (N, n), ``vectors`` (N, n, n) with ``vectors[:, :, k]`` the
    right eigenvector of pole ``k`` on ``x = [q; q'; u]``; ``M`` (N, nq, nq),
    ``K22`` (N, m, m), clamped shapes ``phi`` (N, m, m), eigenvalues
    ``lam_c`` (N, m).  The score is the share of the eigenvector's energy that
    is strain energy in clamped mode ``i``:
    ``lambda_i |phi_i^T M22 v_e|^2 / (|s|^2 v_q^H M v_q + v_e^H K22 v_e)``
    (1/2 for a pure vibration of mode ``i``; near 0 for the rigid-body poles,
    which do not deform the arm, and for the fast servo pole, whose energy is
    kinetic).  Conjugates with negative imaginary part score ``-inf``.

    Parameters
    ----------
    poles : ndarray (N, n)
        Closed-loop poles [rad/s].
    vectors : ndarray (N, n, n)
        Their right eigenvectors.
    M : ndarray (N, nq, nq)
        Mass matrices.
    K22 : ndarray (N, m, m)
        Elastic stiffness blocks [N/m].
    phi : ndarray (N, m, m)
        Clamped mode shapes.
    lam_c : ndarray (N, m)
        Clamped eigenvalues [rad^2/s^2].
    nj : int
        Number of joints.

    Returns
    -------
    ndarray (N, m, n)
        The scores [-].
    """
    nq = M.shape[1]
    vq = vectors[:, :nq, :]
    ve = vq[:, nj:, :]
    kinetic = np.abs(poles) ** 2 * np.real(np.einsum("nik,nij,njk->nk", np.conj(vq), M, vq))
    strain = np.real(np.einsum("nik,nij,njk->nk", np.conj(ve), K22, ve))
    M22 = M[:, nj:, nj:]
    eta = np.einsum("nji,njl,nlk->nik", phi, M22, ve)  # (N, m, n)
    score = lam_c[:, :, None] * np.abs(eta) ** 2 / np.maximum(kinetic + strain, 1e-300)[:, None, :]
    upper = poles.imag >= -1e-12 * np.abs(poles)  # one of each conjugate pair
    return np.where(upper[:, None, :], score, -np.inf)


def assign_modes(poles: np.ndarray, score: np.ndarray) -> dict[str, np.ndarray]:
    """Batched assignment of poles to the vibration modes.

    Two stages: the ``m`` poles with the largest total strain-energy share
    ``sum_i score[i, k]`` are the vibration poles; among them the labels
    maximise the sum of the *fractions* ``score[i, k] / sum_j score[j, k]``
    (which clamped mode dominates each pole's deformation).  Near a singular
    line the right eigenvector of the nearly uncontrollable pair is bent by
    the gain, and only the fractions keep its label.

    Returns ``real``, ``imag`` (>= 0), ``zeta`` of shape (N, m).  A mode whose
    pole is real (overdamped) is reported with ``imag`` 0 and the real part of
    its slower real pole (among the real poles scoring at least half as much
    for that mode and not taken by another mode).

    Parameters
    ----------
    poles : ndarray (N, n)
        Closed-loop poles [rad/s].
    score : ndarray (N, m, n)
        :func:`mode_scores`.

    Returns
    -------
    dict of str to ndarray
        ``real`` [1/s], ``imag`` [rad/s], ``zeta`` [-], each (N, m).
    """
    N, m, n = score.shape
    s = np.where(np.isfinite(score), score, 0.0)
    tot = s[:, 0, :].copy()  # (N, n): sum over the modes, in order
    for i in range(1, m):
        tot += s[:, i, :]
    total = np.where(np.isfinite(score[:, 0, :]), tot, -np.inf)
    top = np.argsort(-total, axis=1)[:, :m]  # (N, m) the vibration poles
    # the fractions of the vibration poles' columns only
    stop = np.take_along_axis(s, top[:, None, :].repeat(m, axis=1), axis=2)  # (N, m, m)
    ftop = stop / np.maximum(np.take_along_axis(tot, top, axis=1), 1e-300)[:, None, :]
    pick = np.zeros((N, m), dtype=int)
    if m <= 4:  # all permutations, vectorised over the batch (the first best)
        perms = np.array(list(permutations(range(m), m)))  # (P, m)
        sums = np.stack([sum(ftop[:, i, perm[i]] for i in range(m)) for perm in perms])
        pick = np.take_along_axis(top, perms[np.argmax(sums, axis=0)], axis=1)
    else:  # the same maximum by the Hungarian method, point by point
        for k in range(N):
            # (imported here: scipy.optimize costs every command 0.3 s to import)
            from scipy.optimize import linear_sum_assignment

            rows, cols = linear_sum_assignment(-ftop[k])
            pick[k, rows] = top[k, cols]
    chosen = np.take_along_axis(poles, pick, axis=1)
    real, imag = chosen.real.copy(), np.abs(chosen.imag)
    overdamped = imag <= 1e-9 * np.abs(chosen)
    kk, ii = np.nonzero(overdamped)
    if len(kk):
        # the slower real pole among those scoring >= half as much for the
        # mode and not taken by another mode (all overdamped modes at once)
        P, S = poles[kk], s[kk, ii]  # (K, n)
        mine = pick[kk, ii]
        ar = np.arange(len(kk))
        others = np.zeros(P.shape, dtype=bool)
        for c in range(m):
            others[ar, pick[kk, c]] |= c != ii
        cand = ~others & (np.abs(P.imag) <= 1e-9 * np.abs(P)) & (S >= 0.5 * S[ar, mine][:, None])
        real[kk, ii] = np.where(cand, P.real, -np.inf).max(axis=1)
        imag[kk, ii] = 0.0
    zeta = np.where(overdamped, 1.0, -real / np.hypot(real, imag))
    return {"real": real, "imag": imag, "zeta": zeta}


def closed_loop_modes(
    sub: Subsystem,
    config: Config,
    Acl: np.ndarray,
    params: Parameters | None = None,
) -> tuple[np.ndarray, list[ModePole]]:
    """Closed-loop poles of ``Acl`` and their assignment to the vibration modes.

    See :func:`mode_scores` (strain-energy share of each clamped mode in the
    right eigenvectors) and :func:`assign_modes`.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    Acl : ndarray (n, n)
        The closed-loop state matrix.
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    poles : ndarray
        Every closed-loop pole [rad/s].
    modes : list of ModePole
        The pole pair of each vibration mode.
    """
    mats = sub.matrices(config, params)
    modes = sub.modes(config, params)
    lam, V = np.linalg.eig(Acl)
    score = mode_scores(
        lam[None],
        V[None],
        mats["M"][None],
        mats["K22"][None],
        modes.clamped_shapes[None],
        (modes.clamped_rad_s**2)[None],
        sub.n_joints,
    )
    a = assign_modes(lam[None], score)
    out = [
        ModePole(i + 1, float(a["real"][0, i]), float(a["imag"][0, i]), float(a["zeta"][0, i]))
        for i in range(sub.n_elastic)
    ]
    return lam, out
