"""The linear subsystems of FLEBOT II (Eq. 15-16) and their vibration modes.

A :class:`Subsystem` wraps the generated CasADi Functions ``M(theta, p)``,
``K(theta, p)``, ``L``, the gravity deflection and the root-moment output
map, and composes from them the state-space model of Eq. (9)-(10)::

    z = [de; e],   dz/dt = A z + B dtau,
    A = [[-S D22, -S K22], [I, 0]],   B = [P; 0],
    S = (M^-1)_22,  P = (M^-1)_21

(``D22`` is the optional modal damping, zero in the paper).  ``theta`` is
always the full joint vector ``[theta1, theta2, theta3]`` in radians; the
linear model does not depend on ``theta1``.

Two sets of frequencies are reported (DESIGN.md): *free* -- the joints free,
zero joint torque: the eigenvalues of ``S K22``; *clamped* -- the joints
locked: ``(K22 - w^2 M22) phi = 0``.  Vibration mode ``i`` means the
``i``-th clamped mode, ascending.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from .errors import ConfigurationError
from .generated import flebot2 as _gen
from .params import Flebot2Params

__all__ = ["Subsystem", "Modes", "subsystem", "SUBSYSTEM_NAMES", "check_angle"]

SUBSYSTEM_NAMES: tuple[str, ...] = ("horizontal", "vertical")


def check_angle(name: str, value: float, unit: str = "rad") -> float:
    """Return ``value`` as a float, or raise ConfigurationError if not finite."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number [{unit}], got {value!r}") from None
    if not math.isfinite(x):
        raise ConfigurationError(f"{name} must be finite [{unit}], got {x}")
    return x


@dataclass(frozen=True)
class Modes:
    """Vibration modes of a subsystem at one configuration.

    Attributes
    ----------
    free_rad_s : ndarray (m,)
        Free frequencies, sqrt(eig(S K22)), ascending [rad/s].
    clamped_rad_s : ndarray (m,)
        Clamped frequencies, joints locked, ascending [rad/s].
    clamped_shapes : ndarray (m, m)
        Column ``i``: clamped mode shape ``phi_i``, mass-normalised
        (``phi^T M22 phi = 1``), its largest-magnitude entry positive.
    """

    free_rad_s: np.ndarray
    clamped_rad_s: np.ndarray
    clamped_shapes: np.ndarray


def _sqrtm_small(A: ca.SX) -> ca.SX:
    """Principal square root of a 1x1 or 2x2 matrix with positive eigenvalues.

    2x2: ``sqrt(A) = (A + s I) / sqrt(tr A + 2 s)``, ``s = sqrt(det A)``.
    """
    n = A.shape[0]
    if n == 1:
        return ca.sqrt(A)
    if n == 2:
        s = ca.sqrt(ca.det(A))
        return (A + s * ca.SX.eye(2)) / ca.sqrt(ca.trace(A) + 2 * s)
    raise NotImplementedError(
        f"modal damping in the CasADi model is implemented for up to 2 elastic "
        f"coordinates, this subsystem has {n}"
    )


