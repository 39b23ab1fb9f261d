"""The explorer's Panel app: controls, views following them, the state in the page address.

:class:`Explorer` holds one state (:class:`~flexmodel.face.explore.state.ExploreState`)
and its widgets.  Its two update paths are the ones ``flexmodel bench`` times:
:meth:`Explorer.update_configuration` (an angle of the plane moved: the
numbers, the marker, the arm, the mode shapes, the step) and
:meth:`Explorer.update_parameters` (a parameter or a fixed angle of the
slice changed: the lines re-traced from the previous ones, the map redrawn,
then the configuration's update).  A click on the map moves the
configuration there.  Served, every control is synchronised with the page's
query (``pn.state.location.sync``).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import socket
from collections.abc import Iterator
from typing import Any

import numpy as np

from flexmodel.core.errors import ConfigurationError, FlexmodelError
from flexmodel.core.loading import load_model, shipped_models
from flexmodel.core.model import Model
from flexmodel.face.explore import compute, views
from flexmodel.face.explore.state import ExploreState, parameter_range

try:
    import panel as pn
    from bokeh import events
except ImportError as exc:  # pragma: no cover - the explore extra is absent
    raise ConfigurationError(
        f"the explorer needs Panel, in the 'explore' extra: pip install 'flexmodel[explore]' ({exc})"
    ) from None

__all__ = ["Explorer", "app", "serve", "page", "free_port", "one_thread", "SliderLabels"]

#: The accessible labels of the sliders: Bokeh's slider handles have a role but no
#: name, so this sets each handle's aria-label to its slider's title (without the value).
_LABEL_JS = """
export function render({ el }) {
  function walk(root, out) {
    for (const e of root.querySelectorAll('*')) {
      if (e.shadowRoot) { out.push(e.shadowRoot); walk(e.shadowRoot, out); }
    }
    return out;
  }
  function label() {
    for (const r of walk(document, [])) {
      const title = r.querySelector('.bk-slider-title');
      const handle = r.querySelector('.noUi-handle');
      if (title && handle) {
        const t = title.firstChild ? title.firstChild.textContent : title.textContent;
        const name = t.replace(/:\\s*$/, '').trim();
        if (handle.getAttribute('aria-label') !== name) handle.setAttribute('aria-label', name);
      }
    }
  }
  label();
  setInterval(label, 250);
}
"""


@functools.cache
def _gomp() -> Any:
    name = ctypes.util.find_library("gomp")
    try:
        return ctypes.CDLL(name) if name else None
    except OSError:  # pragma: no cover - no OpenMP runtime: nothing to set
        return None


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """Run the compiled kernels on one OpenMP thread inside the block (restored after).

    An update evaluates batches of a few hundred points, where starting and
    joining threads costs more than it saves (and, on a busy machine, much more).

    Yields
    ------
    None
        Inside the block the kernels' parallel regions use one thread.
    """
    lib = _gomp()
    if lib is None:
        yield
        return
    before = int(lib.omp_get_max_threads())
    lib.omp_set_num_threads(1)
    try:
        yield
    finally:
        lib.omp_set_num_threads(before)


class SliderLabels(pn.custom.JSComponent):  # type: ignore[misc]
    """Sets each slider handle's aria-label to its title (Bokeh gives it none)."""

    _esm = _LABEL_JS


def _model(model: Model | str | None) -> Model:
    if isinstance(model, Model):
        return model
    return load_model(model or "flebot2")


