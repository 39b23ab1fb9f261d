"""Robot descriptions: TOML -> validated, immutable description objects.

The format is documented in ``docs/robots.md``.  This module only reads and
checks the file; it knows nothing of mechanics.  Every error is a
:class:`DescriptionError` that names the file, the element and the key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import keyword
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "DescriptionError",
    "Parameter",
    "Joint",
    "Link",
    "Fixed",
    "Frame",
    "Body",
    "Redefinition",
    "Description",
    "load_description",
    "parse_description",
    "not_utf8",
    "MAX_SEGMENTS",
    "MAX_COORDINATES",
    "BRYSON_UNITS",
    "meaning_key",
    "code_version",
]

#: The most segments one link may have, and the most coordinates a model may have: a
#: model's matrices are dense and symbolic, so the derivation's time and memory grow
#: with (coordinates)^2 expressions at least (a 40-segment link, 81 coordinates,
#: derives in seconds; far larger models would take hours and gigabytes).
MAX_SEGMENTS = 200
MAX_COORDINATES = 400
#: The derivation's measured cost, for the messages that refuse a model too large:
#: a 40-segment single link (81 coordinates) derived in 43 s on a 2-core machine
#: (docs/scaling.md), and the time grows about as the cube of the coordinate count.
_DERIVE_S_AT, _DERIVE_S = 81, 43.0


def derive_time_text(n_coordinates: int) -> str:
    """The rough time a derivation of ``n_coordinates`` would take, in words."""
    t = _DERIVE_S * (n_coordinates / _DERIVE_S_AT) ** 3
    for unit, s in (("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if t >= 2 * s:
            return f"about {t / s:.3g} {unit}"
    return f"about {t:.2g} s"


#: What each required top-level key holds (for the message when it is missing).
_REQUIRED = {
    "name": "the model's name, an identifier",
    "parameters": "a table of the symbols, name = { value = ..., unit = ..., doc = ... }",
    "chain": "the array [[chain]] of joints, links and fixed rotations from the base",
}

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_AXES = ("x", "y", "z")
_TOP_KEYS = {
    "name",
    "title",
    "gravity",
    "parameters",
    "chain",
    "coordinates",
    "subsystems",
    "bryson",
    "sensors",
}
#: The optional ``[bryson]`` table: the maxima of Bryson's rule of the default LQ
#: weights, by key, with their units (a number each, > 0).
BRYSON_UNITS = {
    "theta": "rad",
    "e": "m",
    "dtheta": "rad/s",
    "de": "m/s",
    "u": "rad/s",
    "v": "rad/s^2",
    "rotation": "rad",
}
#: The sensor kinds of a ``[sensors]`` spec (flexmodel.core.sensors checks the rest on load).
_SENSOR_KINDS = ("coord", "rate", "strain", "torsion", "accel")
_JOINT_KEYS = {
    "joint",
    "axis",
    "inertia",
    "servo_gain",
    "type",
    "stiffness",
    "damping",
    "deflection",
}
_JOINT_TYPES = ("revolute", "prismatic")
#: A joint's units by type: (coordinate, inertia, servo gain, stiffness, damping).
JOINT_UNITS = {
    "revolute": ("rad", "kg m^2", "N m s/rad", "N m/rad", "N m s/rad"),
    "prismatic": ("m", "kg", "N s/m", "N/m", "N s/m"),
}
_BODY_KEYS = {"body", "mass", "com", "inertia"}
_FRAME_KEYS = {"offset", "rpy_deg"}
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
_ELEMENT_KEYS = _JOINT_KEYS | _LINK_KEYS | _FIXED_KEYS | _BODY_KEYS | _FRAME_KEYS
#: Names the generated code binds itself (casadi's module, the Functions' inputs, a
#: helper); a parameter, joint or coordinate of that name would shadow them.
_RESERVED = ("ca", "q", "qd", "theta", "p", "tau", "spd_inverse", "METADATA")
#: ... and the prefix of the generated output variables.
_RESERVED_PREFIX = "out_"


def _unit_key(unit: str) -> str:
    """A unit's spelling normalised for comparison (``"N m/rad"``, ``"N*m/rad"``, ``"Nm/rad"``)."""
    return unit.replace(" ", "").replace("*", "").replace(".", "").replace("\u00b7", "")


class DescriptionError(ValueError):
    """A robot description is malformed (names the file, element and key)."""


#: A quantity in a description: a parameter name or a number (SI units).
Quantity = str | float


@dataclass(frozen=True)
class Parameter:
    name: str
    value: float
    unit: str
    doc: str
    allow_zero: bool = False


#: A joint's axis: a coordinate axis of the current frame, or a unit vector in it.
Axis = str | tuple[float, float, float]


