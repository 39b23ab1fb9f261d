"""Models: one generated module's metadata, parameters and CasADi Functions, for any robot.

A :class:`Model` wraps one generated module (``flexmodel.generated.<name>``,
or a module derived from a user's description): its metadata, a parameters
class, and the CasADi Functions.  Its linear subsystems (Eq. 9-10) and their
vibration modes are :class:`~flexmodel.core.subsystem.Subsystem` (built by
:meth:`Model.subsystem`); a configuration (:data:`Config`) is resolved to the
full joint vector by :meth:`Model.theta`.  ``Subsystem``, ``Modes`` and
``Config`` stay importable from here, where most of the package imports them.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from functools import cached_property
from pathlib import Path
from types import ModuleType
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.core.metadata import ModelMetadata, read_metadata
from flexmodel.core.params import Parameters, parameters_class
from flexmodel.core.plane import Plane
from flexmodel.core.subsystem import Config, Modes, Subsystem
from flexmodel.core.validation import check_angle, check_scalar

__all__ = [
    "Model",
    "Subsystem",
    "Modes",
    "Config",
]


class Model:
    """A robot model: metadata, parameters and the generated CasADi Functions.

    Use :func:`load_model`.  ``Model.Params`` is the frozen parameters
    dataclass; ``model.subsystem(name)`` a linear subsystem.

    Parameters
    ----------
    module : module
        A generated module (``flexmodel.generated.<name>`` or one derived from a description).
    origin : str
        Where it came from (``"shipped:flebot2"``, a path), for messages.

    Raises
    ------
    MetadataError
        If the module's METADATA is not of the current generator format.
    """

    def __init__(self, module: ModuleType, origin: str) -> None:
        self.module = module
        #: The generated module's METADATA, validated and typed.
        self.metadata: ModelMetadata = read_metadata(module.METADATA, origin)
        self.name: str = self.metadata.name
        self.title: str = self.metadata.title
        self.origin = origin
        #: What :func:`~flexmodel.core.loading.load_model` takes to load this model again (in
        #: another process): the shipped name, or the path it came from.
        self.reference: str = origin.removeprefix("shipped:")
        self.Params: type[Parameters] = parameters_class(self.name, self.metadata.parameters)
        self.joints: tuple[str, ...] = tuple(j.name for j in self.metadata.joints)
        self.coordinates: tuple[str, ...] = tuple(c.name for c in self.metadata.coordinates)
        self.subsystem_names: tuple[str, ...] = tuple(self.metadata.subsystems)
        self.uncoupled: tuple[str, ...] = self.metadata.uncoupled
        source = Path(module.__file__).read_bytes() if module.__file__ else b""
        #: Hash of the generated module: every cache is keyed by it.
        self.hash: str = hashlib.sha256(source).hexdigest()[:16]
        self._functions: dict[str, ca.Function] = {}
        self._subsystems: dict[tuple[str, float], Subsystem] = {}

    def __repr__(self) -> str:
        return (
            f"<Model {self.name!r}: {len(self.joints)} joints, {len(self.coordinates)} coordinates>"
        )

    # -- pieces --------------------------------------------------------------
    def function(self, name: str) -> ca.Function:
        """The generated Function ``name`` (built once).

        Parameters
        ----------
        name : str
            A Function of the generated module (``M_full``, ``K_horizontal``, ...).

        Returns
        -------
        casadi.Function
            The Function, cached on the model.

        Raises
        ------
        ConfigurationError
            If the module has no Function of that name.
        """
        if name not in self._functions:
            factory = getattr(self.module, name, None)
            if factory is None:
                raise ConfigurationError(f"model {self.name} has no Function {name!r}")
            self._functions[name] = factory()
        return self._functions[name]

    def subsystem(self, name: str, damping_ratio: float = 0.0) -> Subsystem:
        """The (cached) :class:`Subsystem` called ``name``.

        Parameters
        ----------
        name : str
            One of :attr:`subsystem_names`.
        damping_ratio : float, optional
            Modal damping ratio of every clamped mode (default 0, as in the paper) [-].

        Returns
        -------
        Subsystem
            The subsystem, built once per name and damping ratio.

        Raises
        ------
        ConfigurationError
            If ``name`` is unknown or ``damping_ratio`` is not in [0, 1).
        """
        key = (name, float(damping_ratio))
        if key not in self._subsystems:
            self._subsystems[key] = Subsystem(self, name, damping_ratio)
        return self._subsystems[key]

    def params(self, **values: float) -> Parameters:
        """The default parameters with ``values`` replaced (validated).

        Parameters
        ----------
        **values : float
            Parameter values by name, in SI units (``EI2=40.0`` [N m^2]).

        Returns
        -------
        Parameters
            A frozen instance of :attr:`Params`.

        Raises
        ------
        ParameterError
            If a name is unknown or a value is not allowed (its unit in the message).
        """
        return self.Params().with_values(values)

    def pvec(self, params: Parameters | None) -> np.ndarray:
        """The parameter vector of ``params`` (defaults when None), type-checked.

        Parameters
        ----------
        params : Parameters or None
            Parameters of this model (None: the defaults).

        Returns
        -------
        ndarray
            The values in METADATA order, SI units.

        Raises
        ------
        ParameterError
            If ``params`` are not this model's parameters.
        """
        par = self.Params() if params is None else params
        if not isinstance(par, self.Params):
            raise ParameterError(
                f"params must be the parameters of model {self.name} "
                f"({self.Params.__name__}), got {type(par).__name__}"
            )
        return par.vector()

    def servo_gains(self, joints: Sequence[str], p: Any) -> Any:
        """Servo gains (a column, CasADi or numpy) of ``joints`` from the parameter vector.

        Parameters
        ----------
        joints : sequence of str
            Joint names.
        p : casadi.SX, casadi.MX or ndarray
            The parameter vector (METADATA order, SI units).

        Returns
        -------
        casadi.SX, casadi.MX or ndarray
            The servo gains Lambda of the joints [N m s/rad].

        Raises
        ------
        ConfigurationError
            If a joint has no servo gain in its description.
        """
        names = self.Params.NAMES
        out = []
        for j in joints:
            g = self.metadata.joint(j).servo_gain
            if g is None:
                raise ConfigurationError(
                    f"joint {j!r} of model {self.name} has no servo_gain; the closed-loop "
                    "analyses need one (docs/robots.md)"
                )
            out.append(p[names.index(g)] if isinstance(g, str) else float(g))
        if isinstance(p, (ca.SX, ca.MX)):
            return ca.vertcat(*out)
        return np.array(out, dtype=float)

    # -- configurations ------------------------------------------------------
    @cached_property
    def configuration(self) -> tuple[str, ...]:
        """Joint angles any subsystem's linear model depends on (chain order)."""
        used = {c for s in self.metadata.subsystems.values() for c in s.configuration}
        return tuple(j for j in self.joints if j in used)

    def plane(
        self, vary: Sequence[str] | None = None, fix: Mapping[str, float] | None = None
    ) -> Plane:
        """A slice of the joint space; without ``vary`` the default plane.

        The default plane varies the model's configuration variables when
        there are at most two; otherwise a slice must be chosen.

        Parameters
        ----------
        vary : sequence of str, optional
            The one or two joints that vary (default: the model's configuration).
        fix : mapping of str to float, optional
            Values of the other joints [rad] (default 0).

        Returns
        -------
        Plane
            The slice.

        Raises
        ------
        ConfigurationError
            If the model depends on more than two angles and ``vary`` is not given, the
            joints are invalid, or a prismatic joint would vary.
        ParameterError
            If a fixed angle is not finite.
        """
        if vary is None:
            if len(self.configuration) > 2:
                raise ConfigurationError(
                    f"model {self.name} depends on {len(self.configuration)} joint angles "
                    f"({', '.join(self.configuration)}): choose a 2-D slice "
                    "(vary two of them, fix the others)"
                )
            vary = self.configuration
        prismatic = [j for j in vary if self.metadata.joint(j).type == "prismatic"]
        if prismatic:
            raise ConfigurationError(
                f"model {self.name}: the prismatic joint {prismatic[0]} [m] cannot vary in a "
                "slice: singular sets, lines and maps scan joint angles on the torus; fix it "
                f"({prismatic[0]} in fix, --fix {prismatic[0]}=M) and vary revolute joints only"
            )
        fixed = tuple(
            (
                j,
                check_scalar(v, j, "m")
                if self.metadata.joint(j).type == "prismatic"
                else check_angle(j, v),
            )
            for j, v in (fix or {}).items()
        )
        return Plane(self, tuple(vary), fixed)

    def theta(self, config: Config, require: Sequence[str] = ()) -> np.ndarray:
        """The full joint vector [rad] of ``config``; ``require`` must be given.

        Parameters
        ----------
        config : mapping or sequence
            ``{joint: angle [rad]}``, the full joint vector, or the default plane's values [rad].
        require : sequence of str, optional
            Joints the configuration must give.

        Returns
        -------
        ndarray
            All joint angles [rad], joints left out 0.

        Raises
        ------
        ConfigurationError
            If a name is not a joint, a required joint is missing, or the length is wrong.
        ParameterError
            If an angle is not a finite number.
        """
        nj = len(self.joints)
        th = np.zeros(nj)
        if isinstance(config, Mapping):
            given = set()
            for j, v in config.items():
                if j not in self.joints:
                    raise ConfigurationError(
                        f"{j!r} is not a joint of model {self.name} (joints: {', '.join(self.joints)})"
                    )
                th[self.joints.index(j)] = check_angle(j, v)
                given.add(j)
            missing = [j for j in require if j not in given]
            if missing:
                raise ConfigurationError(
                    f"the configuration needs {', '.join(missing)} [rad] (model {self.name})"
                )
            return th
        values = (
            list(np.asarray(config, dtype=object).ravel())
            if not isinstance(config, (list, tuple))
            else list(config)
        )
        if len(values) == nj:
            for i, v in enumerate(values):
                th[i] = check_angle(self.joints[i], v)
            return th
        names = self.configuration
        if len(values) == len(names) and len(names) <= 2:
            for j, v in zip(names, values):
                th[self.joints.index(j)] = check_angle(j, v)
            return th
        raise ConfigurationError(
            f"a configuration of model {self.name} is a mapping joint -> rad, the full joint "
            f"vector ({', '.join(self.joints)}) or the values of ({', '.join(names)}); "
            f"got {len(values)} values"
        )