class Explorer:
    """The explorer of one model: widgets, views and their updates.

    Parameters
    ----------
    state : ExploreState
        The state shown first.
    sync_url : bool, optional
        Synchronise the controls with the page's query (a served page).
    """

    def __init__(self, state: ExploreState, sync_url: bool = False) -> None:
        self.state = state
        self.lines: list[Any] = []
        self.warm = False
        self.plane = compute.plane_of(state)
        self.synced: list[Any] = []
        self._busy = False
        sub = state.sub
        model = state.model
        self.w_model = pn.widgets.Select(
            label="model", options=list(shipped_models()) if model.name in shipped_models()
            else [model.name], value=model.name,
        )  # fmt: skip
        self.w_sub = pn.widgets.Select(
            label="subsystem", options=list(model.subsystem_names), value=state.subsystem
        )
        self.w_angles = {
            j: pn.widgets.FloatSlider(
                label=f"{j} [deg]", start=-180.0, end=180.0, step=0.1, value=v
            )
            for j, v in state.angles_deg.items()
        }
        params = state.parameters
        self.w_params = {}
        for k in model.Params.NAMES:
            lo, hi = parameter_range(params, k)
            self.w_params[k] = pn.widgets.FloatSlider(
                label=f"{k} [{model.Params.UNITS[k]}]", start=lo, end=hi,
                step=(hi - lo) / 200, value=getattr(params, k), format="0[.]0000",
            )  # fmt: skip
        from flexmodel.control.loop import LAWS
        from flexmodel.shaping import SHAPER_TYPES

        self.w_law = pn.widgets.Select(label="control law", options=list(LAWS), value=state.law)
        self.w_shaper = pn.widgets.Select(
            label="shaper type", options=list(SHAPER_TYPES), value=state.shaper
        )
        self.numbers_pane = pn.pane.HTML("", sizing_mode="stretch_width", name="numbers")
        self.status = pn.pane.Markdown("", name="status")
        # views
        self.arm_fig, self.arm_src = views.arm_figure()
        m = sub.n_elastic
        self.shapes_fig, self.shapes_src = views.shapes_figure(m)
        self.step_fig, self.step_src = views.step_figure()
        if self.plane is not None:
            self.map_fig, self.map_src = views.map_figure((self.plane.vary[0], self.plane.vary[1]))
            self.map_fig.on_event(events.Tap, self._on_tap)
        else:
            names = list(model.Params.NAMES)
            self.map_fig, self.map_src = views.sensitivity_figure(names, m)
        # wiring
        for j, w in self.w_angles.items():
            w.param.watch(lambda e, j=j: self._on_angle(j), "value")
        for w in self.w_params.values():
            w.param.watch(lambda e: self._on_parameters(), "value")
        self.w_law.param.watch(lambda e: self._on_law(), "value")
        self.w_shaper.param.watch(lambda e: self._on_law(), "value")
        self.update_parameters()
        controls = pn.Column(
            "### flexmodel explore",
            self.w_model, self.w_sub, "**configuration**", *self.w_angles.values(),
            self.w_law, self.w_shaper,
            pn.Card(*self.w_params.values(), title="parameters", collapsed=False),
            width=300,
        )  # fmt: skip
        main = pn.Column(
            pn.Row(pn.pane.Bokeh(self.map_fig), pn.pane.Bokeh(self.arm_fig)),
            self.numbers_pane,
            pn.Row(pn.pane.Bokeh(self.step_fig), pn.pane.Bokeh(self.shapes_fig)),
            self.status,
        )
        self.layout = pn.Row(controls, main, SliderLabels())
        if sync_url and pn.state.location is not None:
            self._sync()

    # -- the page address --------------------------------------------------------------

    def _sync(self) -> None:
        loc = pn.state.location
        assert loc is not None
        pairs: list[tuple[Any, str]] = [(self.w_model, "model"), (self.w_sub, "subsystem")]
        pairs += [(w, j) for j, w in self.w_angles.items()]
        pairs += [(w, k) for k, w in self.w_params.items()]
        pairs += [(self.w_law, "law"), (self.w_shaper, "shaper")]
        for w, key in pairs:
            loc.sync(w, {"value": key})
            self.synced.append(w)

    def unsync(self) -> None:
        """Stop synchronising these controls with the page's query."""
        loc = pn.state.location
        if loc is not None:
            for w in self.synced:
                try:
                    loc.unsync(w)
                except Exception:  # noqa: BLE001 - never synced on this location
                    pass
        self.synced = []

    # -- the updates -------------------------------------------------------------------

    def _read(self) -> None:
        st = self.state
        st.angles_deg = {j: float(w.value or 0.0) for j, w in self.w_angles.items()}
        values = {k: float(w.value or 0.0) for k, w in self.w_params.items()}
        st.params = st.parameters.with_values(values)
        st.law = self.w_law.value
        st.shaper = self.w_shaper.value

    def update_numbers(self) -> compute.Numbers:
        """The numbers panel and the map's marker at the controls' configuration.

        Returns
        -------
        compute.Numbers
            The numbers shown.
        """
        self._read()
        st = self.state
        with one_thread():
            n = compute.numbers(st, self.lines if self.plane is not None else None)
        self.numbers_pane.object = views.numbers_html(n, list(st.sub.coordinates))
        if self.plane is not None:
            a, b = (st.angles_deg[j] for j in self.plane.vary)
            self.map_src["marker"].data = {"x": [a], "y": [b]}
        self.numbers = n
        return n

    def update_views(self) -> None:
        """The arm, the mode shapes and the step response at the controls' state."""
        with one_thread():
            self._views()

    def _views(self) -> None:
        st = self.state
        arm = compute.arm_drawing(st)
        self.arm_src["links"].data = {"x": list(arm["x"]), "y": list(arm["y"])}
        self.arm_src["masses"].data = {"x": list(arm["x"][1:-1]), "y": list(arm["y"][1:-1])}
        self.shapes_src["shapes"].data = views.shapes_data(compute.mode_shapes(st)["shapes"])
        try:
            s = compute.step(st)
            self.step_src["step"].data = {k: list(v) for k, v in s.items()}
            note = ""
        except FlexmodelError as exc:  # e.g. not stabilisable: no step to show
            self.step_src["step"].data = {"t": [], "unshaped": [], "shaped": []}
            note = f"step response: {exc}"
        self.status.object = note
        if self.plane is None:
            sens = compute.sensitivities(st)
            data = {"x": sens["names"]}
            for k in range(1, min(sens["relative"].shape[1], 4) + 1):
                data[f"mode{k}"] = list(sens["relative"][:, k - 1])
            self.map_src["bars"].data = data

    def update_configuration(self) -> compute.Numbers:
        """An angle of the plane changed: numbers, marker, then the other views.

        Returns
        -------
        compute.Numbers
            The numbers shown.
        """
        n = self.update_numbers()
        self.update_views()
        return n

    def update_lines(self) -> bool:
        """Re-trace the lines (warm from the previous ones) and redraw the map.

        Returns
        -------
        bool
            Whether the lines came from the warm start.
        """
        self._read()
        st = self.state
        if self.plane is None:
            return False
        self.plane = compute.plane_of(st)
        with one_thread():
            self.lines, self.warm = compute.trace(st, self.lines or None)
            grid, ratio = compute.sigma_map(st)
            pieces = [ln.pieces() for ln in self.lines]  # once, for the walls and the drawing
            labels, count = compute.subspaces(grid, self.lines, pieces)
        for key, data in views.map_data(grid, ratio, self.lines, labels, count, pieces).items():
            self.map_src[key].data = data
        finite = ratio[ratio > -299]
        if finite.size:  # the colours span the map's own range (1st percentile to the top)
            mapper = self.map_fig.select_one({"name": "mapper"})
            mapper.update(low=float(np.percentile(finite, 1)), high=float(finite.max()))
        return self.warm

    def update_parameters(self) -> compute.Numbers:
        """A parameter or a fixed angle changed: lines, map, then the configuration's update.

        Returns
        -------
        compute.Numbers
            The numbers shown.
        """
        self.update_lines()
        return self.update_configuration()

    # -- the callbacks -----------------------------------------------------------------

    def _guard(self, fn: Any) -> None:
        try:
            fn()
        except FlexmodelError as exc:
            self.status.object = f"**error:** {exc}"

    def _on_angle(self, joint: str) -> None:
        if self._busy:
            return
        if self.plane is not None and joint not in self.plane.vary:
            self._guard(self.update_parameters)  # a fixed angle of the slice: a new plane
        else:
            self._guard(self.update_configuration)

    def _on_parameters(self) -> None:
        if not self._busy:
            self._guard(self.update_parameters)

    def _on_law(self) -> None:
        if not self._busy:
            self._guard(self.update_configuration)

    def _on_tap(self, event: Any) -> None:
        assert self.plane is not None
        a, b = self.plane.vary
        x = max(-180.0, min(180.0, float(event.x)))
        y = max(-180.0, min(180.0, float(event.y)))
        self._busy = True
        try:
            self.w_angles[a].value = round(x, 1)
            self.w_angles[b].value = round(y, 1)
        finally:
            self._busy = False
        self._guard(self.update_configuration)


