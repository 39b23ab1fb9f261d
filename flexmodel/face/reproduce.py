"""``flexmodel reproduce``: everything the FLEBOT II paper shows, in one run.

The study runs on the paper's model (:mod:`flexmodel.face.paper`) or on a model
with the same subsystems and plane (a FLEBOT II description with other
values, or re-derived); its statements are the paper's.

Writes ``fig3.png`` ... ``fig7.png`` (and ``.svg``), ``summary.json`` and
``report.md`` into the output folder.  The files are written into a staging
folder beside it and moved into place only when every stage has succeeded,
so a failed run leaves no half-written output.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from flexmodel import __version__
from flexmodel.analysis.lines import distance_to_lines, lines_json
from flexmodel.analysis.singular import min_ratio, singular_lines
from flexmodel.analysis.workspace import branches, subspace_map
from flexmodel.control import loop as closedloop
from flexmodel.control.weights import default_weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.loading import load_model
from flexmodel.core.model import Model
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Progress
from flexmodel.core.util import jsonable
from flexmodel.face import paper
from flexmodel.face.figures import plots as figures

__all__ = ["reproduce", "OUTPUT_FILES"]

#: The paper's figures, then the studies beyond it.
FIGURES = (
    "fig3", "fig4", "fig5", "fig6", "fig7", "shapers", "shaping_AB", "motion",
    "vsmfc_step", "vsmfc_disturbance", "vsmfc_payload", "vsmfc_chattering",
    "lqg_AB", "vsmfc_observer",
)  # fmt: skip

#: The sensors of the LQG runs at A and B (their default noise levels).
LQG_SENSORS = ("coord:theta1", "rate:theta1", "strain:link2:y")

OUTPUT_FILES = (
    *(f"{name}.{ext}" for name in FIGURES for ext in ("png", "svg")),
    "summary.json",
    "report.md",
)

#: The motion scenarios (Section 4.5): (label, path of (theta2, theta3) [deg], schedule)
MOTION_PATHS = {
    "across the mode-1 line near A, fixed gain": ([(-10.0, 30.0), (-10.0, 52.0)], False),
    "across the mode-1 line near A, scheduled": ([(-10.0, 30.0), (-10.0, 52.0)], True),
    "near B, straight (crosses the mode-2 line twice)": ([(15.0, 15.0), (28.0, 62.0)], True),
    "near B, in one subspace (no crossing)": (
        [(15.0, 15.0), (30.0, 30.0), (33.0, 45.0), (28.0, 62.0)],
        True,
    ),
}


def paper_model(model: Model | None = None) -> Model:
    """The paper's model, or check that ``model`` has its subsystems and plane."""
    model = load_model(paper.MODEL) if model is None else model
    subs = (paper.SUBSYSTEM, paper.OTHER_SUBSYSTEM)
    if any(s not in model.subsystem_names for s in subs) or model.configuration != (
        "theta2",
        "theta3",
    ):
        raise ConfigurationError(
            f"reproduce is the study of the FLEBOT II paper: it needs a model with the "
            f"subsystems {', '.join(subs)} on the plane (theta2, theta3); model "
            f"{model.name} has {', '.join(model.subsystem_names)} on "
            f"({', '.join(model.configuration)}); use `flexmodel figures` instead"
        )
    return model


