"""The contract between ``derive`` and the runtime: a generated module's METADATA, typed.

``python -m derive`` writes a plain-dict ``METADATA`` into every generated
module (so that the module needs nothing but CasADi).  The runtime reads it
once, through :func:`read_metadata`, into the frozen dataclasses below, and
validates it: a module of an older generator, or one whose table lacks a key
or has a value of the wrong type, is refused with a
:class:`MetadataError` that says what is wrong and how to regenerate it.
Nothing else in the runtime indexes the raw dict.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flexmodel.core.errors import ConfigurationError

__all__ = [
    "SUPPORTED_GENERATORS",
    "MetadataError",
    "JointInfo",
    "LinkInfo",
    "CoordinateInfo",
    "ParameterInfo",
    "SubsystemInfo",
    "ModelMetadata",
    "read_metadata",
]

#: The generator format versions (``METADATA["generator"]``) this runtime reads.
SUPPORTED_GENERATORS = ("2", "3")


class MetadataError(ConfigurationError):
    """A generated module's METADATA is of another format, or malformed."""


def _get(table: Mapping[str, Any], key: str, kind: type | tuple[type, ...], where: str) -> Any:
    if key not in table:
        raise MetadataError(f"{where}: METADATA has no key {key!r}")
    value = table[key]
    if not isinstance(value, kind):
        names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise MetadataError(
            f"{where}: METADATA[{key!r}] must be {names}, got {type(value).__name__}"
        )
    return value


def _strings(value: Any, key: str, where: str) -> tuple[str, ...]:
    if not isinstance(value, (tuple, list)) or not all(isinstance(x, str) for x in value):
        raise MetadataError(f"{where}: METADATA[{key!r}] must be a sequence of names")
    return tuple(value)


@dataclass(frozen=True)
class JointInfo:
    """A joint: its name, its axis, its actuator inertia and servo gain, its type and spring.

    ``inertia``, ``servo_gain``, ``stiffness`` and ``damping`` are parameter names,
    numbers, or ``None`` (not given in the description).

    Parameters
    ----------
    name : str
        The joint's name (``theta1``).
    axis : str or tuple of float
        Its axis in its frame: ``"x"``, ``"y"``, ``"z"`` or a vector.
    inertia : str, float or None
        The link-side actuator inertia: a parameter name or a value [kg m^2; kg, prismatic].
    servo_gain : str, float or None
        The velocity servo's gain Lambda of Eq. (12): a parameter name or a value
        [N m s/rad; N s/m, prismatic].
    type : {"revolute", "prismatic"}
        A rotation (coordinate in rad) or a translation (in m) along the axis.
    stiffness : str, float or None
        An elastic joint's stiffness [N m/rad; N/m] (None: rigid).
    damping : str, float or None
        Its damping [N m s/rad; N s/m].
    deflection : str or None
        The elastic coordinate of its deflection (the link side is the joint's coordinate
        plus it), or None (rigid; or condensed, when no inertia lies between the joint and
        the next flexible link: ``notes`` says so).
    """

    name: str
    axis: str | tuple[float, ...]
    inertia: str | float | None
    servo_gain: str | float | None
    type: str = "revolute"
    stiffness: str | float | None = None
    damping: str | float | None = None
    deflection: str | None = None

    @property
    def unit(self) -> str:
        """The unit of the joint's coordinate: ``"rad"`` or ``"m"``."""
        return "m" if self.type == "prismatic" else "rad"


@dataclass(frozen=True)
class LinkInfo:
    """A flexible link: its name, the parameter of its length, its segment and node counts.

    Parameters
    ----------
    name : str
        The link's name.
    length : str
        The parameter holding its length [m].
    segments : int
        Its number of lumped segments.
    nodes : int
        Its number of mass nodes.
    """

    name: str
    length: str
    segments: int
    nodes: int


@dataclass(frozen=True)
class CoordinateInfo:
    """A generalised coordinate: a joint angle [rad] or an elastic deflection [m].

    ``link``, ``node``, ``direction``, ``mass`` (an expression in the
    parameters) and ``replaces`` (the coordinate of the chain it stands for,
    where a description renames one, with its ``definition`` in the chain's
    coordinates) are set for elastic coordinates,
    ``axis`` for joints.

    Parameters
    ----------
    name : str
        The coordinate's name (``w2``).
    kind : {"joint", "elastic"}
        A joint angle or an elastic deflection.
    unit : str
        ``"rad"`` or ``"m"``.
    axis : str, optional
        A joint's axis.
    link : str, optional
        The link an elastic coordinate deflects.
    node : int, optional
        Its node on the link.
    direction : str, optional
        The direction of the deflection.
    mass : str, optional
        The mass at the node, an expression in the parameters [kg].
    replaces : str, optional
        The chain coordinate it stands for, where a description renames one.
    definition : str, optional
        Its definition in the chain's coordinates [m].
    joint : str, optional
        The elastic joint whose deflection it is (``direction`` ``"deflection"``; a node's
        rotations have ``direction`` ``"rx"``, ``"ry"``, ``"rz"`` and unit rad).
    """

    name: str
    kind: str
    unit: str
    axis: str | None = None
    link: str | None = None
    node: int | None = None
    direction: str | None = None
    mass: str | None = None
    replaces: str | None = None
    definition: str | None = None
    joint: str | None = None