def app(model: Model | str | None = None, **state: Any) -> Any:
    """The explorer of ``model`` (a Panel layout; shown inline in a notebook).

    Parameters
    ----------
    model : Model or str, optional
        The model or its name (default ``flebot2``).
    **state : Any
        Initial query values: ``subsystem``, joint angles [deg], parameter values, ``law``,
        ``shaper``.

    Returns
    -------
    panel.viewable.Viewable
        The app's layout (a model or subsystem choice rebuilds it in place).
    """
    pn.extension()
    return _root(_model(model), {k: str(v) for k, v in state.items()}, sync_url=False)


def _root(model: Model, query: dict[str, str], sync_url: bool) -> Any:
    root = pn.Column(sizing_mode="stretch_width")
    holder: dict[str, Explorer] = {}

    def build(model: Model, query: dict[str, str]) -> None:
        if "explorer" in holder:
            holder["explorer"].unsync()
        ex = Explorer(ExploreState.from_query(model, query), sync_url=sync_url)
        holder["explorer"] = ex
        root.objects = [ex.layout]

        def on_model(event: Any) -> None:
            if sync_url and pn.state.location is not None:
                pn.state.location.search = f"?model={event.new}"
            build(load_model(event.new), {})

        def on_sub(event: Any) -> None:
            if sync_url and pn.state.location is not None:
                pn.state.location.search = f"?model={ex.state.model.name}&subsystem={event.new}"
            build(ex.state.model, {"subsystem": event.new})

        ex.w_model.param.watch(on_model, "value")
        ex.w_sub.param.watch(on_sub, "value")

    build(model, query)
    root.explorer = holder  # type: ignore[attr-defined]  # for tests and the bench: root.explorer["explorer"]
    return root