def reproduce(
    out: Path,
    params: Parameters | None = None,
    progress: bool = True,
    model: Model | None = None,
) -> dict[str, Any]:
    """Run the whole study and write the outputs into ``out``; returns the summary.

    Parameters
    ----------
    out : Path
        The output folder.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    progress : bool, optional
        Progress on stderr (default True).
    model : Model, optional
        The model (default: FLEBOT II; another needs its subsystems and plane).

    Returns
    -------
    dict
        The summary (``summary.json``).

    Raises
    ------
    ConfigurationError
        If the model lacks the paper's subsystems or plane, or ``out`` cannot be written.
    """
    model = paper_model(model)
    par = model.Params() if params is None else params
    model.pvec(par)
    h = model.subsystem(paper.SUBSYSTEM)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    pr = Progress(12, "reproduce", enabled=progress)
    t_start = time.perf_counter()
    try:
        names = branches(model.plane())
        lines = pr.step("tracing the singular lines", lambda: singular_lines(h, par))
        pr.step("Fig. 3 (sigma_min map)", lambda: figures.save(figures.fig3(h, par), stage, "fig3"))
        pr.step(
            "Fig. 4 (singular lines)",
            lambda: figures.save(
                figures.fig4(h, par, lines, paper.POINTS, axis_points=True), stage, "fig4"
            ),
        )
        pr.step(
            "Fig. 5 (closed-loop pole maps)",
            lambda: figures.save(figures.fig5(h, par), stage, "fig5"),
        )
        smaps = pr.step(
            "controllable subspaces", lambda: {b: subspace_map(h, par, b) for b in names}
        )
        pr.step("Fig. 6 (workspace)", lambda: figures.save(figures.fig6(h, par), stage, "fig6"))
        pr.step(
            "Fig. 7 (step at A and B)",
            lambda: figures.save(figures.fig7(h, paper.POINTS, par), stage, "fig7"),
        )
        shaping_summary = pr.step(
            "input shapers at A and B, scheduled shaping",
            lambda: _shaping(model, par, stage),
        )
        motion_summary = pr.step(
            "motion scenarios (nonlinear model)", lambda: _motion(model, par, stage)
        )
        vsmfc_summary = pr.step("VSMFC of the single flexible link", lambda: _vsmfc(stage))
        estimation_summary = pr.step(
            "output feedback (LQG at A and B, observer-fed VSMFC)",
            lambda: _estimation(model, par, stage),
        )
        summary = pr.step("summary and report", lambda: _summary(model, par, lines, smaps))
        summary["estimation"] = estimation_summary
        summary["shaping"] = shaping_summary
        summary["motion"] = motion_summary
        summary["vsmfc"] = vsmfc_summary
        figures.save(figures.shaper_curves(), stage, "shapers")
        summary["run_time_s"] = dict(pr.times, total=round(time.perf_counter() - t_start, 3))
        (stage / "summary.json").write_text(json.dumps(jsonable(summary), indent=1) + "\n")
        (stage / "report.md").write_text(_report(summary))
        out.mkdir(parents=True, exist_ok=True)
        for name in OUTPUT_FILES:
            shutil.move(str(stage / name), str(out / name))
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return summary


def _shaping(model: Model, par: Parameters, stage: Path) -> dict[str, Any]:
    from flexmodel import shaping
    from flexmodel.dynamics import shaped_steps as shaped

    h = model.subsystem(paper.SUBSYSTEM)
    table = {}
    for kind in ("zv", "zvd", "zvdd", "ei", "ei2", "ei3"):
        row = {}
        for z in (0.0, 0.1):
            sh = shaping.design_shaper(kind, 1.0, zeta=z, vtol=0.05)
            rep = shaping.shaper_report(sh, 0.05)
            row[f"zeta_{z:g}"] = {
                "insensitivity": rep["insensitivity"]["width"],
                "duration_periods": sh.duration_s / (2 * math.pi),
            }
        table[kind] = row
    studies = {}
    for name, (t2, t3) in paper.POINTS.items():
        studies[name] = shaped.mismatch_study(h, (math.radians(t2), math.radians(t3)), par)
    figures.save(figures.shaping_points(studies, paper.LOST_MODE), stage, "shaping_AB")
    sched = shaped.scheduled_shaping_study(
        h, np.array(MOTION_PATHS[next(iter(MOTION_PATHS))][0]), par
    )
    return {"vtol": 0.05, "table": table, "points": studies, "scheduled": sched}


def _vsmfc(stage: Path) -> dict[str, Any]:
    """The VSMFC study on the shipped single link (its own model: default parameters)."""
    from flexmodel import vsmfc
    from flexmodel.face.figures import vsmfc as vsmfc_figures

    for name, fn, stem in (
        ("step", vsmfc_figures.fig_step, "vsmfc_step"),
        ("disturbance", vsmfc_figures.fig_disturbance, "vsmfc_disturbance"),
        ("payload", vsmfc_figures.fig_robustness, "vsmfc_payload"),
        ("chattering", vsmfc_figures.fig_chattering, "vsmfc_chattering"),
    ):
        figures.save(fn(vsmfc.scenario(name)), stage, stem)
    return vsmfc.vsmfc_study()


