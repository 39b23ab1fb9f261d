"""Loading models: the shipped ones by name, generated modules and descriptions by path.

:func:`load_model` returns one :class:`~flexmodel.core.model.Model` per name
or path (cached in the process).  A ``.toml`` description is derived on first
use (SymPy, the ``derive`` extra) and the generated module cached on disk under
``$FLEXMODEL_CACHE/models``, keyed by what the description means (its parsed,
normalised content: comments do not count) and the derivation's source; a ``.py`` path is a generated module, imported as it is.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import casadi as ca

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.core.util import cache_dir

__all__ = ["load_model", "shipped_models"]


_LOADED: dict[str, Model] = {}


def shipped_models() -> tuple[str, ...]:
    """Names of the models shipped with flexmodel.

    Returns
    -------
    tuple of str
        The shipped models (``arm3``, ``flebot2``, ``single_link``), sorted.
    """
    from flexmodel.generated import MODELS

    return tuple(MODELS)


def _import_file(path: Path, name: str) -> ModuleType:
    modname = f"flexmodel_user_models.{name}_{hashlib.sha256(str(path).encode()).hexdigest()[:8]}"
    spec = importlib.util.spec_from_file_location(modname, path)
    if spec is None or spec.loader is None:
        raise ConfigurationError(f"cannot import the model module {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    if not hasattr(module, "METADATA"):
        raise ConfigurationError(f"{path} is not a generated flexmodel module (no METADATA)")
    return module


def _derive_cached(path: Path) -> Path:
    """Derive the description ``path`` once, cached by what it means.

    The key is the hash of the parsed, normalised description
    (``derive.description.meaning_key``: a comment or the order of the keys
    in a table changes nothing, a value does), the derivation's source, and
    the SymPy and CasADi versions.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigurationError(f"cannot read the description {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        data = path.read_bytes()
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigurationError(
            f"{path}: a description must be UTF-8 text; byte 0x{data[exc.start]:02x} at line "
            f"{line} (byte offset {exc.start}) is not (re-save the file as UTF-8)"
        ) from None
    return _derive_text_cached(text, path)


def _urdf_description(
    path: Path, flexible: Path | None, tip: str | None, lock: dict[str, float] | None
) -> str:
    """The description text of a URDF and its annotation file (``derive.urdf``)."""
    try:
        from flexmodel.derive.urdf import UrdfError, import_urdf, read_text
    except ImportError as exc:  # pragma: no cover - the derive package ships with flexmodel
        raise ConfigurationError(f"importing {path} needs flexmodel.derive ({exc})") from None
    try:
        return import_urdf(
            read_text(path, "URDF"),
            None if flexible is None else read_text(flexible, "annotation file"),
            tip=tip,
            lock=lock,
            where=path.name,
            flexible_where=None if flexible is None else flexible.name,  # type: ignore[arg-type]
        )
    except UrdfError as exc:
        raise ConfigurationError(str(exc)) from None


def _derive_text_cached(text: str, path: Path) -> Path:
    """:func:`_derive_cached` of a description's text (``path`` names it in messages)."""
    try:
        from flexmodel.derive.description import (
            DescriptionError,
            code_version,
            meaning_key,
            parse_description,
        )
    except ImportError as exc:  # pragma: no cover - the derive package ships with flexmodel
        raise ConfigurationError(f"deriving {path} needs flexmodel.derive ({exc})") from None
    try:
        desc = parse_description(text, where=path.name)
    except DescriptionError as exc:
        raise ConfigurationError(str(exc)) from None
    key = hashlib.sha256(
        "\0".join(
            [meaning_key(desc), code_version(), ca.CasadiMeta.version(), _derive_version()]
        ).encode()
    ).hexdigest()[:16]
    folder = cache_dir("models", key)
    existing = sorted(folder.glob("*.py")) if folder.is_dir() else []
    if existing:
        return existing[0]
    try:
        from flexmodel.derive.generate import build_module
    except ImportError as exc:
        raise ConfigurationError(
            f"deriving {path} needs SymPy, in the 'derive' extra: pip install 'flexmodel[derive]' "
            f"({exc})"
        ) from None
    try:
        src = build_module(desc, path.name)
    except DescriptionError as exc:
        raise ConfigurationError(str(exc)) from None
    name = desc.name
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{name}.py"
    tmp = folder / f".{name}.tmp"
    tmp.write_text(src, encoding="utf-8", newline="\n")
    tmp.chmod(0o644)
    tmp.replace(target)
    return target


def _derive_version() -> str:
    """SymPy's version, read without importing it (the runtime never imports SymPy itself)."""
    try:
        return importlib.metadata.version("sympy")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        return "no-sympy"


def load_model(
    name_or_path: str | Path = "flebot2",
    flexible: str | Path | None = None,
    tip: str | None = None,
    lock: dict[str, float] | None = None,
) -> Model:
    """A shipped model by name, a generated module by path, a ``.toml`` description or a URDF.

    A description is derived on first use (needs the ``derive`` extra) and
    cached by the hash of its parsed, normalised content under the cache folder (``$FLEXMODEL_CACHE``,
    ``$XDG_CACHE_HOME/flexmodel`` or ``~/.cache/flexmodel``).

    Parameters
    ----------
    name_or_path : str or Path, optional
        A shipped model's name (default ``"flebot2"``), a generated module (``.py``), a
        description (``.toml``) or a URDF (``.urdf``: imported, docs/howto/urdf.md).
    flexible : str or Path, optional
        A URDF's annotation file: which links bend and which joints are elastic.
    tip : str, optional
        The link a URDF's serial chain ends at (a tree with several moving ends).
    lock : dict of str to float, optional
        A URDF's joints held fixed, at these values [rad or m].

    Returns
    -------
    Model
        The model (loaded once per name or path).

    Raises
    ------
    ConfigurationError
        Unknown name, unreadable file, or a description that does not derive.
    """
    key = str(name_or_path)
    if flexible is not None or tip is not None or lock:
        key += f"?flexible={flexible}&tip={tip}&lock={sorted((lock or {}).items())}"
    if key in _LOADED:
        return _LOADED[key]
    if (flexible is not None or tip is not None or lock) and Path(name_or_path).suffix != ".urdf":
        raise ConfigurationError(
            f"flexible, tip and lock are for a URDF (robot.urdf); {name_or_path!r} is not one"
        )
    shipped = shipped_models()
    if isinstance(name_or_path, str) and name_or_path in shipped:
        module = importlib.import_module(f"flexmodel.generated.{name_or_path}")
        model = Model(module, origin=f"shipped:{name_or_path}")
    else:
        path = Path(name_or_path)
        if path.suffix == ".toml":
            if not path.is_file():
                raise ConfigurationError(f"no description file {path}")
            gen = _derive_cached(path.resolve())
            model = Model(_import_file(gen, path.stem), origin=str(path))
        elif path.suffix == ".urdf":
            if not path.is_file():
                raise ConfigurationError(f"no URDF file {path}")
            text = _urdf_description(
                path.resolve(), None if flexible is None else Path(flexible), tip, lock
            )
            gen = _derive_text_cached(text, path)
            # (its origin: the generated module, which load_model takes to load it again)
            model = Model(_import_file(gen, path.stem), origin=str(gen))
        elif path.suffix == ".py":
            if not path.is_file():
                raise ConfigurationError(f"no model module {path}")
            model = Model(_import_file(path.resolve(), path.stem), origin=str(path))
        else:
            raise ConfigurationError(
                f"unknown model {key!r}: expected one of {', '.join(shipped)}, "
                "the path of a generated module (.py), of a description (.toml) or of a URDF "
                "(.urdf)"
            )
    _LOADED[key] = model
    return model