@dataclass(frozen=True)
class ParameterInfo:
    """A model parameter: name, SI unit, default value, description, whether 0 is allowed.

    Parameters
    ----------
    name : str
        The parameter's name (``EI2``).
    unit : str
        Its SI unit (``"N m^2"``).
    default : float
        Its default value, in that unit.
    doc : str
        A one-line description.
    allow_zero : bool
        Whether 0 is a valid value.
    """

    name: str
    unit: str
    default: float
    doc: str
    allow_zero: bool


@dataclass(frozen=True)
class SubsystemInfo:
    """A decoupled linear subsystem.

    ``coordinates`` (its joints first) with their ``indices`` in the model's
    coordinate vector, its actuated ``joints``, the joint angles it depends on
    (``configuration``), the names of its root-moment rows, and the suffix of
    its generated Functions.

    Parameters
    ----------
    name : str
        The subsystem's name (``horizontal``).
    coordinates : tuple of str
        Its coordinates, joints first.
    indices : tuple of int
        Their positions in the model's coordinate vector.
    joints : tuple of str
        Its actuated joints.
    configuration : tuple of str
        The joint angles its linear model depends on.
    moments : tuple of str
        The names of its root bending moments (rows of ``Y``) [N m].
    suffix : str
        The suffix of its generated Functions (``M_<suffix>``).
    """

    name: str
    coordinates: tuple[str, ...]
    indices: tuple[int, ...]
    joints: tuple[str, ...]
    configuration: tuple[str, ...]
    moments: tuple[str, ...]
    suffix: str

    @property
    def n_joints(self) -> int:
        """How many actuated joints the subsystem has."""
        return len(self.joints)


@dataclass(frozen=True)
class ModelMetadata:
    """A generated module's METADATA, validated.

    ``raw`` is the dict as generated (for export, which writes it unchanged).
    ``gravity`` is a number [m/s^2] or the name of the parameter holding it.

    Parameters
    ----------
    name : str
        The model's name (a Python identifier).
    title : str
        A one-line title.
    description_sha256 : str
        The hash of the description it was generated from.
    generator : str
        The generator's format and version.
    gravity : float or str
        Gravitational acceleration [m/s^2] or the parameter holding it.
    joints : tuple of JointInfo
        The joints, in chain order.
    links : tuple of LinkInfo
        The flexible links.
    coordinates : tuple of CoordinateInfo
        The generalised coordinates.
    parameters : tuple of ParameterInfo
        The parameters, in the order of the parameter vector.
    subsystems : mapping of str to SubsystemInfo
        The decoupled linear subsystems.
    uncoupled : tuple of str
        Coordinates in no subsystem.
    notes : tuple of str
        The derivation's notes.
    bryson : mapping of str to float
        The description's ``[bryson]`` table (the maxima of Bryson's rule of
        the default LQ weights, SI units; empty if it has none).
    raw : mapping
        The METADATA dict as generated.
    """

    name: str
    title: str
    description_sha256: str
    generator: str
    gravity: float | str
    joints: tuple[JointInfo, ...]
    links: tuple[LinkInfo, ...]
    coordinates: tuple[CoordinateInfo, ...]
    parameters: tuple[ParameterInfo, ...]
    subsystems: Mapping[str, SubsystemInfo]
    uncoupled: tuple[str, ...]
    notes: tuple[str, ...]
    bryson: Mapping[str, float]
    raw: Mapping[str, Any]

    def joint(self, name: str) -> JointInfo:
        """The joint called ``name``.

        Parameters
        ----------
        name : str
            A joint name.

        Returns
        -------
        JointInfo
            The joint.

        Raises
        ------
        KeyError
            If there is no such joint.
        """
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def coordinate(self, name: str) -> CoordinateInfo:
        """The coordinate called ``name``.

        Parameters
        ----------
        name : str
            A coordinate name.

        Returns
        -------
        CoordinateInfo
            The coordinate.

        Raises
        ------
        KeyError
            If there is no such coordinate.
        """
        for c in self.coordinates:
            if c.name == name:
                return c
        raise KeyError(name)


