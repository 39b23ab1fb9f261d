"""A package's re-exported names, each imported from its module on first use (PEP 562).

A layer's ``__init__`` re-exports its modules' public names.  Importing them
all at once makes every command pay for every module (SciPy's optimiser,
Dask, the pole kernel...); instead the ``__init__`` writes its re-exports as
ordinary ``from flexmodel.layer.module import name`` statements inside
``if TYPE_CHECKING:`` (what mypy, IDEs and readers see) and ends with::

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

which reads those statements from the ``__init__``'s source (one table,
never written twice) and imports a name's module when the name is first
asked for: ``from flexmodel.analysis import sigma`` loads
``flexmodel.analysis.controllability`` only.  ``__all__`` stays the literal
list it is.  A submodule not imported yet is an attribute too
(``flexmodel.analysis.lines``), as it was when the ``__init__`` imported it.
"""

from __future__ import annotations

import ast
import importlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["lazy_exports", "static_exports"]


def static_exports(init_file: str | Path) -> dict[str, tuple[str, str]]:
    """The names an ``__init__`` imports inside ``if TYPE_CHECKING:``, and from where.

    Parameters
    ----------
    init_file : str or Path
        The ``__init__.py`` of the package.

    Returns
    -------
    dict of str to (str, str)
        ``{name: (module, name in the module)}``, for every absolute
        ``from module import name [as alias]`` of those blocks.
    """
    tree = ast.parse(Path(init_file).read_text(encoding="utf-8"))
    out: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        if not (
            isinstance(node, ast.If)
            and isinstance(node.test, ast.Name)
            and node.test.id == "TYPE_CHECKING"
        ):
            continue
        for stmt in node.body:
            if isinstance(stmt, ast.ImportFrom) and stmt.level == 0 and stmt.module:
                for alias in stmt.names:
                    out[alias.asname or alias.name] = (stmt.module, alias.name)
    return out


def lazy_exports(
    package: str, init_file: str | Path
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for the package whose ``__init__`` is ``init_file``.

    Parameters
    ----------
    package : str
        The package's name (its ``__name__``).
    init_file : str or Path
        Its ``__init__.py`` (its ``__file__``), whose ``if TYPE_CHECKING:``
        imports are the re-exported names (:func:`static_exports`).

    Returns
    -------
    (callable, callable)
        The module-level ``__getattr__(name)`` (imports the name's module and
        caches the value in the package; a submodule's name imports the
        submodule) and ``__dir__()``.

    Raises
    ------
    AttributeError
        From the returned ``__getattr__``, for a name that is neither
        re-exported nor a submodule of the package.
    """
    exports = static_exports(init_file)

    def __getattr__(name: str) -> Any:
        if name in exports:
            module, attr = exports[name]
            value = getattr(importlib.import_module(module), attr)
        elif not name.startswith("__"):
            try:
                value = importlib.import_module(f"{package}.{name}")
            except ModuleNotFoundError as exc:
                if exc.name != f"{package}.{name}":
                    raise
                raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        setattr(sys.modules[package], name, value)  # the next access is a plain lookup
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(exports))

    return __getattr__, __dir__
