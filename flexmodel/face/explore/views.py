"""The explorer's figures (Bokeh, as Panel ships it) and its numbers panel (HTML).

Each figure is built once with its data sources; an update replaces the
sources' data (no new figure), so a change redraws in the browser without a
page reload.  The numbers panel is an HTML table whose cells carry ids and
aria-labels (``clamped frequency [rad/s] mode 1``) for a reader, a screen
reader and a test alike.
"""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np
from bokeh.models import ColumnDataSource, FactorRange, LinearColorMapper, Range1d
from bokeh.models.annotations import ColorBar
from bokeh.palettes import Category10_10, Viridis256
from bokeh.plotting import figure

from flexmodel.analysis.lines import Line
from flexmodel.face.explore.compute import Numbers

__all__ = [
    "MODE_COLOURS",
    "LINE_COLOURS",
    "map_figure",
    "map_data",
    "arm_figure",
    "shapes_figure",
    "shapes_data",
    "step_figure",
    "sensitivity_figure",
    "numbers_html",
]

#: One colour per mode (lines, shapes).
MODE_COLOURS = tuple(Category10_10)


#: One colour per mode on the map (visible on the Viridis colours of the ratio).
LINE_COLOURS = ("#ff2d95", "#ff7f0e", "#ffffff", "#00e5ff")


def _colour(mode: int) -> str:
    return MODE_COLOURS[(mode - 1) % len(MODE_COLOURS)]


def _line_colour(mode: int) -> str:
    return LINE_COLOURS[(mode - 1) % len(LINE_COLOURS)]


def map_figure(names: tuple[str, str]) -> tuple[Any, dict[str, ColumnDataSource]]:
    """The map of the plane: sigma ratio image, singular lines, regions, the configuration.

    Parameters
    ----------
    names : (str, str)
        The plane's two joints (the axes).

    Returns
    -------
    fig : bokeh Figure
        The figure.
    sources : dict of str to ColumnDataSource
        ``image``, ``lines``, ``regions`` and ``marker``.
    """
    fig = figure(
        title="log10 sigma_min/sigma_max of Gc; singular lines per mode; regions S1..",
        x_range=Range1d(start=-180, end=180),
        y_range=Range1d(start=-180, end=180),
        width=520,
        height=460,
        x_axis_label=f"{names[0]} [deg]",
        y_axis_label=f"{names[1]} [deg]",
        tools="tap,pan,wheel_zoom,reset,save",
        match_aspect=True,
        name="map",
    )
    src = {
        "image": ColumnDataSource({"image": [np.zeros((2, 2))]}),
        "lines": ColumnDataSource({"xs": [], "ys": [], "colour": [], "mode": []}),
        "regions": ColumnDataSource({"x": [], "y": [], "text": []}),
        "marker": ColumnDataSource({"x": [0.0], "y": [0.0]}),
    }
    mapper = LinearColorMapper(palette=Viridis256, low=-8.0, high=0.0, name="mapper")
    fig.image(
        image="image", x=-180, y=-180, dw=360, dh=360, color_mapper=mapper, source=src["image"]
    )  # type: ignore[call-arg]
    fig.multi_line(
        xs="xs", ys="ys", line_color="colour", line_width=2, source=src["lines"],
        legend_field="mode",
    )  # fmt: skip
    fig.text(
        x="x", y="y", text="text", source=src["regions"], text_color="white",
        text_font_size="11pt", text_align="center", text_baseline="middle",
    )  # fmt: skip
    fig.scatter(
        x="x", y="y", source=src["marker"], size=14, marker="circle_cross",
        fill_color="red", line_color="white", line_width=2,
    )  # fmt: skip
    fig.add_layout(ColorBar(color_mapper=mapper, title="log10 ratio"), "right")
    fig.legend.location = "top_left"
    fig.legend.background_fill_alpha = 0.6
    return fig, src


