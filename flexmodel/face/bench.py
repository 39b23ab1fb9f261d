"""``flexmodel bench``: the batched paths against the naive per-point loop.

A benchmark, not a test: it prints rates and ratios; the test suite checks
correctness only.  Every library figure is the median of ``repeats`` runs on
the full grid; the naive reference (a Python loop per configuration) runs on
an evenly strided subset of the *same* grid, whose size is reported, and its
rate is configurations per second on that subset.  The maximum difference
between the two results is taken on the subset.
"""

from __future__ import annotations

import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flexmodel.analysis import maps
from flexmodel.analysis.singular import clear_cache, singular_lines
from flexmodel.control import pole_maps
from flexmodel.control.assignment import closed_loop_modes
from flexmodel.control.plant import design_plant
from flexmodel.control.weights import default_weights
from flexmodel.core.loading import load_model
from flexmodel.core.model import Model
from flexmodel.core.params import Parameters
from flexmodel.core.util import jsonable
from flexmodel.face import paper

__all__ = ["run"]


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _grid(step_deg: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.radians(np.arange(step_deg / 2, 180, step_deg))
    return np.meshgrid(t, t, indexing="xy")


def _naive_sigma(
    model: Model, name: str, t2: np.ndarray, t3: np.ndarray, p: np.ndarray
) -> np.ndarray:
    ss = model.subsystem(name).state_space
    plane = model.plane()
    out = []
    for a, b in zip(t2, t3):
        A, B = (np.array(x) for x in ss(plane.theta(a, b), p))
        # the controllability matrix [B, AB, A^2 B, ...] (what control.ctrb forms)
        cols = [B]
        for _ in range(A.shape[0] - 1):
            cols.append(A @ cols[-1])
        G = np.hstack(cols)
        out.append(np.linalg.svd(G, compute_uv=False))
    return np.array(out)


def _naive_poles(model: Model, t2: np.ndarray, t3: np.ndarray, par: Parameters) -> np.ndarray:
    import scipy.linalg

    h = model.subsystem(paper.SUBSYSTEM)
    w = default_weights(h)
    out = []
    for a, b in zip(t2, t3):
        A, B = design_plant(h, (a, b), par)
        P = scipy.linalg.solve_continuous_are(A, B, w.Q, w.R)
        K = np.linalg.solve(w.R, B.T @ P)
        _, modes = closed_loop_modes(h, (a, b), A - B @ K, par)
        out.append([m.real for m in modes])
    return np.array(out)


def _benchmarks_dir() -> Path | None:
    """The repository's ``benchmarks/`` folder when flexmodel runs from a checkout, else None."""
    root = Path(__file__).resolve().parents[2]
    folder = root / "benchmarks"
    if (root / "pyproject.toml").is_file() and (folder / "flebot2_sigma.py").is_file():
        return folder
    return None


def hand_sigma_bench(
    T2: np.ndarray, T3: np.ndarray, p: np.ndarray, ours: np.ndarray, repeats: int
) -> tuple[dict[str, Any] | None, str | None]:
    """The hand-written C sigma of FLEBOT II (``benchmarks/flebot2_sigma.c``) on the grid.

    Parameters
    ----------
    T2, T3 : numpy.ndarray
        The grid's theta2, theta3 [rad].
    p : numpy.ndarray
        The parameter vector.
    ours : numpy.ndarray
        flexmodel's sigma map on the grid (..., 4).
    repeats : int
        Runs of which the median time is taken.

    Returns
    -------
    result : dict or None
        Its rate [configurations/s] and largest difference from ``ours``
        (relative to sigma_max); None if it is not run.
    reason : str or None
        Why it is not run (no ``benchmarks/`` folder: flexmodel is installed,
        not run from the repository; or the kernel could not be compiled).
    """
    folder = _benchmarks_dir()
    if folder is None:
        return None, (
            "benchmarks/flebot2_sigma.c not found: flexmodel is not run from a checkout "
            "of its repository"
        )
    spec = importlib.util.spec_from_file_location(
        "flexmodel_benchmarks_flebot2_sigma", folder / "flebot2_sigma.py"
    )
    if spec is None or spec.loader is None:
        return None, f"cannot load {folder / 'flebot2_sigma.py'}"
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fn = module.hand_sigma_function()
    if fn is None:
        return None, "the hand-written kernel could not be compiled"
    a, b = T2.ravel(), T3.ravel()

    def call() -> np.ndarray:
        out: np.ndarray = fn(a, b, p)
        return out

    call()
    t, out = _median_time(call, repeats)
    flat = ours.reshape(-1, 4)
    return {
        "configs_per_s": a.size / t,
        "max_diff_rel_sigma_max": float(np.max(np.abs(out - flat) / flat[:, :1])),
    }, None


def simulation_bench(model: Model, duration: float = 10.0, dt: float = 1e-3) -> dict[str, Any]:
    """A run of the full nonlinear model: flexmodel.dynamics.nonlinear against a solve_ivp loop.

    All joints on their velocity servos following a minimum-jerk move of
    (theta1, theta2, theta3) by (30, 20, -40) deg in 3 s, output every ``dt``;
    both integrate the same generated dynamics (CVODES Adams in flexmodel;
    ``scipy.integrate.solve_ivp`` DOP853 calling the CasADi right-hand side
    from Python), with rtol 1e-10; the largest difference of the joint angles
    is reported.
    """
    import math

    import casadi as ca
    import scipy.integrate

    from flexmodel.dynamics.nonlinear import MinimumJerk, simulate_nonlinear

    start = (0.0, math.radians(-10), math.radians(41))
    end = (math.radians(30), math.radians(10), math.radians(1))
    mv = MinimumJerk(start, end, 0.0, 3.0)
    init = dict(zip(model.joints, start))
    simulate_nonlinear(model, 0.1, dt, initial=init, move=mv)  # warm: build the Functions
    t0 = time.perf_counter()
    res = simulate_nonlinear(model, duration, dt, initial=init, move=mv, rtol=1e-10, atol=1e-12)
    t_fm = time.perf_counter() - t0
    # the same ODE for scipy: x = [q, qd, u], the time as an input
    from flexmodel.dynamics.nonlinear import servo_ode

    f, x0 = servo_ode(model, mv, init)
    t_eval = dt * np.arange(int(round(duration / dt)) + 1)
    t0 = time.perf_counter()
    sol = scipy.integrate.solve_ivp(
        lambda t, x: np.array(f(t, x)).ravel(), (0.0, duration), x0, method="DOP853",
        t_eval=t_eval, rtol=1e-10, atol=1e-12,
    )  # fmt: skip
    t_sp = time.perf_counter() - t0
    nj = len(model.joints)
    diff = float(np.max(np.abs(sol.y[:nj].T - res.q[:, :nj])))
    del ca
    return {
        "simulated_s": duration, "output_dt_s": dt, "flexmodel_s": t_fm, "solve_ivp_s": t_sp,
        "ratio": t_sp / t_fm, "max_joint_diff_rad": diff, "target_s": 2.0,
    }  # fmt: skip


def explore_bench(model: Model, repeats: int = 5) -> dict[str, Any]:
    """The explorer's own update paths (``flexmodel.face.explore``), timed as a slider moves.

    A configuration slider set (its callback: numbers, marker, arm, shapes, step) and the
    numbers alone; a parameter slider set (lines re-traced warm from the previous ones,
    the map redrawn, then the configuration's update) and the lines and map alone.
    Medians of ``repeats`` changes [s]; ``None`` without the explore extra.
    """
    try:
        from flexmodel.face.explore.panel_app import Explorer
        from flexmodel.face.explore.state import ExploreState
    except Exception as exc:  # noqa: BLE001 - the explore extra (Panel) is absent
        return {"skipped": f"no explore extra ({exc})"}
    st = ExploreState(model, paper.SUBSYSTEM, {"theta2": -10.0, "theta3": 41.0})
    ex = Explorer(st)
    a, b = ex.w_angles["theta2"], ex.w_params["GJ2"]
    t_slider, t_numbers, t_param, t_lines, warm = [], [], [], [], 0
    for i in range(repeats):
        t0 = time.perf_counter()
        a.value = -10.0 + 0.5 * (i + 1)  # the slider's callback: the whole configuration update
        t_slider.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ex.update_numbers()
        t_numbers.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        b.value = 32.17 * (1.0 + 0.01 * (i + 1))  # the callback: lines, map, configuration
        t_param.append(time.perf_counter() - t0)
        warm += int(ex.warm)
        b.value = 32.17 * (1.0 + 0.01 * (i + 1.5))
        t0 = time.perf_counter()
        ex.update_lines()
        t_lines.append(time.perf_counter() - t0)
    med = lambda x: float(np.median(x))  # noqa: E731
    return {
        "configuration_change_s": med(t_slider), "numbers_s": med(t_numbers),
        "target_configuration_s": 0.1, "parameter_change_s": med(t_param),
        "lines_and_map_s": med(t_lines), "target_parameter_s": 0.3,
        "warm_starts": warm, "changes": repeats, "law": ex.state.law,
    }  # fmt: skip


def _subprocess_time(code: str, env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def run(repeats: int = 5, quick: bool = False) -> dict[str, Any]:
    """Run every benchmark on the paper's model; returns the results (``--json``).

    Parameters
    ----------
    repeats : int, optional
        Repeats of each measurement (the median is reported).
    quick : bool, optional
        A smaller grid.

    Returns
    -------
    dict
        Rates [configurations/s], ratios and largest differences.
    """
    model = load_model(paper.MODEL)
    par = model.Params()
    p = par.vector()
    h = model.subsystem(paper.SUBSYSTEM)
    from flexmodel.numerics.build import compiler_available

    res: dict[str, Any] = {
        "model": model.name,
        "cores": os.cpu_count(),
        "repeats": repeats,
        "compiled": compiler_available() is not None,
    }
    step_sigma = 1.0 if quick else 0.25
    T2, T3 = _grid(step_sigma)
    for name, target in (("horizontal", 250), ("vertical", 100)):
        sub = model.subsystem(name)
        maps.sigma(sub, T2[:2, :2], T3[:2, :2])  # warm: compile or load the library

        def lib_run(sb: Any = sub) -> np.ndarray:
            return maps.sigma(sb, T2, T3)

        t_lib, lib = _median_time(lib_run, repeats)
        flat = lib.reshape(-1, lib.shape[-1])
        idx = np.arange(0, T2.size, max(1, T2.size // (300 if quick else 3000)))
        _naive_sigma(model, name, T2.ravel()[:2], T3.ravel()[:2], p)  # warm: build the Functions

        def naive_run(n: str = name, i: np.ndarray = idx) -> np.ndarray:
            return _naive_sigma(model, n, T2.ravel()[i], T3.ravel()[i], p)

        t_naive, naive = _median_time(naive_run, max(1, repeats // 2))
        rate_lib, rate_naive = T2.size / t_lib, len(idx) / t_naive
        diff = float(np.max(np.abs(flat[idx] - naive[:, : flat.shape[1]]) / naive[:, :1]))
        res[f"sigma_{name}"] = {
            "grid_deg": step_sigma, "configurations": T2.size, "naive_subset": len(idx),
            "library_configs_per_s": rate_lib, "naive_configs_per_s": rate_naive,
            "ratio": rate_lib / rate_naive, "target_ratio": target,
            "max_diff_rel_sigma_max": diff,
        }  # fmt: skip
    res["sigma_horizontal"]["target_configs_per_s"] = 3e7
    hw, why = hand_sigma_bench(T2, T3, p, maps.sigma(h, T2, T3), repeats)
    res["sigma_horizontal"]["hand_written_c"] = hw
    res["sigma_horizontal"]["hand_written_c_skipped"] = why
    P2, P3 = _grid(1.0 if not quick else 4.0)
    pole_maps.closed_loop_modes_grid(h, P2[:2, :2], P3[:2, :2])
    t_lib, lib = _median_time(lambda: pole_maps.closed_loop_real_parts(h, P2, P3), repeats)
    flat = lib.reshape(-1, lib.shape[-1])
    idx = np.arange(0, P2.size, max(1, P2.size // (50 if quick else 400)))
    _naive_poles(model, P2.ravel()[:2], P3.ravel()[:2], par)  # warm
    t_naive, naive = _median_time(
        lambda: _naive_poles(model, P2.ravel()[idx], P3.ravel()[idx], par), 1
    )
    rate_lib, rate_naive = P2.size / t_lib, len(idx) / t_naive
    ok = np.isfinite(flat[idx]).all(axis=1)
    # the numpy path (batched LAPACK eig; what runs without a C compiler), once
    compiled_poles = pole_maps.pole_kernel_available(h)
    t_np, g_np = _median_time(
        lambda: pole_maps.closed_loop_modes_grid(h, P2, P3, compiled=False), 1
    )
    g_lib = pole_maps.closed_loop_modes_grid(h, P2, P3)
    g_np = {k: v.reshape(-1, v.shape[-1]) for k, v in g_np.items() if k != "stabilizable"}
    g_lib = {k: v.reshape(-1, v.shape[-1]) for k, v in g_lib.items() if k != "stabilizable"}
    fin = np.isfinite(g_np["real"])
    z_lib, z_np = g_lib["real"] + 1j * g_lib["imag"], g_np["real"] + 1j * g_np["imag"]
    res["poles_lqr"] = {
        "grid_deg": 1.0 if not quick else 4.0, "configurations": P2.size, "naive_subset": len(idx),
        "library_configs_per_s": rate_lib, "naive_configs_per_s": rate_naive,
        "ratio": rate_lib / rate_naive, "target_ratio": 40, "target_configs_per_s": 1e5,
        "max_diff_rel": float(np.max(np.abs(flat[idx][ok] - naive[ok]) / np.abs(naive[ok]))),
        "compiled_kernel": compiled_poles,
        "numpy_path_configs_per_s": P2.size / t_np,
        "numpy_path_max_diff_rel": float(
            np.max(np.abs(g_np["real"][idx][ok] - naive[ok]) / np.abs(naive[ok]))
        ),
        "vs_numpy_path_same_nan": bool(np.array_equal(fin, np.isfinite(g_lib["real"]))),
        "vs_numpy_path_max_diff_rel_pole": float(
            np.max(np.abs(z_lib[fin] - z_np[fin]) / np.abs(z_np[fin]))
        ),
        "vs_numpy_path_max_diff_rel_real": float(
            np.max(np.abs(g_lib["real"][fin] - g_np["real"][fin]) / np.abs(g_np["real"][fin]))
        ),
    }  # fmt: skip
    clear_cache()

    def lines_run() -> list:  # type: ignore[type-arg]
        clear_cache()
        return singular_lines(h, par)

    t_lines, lines = _median_time(
        lines_run,
        max(1, repeats // 2),
    )
    res["singular_lines"] = {
        "seconds": t_lines,
        "target_seconds": 0.5,
        "points": int(sum(len(ln.a) for ln in lines)),
    }
    res["simulation"] = simulation_bench(model, duration=2.0 if quick else 10.0)
    res["explore"] = explore_bench(model, 3 if quick else repeats)
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        env["FLEXMODEL_CACHE"] = tmp
        code = (
            "import numpy as np, flexmodel, flexmodel.analysis.maps as m; "
            f"h = flexmodel.load_model({paper.MODEL!r}).subsystem({paper.SUBSYSTEM!r}); "
            "m.sigma(h, np.zeros(4), np.ones(4))"
        )
        res["first_call_with_compilation_s"] = _subprocess_time(code, env)
        res["import_flexmodel_s"] = _subprocess_time("import flexmodel", env) - _subprocess_time(
            "pass", env
        )
    res["targets_met"] = {
        "sigma_horizontal_rate": res["sigma_horizontal"]["library_configs_per_s"] >= 3e7,
        "poles_rate": res["poles_lqr"]["library_configs_per_s"] >= 1e5,
        "sigma_horizontal_ratio": res["sigma_horizontal"]["ratio"] >= 250,
        "sigma_vertical_ratio": res["sigma_vertical"]["ratio"] >= 100,
        "poles_ratio": res["poles_lqr"]["ratio"] >= 40,
        "singular_lines": t_lines < 0.5,
        "first_call": res["first_call_with_compilation_s"] < 5,
        "import": res["import_flexmodel_s"] < 1,
        "simulation_10s_under_2s": res["simulation"]["flexmodel_s"] < 2.0
        if res["simulation"]["simulated_s"] == 10.0
        else None,
        "explore_numbers": res["explore"]["numbers_s"] < 0.1
        if "numbers_s" in res["explore"]
        else None,
        "explore_lines_and_map": res["explore"]["lines_and_map_s"] < 0.3
        if "lines_and_map_s" in res["explore"]
        else None,
    }
    return res


def report(res: dict[str, Any]) -> str:
    """Human-readable table of :func:`run`'s results."""
    lines = [
        f"cores: {res['cores']}, compiled C: {res['compiled']}, median of {res['repeats']} repeats"
    ]
    for key in ("sigma_horizontal", "sigma_vertical", "poles_lqr"):
        r = res[key]
        lines.append(
            f"{key:17s} {r['configurations']:>7d} configs: library {r['library_configs_per_s']:.3g}/s, "
            f"naive {r['naive_configs_per_s']:.3g}/s (subset of {r['naive_subset']}), "
            f"ratio {r['ratio']:.0f}x (target {r['target_ratio']}x)"
        )
    r = res["poles_lqr"]
    lines.append(
        f"poles_lqr: max difference to naive {r['max_diff_rel']:.1e} (numpy path "
        f"{r['numpy_path_max_diff_rel']:.1e}); numpy path (no compiler) "
        f"{r['numpy_path_configs_per_s']:.3g}/s; compiled vs numpy path: max difference "
        f"{r['vs_numpy_path_max_diff_rel_pole']:.1e} of |pole|, "
        f"{r['vs_numpy_path_max_diff_rel_real']:.1e} of the real part, same NaN: "
        f"{r['vs_numpy_path_same_nan']}"
    )
    lines.append(
        f"sigma_horizontal max difference to naive {res['sigma_horizontal']['max_diff_rel_sigma_max']:.1e} "
        f"of sigma_max; sigma_vertical {res['sigma_vertical']['max_diff_rel_sigma_max']:.1e}"
    )
    hw = res["sigma_horizontal"].get("hand_written_c")
    if hw:
        lines.append(
            f"hand-written C sigma (horizontal): {hw['configs_per_s']:.3g}/s, "
            f"max difference {hw['max_diff_rel_sigma_max']:.1e} of sigma_max"
        )
    else:
        why = res["sigma_horizontal"].get("hand_written_c_skipped")
        lines.append(f"hand-written C sigma (horizontal): skipped ({why})")
    s = res["singular_lines"]
    lines.append(
        f"singular lines    {s['seconds']:.2f} s for {s['points']} points (target {s['target_seconds']} s)"
    )
    lines.append(
        f"first call incl. compilation {res['first_call_with_compilation_s']:.2f} s; import {res['import_flexmodel_s']:.2f} s"
    )
    sm = res["simulation"]
    lines.append(
        f"simulation        {sm['simulated_s']:g} s of FLEBOT II at {1e3 * sm['output_dt_s']:g} ms: "
        f"flexmodel {sm['flexmodel_s']:.2f} s, solve_ivp {sm['solve_ivp_s']:.2f} s "
        f"(ratio {sm['ratio']:.1f}x; max joint difference {sm['max_joint_diff_rad']:.1e} rad)"
    )
    ex = res.get("explore", {})
    if "numbers_s" in ex:
        lines.append(
            f"explore           configuration slider {1e3 * ex['configuration_change_s']:.0f} ms "
            f"(numbers {1e3 * ex['numbers_s']:.0f} ms, target 100 ms); parameter slider "
            f"{1e3 * ex['parameter_change_s']:.0f} ms (lines re-traced and map "
            f"{1e3 * ex['lines_and_map_s']:.0f} ms, target 300 ms; {ex['warm_starts']} of "
            f"{ex['changes']} warm)"
        )
    elif ex:
        lines.append(f"explore           skipped: {ex['skipped']}")
    lines.append("targets met: " + ", ".join(f"{k}={v}" for k, v in res["targets_met"].items()))
    return "\n".join(lines)


def main_json(res: dict[str, Any]) -> str:
    return json.dumps(jsonable(res), indent=1)