class Subsystem:
    """A linear subsystem of Eq. (5): ``M(theta) q'' + K q = L dtau``.

    Parameters
    ----------
    name : {"horizontal", "vertical"}
    damping_ratio : float, optional
        Modal damping ratio of every clamped mode, ``D22 = 2 zeta M22
        sqrtm(M22^-1 K22)`` (default 0, as in the paper).
    """

    def __init__(self, name: str, damping_ratio: float = 0.0) -> None:
        if name not in SUBSYSTEM_NAMES:
            raise ConfigurationError(
                f"unknown subsystem {name!r}; expected one of {', '.join(SUBSYSTEM_NAMES)}"
            )
        zeta = check_angle("damping_ratio", damping_ratio, unit="-")
        if not 0 <= zeta < 1:
            raise ConfigurationError(f"damping_ratio must be in [0, 1) [-], got {zeta}")
        info = _gen.SUBSYSTEMS[name]
        sfx = info["suffix"]
        self.name = name
        self.damping_ratio = zeta
        self.coordinates: tuple[str, ...] = tuple(info["coordinates"])
        self.n_joints: int = int(info["n_joints"])
        self.n_elastic: int = len(self.coordinates) - self.n_joints
        #: CasADi Functions (theta, p) -> matrix, from ``generated/``.
        self.M: ca.Function = getattr(_gen, f"M_{sfx}")()
        self.K: ca.Function = getattr(_gen, f"K_{sfx}")()
        self.gravity: ca.Function = getattr(_gen, f"g_{sfx}")()
        self.e0: ca.Function = getattr(_gen, f"e0_{sfx}")()
        self.Y: ca.Function = getattr(_gen, f"Y_{sfx}")()
        #: Constant input matrix ``L = [I; 0]``.
        self.L: ca.DM = getattr(_gen, f"L_{sfx}")()

    def __repr__(self) -> str:
        return f"Subsystem({self.name!r}, damping_ratio={self.damping_ratio})"

    # -- symbolic blocks -----------------------------------------------------
    def blocks(self, theta: Any, p: Any) -> dict[str, Any]:
        """M11, M12, M22, K22, S = (M^-1)_22, P = (M^-1)_21 of Eq. (7)-(8).

        Works on SX and MX as well as on numbers (via DM).
        """
        nj = self.n_joints
        M = self.M(theta, p)
        K = self.K(theta, p)
        M11, M12, M22 = M[:nj, :nj], M[:nj, nj:], M[nj:, nj:]
        K22 = K[nj:, nj:]
        M11inv = ca.inv_minor(M11)
        Ms = M22 - M12.T @ M11inv @ M12  # Schur complement = S^-1
        S = ca.inv_minor(Ms)
        P = -S @ M12.T @ M11inv
        return {"M11": M11, "M12": M12, "M22": M22, "K22": K22, "S": S, "P": P}

    @cached_property
    def state_space(self) -> ca.Function:
        """CasADi Function (theta, p) -> (A, B) of Eq. (9)-(10)."""
        theta = ca.SX.sym("theta", 3)
        p = ca.SX.sym("p", len(_gen.PARAM_NAMES))
        b = self.blocks(theta, p)
        m = self.n_elastic
        D22 = self._damping(b["M22"], b["K22"])
        A = ca.blockcat([[-b["S"] @ D22, -b["S"] @ b["K22"]], [ca.SX.eye(m), ca.SX(m, m)]])
        B = ca.vertcat(b["P"], ca.SX(m, self.n_joints))
        return ca.Function(
            f"state_space_{self.name}", [theta, p], [A, B], ["theta", "p"], ["A", "B"]
        )

    def _damping(self, M22: ca.SX, K22: ca.SX) -> ca.SX:
        if self.damping_ratio == 0:
            return ca.SX(self.n_elastic, self.n_elastic)
        return 2 * self.damping_ratio * M22 @ _sqrtm_small(ca.solve(M22, K22))

    # -- numbers ---------------------------------------------------------------
    @staticmethod
    def _args(theta2: float, theta3: float, params: Flebot2Params | None) -> tuple:
        t2 = check_angle("theta2", theta2)
        t3 = check_angle("theta3", theta3)
        par = Flebot2Params() if params is None else params
        if not isinstance(par, Flebot2Params):
            raise TypeError(f"params must be a Flebot2Params, got {type(par).__name__}")
        return np.array([0.0, t2, t3]), par.vector()

    def matrices(
        self, theta2: float, theta3: float, params: Flebot2Params | None = None
    ) -> dict[str, np.ndarray]:
        """Numeric M, K, L, A, B and the blocks of Eq. (7)-(9) at a configuration.

        Angles in radians; ``params`` defaults to Table 1.
        """
        theta, p = self._args(theta2, theta3, params)
        out = {k: np.array(v) for k, v in self.blocks(theta, p).items()}
        out["M"] = np.array(self.M(theta, p))
        out["K"] = np.array(self.K(theta, p))
        out["L"] = np.array(self.L)
        A, B = self.state_space(theta, p)
        out["A"], out["B"] = np.array(A), np.array(B)
        out["Y"] = np.array(self.Y(theta, p))
        out["e0"] = np.array(self.e0(theta, p)).ravel()
        return out

    def modes(self, theta2: float, theta3: float, params: Flebot2Params | None = None) -> Modes:
        """Free and clamped vibration modes (undamped) at a configuration."""
        mats = self.matrices(theta2, theta3, params)
        K22, M22 = mats["K22"], mats["M22"]
        Ms = np.linalg.inv(mats["S"])
        Ms = (Ms + Ms.T) / 2
        lam_free = scipy.linalg.eigh(K22, Ms, eigvals_only=True)
        lam_c, phi = scipy.linalg.eigh(K22, M22)
        # sign convention: largest-magnitude entry positive
        idx = np.argmax(np.abs(phi), axis=0)
        phi = phi * np.sign(phi[idx, np.arange(phi.shape[1])])
        return Modes(
            free_rad_s=np.sqrt(np.sort(lam_free)),
            clamped_rad_s=np.sqrt(lam_c),
            clamped_shapes=phi,
        )

    def to_statespace(
        self,
        theta2: float,
        theta3: float,
        params: Flebot2Params | None = None,
        output: str = "state",
    ) -> Any:
        """The model of Eq. (9)-(10) as a ``control.StateSpace``.

        ``output="state"`` gives ``y = z``; ``output="moments"`` the root
        bending moments of links 2 and 3 [N m], ``y = [0, Y] z``.  Needs the
        optional dependency python-control.
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_statespace needs python-control: pip install control") from exc
        mats = self.matrices(theta2, theta3, params)
        A, B = mats["A"], mats["B"]
        m = self.n_elastic
        if output == "state":
            C = np.eye(2 * m)
        elif output == "moments":
            C = np.hstack([np.zeros((2, m)), mats["Y"]])
        else:
            raise ConfigurationError(f"output must be 'state' or 'moments', got {output!r}")
        D = np.zeros((C.shape[0], B.shape[1]))
        return control.ss(A, B, C, D)


_CACHE: dict[tuple[str, float], Subsystem] = {}


def subsystem(name: str, damping_ratio: float = 0.0) -> Subsystem:
    """The (cached) :class:`Subsystem` called ``name``."""
    key = (name, float(damping_ratio))
    if key not in _CACHE:
        _CACHE[key] = Subsystem(name, damping_ratio)
    return _CACHE[key]