@dataclass(frozen=True)
class Joint:
    name: str
    axis: Axis
    inertia: Quantity | None
    servo_gain: Quantity | None
    #: "revolute" (coordinate in rad) or "prismatic" (in m)
    type: str = "revolute"
    #: an elastic joint's stiffness [N m/rad or N/m] (None: rigid)
    stiffness: Quantity | None = None
    #: its damping [N m s/rad or N s/m] (None: undamped)
    damping: Quantity | None = None
    #: the name of its elastic deflection (the link side is the joint's coordinate plus it)
    deflection: str | None = None

    @property
    def units(self) -> tuple[str, str, str, str, str]:
        """(coordinate, inertia, servo gain, stiffness, damping) units of its type."""
        return JOINT_UNITS[self.type]


@dataclass(frozen=True)
class Link:
    name: str
    length: Quantity
    EI: tuple[Quantity, Quantity] | None
    GJ: Quantity | None
    tip_mass: Quantity | None
    mass_per_length: Quantity | None
    segments: int
    coordinates: tuple[str, ...] | None


@dataclass(frozen=True)
class Fixed:
    axis: str
    angle_deg: float


@dataclass(frozen=True)
class Frame:
    """A rigid, massless change of frame: ``offset`` [m] first, then the rotation ``rpy_deg``."""

    offset: tuple[Quantity, Quantity, Quantity] | None
    rpy_deg: tuple[float, float, float] | None


@dataclass(frozen=True)
class Body:
    """A rigid body at the current point: mass, centre of mass, inertia about it (current frame)."""

    name: str
    mass: Quantity
    com: tuple[Quantity, Quantity, Quantity]
    #: ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` about the centre of mass, or None (a point mass)
    inertia: tuple[Quantity, Quantity, Quantity, Quantity, Quantity, Quantity] | None


@dataclass(frozen=True)
class Redefinition:
    """``name = sum(coefficient * coordinate)``, replacing ``replaces``."""

    name: str
    terms: tuple[tuple[str, float], ...]
    replaces: str


Element = Joint | Link | Fixed | Frame | Body

#: Fields added to the chain elements after the first format: left out of the meaning key
#: where they hold their default, so that a description without them keeps its key.
_NEW_FIELD_DEFAULTS = {"type": "revolute", "stiffness": None, "damping": None, "deflection": None}


@dataclass(frozen=True)
class Description:
    name: str
    title: str
    gravity: Quantity
    parameters: tuple[Parameter, ...]
    chain: tuple[Element, ...]
    redefinitions: tuple[Redefinition, ...]
    subsystems: tuple[tuple[str, tuple[str, ...]], ...]
    source: str
    sha256: str
    #: The ``[bryson]`` table, (key, value) pairs in :data:`BRYSON_UNITS` order.
    bryson: tuple[tuple[str, float], ...] = ()
    #: ``[sensors]``: (name, spec) pairs, in the description's order (optional)
    sensors: tuple[tuple[str, str], ...] = ()

    @property
    def joints(self) -> tuple[Joint, ...]:
        return tuple(e for e in self.chain if isinstance(e, Joint))

    @property
    def links(self) -> tuple[Link, ...]:
        return tuple(e for e in self.chain if isinstance(e, Link))

    @property
    def bodies(self) -> tuple[Body, ...]:
        return tuple(e for e in self.chain if isinstance(e, Body))

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)


