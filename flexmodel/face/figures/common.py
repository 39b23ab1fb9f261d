"""What every figure shares: the figure to draw into, saving, the panels' labels and styles.

A figure function draws into a whole ``Figure`` or a ``SubFigure`` of the user's
(:func:`figure_for`); :func:`save` writes it in :data:`FORMATS`.  The panel
helpers label a plane's axes (:func:`plane_labels`, :func:`tex_label`) and name
the parameters under a figure (:func:`param_note`); ``LINESTYLES`` and
``COLORS`` are the styles of the modes' lines.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure, SubFigure

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model, Plane
from flexmodel.core.params import Parameters

__all__ = [
    "figure_for",
    "save",
    "save_as",
    "FORMATS",
    "param_note",
    "tex_label",
    "plane_labels",
]

#: A figure function draws into a whole Figure or into a SubFigure of the
#: user's (``fig.subfigures(...)``), to compose panels.
FigureLike = Figure | SubFigure

#: The file formats :func:`save` writes.
FORMATS = ("png", "svg", "pdf")


def figure_for(fig: FigureLike | None, size: tuple[float, float]) -> FigureLike:
    """``fig`` itself to draw into (cleared), or a new constrained-layout Figure of ``size`` [in].

    Parameters
    ----------
    fig : Figure, SubFigure or None
        A figure to draw into, or None.
    size : (float, float)
        The new figure's size [in].

    Returns
    -------
    Figure or SubFigure
        The figure to draw into.

    Raises
    ------
    TypeError
        If ``fig`` is neither a Figure nor a SubFigure.
    """
    if fig is None:
        return Figure(figsize=size, layout="constrained")
    if not isinstance(fig, (Figure, SubFigure)):
        raise TypeError(f"fig must be a matplotlib Figure or SubFigure, got {type(fig).__name__}")
    fig.clear()
    return fig


LINESTYLES = {1: "--", 2: "-.", 3: ":"}
COLORS = {1: "tab:blue", 2: "tab:red", 3: "tab:green"}

Points = dict[str, tuple[float, float]]


def param_note(model: Model, params: Parameters | None) -> str:
    """The note under a figure: the model and the parameters that differ from its defaults.

    Parameters
    ----------
    model : Model
        The model.
    params : Parameters or None
        The parameters (None: the defaults).

    Returns
    -------
    str
        ``"<model>, default parameters"``, with ``" with k=v, ..."`` for the changed ones.
    """
    note = f"{model.name}, default parameters"
    if params is None:
        return note
    base = model.Params()
    changed = [f"{k}={v:g}" for k, v in params.to_dict().items() if v != getattr(base, k)]
    return note + (" with " + ", ".join(changed) if changed else "")


def tex_label(name: str) -> str:
    """``theta2`` -> ``$\\theta_2$``; other names as they are.

    Parameters
    ----------
    name : str
        A joint or coordinate name.

    Returns
    -------
    str
        The axis label (TeX for a joint angle ``theta<k>``).
    """
    if name.startswith("theta") and name[5:].isdigit():
        return rf"$\theta_{{{name[5:]}}}$"
    return name


def plane_labels(ax, plane: Plane) -> None:  # type: ignore[no-untyped-def]
    """Label the axes of a plane's panel with its two angles [deg].

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    plane : Plane
        The plane whose ``vary`` angles are the x and y axes.
    """
    ax.set_xlabel(f"{tex_label(plane.vary[0])} [deg]")
    ax.set_ylabel(f"{tex_label(plane.vary[1])} [deg]")


def save(
    fig: FigureLike, out: Path | str, stem: str, formats: tuple[str, ...] = ("png", "svg")
) -> list[Path]:
    """Write ``stem.<format>`` into ``out`` for each of ``formats`` (see :data:`FORMATS`).

    PNG at 150 dpi; SVG and PDF are vector.  Returns the paths.

    Parameters
    ----------
    fig : Figure or SubFigure
        The figure.
    out : Path or str
        The folder.
    stem : str
        The files' name without suffix.
    formats : tuple of str, optional
        Of :data:`FORMATS`.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ConfigurationError
        If a format is unknown.
    """
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ConfigurationError(
            f"figure formats must be among {', '.join(FORMATS)}, got {', '.join(formats) or 'none'}"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for f in dict.fromkeys(formats):
        path = out / f"{stem}.{f}"
        save_as(fig, path)
        paths.append(path)
    return paths


def save_as(fig: FigureLike, path: Path | str) -> None:
    """Write the figure (the whole Figure a SubFigure belongs to) to ``path``, format by suffix.

    PNG at 150 dpi.

    Parameters
    ----------
    fig : Figure or SubFigure
        The figure.
    path : Path or str
        The file; its suffix gives the format.
    """
    target = fig
    while isinstance(target, SubFigure):
        target = target.figure
    assert isinstance(target, Figure)
    if str(path).lower().endswith(".png"):
        target.savefig(path, dpi=150)
    else:
        target.savefig(path)