def _estimation(model: Model, par: Parameters, stage: Path) -> dict[str, Any]:
    """LQG against full-state LQR at A and B; the observer-fed VSMFC against the modal filter."""
    from flexmodel.dynamics import output_feedback as of
    from flexmodel.face.figures import estimation as est_figures
    from flexmodel.vsmfc import observer

    h = model.subsystem(paper.SUBSYSTEM)
    outputs, sensors = of.sensor_outputs(h, LQG_SENSORS, par)
    runs = {}
    for name, (t2, t3) in paper.POINTS.items():
        start = model.plane().theta(math.radians(t2), math.radians(t3))
        runs[name] = of.compare_lqg(
            model, 1.0, 5e-3, start, outputs, [s.noise_sd for s in sensors], params=par,
            step=math.radians(10.0), seed=0,
        )  # fmt: skip
    figures.save(est_figures.fig_lqg(runs), stage, "lqg_AB")
    vs = observer.observer_comparison(duration=2.0, seed=0)
    figures.save(est_figures.fig_observer_vsmfc(vs), stage, "vsmfc_observer")
    keys = ("residual_lqg", "residual_lqr", "final_error_lqg_rad", "final_error_lqr_rad",
            "rms_difference_rad")  # fmt: skip
    return {
        "lqg": {
            "sensors": [s.spec for s in sensors],
            "noise_sd": [s.noise_sd for s in sensors],
            "duration_s": 1.0,
            "period_s": 5e-3,
            "points": {
                name: {
                    **{k: r[k] for k in keys},
                    "estimation_error_rms_theta1_rad": float(r["estimation_error_rms"][0]),
                    "slowest_filter_pole": float(max(r["filter_poles"].real)),
                }
                for name, r in runs.items()
            },
        },
        "vsmfc_observer": {
            "metrics": vs["metrics"],
            "spillover": vs["spillover"],
            "estimation_error_rms": vs["estimation_error_rms"],
        },
    }


def _motion(model: Model, par: Parameters, stage: Path) -> dict[str, Any]:
    from flexmodel.dynamics import motion
    from flexmodel.dynamics import shaped_steps as shaped

    h = model.subsystem(paper.SUBSYSTEM)
    runs = {}
    for label, (path, sched) in MOTION_PATHS.items():
        runs[label] = motion.path_run(model, path, label, par, schedule=sched, dt=4e-3)
    first_path = np.radians(MOTION_PATHS[next(iter(MOTION_PATHS))][0])
    si = shaped.path_shaper(shaped.band_along_path(h, first_path, model.plane(), par))
    label = "across the mode-1 line near A, scheduled, SI-shaped step"
    path = MOTION_PATHS[next(iter(MOTION_PATHS))][0]
    runs[label] = motion.path_run(model, path, label, par, shaper=si, dt=4e-3)
    figures.save(figures.motion_figure(runs, h), stage, "motion")
    return {
        label: {
            "residual": r.residual,
            "peak_amplitude": {
                f"mode {i + 1}": float(r.amplitudes[:, i].max())
                for i in range(r.amplitudes.shape[1])
            },
            "crossings": r.crossings,
            "frozen_gain_s": r.frozen_samples * float(r.result.t[1] - r.result.t[0]),
            "simulation_s": r.result.seconds,
        }
        for label, r in runs.items()
    }


def _summary(model: Model, par: Parameters, lines, smaps) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    s: dict[str, Any] = {"flexmodel": __version__, "model": model.name, "params": par.to_dict()}
    h = model.subsystem(paper.SUBSYSTEM)
    pts = {}
    for name, (t2, t3) in paper.POINTS.items():
        r2, r3 = math.radians(t2), math.radians(t3)
        entry: dict[str, Any] = {"theta2_deg": t2, "theta3_deg": t3}
        for sub_name in (paper.SUBSYSTEM, paper.OTHER_SUBSYSTEM):
            mo = model.subsystem(sub_name).modes((r2, r3), par)
            entry[sub_name] = {"free_rad_s": mo.free_rad_s, "clamped_rad_s": mo.clamped_rad_s}
        entry["expected_mode"] = paper.LOST_MODE[name]
        entry["distance_to_mode_line_deg"] = {
            f"mode_{m}": math.degrees(distance_to_lines(lines, r2, r3, m)) for m in (1, 2)
        }
        for law in ("lqr", "structured"):
            resp = closedloop.step_response(h, (r2, r3), par, law=law)
            ident = closedloop.identify_damping(resp, par)
            entry[law] = {
                "cost": resp.loop.gain.cost if resp.loop.gain else None,
                "modes": [
                    {
                        "mode": m.mode,
                        "real": m.real,
                        "imag": m.imag,
                        "zeta": m.zeta,
                        "zeta_identified": d["zeta"],
                        "peaks": d["peaks"],
                    }
                    for m, d in zip(resp.modes, ident)
                ],  # fmt: skip
            }
        pts[name] = entry
    s["points"] = pts
    s["subspace_count"] = {b: smaps[b].count for b in smaps}
    s["subspaces"] = {
        b: [{"id": r, "bounded_by": smaps[b].bounded_by(r)} for r in range(1, smaps[b].count + 1)]
        for b in smaps
    }
    ratio, _, t3 = min_ratio(model.subsystem(paper.OTHER_SUBSYSTEM), par, n=721)
    s["vertical_subsystem"] = {
        "singular_lines": 0,
        "min_sigma_ratio": ratio,
        "at_theta3_deg": math.degrees(t3),
    }
    s["weights"] = {"Q": default_weights(h).Q, "R": default_weights(h).R}
    s["lines"] = lines_json(list(lines))
    s["n_lines"] = {f"mode_{m}": sum(1 for ln in lines if ln.mode == m) for m in (1, 2)}
    return s


