"""Linear subsystems of a model (Eq. 9-10) and their vibration modes.

A :class:`Subsystem` is one decoupled block of the linearisation of a
:class:`~flexmodel.core.model.Model`, ``M(theta) q'' + K(theta) q = L dtau``, with the
state-space model of Eq. (9)-(10)::

    z = [de; e],   dz/dt = A z + B dtau,
    A = [[-S D22, -S K22], [I, 0]],   B = [P; 0],
    S = (M^-1)_22,  P = (M^-1)_21

(``D22`` is the optional modal damping, zero in the paper).  Two sets of
frequencies are reported (docs/model.md): *free* -- the joints free, zero
joint torque: the eigenvalues of ``S K22``; *clamped* -- the joints locked:
``(K22 - w^2 M22) phi = 0``.  Vibration mode ``i`` is the ``i``-th clamped
mode, ascending.

Configurations
--------------
The linear model of a subsystem depends on its *configuration variables*
(``Subsystem.configuration``), some of the joint angles.  A configuration is
given as a mapping ``{joint: angle [rad]}``, as a sequence of the model's
full joint vector, or as a sequence in the order of the model's default
:class:`~flexmodel.core.Plane` (for FLEBOT II ``(theta2, theta3)``).  Joints left out are 0.

(Over 500 lines because the numeric blocks of a many-mode subsystem, formed
with LAPACK beside the symbolic ones of Eq. (7)-(9), belong to the subsystem.)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.linalg import spd_inverse
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_scalar

if TYPE_CHECKING:
    from flexmodel.core.model import Model

__all__ = [
    "Subsystem",
    "Modes",
    "Config",
]

#: A configuration: ``{joint: rad}``, the full joint vector, or default-plane values.
Config = Mapping[str, float] | Sequence[float] | np.ndarray


@dataclass(frozen=True)
class Modes:
    """Vibration modes of a subsystem at one configuration.

    Returned by :meth:`Subsystem.modes`.

    Parameters
    ----------
    free_rad_s : ndarray (m,)
        Free frequencies, sqrt(eig(S K22)), ascending [rad/s].
    clamped_rad_s : ndarray (m,)
        Clamped frequencies, joints locked, ascending [rad/s].
    clamped_shapes : ndarray (m, m)
        Column ``i``: clamped mode shape ``phi_i``, mass-normalised
        (``phi^T M22 phi = 1``), its largest-magnitude entry positive [1/sqrt(kg)].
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
    raise ConfigurationError(
        f"modal damping in the CasADi model is available for up to 2 elastic coordinates, "
        f"this subsystem has {n}; the numeric path (Subsystem.matrices) has it for any number"
    )


