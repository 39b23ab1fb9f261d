"""Parameter studies at scale: sweeps of the singular lines over a parameter grid.

For every parameter set of a grid, :func:`sweep` evaluates the frequencies at
given configurations, traces every singular line, and reports the distance
(deg, on the torus of the plane) from each configuration to the nearest line
-- at the exact foot point on the curve (:func:`flexmodel.analysis.lines.exact_nearest`),
so not limited by the polyline's spacing -- and that line's mode, the number of controllable subspaces per elbow branch
and the smallest sigma_min/sigma_max of Gc on a grid.

* **Warm starts.** The grid is walked in boustrophedon order (neighbouring
  sets differ in one parameter by one grid step) and cut into chunks of
  :func:`chunk_size_for` sets; within a chunk, each set starts from the lines of
  the set before: each line is projected onto the new curve as a whole by
  one batched Newton along its normals, or, where that fails, traced afresh
  from one corrected point.  Where the lines reconnect (a failed correction,
  a changed mode, or a check cut whose roots do not match the warm lines'
  crossings) the set falls back to a cold start.  The chunks are the same
  serial or distributed, so the results are identical (and a test checks
  it).
* **Engine.** Dask (``dask.distributed``, the ``sweep`` extra): an embedded
  ``LocalCluster`` on this machine's cores, or an existing cluster at
  ``scheduler``; without Dask the sweep runs serially and says so.
* **Subspace counts** are counted on the middle row of each branch (the
  second angle at -+90 deg, the first angle around the circle): the number of
  crossings of the traced lines with it, 1 if none.  Exact when every line crosses the branch
  strip from edge to edge, as FLEBOT II's do (a line closed inside a strip
  would not be counted); the nominal counts equal the union-find labelling of
  :class:`flexmodel.analysis.workspace.SubspaceMap`.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flexmodel.analysis.lines import Line, exact_nearest, nearest_point
from flexmodel.analysis.singular import labelled_system, roots_on_cut, singular_lines, trace_line
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.loading import load_model
from flexmodel.core.model import Model
from flexmodel.core.params import Parameters, parse_ranges
from flexmodel.core.progress import Progress
from flexmodel.core.util import jsonable
from flexmodel.core.validation import check_integer, check_scalar
from flexmodel.numerics.batched_modes import batch_matrices, clamped_batch
from flexmodel.numerics.continuation import densify, project, wrap

__all__ = [
    "SweepResult",
    "sweep",
    "parse_vary",
    "check_scheduler_address",
    "write_outputs",
    "warm_lines",
    "snake_order",
]

#: ``[PROTOCOL://]HOST:PORT`` of a Dask scheduler (HOST a name, an IPv4 address or
#: an IPv6 address in brackets).
_ADDRESS = re.compile(
    r"^(?:(tcp|tls|ws|wss|ucx)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(\d{1,5})$"
)


def check_scheduler_address(address: str) -> str:
    """Return a Dask scheduler address ``[tcp://]HOST:PORT`` unchanged, or raise.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` (or ``tls://``, ``ws://``, ``wss://``, ``ucx://``), or
        ``HOST:PORT``.

    Returns
    -------
    str
        The address.

    Raises
    ------
    ConfigurationError
        If it is not of that form, or its port is not in 1..65535.
    """
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise ConfigurationError(
            f"scheduler address must be [tcp://]HOST:PORT (a port in 1..65535), got {address!r}"
        )
    return address


def parse_vary(items: Sequence[str], model: Model) -> dict[str, tuple[float, float, int]]:
    """``NAME=LO:HI:N`` strings -> {name: (lo, hi, n)} (validated, SI units).

    Parameters
    ----------
    items : sequence of str
        ``NAME=LO:HI:N`` strings (the ``--vary`` options), values in SI units.
    model : Model
        The model whose parameters are varied.

    Returns
    -------
    dict of str to (float, float, int)
        ``{name: (lo, hi, n)}``.

    Raises
    ------
    ParameterError
        If a name is unknown, a value invalid, or the format wrong.
    """
    out = parse_ranges(items, model.Params, count=True)
    return {k: (v[0], v[1], int(v[2])) for k, v in out.items()}


def _subsample(X: np.ndarray, spacing: float) -> np.ndarray:
    """Indices of rows of ``X`` about ``spacing`` apart in the angles (first and last kept)."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(X[:, :2], axis=0).T))])
    cell = np.floor(s / spacing)
    idx = np.flatnonzero(np.diff(cell, prepend=-1.0) > 0)
    if idx[-1] != len(X) - 1:
        idx = np.append(idx, len(X) - 1)
    return idx


def _project_line(sys_, ln: Line, p: np.ndarray, spacing: float, step: float):  # type: ignore[no-untyped-def]
    """Move a closed line of a nearby parameter set onto the curve at ``p`` (or None).

    Points about ``spacing`` apart are projected by one batched Newton,
    each along the old line's normal; the result is accepted only if every
    point converged, moved less than 3 deg, and the polyline kept its order
    and closure; it is then densified to ``step``.
    """
    X = ln.unknowns
    if X is None or not ln.closed or len(X) < 8:
        return None
    Xs = X[_subsample(X, spacing)]
    if len(Xs) < 6:
        return None
    A = Xs[:, :2]
    D = np.empty_like(A)
    D[1:-1] = A[2:] - A[:-2]
    D[0] = D[-1] = A[1] - A[-2] + (A[-1] - A[0])  # the point before the start is A[-2] - shift
    D /= np.linalg.norm(D, axis=1)[:, None]
    Y, ok = project(sys_, Xs, D, p)
    if not np.all(ok):
        return None
    moved = np.hypot(*(Y[:, :2] - A).T)
    if moved.max() > math.radians(3.0):
        return None
    dY, dA = np.diff(Y[:, :2], axis=0), np.diff(A, axis=0)
    if np.any(np.einsum("ij,ij->i", dY, dA) <= 0) or np.hypot(*dY.T).max() > 2.5 * spacing:
        return None
    shift = A[-1] - A[0]
    if np.max(np.abs(Y[-1, :2] - Y[0, :2] - shift)) > 1e-8:
        return None
    Y[-1] = Y[0]
    Y[-1, :2] += shift
    try:
        return densify(sys_, Y, p, step)
    except NumericalError:
        return None


def _retrace_line(sys_, sub, ln: Line, params, plane, p, step):  # type: ignore[no-untyped-def]
    """Trace a line afresh from one point of a nearby parameter set's line (or None)."""
    a0, b0 = float(ln.a[0]), float(ln.b[0])
    mo = sub.modes(plane.theta(a0, b0), params)
    i = ln.mode - 1
    lam_phi = np.concatenate([[mo.clamped_rad_s[i] ** 2], mo.clamped_shapes[:, i]])
    x0 = None
    # correct on the cut of fixed b (free a) first, then on the cut of fixed a
    for free, fixed, start in ((0, b0, a0), (1, a0, b0)):
        y, ok = sys_.solve_cut(free, fixed, np.concatenate([[start], lam_phi]), p)
        if ok and abs(float(wrap(y[0] - start))) < math.radians(5):
            x0 = sys_.full(free, fixed, y)
            break
    if x0 is None:
        return None
    try:
        arr, closed = trace_line(sys_, x0, p, step)
    except NumericalError:
        return None
    if not closed:
        return None
    return arr


#: The check cuts of a warm start (one of each kind, off the cold start's cuts).
CHECK_CUTS = ((0, -math.pi + math.pi / 6 + 0.1234), (1, math.pi / 3 - 0.0567))


def warm_lines(sub, params, previous: Sequence[Line], plane=None, step_deg: float = 0.2):  # type: ignore[no-untyped-def]
    """Trace the lines at ``params`` from the lines of a nearby parameter set.

    Each previous line is first projected onto the new curve as a whole (one
    batched Newton along its normals, :func:`flexmodel.continuation.project`);
    where that is not trustworthy it is traced afresh from one corrected
    point.  Returns the new lines, or None when a warm start is not
    trustworthy: a line could not be followed, its mode changed, or a check
    cut of each kind (fixed second angle, fixed first angle) has roots where
    the new lines do not cross it -- the lines reconnected or a new one
    appeared.  The caller then starts cold.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters
        The new parameter set.
    previous : sequence of Line
        The lines of a nearby parameter set.
    plane : Plane, optional
        The plane of the lines (default: the model's default plane).
    step_deg : float, optional
        Largest spacing of the traced lines' points [deg].

    Returns
    -------
    list of Line or None
        The lines at ``params``, or None when the warm start is not trustworthy.
    """
    plane = sub.model.plane() if plane is None else plane
    sys_ = labelled_system(sub, plane)
    p = params.vector()
    step = math.radians(step_deg)
    trace_step = max(step, math.radians(1.5))
    out: list[Line] = []
    for ln in previous:
        arr = _project_line(sys_, ln, p, trace_step, step)
        if arr is None:
            arr = _retrace_line(sys_, sub, ln, params, plane, p, step)
        if arr is None:
            return None
        out.append(Line(ln.mode, arr[:, 0], arr[:, 1], True, ln.names, arr))
    # the labelled eigenvalue of each line is still its mode's (one batch)
    if out:
        th = np.array([plane.theta(ln.a[0], ln.b[0]) for ln in out])
        M, K = batch_matrices(sub, th, p)
        nj = sub.n_joints
        lam, _ = clamped_batch(M[:, nj:, nj:], K[:, nj:, nj:])
        for j, ln in enumerate(out):
            lab = ln.unknowns[0, 2]  # type: ignore[index]
            if abs(lam[j, ln.mode - 1] - lab) > 1e-8 * abs(lab):
                return None
    for free, cut in CHECK_CUTS:
        roots = roots_on_cut(sub, plane, free, cut, p, 721)
        axis = 1 - free  # the fixed angle
        if len(roots) != sum(_crossings_of(ln, cut, axis) for ln in out):
            return None
    out.sort(key=lambda ln: (ln.mode, float(wrap(ln.a[0]))))
    return out


def _crossings_of(line: Line, value: float, axis: int = 1) -> int:
    """How many times a polyline crosses the cut where angle ``axis`` is ``value`` (mod 2 pi)."""
    d = np.asarray(wrap((line.b if axis == 1 else line.a) - value))
    s = np.sign(d)
    return int(np.sum((s[:-1] * s[1:] < 0) & (np.abs(np.diff(d)) < math.pi)))


def snake_order(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Grid indices in boustrophedon order: consecutive ones differ by one step of one axis.

    Parameters
    ----------
    shape : sequence of int
        The grid's number of values per axis.

    Returns
    -------
    list of tuple of int
        Every index of the grid, once.
    """
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    inner = snake_order(shape[1:])
    out: list[tuple[int, ...]] = []
    for i in range(shape[0]):
        out += [(i, *t) for t in (inner if i % 2 == 0 else inner[::-1])]
    return out


@dataclass
class SweepResult:
    """The rows of a sweep, its lines and how it ran.

    Parameters
    ----------
    names : tuple of str
        The varied parameters.
    rows : list of dict
        One row per parameter set and ``at`` configuration (the columns of ``results.csv``:
        parameters [SI units], angles and distances [deg], frequencies [rad/s]).
    lines : dict of int to list of Line
        The traced lines of each parameter set, by its index.
    engine : str
        Where it ran (``"serial"``, ``"dask LocalCluster(2 workers)"``, ``"dask tcp://..."``).
    seconds : float
        Wall time [s].
    cold_starts : int
        Parameter sets whose lines were traced from scratch.
    warm_starts : int
        Parameter sets whose lines were moved from the set before.
    units : dict of str to str
        The unit of each column.
    manifest : dict
        What was asked (written to ``manifest.json``): the model and its
        origin, the subsystem, the values of the parameters held fixed [SI
        units] and those that differ from the defaults (``changed``), the grid,
        the configurations and the line spacing [deg], warm starts, the engine.
    """

    names: tuple[str, ...]
    rows: list[dict[str, Any]] = field(default_factory=list)
    lines: dict[int, list[Line]] = field(default_factory=dict)
    engine: str = "serial"
    seconds: float = 0.0
    cold_starts: int = 0
    warm_starts: int = 0
    units: dict[str, str] = field(default_factory=dict)  # of the varied parameters
    manifest: dict[str, Any] = field(default_factory=dict)


def _evaluate_chunk(
    model_ref: str,
    sub_name: str,
    sets: list[tuple[int, dict[str, float]]],
    at: list[tuple[float, float]],
    warm: bool,
    step_deg: float = 0.2,
    fixed: Mapping[str, float] | None = None,
) -> list[tuple[int, dict[str, Any], list[Line], bool]]:
    from flexmodel.analysis.maps import sigma as sigma_map

    model = load_model(model_ref)
    sub = model.subsystem(sub_name)
    plane = model.plane()
    sys_ = labelled_system(sub, plane)
    g = np.linspace(-math.pi, math.pi, 61)
    G2, G3 = np.meshgrid(g, g, indexing="ij")
    out = []
    previous: list[Line] | None = None
    for idx, values in sets:
        par = model.Params().with_values({**(fixed or {}), **values})
        p = par.vector()
        lines = None
        if warm and previous is not None:
            lines = warm_lines(sub, par, previous, plane, step_deg)
        was_warm = lines is not None
        if lines is None:
            lines = singular_lines(sub, par, step_deg=step_deg, plane=plane)
        previous = lines
        row: dict[str, Any] = {"index": idx, **values}
        # subspaces per branch: the line crossings of its middle row, 1 if none
        counts = {
            f"subspaces_{plane.vary[1]}_{side}": max(1, sum(_crossings_of(ln, b) for ln in lines))
            for side, b in (("negative", -math.pi / 2), ("positive", math.pi / 2))
        }
        sv = sigma_map(sub, G2, G3, par, plane=plane)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratios = np.where(sv[..., 0] > 0, sv[..., -1] / sv[..., 0], np.nan)
        # NaN where B = 0 (left out), or where the map's sigma_min has no digit (many modes:
        # then the smallest ratio is not known, and is NaN too)
        unresolved = bool(np.any((sv[..., 0] > 0) & np.isnan(sv[..., -1])))
        ratio = math.nan if unresolved else float(np.nanmin(ratios))
        per_at = []
        for a_deg, b_deg in at:
            a, b = math.radians(a_deg), math.radians(b_deg)
            try:  # the exact foot point on the curve, free of the polyline's chord error
                d, i_line, _ = exact_nearest(sys_, lines, a, b, p)
                mode = lines[i_line].mode if i_line >= 0 else 0  # no line: inf, mode 0
            except NumericalError:  # the polyline's (within step^2 * curvature / 8)
                d, _, _, mode = nearest_point(lines, a, b)
            mo = sub.modes(plane.theta(a, b), par)
            r = dict(row)
            r.update(
                {f"{plane.vary[0]}_deg": a_deg, f"{plane.vary[1]}_deg": b_deg,
                 "nearest_mode": mode, "distance_deg": math.degrees(d), **counts,
                 "sigma_ratio_min": ratio}
            )  # fmt: skip
            for k, w in enumerate(mo.clamped_rad_s):
                r[f"clamped_{k + 1}_rad_s"] = float(w)
            for k, w in enumerate(mo.free_rad_s):
                r[f"free_{k + 1}_rad_s"] = float(w)
            per_at.append(r)
        out.append((idx, {"rows": per_at}, lines, was_warm))
    return out


#: Largest number of parameter sets per chunk of a sweep (one cold start each).
CHUNK_SIZE = 100


def chunk_size_for(n_sets: int) -> int:
    """Sets per chunk: at most :data:`CHUNK_SIZE`, else about eight chunks.

    A function of the grid's size only, so that the chunks -- and the
    results -- are the same serial or distributed, on any number of workers.
    """
    return max(1, min(CHUNK_SIZE, max(10, math.ceil(n_sets / 8))))


def sweep(
    model: Model,
    vary: Mapping[str, tuple[float, float, int]],
    at: Sequence[tuple[float, float]],
    subsystem: str | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    warm: bool = True,
    distributed: bool = True,
    progress: bool = True,
    chunk_size: int | None = None,
    step_deg: float = 0.5,
    params: Parameters | None = None,
    scheduler_timeout: float = 10.0,
) -> SweepResult:
    """Evaluate every parameter set of the grid ``vary`` (see the module docstring).

    ``at``: configurations (the plane's two angles) [deg].  ``scheduler``:
    the address of an existing Dask scheduler (``tcp://HOST:PORT``); else a
    ``LocalCluster`` with ``workers`` processes (default: the cores), or
    serial when ``distributed`` is False or Dask is not installed.  The grid
    is walked in boustrophedon order (:func:`snake_order`) and cut into
    chunks of ``chunk_size`` consecutive sets (default
    :func:`chunk_size_for`); ``step_deg`` is the largest
    spacing of the traced lines' points [deg] (the distances are computed at
    the exact foot point on the curve, whatever the spacing).

    Parameters
    ----------
    model : Model
        The model.
    vary : mapping of str to (float, float, int)
        ``{name: (lo, hi, n)}``: each parameter's range [SI units] and number of values
        (:func:`parse_vary`).
    at : sequence of (float, float)
        Configurations whose distance to the lines is reported (the plane's two angles) [deg].
    subsystem : str, optional
        The subsystem (default: the first with singular lines).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    workers : int, optional
        Processes of the embedded ``LocalCluster`` (default: the cores).
    warm : bool, optional
        Start each set's lines from the set before (default True; False: every set cold).
    distributed : bool, optional
        Use Dask (default True; False: serial).
    progress : bool, optional
        A progress bar on stderr (default True).
    chunk_size : int, optional
        Consecutive parameter sets per task.
    step_deg : float, optional
        Largest spacing of the traced lines' points [deg].
    params : Parameters, optional
        The values of the parameters that are not varied (default: the
        model's defaults); a varied parameter takes the grid's values.
    scheduler_timeout : float, optional
        How long to wait for the scheduler at ``scheduler`` to answer [s].

    Returns
    -------
    SweepResult
        The rows, the lines and how the sweep ran.

    Raises
    ------
    ConfigurationError
        For a model whose configuration is not two angles, a malformed
        scheduler address (:func:`check_scheduler_address`), a worker count
        below 1, a scheduler that does not answer within ``scheduler_timeout``,
        or ``params`` of another model.
    ParameterError
        If a value is out of its range.
    """
    if len(model.configuration) != 2:
        raise ConfigurationError(
            "a sweep needs a model whose configuration is a plane of two angles"
        )
    if chunk_size is not None and chunk_size < 1:
        raise ConfigurationError(f"chunk_size must be >= 1, got {chunk_size}")
    if not 0 < step_deg <= 2:
        raise ConfigurationError(f"step_deg must be in (0, 2] deg, got {step_deg}")
    if workers is not None:
        workers = check_integer(workers, "number of workers", low=1)
    if scheduler is not None:
        check_scheduler_address(scheduler)
    timeout = check_scalar(scheduler_timeout, "scheduler_timeout", "s", low=0.0, low_open=True)
    base = model.Params() if params is None else params
    if not isinstance(base, model.Params):
        raise ConfigurationError(f"params must be parameters of model {model.name}")
    defaults = model.Params().to_dict()
    fixed = {k: v for k, v in base.to_dict().items() if k not in vary}
    sub_name = subsystem or next(
        n for n in model.subsystem_names if model.subsystem(n).n_joints == 1
    )
    names = tuple(vary)
    axes = [np.linspace(lo, hi, n) for lo, hi, n in vary.values()]
    shape = [len(ax) for ax in axes]
    order = snake_order(shape)
    flat = {t: i for i, t in enumerate(itertools.product(*(range(n) for n in shape)))}
    sets = [(flat[t], {nm: float(axes[k][t[k]]) for k, nm in enumerate(names)}) for t in order]
    size = chunk_size_for(len(sets)) if chunk_size is None else chunk_size
    chunks = [sets[k : k + size] for k in range(0, len(sets), size)]
    model_ref = model.reference
    res = SweepResult(names, units={n: model.Params.UNITS[n] for n in names})
    res.manifest = {
        "model": model.name, "origin": model.origin, "subsystem": sub_name,
        "parameters": fixed, "changed": {k: v for k, v in fixed.items() if v != defaults[k]},
        "vary": {k: list(v) for k, v in vary.items()}, "at_deg": [list(a) for a in at],
        "step_deg": step_deg, "warm": warm,
    }  # fmt: skip
    t0 = time.perf_counter()
    results: list[tuple[int, dict[str, Any], list[Line], bool]] = []
    client = None
    if distributed:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            if scheduler:
                raise ConfigurationError(
                    f"a sweep on the Dask scheduler {scheduler} needs dask.distributed: "
                    "pip install 'flexmodel[sweep]'"
                ) from None
            print("sweep: dask is not installed (pip install 'flexmodel[sweep]'): running serially",
                  file=sys.stderr)  # fmt: skip
        else:
            if scheduler:
                try:
                    client = Client(scheduler, timeout=timeout)
                except (OSError, TimeoutError) as exc:
                    raise ConfigurationError(
                        f"no Dask scheduler answered at {scheduler} within {timeout:g} s "
                        f"({type(exc).__name__})"
                    ) from None
                res.engine = f"dask {scheduler}"
            else:
                nw = workers or os.cpu_count() or 1
                cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                                       dashboard_address=None)  # fmt: skip
                client = Client(cluster)
                res.engine = f"dask LocalCluster({nw} workers)"
    bar = Progress(len(sets), "sweep", unit="set", enabled=progress)
    try:
        if client is not None:
            futures = [client.submit(_evaluate_chunk, model_ref, sub_name, ch, list(at), warm,
                                     step_deg, fixed, pure=False) for ch in chunks]  # fmt: skip
            from dask.distributed import as_completed

            for fut in as_completed(futures):
                part = fut.result()
                results += part
                bar.update(len(part))
        else:
            for ch in chunks:
                part = _evaluate_chunk(model_ref, sub_name, ch, list(at), warm, step_deg, fixed)
                results += part
                bar.update(len(part))
    finally:
        bar.close()
        if client is not None:
            cl = client.cluster
            client.close()
            if cl is not None and not scheduler:
                cl.close()
    results.sort(key=lambda r: r[0])
    for idx, payload, lines, was_warm in results:
        res.rows += payload["rows"]
        res.lines[idx] = lines
        res.warm_starts += int(was_warm)
        res.cold_starts += int(not was_warm)
    res.seconds = time.perf_counter() - t0
    res.manifest["engine"] = res.engine
    return res


def write_outputs(res: SweepResult, out: Path, plane_names: tuple[str, ...]) -> list[Path]:
    """``results.csv``, ``lines.npz`` and ``manifest.json`` in ``out`` (written atomically).

    The manifest records what was asked (:attr:`SweepResult.manifest`: the
    model, the subsystem, the fixed parameters and those changed from the
    defaults, the grid, the configurations, the spacing, the engine).

    The figure of the distances is :func:`flexmodel.face.figures.sweep_distance`
    (the face draws it; this layer imports no plotting library).
    """
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    tmp = out / ".results.csv.partial"
    cols = list(res.rows[0]) if res.rows else []
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[c for c in cols if c != "index"], extrasaction="ignore")
        w.writeheader()
        for r in res.rows:
            w.writerow(r)
    tmp.replace(out / "results.csv")
    paths.append(out / "results.csv")
    arrays = {}
    for idx, lines in res.lines.items():
        for k, ln in enumerate(lines):
            arrays[f"set{idx}_line{k}_mode{ln.mode}"] = np.stack([ln.a, ln.b])
    tmpz = out / ".lines.partial.npz"
    np.savez(tmpz, **arrays)  # type: ignore[arg-type]
    tmpz.replace(out / "lines.npz")
    paths.append(out / "lines.npz")
    tmpm = out / ".manifest.json.partial"
    tmpm.write_text(json.dumps(jsonable(res.manifest), indent=1) + "\n")
    tmpm.replace(out / "manifest.json")
    paths.append(out / "manifest.json")
    return paths