def meaning_key(desc: Description) -> str:
    """Hash of what ``desc`` means: its parsed, normalised content, not its text.

    Comments, blank lines, the spelling of numbers (``1`` or ``1.0``, ``1e3``
    or ``1000.0``) and the order of the keys inside a table do not change
    it; every value, name, unit, doc line, and the order of what is ordered
    (the parameter table: the order of ``p``; the chain; the coordinate
    redefinitions; the subsystems) does.
    """

    def tagged(e: object) -> dict[str, Any]:
        fields = dataclasses.asdict(e)  # type: ignore[call-overload]
        if isinstance(e, Joint):
            fields = {
                k: v
                for k, v in fields.items()
                if k not in _NEW_FIELD_DEFAULTS or v != _NEW_FIELD_DEFAULTS[k]
            }
        return {"kind": type(e).__name__, **fields}

    content = {
        "name": desc.name,
        "title": desc.title,
        "gravity": desc.gravity,
        "parameters": [dataclasses.asdict(p) for p in desc.parameters],
        "chain": [tagged(e) for e in desc.chain],
        "redefinitions": [dataclasses.asdict(r) for r in desc.redefinitions],
        "subsystems": [list(s) for s in desc.subsystems],
    }
    if desc.bryson:  # (absent: the key of every description without it is unchanged)
        content["bryson"] = [list(kv) for kv in desc.bryson]
    if desc.sensors:  # only when given: the keys of descriptions without sensors stay
        content["sensors"] = [list(s) for s in desc.sensors]
    text = json.dumps(_normal(content), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _normal(x: Any) -> Any:
    """Numbers as floats (``1`` and ``1.0`` mean the same), containers as lists and dicts."""
    if isinstance(x, dict):
        return {k: _normal(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_normal(v) for v in x]
    if isinstance(x, int) and not isinstance(x, bool):
        return float(x)
    return x


def code_version() -> str:
    """Hash of the derivation's own source (every ``.py`` file of this package)."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def load_description(path: str | Path) -> Description:
    """Read and validate the description file ``path``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise DescriptionError(f"{path}: cannot read the description ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise DescriptionError(f"{path}: {not_utf8(path.read_bytes(), exc)}") from None
    return parse_description(text, where=str(path))


def not_utf8(data: bytes, exc: UnicodeDecodeError) -> str:
    """What is wrong with a description that is not UTF-8: the line, column and byte."""
    line = data.count(b"\n", 0, exc.start) + 1
    col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
    return (
        f"a description must be UTF-8 text; byte 0x{data[exc.start]:02x} at line {line}, "
        f"column {col} (byte offset {exc.start}) is not (re-save the file as UTF-8)"
    )


def parse_description(text: str, where: str = "<description>") -> Description:
    """Validate the TOML ``text`` of a description."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DescriptionError(f"{where}: not valid TOML: {exc}") from None
    return _Parser(where).parse(data, text)


class _Parser:
    def __init__(self, where: str) -> None:
        self.where = where
        self.params: dict[str, Parameter] = {}
        #: every name of the description so far (parameters, joints, links, coordinates)
        self.names: set[str] = set()

    def fail(self, msg: str) -> DescriptionError:
        return DescriptionError(f"{self.where}: {msg}")

    def ident(self, value: Any, what: str) -> str:
        if not isinstance(value, str) or not _IDENT.match(value):
            raise self.fail(f"{what} must be a Python identifier, got {value!r}")
        if keyword.iskeyword(value):
            raise self.fail(f"{what} must be a Python identifier, got the keyword {value!r}")
        return value

    def keys(self, table: dict, allowed: set[str], what: str) -> None:
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise self.fail(
                f"{what}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})"
            )

    def quantity(self, value: Any, what: str, unit: str, allow_zero: bool = False) -> Quantity:
        if isinstance(value, bool):
            raise self.fail(f"{what} must be a number [{unit}] or a parameter name, got {value!r}")
        if isinstance(value, (int, float)):
            x = float(value)
            if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
                bound = ">= 0" if allow_zero else "> 0"
                raise self.fail(f"{what} must be finite and {bound} {unit}, got {value!r}")
            return x
        if isinstance(value, str):
            if value not in self.params:
                raise self.fail(
                    f"{what} names {value!r}, which is not in [parameters] "
                    f"(known: {', '.join(self.params) or 'none'})"
                )
            return value
        raise self.fail(f"{what} must be a number [{unit}] or a parameter name, got {value!r}")

    def parse(self, data: dict, text: str) -> Description:
        self.keys(data, _TOP_KEYS, "top level")
        for key, holds in _REQUIRED.items():
            if key not in data:
                raise self.fail(f"missing the required key {key!r} ({holds})")
        name = self.ident(data["name"], "name")
        title = data.get("title", name)
        if not isinstance(title, str):
            raise self.fail(f"title must be a string, got {title!r}")
        # the title heads the generated module's docstring
        if not title.isprintable() or "\\" in title or '"""' in title:
            raise self.fail(
                f"title must be one line of printable text without backslashes or triple "
                f"quotes, got {title!r}"
            )
        self.parse_parameters(data["parameters"])
        gravity = self.quantity(data.get("gravity", 0.0), "gravity", "m/s^2", allow_zero=True)
        chain = self.parse_chain(data["chain"])
        n_coordinates = sum(
            (2 if e.stiffness is not None else 1)
            if isinstance(e, Joint)
            else len(e.coordinates or ()) + (3 if isinstance(e, Body) else 0)
            if isinstance(e, Link)
            else 3
            if isinstance(e, Body)
            else 0
            for e in chain
        )
        if n_coordinates > MAX_COORDINATES:
            raise self.fail(
                f"the chain has {n_coordinates} coordinates; flexmodel derives models of at "
                f"most {MAX_COORDINATES} (its dense {n_coordinates} x {n_coordinates} inertia "
                f"matrix would have {n_coordinates**2} symbolic entries, and its derivation "
                f"would take {derive_time_text(n_coordinates)} on a 2-core machine): use fewer "
                "segments"
            )
        redefs = self.parse_redefinitions(data.get("coordinates", {}))
        subs = self.parse_subsystems(data.get("subsystems", {}), chain)
        bryson = self.parse_bryson(data.get("bryson", {}))
        self.check_generated_names(chain, redefs)
        sensors = self.parse_sensors(data.get("sensors", {}))
        return Description(
            name=name,
            title=title,
            gravity=gravity,
            parameters=tuple(self.params.values()),
            chain=chain,
            redefinitions=redefs,
            subsystems=subs,
            source=text,
            sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
            bryson=bryson,
            sensors=sensors,
        )

    def parse_bryson(self, table: Any) -> tuple[tuple[str, float], ...]:
        if not isinstance(table, dict):
            raise self.fail("[bryson] must be a table of numbers (theta = 0.1, e = 0.005, ...)")
        self.keys(table, set(BRYSON_UNITS), "[bryson]")
        out = []
        for key, unit in BRYSON_UNITS.items():
            if key not in table:
                continue
            value = table[key]
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or value <= 0
            ):
                raise self.fail(
                    f"[bryson] {key} must be a positive finite number [{unit}], got {value!r}"
                )
            out.append((key, float(value)))
        return tuple(out)

    def parse_sensors(self, table: Any) -> tuple[tuple[str, str], ...]:
        """``[sensors]``: ``NAME = "KIND:TARGET[:AXIS][@NOISE_SD]"`` (docs/robots.md)."""
        if not isinstance(table, dict):
            raise self.fail('[sensors] must be a table of NAME = "KIND:TARGET[:AXIS]"')
        out = []
        for name, spec in table.items():
            self.ident(name, "[sensors] name")
            if not isinstance(spec, str) or spec.split(":")[0].strip().lower() not in _SENSOR_KINDS:
                raise self.fail(
                    f"[sensors] {name} must be a spec string KIND:TARGET[:AXIS][@NOISE_SD] with "
                    f"KIND one of {', '.join(_SENSOR_KINDS)}, got {spec!r}"
                )
            out.append((name, spec.strip()))
        return tuple(out)

    def parse_parameters(self, table: Any) -> None:
        if not isinstance(table, dict) or not table:
            raise self.fail("[parameters] must be a non-empty table")
        for pname, entry in table.items():
            self.ident(pname, "parameter name")
            what = f"parameter {pname!r}"
            if not isinstance(entry, dict):
                raise self.fail(f"{what} must be a table {{ value = ..., unit = ..., doc = ... }}")
            self.keys(entry, _PARAM_KEYS, what)
            for key in ("value", "unit", "doc"):
                if key not in entry:
                    raise self.fail(f"{what}: missing {key!r}")
            unit, doc = entry["unit"], entry["doc"]
            if not isinstance(unit, str) or not unit.strip():
                raise self.fail(f"{what}: unit must be a non-empty string, got {unit!r}")
            if not isinstance(doc, str):
                raise self.fail(f"{what}: doc must be a string, got {doc!r}")
            allow_zero = entry.get("allow_zero", False)
            if not isinstance(allow_zero, bool):
                raise self.fail(f"{what}: allow_zero must be true or false, got {allow_zero!r}")
            value = entry["value"]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise self.fail(f"{what}: value must be a number [{unit}], got {value!r}")
            x = float(value)
            if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
                bound = ">= 0" if allow_zero else "> 0"
                raise self.fail(f"{what}: value must be finite and {bound} {unit}, got {value!r}")
            self.params[pname] = Parameter(pname, x, unit, doc, allow_zero)

    def parse_chain(self, items: Any) -> tuple[Element, ...]:
        if not isinstance(items, list) or not items:
            raise self.fail(
                "chain must be a non-empty array of tables ([[chain]] entries: joints, links "
                f"and fixed rotations from the base), got {items!r}"
            )
        out: list[Element] = []
        names = self.names
        names.update(self.params)
        for i, item in enumerate(items, start=1):
            what = f"chain element {i}"
            if not isinstance(item, dict):
                raise self.fail(f"{what} must be a table")
            kinds = [k for k in ("joint", "link", "fixed", "body") if k in item]
            if not kinds and set(item) & _FRAME_KEYS:
                kinds = ["frame"]
            if len(kinds) != 1:
                unknown = sorted(set(item) - _ELEMENT_KEYS)
                if not kinds and unknown:
                    raise self.fail(
                        f"{what}: unknown key {unknown[0]!r}; a chain element has exactly one "
                        "of 'joint', 'link', 'fixed', 'body', or is an 'offset'/'rpy_deg' frame"
                    )
                raise self.fail(
                    f"{what} must have exactly one of 'joint', 'link', 'fixed', 'body' (or only "
                    f"'offset'/'rpy_deg'); it has {', '.join(map(repr, item)) or 'no key'}"
                )
            kind = kinds[0]
            if kind == "joint":
                out.append(self.parse_joint(item, what, names))
            elif kind == "fixed":
                self.keys(item, _FIXED_KEYS, what)
                axis = item["fixed"]
                if axis not in _AXES:
                    raise self.fail(f"{what}: fixed must be 'x', 'y' or 'z', got {axis!r}")
                if "angle_deg" not in item:
                    raise self.fail(
                        f"{what} (fixed rotation about {axis}): the key angle_deg is missing "
                        "(the angle of the rotation [deg])"
                    )
                angle = item["angle_deg"]
                if isinstance(angle, bool) or not isinstance(angle, (int, float)):
                    raise self.fail(f"{what}: angle_deg must be a number [deg], got {angle!r}")
                if not math.isfinite(float(angle)):
                    raise self.fail(f"{what}: angle_deg must be finite [deg], got {angle!r}")
                out.append(Fixed(axis, float(angle)))
            elif kind == "frame":
                self.keys(item, _FRAME_KEYS, what)
                offset = (
                    self.vector(item["offset"], f"{what}: offset", "m", 3)
                    if "offset" in item
                    else None
                )
                rpy = None
                if "rpy_deg" in item:
                    raw = item["rpy_deg"]
                    if (
                        not isinstance(raw, list)
                        or len(raw) != 3
                        or any(
                            isinstance(v, bool)
                            or not isinstance(v, (int, float))
                            or not math.isfinite(v)
                            for v in raw
                        )
                    ):
                        raise self.fail(
                            f"{what}: rpy_deg must be three finite numbers [roll, pitch, yaw] "
                            f"[deg], got {raw!r}"
                        )
                    rpy = (float(raw[0]), float(raw[1]), float(raw[2]))
                out.append(Frame(offset, rpy))  # type: ignore[arg-type]
            elif kind == "body":
                out.append(self.parse_body(item, what, names))
            else:
                out.append(self.parse_link(item, what, names))
        self.check_elastic_joints(out)
        return tuple(out)

    def signed(self, value: Any, what: str, unit: str) -> Quantity:
        """A number of either sign [unit], or a parameter name."""
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(float(value)):
                raise self.fail(f"{what} must be finite [{unit}], got {value!r}")
            return float(value)
        return self.quantity(value, what, unit)

    def vector(self, raw: Any, what: str, unit: str, n: int) -> tuple[Quantity, ...]:
        if not isinstance(raw, list) or len(raw) != n:
            raise self.fail(f"{what} must be a list of {n} values [{unit}], got {raw!r}")
        return tuple(self.signed(v, f"{what}[{k}]", unit) for k, v in enumerate(raw))

    def parse_joint(self, item: dict, what: str, names: set[str]) -> Joint:
        self.keys(item, _JOINT_KEYS, what)
        jname = self.ident(item["joint"], f"{what}: joint")
        what = f"joint {jname!r}"
        jtype = item.get("type", "revolute")
        if jtype not in _JOINT_TYPES:
            raise self.fail(
                f"{what}: type must be 'revolute' or 'prismatic', got {jtype!r} (a fixed joint "
                "is an 'offset'/'rpy_deg' element; floating and planar joints are not modelled)"
            )
        _, u_inertia, u_gain, u_stiff, u_damp = JOINT_UNITS[jtype]
        raw = item.get("axis")
        axis: Axis
        if raw in _AXES:
            axis = raw
        elif isinstance(raw, list):
            vec = self.vector(raw, f"{what}: axis", "-", 3)
            if any(isinstance(v, str) for v in vec):
                raise self.fail(f"{what}: axis must be three numbers, got {raw!r}")
            norm = math.sqrt(sum(float(v) ** 2 for v in vec))
            if not norm > 0:
                raise self.fail(f"{what}: axis {raw!r} is the zero vector (it has no direction)")
            axis = tuple(float(v) for v in vec)  # type: ignore[assignment]
        else:
            raise self.fail(
                f"{what}: axis must be 'x', 'y', 'z' or a vector [ax, ay, az], got {raw!r}"
            )
        inertia = item.get("inertia")
        if inertia is not None:
            inertia = self.quantity(inertia, f"{what}: inertia", u_inertia, True)
        gain = item.get("servo_gain")
        if gain is not None:
            gain = self.quantity(gain, f"{what}: servo_gain", u_gain)
        stiffness = damping = deflection = None
        if "stiffness" in item:
            stiffness = self.quantity(item["stiffness"], f"{what}: stiffness", u_stiff)
            deflection = self.ident(item.get("deflection", f"{jname}_d"), f"{what}: deflection")
        for key in ("damping", "deflection"):
            if key in item and stiffness is None:
                raise self.fail(
                    f"{what}: {key} needs stiffness [{u_stiff}] (only an elastic joint has one)"
                )
        if "damping" in item:
            damping = self.quantity(item["damping"], f"{what}: damping", u_damp, True)
        other = "prismatic" if jtype == "revolute" else "revolute"
        for key, q, k in (
            ("inertia", inertia, 1),
            ("servo_gain", gain, 2),
            ("stiffness", stiffness, 3),
            ("damping", damping, 4),
        ):
            if isinstance(q, str):
                unit = self.params[q].unit
                if (
                    _unit_key(unit)
                    == _unit_key(JOINT_UNITS[other][k])
                    != _unit_key(JOINT_UNITS[jtype][k])
                ):
                    raise self.fail(
                        f"{what}: {key} names the parameter {q!r} in {unit}, the unit of a "
                        f"{other} joint's {key}; a {jtype} joint's {key} is in "
                        f"{JOINT_UNITS[jtype][k]}"
                    )
        self.unique(jname, names, what)
        if deflection is not None:
            self.unique(deflection, names, f"{what}: deflection")
        return Joint(jname, axis, inertia, gain, jtype, stiffness, damping, deflection)

    def parse_body(self, item: dict, what: str, names: set[str]) -> Body:
        self.keys(item, _BODY_KEYS, what)
        bname = self.ident(item["body"], f"{what}: body")
        what = f"body {bname!r}"
        if "mass" not in item:
            raise self.fail(f"{what}: missing 'mass' [kg]")
        mass = self.quantity(item["mass"], f"{what}: mass", "kg")
        com = self.vector(item.get("com", [0.0, 0.0, 0.0]), f"{what}: com", "m", 3)
        inertia = None
        if "inertia" in item:
            raw = item["inertia"]
            if not isinstance(raw, list) or len(raw) != 6:
                raise self.fail(
                    f"{what}: inertia must list six values [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] "
                    f"[kg m^2], got {raw!r}"
                )
            keys = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
            inertia = tuple(
                self.quantity(v, f"{what}: inertia {k}", "kg m^2", allow_zero=True)
                if n < 3
                else self.signed(v, f"{what}: inertia {k}", "kg m^2")
                for n, (k, v) in enumerate(zip(keys, raw))
            )
            self.check_inertia(inertia, what)
        self.unique(bname, names, what)
        return Body(bname, mass, com, inertia)  # type: ignore[arg-type]

    def value_of(self, q: Quantity) -> float:
        return float(self.params[q].value) if isinstance(q, str) else float(q)

    def check_inertia(self, inertia: tuple, what: str) -> None:
        """An inertia tensor must be physical: positive semidefinite, triangle inequality."""
        ixx, iyy, izz, ixy, ixz, iyz = (self.value_of(v) for v in inertia)
        mat = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        d3 = (
            mat[0][0] * (mat[1][1] * mat[2][2] - mat[1][2] * mat[2][1])
            - mat[0][1] * (mat[1][0] * mat[2][2] - mat[1][2] * mat[2][0])
            + mat[0][2] * (mat[1][0] * mat[2][1] - mat[1][1] * mat[2][0])
        )
        scale = max(abs(x) for x in (ixx, iyy, izz, ixy, ixz, iyz))
        # positive semidefinite (a thin rod has one principal moment 0), by all its principal
        # minors
        tol = 1e-12
        minors = (
            ixx,
            iyy,
            izz,
            ixx * iyy - ixy * ixy,
            ixx * izz - ixz * ixz,
            iyy * izz - iyz * iyz,
            d3,
        )
        powers = (1, 1, 1, 2, 2, 2, 3)
        if scale == 0 or any(mn < -tol * scale**k for mn, k in zip(minors, powers)):
            raise self.fail(
                f"{what}: inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] = "
                f"{[ixx, iyy, izz, ixy, ixz, iyz]} kg m^2 is not positive definite "
                "(not the inertia of a body)"
            )
        # the principal moments must satisfy the triangle inequality (a body's mass lies in space)
        tr = ixx + iyy + izz
        # the eigenvalues of a symmetric 3x3 (closed form)
        q = tr / 3
        p1 = ixy**2 + ixz**2 + iyz**2
        p2 = (ixx - q) ** 2 + (iyy - q) ** 2 + (izz - q) ** 2 + 2 * p1
        pp = math.sqrt(p2 / 6)
        if pp == 0:
            eig = [q, q, q]
        else:
            b = [[(mat[i][j] - (q if i == j else 0)) / pp for j in range(3)] for i in range(3)]
            detb = (
                b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
                - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
                + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0])
            )
            r = max(-1.0, min(1.0, detb / 2))
            phi = math.acos(r) / 3
            e1 = q + 2 * pp * math.cos(phi)
            e3 = q + 2 * pp * math.cos(phi + 2 * math.pi / 3)
            eig = [e1, 3 * q - e1 - e3, e3]
        big = max(eig)
        # (to 1e-6: inertias from CAD are printed to six or eight digits)
        if big > (tr - big) * (1 + 1e-6):
            raise self.fail(
                f"{what}: inertia's principal moments {sorted(eig)} kg m^2 break the triangle "
                f"inequality (the largest, {big:.6g}, exceeds the sum of the other two): not the "
                "inertia of a body"
            )

    def check_elastic_joints(self, chain: list[Element]) -> None:
        """An elastic joint needs a link side that moves: some mass after it in the chain."""
        for i, el in enumerate(chain):
            if not isinstance(el, Joint) or el.stiffness is None:
                continue
            after = chain[i + 1 :]
            if not any(
                isinstance(e, Body)
                or (
                    isinstance(e, Link)
                    and (e.tip_mass is not None or e.mass_per_length is not None)
                )
                for e in after
            ):
                raise self.fail(
                    f"joint {el.name!r}: stiffness is given, but no mass follows the joint in the "
                    "chain: its link side has nothing to move (remove stiffness, or add the body "
                    "it drives)"
                )

    def unique(self, name: str, names: set[str], what: str) -> None:
        if name in names:
            raise self.fail(f"{what}: the name {name!r} is used twice")
        names.add(name)

    def parse_link(self, item: dict, what: str, names: set[str]) -> Link:
        self.keys(item, _LINK_KEYS, what)
        lname = self.ident(item["link"], f"{what}: link")
        what = f"link {lname!r}"
        if "length" not in item:
            raise self.fail(f"{what}: missing 'length' [m]")
        length = self.quantity(item["length"], f"{what}: length", "m")
        EI: tuple[Quantity, Quantity] | None = None
        if "EI" in item:
            raw = item["EI"]
            pair = raw if isinstance(raw, list) else [raw, raw]
            if len(pair) != 2:
                raise self.fail(f"{what}: EI must be one value or a list of two [N m^2]")
            EI = (
                self.quantity(pair[0], f"{what}: EI (about x)", "N m^2"),
                self.quantity(pair[1], f"{what}: EI (about y)", "N m^2"),
            )
        GJ = self.quantity(item["GJ"], f"{what}: GJ", "N m^2") if "GJ" in item else None
        tip = (
            self.quantity(item["tip_mass"], f"{what}: tip_mass", "kg")
            if "tip_mass" in item
            else None
        )
        rho = (
            self.quantity(item["mass_per_length"], f"{what}: mass_per_length", "kg/m")
            if "mass_per_length" in item
            else None
        )
        segments = item.get("segments", 1)
        if isinstance(segments, bool) or not isinstance(segments, int) or segments < 1:
            raise self.fail(f"{what}: segments must be an integer >= 1, got {segments!r}")
        if segments > MAX_SEGMENTS:
            raise self.fail(
                f"{what}: segments = {segments} would give the link {2 * segments} coordinates "
                f"(an inertia matrix of at least {(2 * segments) ** 2} symbolic entries; its "
                f"derivation would take {derive_time_text(2 * segments + 1)} on a 2-core "
                f"machine, growing as the cube of the size); at most {MAX_SEGMENTS}"
            )
        if segments > 1 and rho is None:
            raise self.fail(f"{what}: segments = {segments} needs mass_per_length [kg/m]")
        n_nodes = 0 if (tip is None and rho is None) else segments
        coords = item.get("coordinates")
        if coords is not None:
            if not isinstance(coords, list) or len(coords) != 2 * n_nodes:
                raise self.fail(
                    f"{what}: coordinates must list {2 * n_nodes} names (x and y of each of "
                    f"its {n_nodes} nodes), got {coords!r}"
                )
            coords = tuple(self.ident(c, f"{what}: an entry of coordinates") for c in coords)
        else:
            coords = tuple(f"{lname}_{ax}{k}" for k in range(1, n_nodes + 1) for ax in ("x", "y"))
        self.unique(lname, names, what)
        for c in coords:
            self.unique(c, names, what)
        return Link(lname, length, EI, GJ, tip, rho, segments, coords)

    def parse_redefinitions(self, table: Any) -> tuple[Redefinition, ...]:
        if not isinstance(table, dict):
            raise self.fail("[coordinates] must be a table")
        out = []
        for new, entry in table.items():
            self.ident(new, "[coordinates] name")
            what = f"[coordinates] {new!r}"
            if new in self.names:
                raise self.fail(f"{what}: the name {new!r} is used twice")
            self.names.add(new)
            replaces = None
            if isinstance(entry, dict):
                self.keys(entry, {"expr", "replaces"}, what)
                expr, replaces = entry.get("expr"), entry.get("replaces")
            else:
                expr = entry
            if not isinstance(expr, str):
                raise self.fail(f'{what} must be a string such as "w2 + w3r", got {expr!r}')
            terms = self.linear_terms(expr, what)
            names = [n for n, _ in terms]
            if replaces is None:
                replaces = names[-1]
            if replaces not in names:
                raise self.fail(f"{what}: replaces {replaces!r}, which its expression lacks")
            out.append(Redefinition(new, tuple(terms), replaces))
        return tuple(out)

    def linear_terms(self, expr: str, what: str) -> list[tuple[str, float]]:
        text = expr.replace(" ", "")
        if not text:
            raise self.fail(f"{what}: empty expression")
        if text[0] not in "+-":
            text = "+" + text
        pattern = re.compile(
            r"([+-])(?:(\d+(?:\.\d*)?(?:[eE][+-]?\d+)?)\*)?([A-Za-z_][A-Za-z0-9_]*)"
        )
        pos, terms = 0, {}
        while pos < len(text):
            m = pattern.match(text, pos)
            if not m:
                raise self.fail(
                    f"{what}: cannot read {expr!r} as a sum of terms c*name with numeric c"
                )
            sign = -1.0 if m.group(1) == "-" else 1.0
            coef = float(m.group(2)) if m.group(2) else 1.0
            terms[m.group(3)] = terms.get(m.group(3), 0.0) + sign * coef
            pos = m.end()
        return list(terms.items())

    def check_generated_names(
        self, chain: tuple[Element, ...], redefs: tuple[Redefinition, ...]
    ) -> None:
        """No name may be one the generated code binds or derives itself.

        Every parameter, joint and coordinate becomes a local variable of the
        generated Functions, beside the inputs, casadi's ``ca``, the output
        variables ``out_*`` and the derived symbols ``c_<joint>``, ``s_<joint>``
        (cosine, sine), ``tau_<joint>`` (torque) and ``d<coordinate>``
        (velocity): a description name equal to one of them would shadow it
        (a crash, or a model silently wrong).
        """
        named: list[tuple[str, str]] = [(f"parameter {n!r}", n) for n in self.params]
        coords: list[str] = []
        for el in chain:
            if isinstance(el, Joint):
                named.append((f"joint {el.name!r}", el.name))
                coords.append(el.name)
                if el.deflection is not None:
                    named.append((f"joint {el.name!r}: deflection", el.deflection))
                    coords.append(el.deflection)
            elif isinstance(el, Body):
                named.append((f"body {el.name!r}", el.name))
            elif isinstance(el, Link):
                named += [(f"link {el.name!r}: coordinate {c!r}", c) for c in el.coordinates or ()]
                coords += list(el.coordinates or ())
        named += [(f"[coordinates] {rd.name!r}", rd.name) for rd in redefs]
        coords += [rd.name for rd in redefs]
        derived: dict[str, str] = {}
        for el in chain:
            if isinstance(el, Joint):
                derived[f"c_{el.name}"] = f"the cosine of joint {el.name!r}"
                derived[f"s_{el.name}"] = f"the sine of joint {el.name!r}"
                derived[f"tau_{el.name}"] = f"the torque of joint {el.name!r}"
        for c in coords:
            derived.setdefault(f"d{c}", f"the velocity of {c!r}")
        for what, n in named:
            if n in _RESERVED or n.startswith(_RESERVED_PREFIX):
                raise self.fail(
                    f"{what}: the name {n!r} is reserved by the generated code "
                    f"({', '.join(_RESERVED)} and names starting with {_RESERVED_PREFIX!r})"
                )
            if n in derived:
                raise self.fail(
                    f"{what}: the name {n!r} is the generated code's symbol for "
                    f"{derived[n]}; rename it"
                )

    def parse_subsystems(self, table: Any, chain: tuple[Element, ...]) -> tuple:
        if not isinstance(table, dict):
            raise self.fail("[subsystems] must be a table")
        joints = [e.name for e in chain if isinstance(e, Joint)]
        out = []
        seen: set[str] = set()
        for sname, members in table.items():
            self.ident(sname, "subsystem name")
            if sname == "uncoupled":
                raise self.fail("the subsystem name 'uncoupled' is reserved")
            if not isinstance(members, list) or not members:
                raise self.fail(f"subsystem {sname!r} must list its joints")
            for j in members:
                if j not in joints:
                    raise self.fail(
                        f"subsystem {sname!r} lists {j!r}, which is not a joint "
                        f"(joints: {', '.join(joints)})"
                    )
                if j in seen:
                    raise self.fail(f"joint {j!r} is in two subsystems")
                seen.add(j)
            out.append((sname, tuple(members)))
        return tuple(out)