class Subsystem:
    """A linear subsystem of Eq. (5): ``M(theta) q'' + K(theta) q = L dtau``.

    Get one from :meth:`Model.subsystem`.

    Parameters
    ----------
    model : Model
        The model the subsystem belongs to.
    name : str
        One of ``model.subsystem_names``.
    damping_ratio : float, optional
        Modal damping ratio of every clamped mode, ``D22 = 2 zeta M22
        sqrtm(M22^-1 K22)`` (default 0, as in the paper) [-].

    Raises
    ------
    ConfigurationError
        If ``name`` is not a subsystem of ``model``, or ``damping_ratio`` is not in [0, 1).
    """

    def __init__(self, model: Model, name: str, damping_ratio: float = 0.0) -> None:
        if name not in model.subsystem_names:
            raise ConfigurationError(
                f"unknown subsystem {name!r} of model {model.name}; expected one of "
                f"{', '.join(model.subsystem_names)}"
            )
        zeta = check_scalar(damping_ratio, "damping_ratio", "-")
        if not 0 <= zeta < 1:
            raise ConfigurationError(f"damping_ratio must be in [0, 1) [-], got {zeta}")
        info = model.metadata.subsystems[name]
        sfx = info.suffix
        self.model = model
        self.name = name
        self.damping_ratio = zeta
        self.coordinates: tuple[str, ...] = info.coordinates
        self.joints: tuple[str, ...] = info.joints
        self.n_joints: int = info.n_joints
        self.n_elastic: int = len(self.coordinates) - self.n_joints
        #: Joint angles the linear model depends on (chain order).
        self.configuration: tuple[str, ...] = info.configuration
        #: Names of the rows of ``Y`` (root bending moments).
        self.moment_names: tuple[str, ...] = info.moments
        self._suffix = sfx
        #: Constant input matrix ``L = [I; 0]``.
        self.L: ca.DM = getattr(model.module, f"L_{sfx}")()

    def __repr__(self) -> str:
        return f"Subsystem({self.model.name!r}, {self.name!r}, damping_ratio={self.damping_ratio})"

    # -- the generated Functions, (theta, p) -> matrix, theta the full joint vector; each
    # built on first use (a many-segment K holds the symbolic inverse of its compliance:
    # seconds of CasADi construction that a command reading M and C only never pays)
    @property
    def M(self) -> ca.Function:
        """``(theta, p) -> M``, the subsystem's mass matrix of Eq. (7) (SI units)."""
        return self.model.function(f"M_{self._suffix}")

    @property
    def K(self) -> ca.Function:
        """``(theta, p) -> K``, its stiffness matrix of Eq. (7), zero in the joints' rows and columns."""
        return self.model.function(f"K_{self._suffix}")

    @property
    def gravity(self) -> ca.Function:
        """``(theta, p) -> g``, its gravity terms at e = 0 (SI units)."""
        return self.model.function(f"g_{self._suffix}")

    @property
    def e0(self) -> ca.Function:
        """``(theta, p) -> e0 = -C_e g_e``, the static deflection under gravity, Eq. (3)."""
        return self.model.function(f"e0_{self._suffix}")

    @property
    def Y(self) -> ca.Function:
        """``(theta, p) -> Y``, the root bending moments (rows :attr:`moment_names`) per unit elastic coordinate."""
        return self.model.function(f"Y_{self._suffix}")

    @property
    def compliance(self) -> ca.Function | None:
        """``(theta, p) -> C22 = K22^-1``, the flexibility of the elastic coordinates.

        None for a module that has none; a polynomial in the angles, where
        ``K22`` holds the inverse of it.
        """
        name = f"compliance_{self._suffix}"
        return self.model.function(name) if hasattr(self.model.module, name) else None

    @property
    def d(self) -> int:
        """Dimension of the configuration space (number of configuration variables)."""
        return len(self.configuration)

    def servo_gains(self, p: Any) -> Any:
        """Diagonal of the servo gain matrix Lambda of Eq. (13) for this subsystem's joints.

        Parameters
        ----------
        p : casadi.SX, casadi.MX or ndarray
            The parameter vector (METADATA order, SI units).

        Returns
        -------
        casadi.SX, casadi.MX or ndarray
            The gains of the subsystem's joints, a column [N m s/rad].
        """
        return self.model.servo_gains(self.joints, p)

    def joint_damping(self, p: Any) -> Any:
        """The dampers of the elastic joints: a diagonal on their deflections, m x m.

        The ``damping`` of each elastic joint whose deflection is one of this subsystem's
        elastic coordinates (docs/robots.md); zero elsewhere.

        Parameters
        ----------
        p : casadi.SX, casadi.MX or ndarray
            The parameter vector (METADATA order, SI units).

        Returns
        -------
        casadi.SX or ndarray
            The damping matrix [N m s/rad; N s/m] (zero without damped joints).
        """
        names = self.model.Params.NAMES
        elastic = list(self.coordinates[self.n_joints :])
        m = len(elastic)
        entries = []
        for j in self.model.metadata.joints:
            if j.deflection in elastic and j.damping is not None:
                c = p[names.index(j.damping)] if isinstance(j.damping, str) else float(j.damping)
                entries.append((elastic.index(j.deflection), c))
        if isinstance(p, (ca.SX, ca.MX)):
            D = ca.SX(m, m) if isinstance(p, ca.SX) else ca.MX(m, m)
            for i, c in entries:
                D[i, i] = c
            return D
        out = np.zeros((m, m))
        for i, c in entries:
            out[i, i] = float(c)
        return out

    # -- symbolic blocks -----------------------------------------------------
    def blocks(self, theta: Any, p: Any) -> dict[str, Any]:
        """M11, M12, M22, K22, S = (M^-1)_22, P = (M^-1)_21 of Eq. (7)-(8).

        Works on SX and MX as well as on numbers (via DM).

        Parameters
        ----------
        theta : casadi.SX, casadi.MX or array_like
            All joint angles of the model [rad].
        p : casadi.SX, casadi.MX or array_like
            The parameter vector (METADATA order, SI units).

        Returns
        -------
        dict
            ``"M11"``, ``"M12"``, ``"M22"`` [kg m^2, kg m, kg], ``"K22"`` [N/m],
            ``"S"`` and ``"P"``, of the type of the inputs.
        """
        nj = self.n_joints
        M = self.M(theta, p)
        K = self.K(theta, p)
        M11, M12, M22 = M[:nj, :nj], M[:nj, nj:], M[nj:, nj:]
        K22 = K[nj:, nj:]
        M11inv = ca.inv(M11)
        Ms = M22 - M12.T @ M11inv @ M12  # Schur complement = S^-1
        S = ca.inv(Ms)
        P = -S @ M12.T @ M11inv
        return {"M11": M11, "M12": M12, "M22": M22, "K22": K22, "S": S, "P": P}

    def linear_blocks(
        self, config: Config, params: Parameters | None = None
    ) -> dict[str, np.ndarray]:
        """Numeric M, K, L and the blocks of Eq. (7)-(8): the part of :meth:`matrices` modes need.

        For more than two elastic coordinates K22 is the compliance inverted in
        numbers (:func:`~flexmodel.core.linalg.spd_inverse`, as the batches do):
        the SX of ``K`` holds its symbolic inverse, seconds of CasADi construction
        for a many-segment link, and neither it nor ``Y`` and ``e0`` is built here.

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`theta`) [rad].
        params : Parameters, optional
            The parameters (default: the model's defaults).

        Returns
        -------
        dict of str to ndarray
            ``M``, ``K``, ``L`` and ``M11``, ``M12``, ``M22``, ``K22``, ``S``, ``P`` (as :meth:`matrices`).

        Raises
        ------
        ConfigurationError
            If the subsystem has no elastic coordinates, or the configuration is invalid.
        ParameterError
            If an angle or a parameter is invalid.
        NumericalError
            If a matrix is not finite at the configuration.
        """
        theta, p = self.arguments(config, params)
        if self.n_elastic == 0:
            raise ConfigurationError(
                f"subsystem {self.name} of model {self.model.name} has no elastic coordinates"
            )
        nj = self.n_joints
        Mn = np.array(self.M(theta, p))
        compliance = self.compliance
        if self.n_elastic > 2 and compliance is not None:
            Kn = np.zeros_like(Mn)
            Kn[nj:, nj:] = spd_inverse(np.array(compliance(theta, p)))
        else:
            Kn = np.array(self.K(theta, p))
        if self.n_elastic > 2:
            # in numbers: CasADi's inverse of a numeric matrix costs ~15 ms at 20 x 20
            out = self._numeric_blocks(Mn, Kn)
        else:
            out = {k: np.array(v) for k, v in self.blocks(theta, p).items()}
        out["M"], out["K"] = Mn, Kn
        out["L"] = np.array(self.L)
        bad = [k for k, v in out.items() if not np.all(np.isfinite(v))]
        if bad:
            raise NumericalError(
                f"subsystem {self.name} of model {self.model.name}: {', '.join(bad)} not finite "
                f"at this configuration (the parameters reach the ends of floating point)"
            )
        return out

    def _numeric_blocks(self, M: np.ndarray, K: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`blocks` of numeric ``M`` and ``K``, by LAPACK."""
        nj = self.n_joints
        M11, M12, M22 = M[:nj, :nj], M[:nj, nj:], M[nj:, nj:]
        M11inv = np.linalg.inv(M11)
        S = np.linalg.inv(M22 - M12.T @ M11inv @ M12)
        P = -S @ M12.T @ M11inv
        return {"M11": M11, "M12": M12, "M22": M22, "K22": K[nj:, nj:], "S": S, "P": P}

    def damping_matrix(self, M22: Any, K22: Any, p: Any = None) -> Any:
        """D22: modal damping 2 zeta M22 sqrtm(M22^-1 K22) plus the elastic joints' dampers.

        The modal part in SX needs m <= 2 when zeta > 0; the joints' dampers
        (:meth:`joint_damping`) are added when ``p`` is given.

        Parameters
        ----------
        M22 : casadi.SX
            The elastic block of the mass matrix [kg].
        K22 : casadi.SX
            The elastic block of the stiffness matrix [N/m].
        p : casadi.SX, optional
            The parameter vector, for the joints' dampers.

        Returns
        -------
        casadi.SX
            The damping matrix D22 [N s/m] (zero without a damping ratio or dampers).

        Raises
        ------
        ConfigurationError
            With a damping ratio and more than two elastic coordinates (use :meth:`matrices`).
        """
        D = (
            ca.SX(self.n_elastic, self.n_elastic)
            if self.damping_ratio == 0
            else 2 * self.damping_ratio * M22 @ _sqrtm_small(ca.solve(M22, K22))
        )
        return D if p is None else D + self.joint_damping(p)

    @cached_property
    def state_space(self) -> ca.Function:
        """CasADi Function (theta, p) -> (A, B) of Eq. (9)-(10)."""
        theta = ca.SX.sym("theta", len(self.model.joints))
        p = ca.SX.sym("p", len(self.model.Params.NAMES))
        b = self.blocks(theta, p)
        m = self.n_elastic
        D22 = self.damping_matrix(b["M22"], b["K22"], p)
        A = ca.blockcat([[-b["S"] @ D22, -b["S"] @ b["K22"]], [ca.SX.eye(m), ca.SX(m, m)]])
        B = ca.vertcat(b["P"], ca.SX(m, self.n_joints))
        return ca.Function(
            f"state_space_{self.name}", [theta, p], [A, B], ["theta", "p"], ["A", "B"]
        )

    # -- numbers ---------------------------------------------------------------
    def theta(self, config: Config) -> np.ndarray:
        """The full joint vector [rad] of ``config`` (see the module docstring).

        Besides the model's forms, the values of this subsystem's own
        configuration angles in order (FLEBOT II's vertical subsystem:
        ``(theta3,)``).

        Parameters
        ----------
        config : mapping or sequence
            ``{joint: angle [rad]}``, the full joint vector, the default plane's values, or
            this subsystem's configuration angles in order [rad].

        Returns
        -------
        ndarray
            All joint angles of the model [rad], joints left out 0.

        Raises
        ------
        ConfigurationError
            If an angle the subsystem depends on is missing, a name is not a joint, or the
            sequence has the wrong length.
        ParameterError
            If an angle is not a finite number.
        """
        names = self.configuration
        if not isinstance(config, Mapping) and names:
            vals = (
                list(config)
                if isinstance(config, (list, tuple))
                else list(np.asarray(config, dtype=object).ravel())
            )
            if len(vals) == len(names) and len(vals) not in (
                len(self.model.joints),
                len(self.model.configuration),
            ):
                return self.model.theta(dict(zip(names, vals)), require=names)
        return self.model.theta(config, require=names)

    def arguments(self, config: Config, params: Parameters | None) -> tuple[np.ndarray, np.ndarray]:
        """``(theta, p)`` for the generated Functions, validated.

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`theta`) [rad].
        params : Parameters or None
            The parameters (None: the model's defaults).

        Returns
        -------
        theta : ndarray
            All joint angles [rad].
        p : ndarray
            The parameter vector (METADATA order, SI units).

        Raises
        ------
        ConfigurationError, ParameterError
            As :meth:`theta` and :meth:`Model.pvec`.
        """
        return self.theta(config), self.model.pvec(params)

    def matrices(self, config: Config, params: Parameters | None = None) -> dict[str, np.ndarray]:
        """Numeric M, K, L, A, B, Y, e0 and the blocks of Eq. (7)-(9) at a configuration.

        Angles in radians; ``params`` defaults to the model's defaults.  With
        a damping ratio, ``D22`` is formed from the clamped modes (any size).

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`theta`) [rad].
        params : Parameters, optional
            The parameters (default: the model's defaults).

        Returns
        -------
        dict of str to ndarray
            ``M`` and ``K`` (the subsystem's, SI units), ``L``, ``A`` and ``B`` of Eq. (9)-(10),
            the root-moment map ``Y`` [N m per m], the gravity deflection ``e0`` [m] and the
            blocks ``M11``, ``M12``, ``M22``, ``K22``, ``S``, ``P``.

        Raises
        ------
        ConfigurationError
            If the subsystem has no elastic coordinates, or the configuration is invalid.
        ParameterError
            If an angle or a parameter is invalid.
        """
        out = self.linear_blocks(config, params)
        theta, p = self.arguments(config, params)
        m, nj = self.n_elastic, self.n_joints
        if m <= 2:
            A, B = self.state_space(theta, p)
            out["A"], out["B"] = np.array(A), np.array(B)
        else:
            # in numbers: the symbolic state space inverts an m x m SX matrix
            M22, S = out["M22"], out["S"]
            D22 = np.zeros((m, m))
            if self.damping_ratio > 0:
                import scipy.linalg  # (a function-level import: `import flexmodel` without SciPy)

                lam, phi = scipy.linalg.eigh(out["K22"], M22)
                D22 = M22 @ phi @ np.diag(2 * self.damping_ratio * np.sqrt(lam)) @ phi.T @ M22
            D22 = D22 + self.joint_damping(p)
            out["A"] = np.block([[-S @ D22, -S @ out["K22"]], [np.eye(m), np.zeros((m, m))]])
            out["B"] = np.vstack([out["P"], np.zeros((m, nj))])
        out["Y"] = np.array(self.Y(theta, p))
        out["e0"] = np.array(self.e0(theta, p)).ravel()
        return out

    def modal_amplitudes(
        self, config: Config, e: np.ndarray, ed: np.ndarray, params: Parameters | None = None
    ) -> np.ndarray:
        """Amplitude of every clamped mode of an elastic state [sqrt(kg) m].

        The elastic deflections ``e`` [m] and their rates ``ed`` [m/s] (the
        subsystem's elastic coordinates, in its order) are projected on the
        mass-normalised clamped modes at ``config``, ``eta = Phi^T M22 e``; the
        amplitude of mode ``i`` is ``sqrt(eta_i^2 + (eta_i' / omega_i)^2)``
        (the mass-normalised modal coordinate of a free oscillation).

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`matrices`).
        e, ed : ndarray (m,)
            Elastic deflections [m] and rates [m/s], measured from the
            equilibrium (the gravity deflection, where there is one).
        params : Parameters, optional
            The parameters (default: the model's defaults).

        Returns
        -------
        ndarray (m,)
            Amplitude per clamped mode, ascending in frequency [sqrt(kg) m].
        """
        mats = self.linear_blocks(config, params)
        modes = self.modes(config, params)
        W = mats["M22"] @ modes.clamped_shapes
        eta, etad = e @ W, ed @ W
        return np.sqrt(eta**2 + (etad / modes.clamped_rad_s) ** 2)

    def modes(self, config: Config, params: Parameters | None = None) -> Modes:
        """Free and clamped vibration modes (undamped) at a configuration.

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`theta`) [rad].
        params : Parameters, optional
            The parameters (default: the model's defaults).

        Returns
        -------
        Modes
            Free and clamped frequencies [rad/s] and the clamped mode shapes.

        Raises
        ------
        ConfigurationError
            If the configuration is invalid or the free problem is singular (the elastic
            coordinates have no inertia of their own with the joints free).
        ParameterError
            If an angle or a parameter is invalid.
        """
        mats = self.linear_blocks(config, params)
        K22, M22 = mats["K22"], mats["M22"]
        # the Schur complement M22 - M21 M11^-1 M12 = S^-1, formed directly
        Ms = M22 - mats["M12"].T @ np.linalg.solve(mats["M11"], mats["M12"])
        Ms = (Ms + Ms.T) / 2
        try:
            np.linalg.cholesky(Ms)
        except np.linalg.LinAlgError:
            raise ConfigurationError(
                f"the free problem of subsystem {self.name} of model {self.model.name} is "
                "singular: with the joints free, the elastic coordinates have no inertia of "
                "their own (M22 - M21 M11^-1 M12 is not positive definite; a joint without "
                "actuator inertia that carries a single mass?)"
            ) from None
        import scipy.linalg  # (a function-level import: `import flexmodel` without SciPy)

        lam_free = scipy.linalg.eigh(K22, Ms, eigvals_only=True)
        lam_c, phi = scipy.linalg.eigh(K22, M22)
        idx = np.argmax(np.abs(phi), axis=0)
        phi = phi * np.sign(phi[idx, np.arange(phi.shape[1])])
        return Modes(
            free_rad_s=np.sqrt(np.sort(lam_free)),
            clamped_rad_s=np.sqrt(lam_c),
            clamped_shapes=phi,
        )

    def to_statespace(
        self,
        config: Config,
        params: Parameters | None = None,
        output: str = "state",
    ) -> Any:
        """The torque plant as a ``control.StateSpace``, named (needs python-control).

        The model of Eq. (9)-(10): joint torques in, the elastic coordinates
        of the clamped problem as states.  The design plant of the
        controllers (Eq. (13) with the servo and the velocity command as a
        state) is :func:`flexmodel.control.design_statespace`; their state
        orders side by side:

        ==========  ============================================  ==========================
        plant       states, in order                              inputs
        ==========  ============================================  ==========================
        ``torque``  ``d<e>`` for each elastic coordinate ``e``,    ``tau_<joint>`` [N m]
                    then ``<e>`` (``z = [e'; e]``, 2 m states)
        ``design``  ``<q>`` for every coordinate (joints, then     ``v_<joint>`` [rad/s^2]
                    elastic), then ``d<q>``, then ``u_<joint>``
                    (``x = [q; q'; u]``, 2 nq + nj states)
        ==========  ============================================  ==========================

        ``output="state"`` gives ``y = z`` (named as the states);
        ``output="moments"`` the root bending moments ``moment_names`` [N m],
        ``y = [0, Y] z``.

        Parameters
        ----------
        config : mapping or sequence
            The configuration (as for :meth:`theta`) [rad].
        params : Parameters, optional
            The parameters (default: the model's defaults).
        output : {"state", "moments"}, optional
            The outputs: the states [m/s, m] or the root bending moments [N m].

        Returns
        -------
        control.StateSpace
            The torque plant with named states, inputs ``tau_<joint>`` [N m] and outputs.

        Raises
        ------
        ImportError
            Without python-control.
        ConfigurationError
            If ``output`` is neither, or as :meth:`matrices`.
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_statespace needs python-control: pip install control") from exc
        if output not in ("state", "moments"):
            raise ConfigurationError(f"output must be 'state' or 'moments', got {output!r}")
        mats = self.matrices(config, params)
        A, B = mats["A"], mats["B"]
        m = self.n_elastic
        elastic = self.coordinates[self.n_joints :]
        if output == "state":
            C = np.eye(2 * m)
            outputs = [f"d{c}" for c in elastic] + list(elastic)
        else:
            C = np.hstack([np.zeros((len(self.moment_names), m)), mats["Y"]])
            outputs = [n.replace(" ", "_") for n in self.moment_names]
        D = np.zeros((C.shape[0], B.shape[1]))
        return control.ss(
            A,
            B,
            C,
            D,
            states=[f"d{c}" for c in elastic] + list(elastic),
            inputs=[f"tau_{j}" for j in self.joints],
            outputs=outputs,
        )