def map_data(
    grid_deg: np.ndarray,
    log_ratio: np.ndarray,
    lines: list[Line],
    labels: np.ndarray,
    count: int,
    pieces: list[list[Any]] | None = None,
) -> dict[str, dict[str, list[Any]]]:
    """The new data of the map's sources (see :func:`map_figure`).

    Parameters
    ----------
    grid_deg : ndarray (n,)
        The grid's angles [deg].
    log_ratio : ndarray (n, n)
        log10 sigma_min/sigma_max [-].
    lines : list of Line
        The singular lines.
    labels : ndarray (n, n)
        The regions (``compute.subspaces``).
    count : int
        Their number.
    pieces : list, optional
        ``Line.pieces()`` of each line, when the caller has them.

    Returns
    -------
    dict
        ``image``, ``lines`` and ``regions`` data.
    """
    xs, ys, colours, modes = [], [], [], []
    parts = pieces if pieces is not None else [ln.pieces() for ln in lines]
    for ln, pcs in zip(lines, parts):
        for a, b in pcs:
            xs.append(np.degrees(a))
            ys.append(np.degrees(b))
            colours.append(_line_colour(ln.mode))
            modes.append(f"mode {ln.mode}")
    rx: list[float] = []
    ry: list[float] = []
    rt: list[str] = []
    G1, G2 = np.meshgrid(grid_deg, grid_deg, indexing="xy")
    for k in range(1, count + 1):
        sel = labels == k
        if sel.sum() < 0.002 * labels.size:  # a sliver between lines that nearly touch
            continue
        # a point of the region nearest its centroid (regions wrap: use the grid's points)
        cx, cy = G1[sel].mean(), G2[sel].mean()
        d = (G1[sel] - cx) ** 2 + (G2[sel] - cy) ** 2
        i = int(np.argmin(d))
        rx.append(float(G1[sel][i]))
        ry.append(float(G2[sel][i]))
        rt.append(f"S{len(rt) + 1}")
    return {
        "image": {"image": [log_ratio]},
        "lines": {"xs": xs, "ys": ys, "colour": colours, "mode": modes},
        "regions": {"x": rx, "y": ry, "text": rt},
    }


def arm_figure() -> tuple[Any, dict[str, ColumnDataSource]]:
    """The arm in its configuration: links and masses (nodes) in the plane of the first joint.

    Returns
    -------
    fig : bokeh Figure
        The figure.
    sources : dict of str to ColumnDataSource
        ``links`` and ``masses``.
    """
    fig = figure(
        title="the arm (rigid), in the plane of the first joint [m]",
        width=360, height=360, match_aspect=True, tools="pan,wheel_zoom,reset,save", name="arm",
    )  # fmt: skip
    src = {
        "links": ColumnDataSource({"x": [], "y": []}),
        "masses": ColumnDataSource({"x": [], "y": []}),
    }
    fig.line(x="x", y="y", source=src["links"], line_width=4, line_color="#444444")
    fig.scatter(x="x", y="y", source=src["masses"], size=10, fill_color="#d62728")
    fig.scatter(x=[0.0], y=[0.0], size=14, marker="square", fill_color="#1f77b4")
    return fig, src


def shapes_figure(m: int) -> tuple[Any, dict[str, ColumnDataSource]]:
    """The clamped mode shapes, overlaid: each elastic coordinate's deflection per mode.

    Parameters
    ----------
    m : int
        The number of modes.

    Returns
    -------
    fig : bokeh Figure
        The figure.
    sources : dict of str to ColumnDataSource
        ``shapes`` (``xs``: coordinate index, ``ys``: deflection, one row per mode).
    """
    fig = figure(
        title="clamped mode shapes (lowest 4; largest 1)",
        width=360, height=300, tools="save", name="shapes", y_range=Range1d(start=-1.1, end=1.1),
        x_axis_label="elastic coordinate (chain order)", y_axis_label="deflection [-]",
    )  # fmt: skip
    src = {"shapes": ColumnDataSource({"xs": [], "ys": [], "colour": [], "mode": []})}
    fig.multi_line(
        xs="xs", ys="ys", line_color="colour", line_width=2, source=src["shapes"],
        legend_field="mode",
    )  # fmt: skip
    fig.legend.location = "bottom_left"
    return fig, src


def shapes_data(shapes: np.ndarray) -> dict[str, list[Any]]:
    """The data of :func:`shapes_figure` for ``shapes`` (m_coordinates, m) [-]."""
    n, m = shapes.shape
    m = min(m, 4)  # the lowest four modes (more are unreadable overlaid)
    x = list(range(1, n + 1))
    return {
        "xs": [x] * m,
        "ys": [list(shapes[:, k]) for k in range(m)],
        "colour": [_colour(k + 1) for k in range(m)],
        "mode": [f"mode {k + 1}" for k in range(m)],
    }