def read_metadata(table: Any, where: str) -> ModelMetadata:
    """Validate a generated module's METADATA and return it typed.

    Parameters
    ----------
    table : object
        The module's ``METADATA``.
    where : str
        The module (for messages).

    Returns
    -------
    ModelMetadata
        The typed metadata.

    Raises
    ------
    MetadataError
        If the table is of an unsupported generator format (regenerate the
        module with ``flexmodel derive`` or ``python -m derive``), lacks a key,
        or holds a value of the wrong type.
    """
    if not isinstance(table, Mapping):
        raise MetadataError(f"{where}: METADATA must be a dict, got {type(table).__name__}")
    gen = str(table.get("generator", "1"))
    if gen not in SUPPORTED_GENERATORS:
        raise MetadataError(
            f"{where} was generated by generator format {gen}; this flexmodel reads format "
            f"{', '.join(SUPPORTED_GENERATORS)}: regenerate it from its description with "
            "`flexmodel derive DESCRIPTION.toml --out DIR` (or `python -m derive` for the shipped robots)"
        )
    seq = (tuple, list)
    try:
        joints = tuple(
            JointInfo(
                str(j["name"]),
                j["axis"] if isinstance(j["axis"], str) else tuple(float(x) for x in j["axis"]),
                j.get("inertia"),
                j.get("servo_gain"),
                str(j.get("type", "revolute")),
                j.get("stiffness"),
                j.get("damping"),
                j.get("deflection"),
            )
            for j in _get(table, "joints", seq, where)
        )
        links = tuple(
            LinkInfo(str(k["name"]), str(k["length"]), int(k["segments"]), int(k["nodes"]))
            for k in _get(table, "links", seq, where)
        )
        coords = tuple(
            CoordinateInfo(
                name=str(c["name"]),
                kind=str(c["kind"]),
                unit=str(c["unit"]),
                axis=c.get("axis"),
                link=c.get("link"),
                node=None if c.get("node") is None else int(c["node"]),
                direction=c.get("direction"),
                mass=c.get("mass"),
                replaces=c.get("replaces"),
                definition=c.get("definition"),
                joint=c.get("joint"),
            )  # fmt: skip
            for c in _get(table, "coordinates", seq, where)
        )
        params = tuple(
            ParameterInfo(
                str(p["name"]),
                str(p["unit"]),
                float(p["default"]),
                str(p["doc"]),
                bool(p["allow_zero"]),
            )  # fmt: skip
            for p in _get(table, "parameters", seq, where)
        )
        subs = {
            str(name): SubsystemInfo(
                name=str(name),
                coordinates=_strings(s["coordinates"], "coordinates", where),
                indices=tuple(int(i) for i in s["indices"]),
                joints=_strings(s["joints"], "joints", where),
                configuration=_strings(s["configuration"], "configuration", where),
                moments=_strings(s["moments"], "moments", where),
                suffix=str(s["suffix"]),
            )
            for name, s in _get(table, "subsystems", Mapping, where).items()
        }
    except (KeyError, TypeError, ValueError) as exc:
        raise MetadataError(
            f"{where}: malformed METADATA entry ({type(exc).__name__}: {exc})"
        ) from None
    for s in subs.values():
        if len(s.indices) != len(s.coordinates) or int(
            table["subsystems"][s.name]["n_joints"]
        ) != len(s.joints):
            raise MetadataError(f"{where}: METADATA subsystem {s.name!r} is inconsistent")
    gravity = _get(table, "gravity", (int, float, str), where)
    bryson = _get(table, "bryson", Mapping, where) if "bryson" in table else {}
    try:
        bryson = {str(k): float(v) for k, v in bryson.items()}
    except (TypeError, ValueError) as exc:
        raise MetadataError(f"{where}: malformed METADATA bryson ({exc})") from None
    return ModelMetadata(
        name=_get(table, "name", str, where),
        title=_get(table, "title", str, where),
        description_sha256=str(table.get("description_sha256", "")),
        generator=gen,
        gravity=gravity if isinstance(gravity, str) else float(gravity),
        joints=joints,
        links=links,
        coordinates=coords,
        parameters=params,
        subsystems=subs,
        uncoupled=_strings(table.get("uncoupled", ()), "uncoupled", where),
        notes=_strings(table.get("notes", ()), "notes", where),
        bryson=bryson,
        raw=table,
    )