def page(default_model: str = "flebot2") -> Any:
    """The served page of one session: the state of the page's query.

    Parameters
    ----------
    default_model : str, optional
        The model of a query without ``model``.

    Returns
    -------
    panel.viewable.Viewable
        The page.
    """
    args = {k: v[0].decode() for k, v in (pn.state.session_args or {}).items()}
    name = args.pop("model", default_model)
    try:
        model = load_model(name)
        return _root(model, args, sync_url=True)
    except FlexmodelError as exc:
        return pn.pane.Markdown(f"**flexmodel explore: error:** {exc}")


def free_port(host: str = "127.0.0.1") -> int:
    """A free TCP port on ``host``.

    Parameters
    ----------
    host : str, optional
        The address.

    Returns
    -------
    int
        The port.
    """
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def serve(
    model: Model | str | None = None, host: str = "127.0.0.1", port: int = 0, show: bool = True
) -> Any:
    """Serve the explorer on ``host:port`` until interrupted; prints the page's address.

    Parameters
    ----------
    model : Model or str, optional
        The model of a page without ``model`` in its query (default ``flebot2``).
    host : str, optional
        The address to listen on (default loopback).
    port : int, optional
        The port (0: a free one).
    show : bool, optional
        Open a browser on the page.

    Returns
    -------
    Any
        The server, once stopped.
    """
    name = _model(model).name
    port = port or free_port(host)
    pn.extension()
    server = pn.serve(
        {"explore": lambda: page(name)},
        address=host,
        port=port,
        show=False,
        start=False,
        websocket_origin=[f"{host}:{port}", f"localhost:{port}"],
        title="flexmodel explore",
    )
    url = f"http://{host}:{port}/explore?model={name}"
    print(f"flexmodel explore: serving {url}", flush=True)
    if show:
        import webbrowser

        webbrowser.open(url)
    server.start()
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    return server