def step_figure() -> tuple[Any, dict[str, ColumnDataSource]]:
    """The step of the chosen law, unshaped and shaped.

    Returns
    -------
    fig : bokeh Figure
        The figure.
    sources : dict of str to ColumnDataSource
        ``step`` (``t``, ``unshaped``, ``shaped``).
    """
    fig = figure(
        title="10 deg step of the first joint: unshaped and shaped",
        width=460, height=300, tools="pan,wheel_zoom,reset,save", name="step",
        x_axis_label="t [s]", y_axis_label="joint [deg]",
    )  # fmt: skip
    src = {"step": ColumnDataSource({"t": [], "unshaped": [], "shaped": []})}
    fig.line(x="t", y="unshaped", source=src["step"], legend_label="unshaped", line_width=2)
    fig.line(
        x="t", y="shaped", source=src["step"], legend_label="shaped", line_width=2,
        line_color="#ff7f0e",
    )  # fmt: skip
    fig.legend.location = "bottom_right"
    return fig, src


def sensitivity_figure(names: list[str], m: int) -> tuple[Any, dict[str, ColumnDataSource]]:
    """Bars of the relative sensitivity of each clamped frequency to each parameter.

    Parameters
    ----------
    names : list of str
        The parameters.
    m : int
        The number of modes (at most 4 are drawn).

    Returns
    -------
    fig : bokeh Figure
        The figure.
    sources : dict of str to ColumnDataSource
        ``bars`` (``x``: parameter, one column ``mode k`` per mode).
    """
    fig = figure(
        title="parameter sensitivity (p/omega) d omega/dp of the clamped frequencies",
        x_range=FactorRange(factors=names), width=520, height=420, tools="save", name="sensitivity",
    )  # fmt: skip
    shown = min(m, 4)
    src = {
        "bars": ColumnDataSource(
            {"x": names, **{f"mode{k}": [0.0] * len(names) for k in range(1, shown + 1)}}
        )
    }
    width = 0.8 / shown
    for k in range(1, shown + 1):
        from bokeh.transform import dodge

        fig.vbar(
            x=dodge("x", -0.4 + width * (k - 0.5), range=fig.x_range), top=f"mode{k}",
            width=width, source=src["bars"], fill_color=_colour(k), legend_label=f"mode {k}",
        )  # fmt: skip
    return fig, src


def _f(x: float | None, fmt: str) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return format(x, fmt)


def numbers_html(n: Numbers, names: list[str]) -> str:
    """The numbers panel: a table, one row per mode, each cell with an id and an aria-label.

    Parameters
    ----------
    n : Numbers
        The numbers.
    names : list of str
        The elastic coordinates (the title's note).

    Returns
    -------
    str
        The HTML.
    """
    heads = [
        ("mode", "mode"),
        ("clamped", "clamped frequency [rad/s]"),
        ("free", "free frequency [rad/s]"),
        ("participation", "participation (controllability) [-]"),
        ("pole-real", "closed-loop pole real part [rad/s]"),
        ("pole-imag", "closed-loop pole imaginary part [rad/s]"),
        ("zeta", "damping ratio zeta [-]"),
        ("distance", "distance to the nearest line [deg]"),
    ]
    rows = []
    m = len(n.clamped_rad_s)
    for i in range(m):
        pole = n.poles[i]
        vals = [
            str(i + 1),
            _f(float(n.clamped_rad_s[i]), ".6f"),
            _f(float(n.free_rad_s[i]), ".6f"),
            _f(float(n.participation[i]), ".6e"),
            _f(None if pole is None else pole[0], ".6f"),
            _f(None if pole is None else pole[1], ".6f"),
            _f(n.zeta[i], ".6f"),
            _f(n.distance_deg[i] if i < len(n.distance_deg) else None, ".3f"),
        ]
        cells = "".join(
            f'<td id="{key}-{i + 1}" aria-label="{html.escape(label)} mode {i + 1}">{v}</td>'
            for (key, label), v in zip(heads, vals)
        )
        rows.append(f"<tr>{cells}</tr>")
    head = "".join(f'<th scope="col" id="head-{k}">{html.escape(t)}</th>' for k, t in heads)
    status = "stabilisable" if n.stabilizable else "NOT stabilisable"
    return (
        '<div id="numbers" aria-label="numbers at the configuration">'
        f'<p><span id="ratio" aria-label="sigma_min/sigma_max">sigma_min/sigma_max = '
        f'{"not resolved" if math.isnan(n.ratio) else format(n.ratio, ".6e")}</span>; law <span id="law">{n.law}</span> '
        f'(<span id="stabilizable">{status}</span>)</p>'
        '<table id="numbers-table" aria-label="numbers per mode" '
        'style="border-collapse: collapse; font-family: monospace; font-size: 12px">'
        f"<thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
        "<style>#numbers-table td, #numbers-table th {border: 1px solid #ccc; padding: 2px 6px;"
        " text-align: right}</style>"
    )