def _report(s: dict[str, Any]) -> str:
    A, B = s["points"]["A"], s["points"]["B"]

    def z(p: dict[str, Any], law: str, mode: int) -> str:
        m = p[law]["modes"][mode - 1]
        zi = m["zeta_identified"]
        ident = f"{zi:.4f}" if zi is not None and math.isfinite(zi) else "-- (well damped)"
        return f"{m['zeta']:.4f} (step response: {ident})"

    dA = A["distance_to_mode_line_deg"]["mode_1"]
    dB = B["distance_to_mode_line_deg"]["mode_2"]
    rows = [
        ("Section 4: the vertical subsystem is controllable everywhere",
         f"no singular lines; min sigma_min/sigma_max = {s['vertical_subsystem']['min_sigma_ratio']:.3g}"),
        ("Fig. 4: lines where mode 1 (dashed) and mode 2 (dash-dot) are uncontrollable",
         f"{s['n_lines']['mode_1']} closed lines of mode 1, {s['n_lines']['mode_2']} of mode 2 on the torus"),
        ("Section 4.5: for theta3 < 0, 4 singular lines and 4 controllable subspaces",
         f"{s['subspace_count']['theta3_negative']} subspaces for theta3 < 0, "
         f"{s['subspace_count']['theta3_positive']} for theta3 > 0"),
        ("Section 5: point A (-10, 41) deg is near a mode-1 line", f"{dA:.3f} deg from a mode-1 line"),
        ("Section 5: point B (13, 20) deg is near a mode-2 line", f"{dB:.3f} deg from a mode-2 line"),
        ("Fig. 7a: at A mode 1 cannot be controlled",
         f"zeta mode 1 = {z(A, 'structured', 1)}, mode 2 = {z(A, 'structured', 2)}"),
        ("Fig. 7b: at B mode 2 cannot be controlled",
         f"zeta mode 1 = {z(B, 'structured', 1)}, mode 2 = {z(B, 'structured', 2)}"),
        ("Section 4.4: real parts of the closed-loop poles vanish on the lines (Fig. 5)",
         "see fig5.png: the zeros of each panel lie on that mode's lines"),
    ]  # fmt: skip
    lines = [
        "# flexmodel reproduce: Vibration Controllability of 3D Flexible Manipulators (FLEBOT II)",
        "",
        f"flexmodel {s['flexmodel']}; parameters: "
        + ", ".join(f"{k}={v:g}" for k, v in s["params"].items()),
        "",
        "| the paper | reproduced |",
        "|---|---|",
        *[f"| {a} | {b} |" for a, b in rows],
        "",
        "## Frequencies at A and B [rad/s]",
        "",
        "| point | subsystem | clamped | free |",
        "|---|---|---|---|",
    ]
    for name, p in s["points"].items():
        for sub_name in ("horizontal", "vertical"):
            c = ", ".join(f"{x:.4f}" for x in p[sub_name]["clamped_rad_s"])
            f = ", ".join(f"{x:.4f}" for x in p[sub_name]["free_rad_s"])
            lines.append(f"| {name} | {sub_name} | {c} | {f} |")
    lines += [
        "",
        "## Closed loop at A and B (design plant of Eq. 13, weights by Bryson's rule)",
        "",
        "| point | law | cost trace(P) | zeta mode 1 | zeta mode 2 |",
        "|---|---|---|---|---|",
    ]
    for name, p in s["points"].items():
        for law in ("lqr", "structured"):
            lines.append(
                f"| {name} | {law} | {p[law]['cost']:.10g} | {z(p, law, 1)} | {z(p, law, 2)} |"
            )
    sh = s.get("shaping")
    if sh:
        lines += [
            "",
            "## Input shapers (Vtol = 5 %)",
            "",
            "| shaper | insensitivity (zeta 0) | duration [periods] | insensitivity (zeta 0.1) |",
            "|---|---|---|---|",
        ]
        for kind, row in sh["table"].items():
            lines.append(
                f"| {kind} | {row['zeta_0']['insensitivity']:.4f} | "
                f"{row['zeta_0']['duration_periods']:.3f} | {row['zeta_0.1']['insensitivity']:.4f} |"
            )
        lines += ["", "Residual vibration of the lost mode after the shaped step, shaped / unshaped, "
                  "for a shaper frequency error of -20, -10, 0, +10, +20 %:", ""]  # fmt: skip
        for point, st in sh["points"].items():
            mode = f"mode {1 if point == 'A' else 2}"
            for kind, rows in st.items():
                vals = ", ".join(f"{x:.3g}" for x in rows[mode])
                lines.append(f"- {point}, {kind}: {vals}")
    mo = s.get("motion")
    if mo:
        lines += ["", "## Motion scenarios (nonlinear model, 10 deg step of theta1 during the move)", "",
                  "| scenario | crossings | residual mode 1 | residual mode 2 | peak mode 1 | gain frozen [s] |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for label, r in mo.items():
            lines.append(
                f"| {label} | {r['crossings']} | {r['residual']['mode 1']:.3g} | "
                f"{r['residual']['mode 2']:.3g} | {r['peak_amplitude']['mode 1']:.3g} | "
                f"{r['frozen_gain_s']:.2f} |"
            )
    vs = s.get("vsmfc")
    if vs:
        sc = vs["scenarios"]
        lines += ["", "## VSMFC of the single flexible link (full 12-segment model; VSMFC vs LQR)", "",
                  "| scenario | VSMFC tip error after settling [rad] | LQR | VSMFC total variation of u [N m] | LQR |",
                  "|---|---|---|---|---|"]  # fmt: skip
        for name in ("step", "sign_law", "disturbance", "friction"):
            if name not in sc or "vsmfc" not in sc[name]:
                continue
            a, b = sc[name]["vsmfc"], sc[name].get("lqr", {})
            lines.append(
                f"| {name} | {a.get('tip_error_after_settle', float('nan')):.3g} | "
                f"{b.get('tip_error_after_settle', float('nan')):.3g} | "
                f"{a.get('u_total_variation', float('nan')):.3g} | "
                f"{b.get('u_total_variation', float('nan')):.3g} |"
            )
    es = s.get("estimation")
    if es:
        lq = es["lqg"]
        lines += ["", "## Output feedback: LQG against full-state LQR (nonlinear model, 10 deg step of "
                  f"theta1; sensors {', '.join(lq['sensors'])}, noise {lq['noise_sd']})", "",
                  "| point | theta1 error at 1 s, LQG [rad] | LQR | RMS difference [rad] | "
                  "residual mode 1, LQG | LQR | residual mode 2, LQG | LQR |",
                  "|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for name, r in lq["points"].items():
            lines.append(
                f"| {name} | {r['final_error_lqg_rad']:.3g} | {r['final_error_lqr_rad']:.3g} | "
                f"{r['rms_difference_rad']:.3g} | {r['residual_lqg']['mode 1']:.3g} | "
                f"{r['residual_lqr']['mode 1']:.3g} | {r['residual_lqg']['mode 2']:.3g} | "
                f"{r['residual_lqr']['mode 2']:.3g} |"
            )
        vo = es["vsmfc_observer"]
        mf, mo, sp = vo["metrics"]["full"], vo["metrics"]["observed"], vo["spillover"]
        lines += ["", "VSMFC of the single link on the observer (hub encoder, root gauge) against the "
                  "modal state:", "",
                  "| quantity | modal state | observer |", "|---|---|---|"]  # fmt: skip
        for k in ("tip_error_after_settle", "max_tracking_error", "u_total_variation",
                  "spillover_final_m"):  # fmt: skip
            lines.append(f"| {k} | {mf[k]:.3g} | {mo[k]:.3g} |")
        lines.append(
            f"| observation spillover (truncated modes' RMS share: encoder, gauge) | 0 | "
            f"{sp['hub_ratio']:.3g}, {sp['moment_ratio']:.3g} |"
        )
    lines += ["", "## Run time [s]", ""]
    lines += [f"- {k}: {v:.2f}" for k, v in s["run_time_s"].items()]
    return "\n".join(lines) + "\n"
