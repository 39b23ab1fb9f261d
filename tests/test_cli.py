"""The command-line interface."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import MODEL, ROOT

from flexmodel.face.cli import main

H = MODEL.subsystem("horizontal")


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_modes_json(capsys):
    code, out, _ = run(
        capsys, "modes", "--subsystem", "horizontal", "--theta2", "-10", "--theta3", "41", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert data["model"] == "flebot2" and data["subsystem"] == "horizontal"
    assert data["theta2_deg"] == -10 and data["theta3_deg"] == 41
    assert data["params"] == MODEL.Params().to_dict()
    modes = H.modes((np.radians(-10), np.radians(41)))
    np.testing.assert_allclose(data["free_rad_s"], modes.free_rad_s, rtol=1e-15)
    np.testing.assert_allclose(data["clamped_rad_s"], modes.clamped_rad_s, rtol=1e-15)
    assert data["free_rad_s"] == sorted(data["free_rad_s"])


def test_modes_set_overrides(capsys):
    code, out, _ = run(
        capsys, "modes", "--subsystem", "vertical", "--theta2", "13", "--theta3", "20",
        "--set", "EI2=30", "--set", "m3=0.5", "--json",
    )  # fmt: skip
    assert code == 0
    data = json.loads(out)
    par = MODEL.Params(EI2=30, m3=0.5)
    assert data["params"]["EI2"] == 30 and data["params"]["m3"] == 0.5
    modes = MODEL.subsystem("vertical").modes((np.radians(13), np.radians(20)), par)
    np.testing.assert_allclose(data["clamped_rad_s"], modes.clamped_rad_s, rtol=1e-15)


def test_modes_table(capsys):
    code, out, _ = run(capsys, "modes", "--theta2", "13", "--theta3", "20", "--set", "GJ2=20")
    assert code == 0
    assert "clamped [rad/s]" in out and "GJ2=20" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "EI4=1"], "unknown parameter 'EI4'"),
        (["--set", "m2=0"], "m2 must be > 0 [kg]"),
        (["--set", "m2=nan"], "m2 must be finite"),
        (["--set", "EI2"], "NAME=VALUE"),
        (["--theta2", "nan"], "--theta2 must be finite [deg]"),
        (["--theta3", "inf"], "--theta3 must be finite [deg]"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, args, message):
    base = {"--theta2": "10", "--theta3": "20"}
    argv = ["modes"]
    for k, v in base.items():
        if k not in args:
            argv += [k, v]
    code, out, err = run(capsys, *argv, *args)
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1


def test_argparse_errors_are_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "flexmodel", "modes", "--subsystem", "lateral", "--theta2", "1", "--theta3", "1"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "invalid choice" in r.stderr


def test_modes_reports_sigma_and_coupling(capsys):
    code, out, _ = run(capsys, "modes", "--theta2", "-10", "--theta3", "41", "--json")
    data = json.loads(out)
    assert len(data["sigma"]) == 4 and data["sigma"] == sorted(data["sigma"], reverse=True)
    assert len(data["coupling"]) == 2 and data["coupling"][0] < data["coupling"][1]
    code, out, _ = run(capsys, "modes", "--theta2", "0", "--theta3", "0", "--json")
    data = json.loads(out)
    assert data["sigma_ratio"] is None  # 0/0 where the arm is on the vertical axis


def test_singular_json(capsys):
    from flexmodel.analysis.singular import singular_points

    code, out, _ = run(capsys, "singular", "--theta2", "-10", "--theta2", "13.5", "--json")
    assert code == 0
    pts = json.loads(out)["points"]
    assert {p["theta2_deg"] for p in pts} == {-10.0, 13.5}
    ref = singular_points(H, np.radians(13.5))
    got = [p for p in pts if p["theta2_deg"] == 13.5]
    assert [(p["mode"], p["theta3_deg"]) for p in got] == [
        (r.mode, np.degrees(r.angle("theta3"))) for r in ref
    ]
    assert all(-180 < p["theta3_deg"] <= 180 for p in pts)


def test_singular_with_set_and_vertical(capsys):
    code, out, _ = run(capsys, "singular", "--theta2", "20", "--set", "GJ2=25", "--json")
    assert code == 0 and len(json.loads(out)["points"]) > 0
    # the vertical subsystem depends on theta3 only: its singular set is points of theta3
    # (none: two inputs), and a joint option, which it would ignore, is refused
    code, out, _ = run(capsys, "singular", "--subsystem", "vertical", "--json")
    assert code == 0 and json.loads(out) == {"points": []}
    code, _, err = run(capsys, "singular", "--subsystem", "vertical", "--theta2", "20", "--json")
    assert code == 2 and "--theta2 is not a cut of this plane" in err


def test_lines_json(capsys):
    code, out, _ = run(capsys, "lines", "--json")
    assert code == 0
    lines = json.loads(out)["lines"]
    assert {ln["mode"] for ln in lines} == {1, 2}
    for ln in lines:
        a, b = np.array(ln["theta2_deg"]), np.array(ln["theta3_deg"])
        assert len(a) == len(b) > 1
        assert np.all(np.abs(a) <= 180) and np.all(np.abs(b) <= 180)
        assert np.hypot(np.diff(a), np.diff(b)).max() <= 0.25
    code, out, _ = run(capsys, "lines", "--subsystem", "vertical", "--json")
    vertical = json.loads(out)
    assert vertical["lines"] == [] and "no singular lines" in vertical["note"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["singular", "--theta2", "nan"], "--theta2 must be finite [deg]"),
        (["singular", "--theta2", "10", "--set", "foo=1"], "unknown parameter 'foo'"),
        (["lines", "--set", "EI3=-2"], "EI3 must be > 0 [N m^2]"),
        (["figures", "--fig", "3", "--out", "{file}/sub"], "cannot be created"),
        (["figures", "--fig", "3", "--out", "{file}"], "is not a folder"),
    ],
)
def test_bad_input_of_controllability_commands(capsys, tmp_path, argv, message):
    (tmp_path / "afile").write_text("x")
    argv = [a.replace("{file}", str(tmp_path / "afile")) for a in argv]
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and err.count("\n") == 1


def test_unknown_subsystem_is_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "flexmodel", "singular", "--subsystem", "lateral", "--theta2", "1"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1


def test_figures_written(tmp_path, capsys):
    code, out, _ = run(capsys, "figures", "--fig", "4", "--out", str(tmp_path / "figs"))
    assert code == 0
    for ext in ("png", "svg"):
        path = tmp_path / "figs" / f"fig4.{ext}"
        assert path.stat().st_size > 10_000


@pytest.mark.parametrize("law", ["lqr", "structured"])
def test_poles_json_recomputes_from_the_reported_gain(capsys, law):
    from flexmodel.control.plant import design_plant

    code, out, _ = run(capsys, "poles", "--theta2", "30", "--theta3", "-60", "--law", law, "--json")
    assert code == 0
    d = json.loads(out)
    assert d["stabilizable"] is True and d["law"] == law and d["model"] == "flebot2"
    assert d["state_order"] == ["theta1", "w2", "w3", "dtheta1", "dw2", "dw3", "u1"]
    A, B = design_plant(H, (np.radians(30), np.radians(-60)))
    K = np.array(d["K"])
    poles = np.array([complex(a, b) for a, b in d["poles"]])
    ref = np.linalg.eigvals(A - B @ K)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref), rtol=1e-9)
    assert all(p.real < 0 for p in poles)
    assert [m["mode"] for m in d["modes"]] == [1, 2]
    assert np.array(d["Q"]).shape == (7, 7) and np.array(d["R"]).shape == (1, 1)
    if law == "structured":
        assert K[0, -1] == 0 and {"Fpt", "Fit", "Fpe", "Fie"} <= set(d)


def test_poles_on_a_line_reports_the_uncontrollable_pair(capsys):
    from flexmodel.analysis.singular import singular_points

    pt = [p for p in singular_points(H, np.radians(-10)) if p.mode == 1][0]
    code, out, _ = run(
        capsys,
        "poles",
        "--theta2",
        "-10",
        "--theta3",
        repr(float(np.degrees(pt.angle("theta3")))),
        "--json",
    )
    d = json.loads(out)
    assert code == 0 and d["stabilizable"] is False
    assert d["K"] is None and d["poles"] is None and d["cost"] is None
    m1 = d["modes"][0]
    assert abs(m1["real"]) <= 1e-5 * m1["imag"] and m1["imag"] == pytest.approx(pt.omega, rel=1e-6)
    assert d["modes"][1]["real"] is None


def test_step_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "a.png"
    code, out, _ = run(capsys, "step", "--point", "A", "--json", "--plot", str(plot))
    assert code == 0 and plot.stat().st_size > 10_000
    d = json.loads(out)
    assert d["theta2_deg"] == -10 and d["theta3_deg"] == 41 and d["law"] == "structured"
    assert d["model"] == "flebot2"
    assert d["theta1_response_deg"][-1] == pytest.approx(10, abs=0.2)
    assert d["identified"][0]["zeta"] < 0.02 < d["modes"][1]["zeta"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["step", "--point", "A", "--theta2", "3"], "not both"),
        (["step", "--theta2", "3"], "needs --theta3 [deg]"),
        (["step"], "give --point A|B or the joint angles --theta2, --theta3 [deg]"),
        (["poles", "--theta2", "inf", "--theta3", "1"], "--theta2 must be finite"),
        (["step", "--point", "B", "--set", "Lambda1=-1"], "Lambda1 must be > 0"),
    ],
)
def test_bad_input_of_control_commands(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and err.count("\n") == 1


def test_step_on_a_line_is_a_clear_error(capsys):
    from flexmodel.analysis.singular import singular_points

    pt = [p for p in singular_points(H, np.radians(13)) if p.mode == 2][-1]
    code, _, err = run(
        capsys, "step", "--theta2", "13", "--theta3", repr(float(np.degrees(pt.angle("theta3"))))
    )
    assert code == 2 and "stabilis" in err and err.count("\n") == 1


def test_subspace_json(capsys):
    code, out, _ = run(capsys, "subspace", "--theta2", "-10", "--theta3", "-41", "--json")
    d = json.loads(out)
    assert code == 0 and d["branch"] == "theta3_negative" and d["count"] == 4
    assert isinstance(d["subspace"], int) and len(d["bounded_by"]) >= 2
    code, out, _ = run(capsys, "subspace", "--theta2", "-10", "--theta3", "41", "--json")
    assert json.loads(out)["branch"] == "theta3_positive"


def test_crossings_json_with_negative_angles(capsys):
    code, out, _ = run(capsys, "crossings", "--from=-10,41", "--to=13,20", "--json")
    d = json.loads(out)
    assert code == 0 and [c["mode"] for c in d["crossings"]] == [1]
    c = d["crossings"][0]
    assert -10 < c["theta2_deg"] < 13 and 20 < c["theta3_deg"] < 41


@pytest.mark.parametrize(
    "argv, message",
    [
        (["crossings", "--from=1,2,3", "--to=1,2"], "expects THETA2,THETA3"),
        (["crossings", "--from=a,2", "--to=1,2"], "expects THETA2,THETA3"),
        (["crossings", "--from=nan,2", "--to=1,2"], "must be finite"),
        (["subspace", "--theta2", "1", "--theta3", "0"], "no elbow branch"),
        (["reproduce", "--set", "m9=1"], "unknown parameter 'm9'"),
    ],
)
def test_bad_input_of_workspace_commands(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and err.count("\n") == 1


def test_reproduce_fails_fast_and_writes_nothing(tmp_path):
    # "fast": the output folder and the parameters are checked before any work is
    # done (the speed itself is measured by `flexmodel bench`, not asserted here)
    afile = tmp_path / "afile"
    afile.write_text("x")
    for argv in (
        ["--out", str(afile)],
        ["--out", str(afile / "sub")],
        ["--out", str(tmp_path / "o"), "--set", "EI2=0"],
    ):
        r = subprocess.run(
            [sys.executable, "-m", "flexmodel", "reproduce", *argv], capture_output=True, text=True
        )
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert "[1/" not in r.stderr  # failed before the first stage started
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.slow
def test_reproduce_writes_everything(tmp_path, capsys):
    from flexmodel.face.reproduce import OUTPUT_FILES

    out = tmp_path / "rep"
    code, stdout, err = run(capsys, "reproduce", "--out", str(out))
    assert code == 0 and str(out.resolve()) in stdout
    stages = re.findall(r"\[(\d+)/(\d+)\]", err)
    assert stages and stages[-1][0] == stages[-1][1]  # every stage ran
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    s = json.loads((out / "summary.json").read_text())
    assert s["subspace_count"] == {"theta3_negative": 4, "theta3_positive": 4}
    assert s["points"]["A"]["distance_to_mode_line_deg"]["mode_1"] < 1
    assert s["points"]["B"]["distance_to_mode_line_deg"]["mode_2"] < 3
    assert set(s["run_time_s"]) >= {"total", "tracing the singular lines"}
    assert "| the paper | reproduced |" in (out / "report.md").read_text()
    # the studies beyond the paper: the fixed gain designed on one side of the line
    # lets mode 1 grow on the other side, the scheduled one does not
    mo = s["motion"]
    fixed = mo["across the mode-1 line near A, fixed gain"]["residual"]["mode 1"]
    sched = mo["across the mode-1 line near A, scheduled"]["residual"]["mode 1"]
    assert fixed > 1e3 * sched
    assert mo["near B, in one subspace (no crossing)"]["crossings"] == 0
    assert mo["near B, straight (crosses the mode-2 line twice)"]["crossings"] == 2
    # shaping the step at A removes most of the lost mode's residual at the nominal frequency
    ei = s["shaping"]["points"]["A"]["ei"]
    assert ei["mode 1"][ei["error"].index(0.0)] < 0.1
    # output feedback: LQG at A and B keeps the full-state LQR's residual vibration of the
    # mode the point does not lose within a factor of 4; the observer-fed VSMFC tracks as the
    # modal-state one (5 %), and its root gauge sees the truncated modes
    for name, lost in (("A", "mode 1"), ("B", "mode 2")):
        r = s["estimation"]["lqg"]["points"][name]
        kept = "mode 2" if lost == "mode 1" else "mode 1"
        assert r["residual_lqg"][kept] < 4 * r["residual_lqr"][kept]
        assert r["rms_difference_rad"] < 0.01
    vo = s["estimation"]["vsmfc_observer"]
    full, obs = vo["metrics"]["full"], vo["metrics"]["observed"]
    assert abs(obs["max_tracking_error"] / full["max_tracking_error"] - 1) < 0.05
    assert vo["spillover"]["moment_ratio"] > 10 * vo["spillover"]["hub_ratio"] > 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_values_starting_with_a_minus_sign(capsys):
    code, _, err = run(capsys, "modes", "--theta2", "-inf", "--theta3", "1")
    assert code == 2 and "--theta2 must be finite [deg]" in err
    code, out, _ = run(capsys, "crossings", "--from", "-10,41", "--to", "13,20", "--json")
    assert code == 0 and json.loads(out)["from_deg"] == [-10.0, 41.0]


def test_models_json(capsys):
    code, out, _ = run(capsys, "models", "--json")
    assert code == 0
    models = {m["name"]: m for m in json.loads(out)["models"]}
    assert set(models) == {"flebot2", "single_link", "arm3", "reach3"}
    fb = models["flebot2"]
    assert fb["joints"] == ["theta1", "theta2", "theta3"]
    assert fb["configuration"] == ["theta2", "theta3"]
    assert set(fb["subsystems"]) == {"horizontal", "vertical"}
    assert [p["name"] for p in fb["parameters"]] == list(MODEL.Params.NAMES)
    code, out, _ = run(capsys, "models", "--model", "flebot2", "--json")
    assert code == 0 and [m["name"] for m in json.loads(out)["models"]] == ["flebot2"]


def test_model_option(capsys):
    argv = ["modes", "--theta2", "-10", "--theta3", "41", "--json"]
    code, out, _ = run(capsys, *argv)
    code2, out2, _ = run(capsys, *argv, "--model", "flebot2")
    assert code == code2 == 0 and json.loads(out) == json.loads(out2)
    code, out, err = run(capsys, *argv, "--model", "no_such_robot")
    assert code == 2 and out == "" and "unknown model" in err and err.count("\n") == 1


def test_numerical_failure_exits_3_with_one_line(capsys, monkeypatch):
    import flexmodel
    from flexmodel.control import loop as closedloop

    def fail(*args, **kwargs):
        raise flexmodel.NumericalError("Newton-Kleinman did not converge")

    monkeypatch.setattr(closedloop, "closed_loop", fail)
    code, out, err = run(capsys, "poles", "--theta2", "30", "--theta3", "-60", "--json")
    assert code == 3 and out == ""
    assert "did not converge" in err and err.count("\n") == 1


def test_shaper_json_closed_form(capsys):
    code, out, _ = run(capsys, "shaper", "--type", "zvd", "--omega", "10", "--json")
    d = json.loads(out)
    assert code == 0 and d["type"] == "zvd"
    # ZVD, undamped (Singer and Seering 1990): 1/4, 1/2, 1/4 every half period
    # times up to 0.63 s, the first 0: atol 1e-13 s is below 1e-12 of the largest;
    # the amplitudes have no zero entry, so rtol alone bounds each
    np.testing.assert_allclose(
        d["times_s"], [0, np.pi / 10, 2 * np.pi / 10], rtol=1e-12, atol=1e-13
    )
    np.testing.assert_allclose(d["amplitudes"], [0.25, 0.5, 0.25], rtol=1e-12, atol=0)
    code, _, err = run(capsys, "shaper", "--type", "ei", "--omega", "10", "--vtol", "1.5")
    assert code == 2 and "vtol" in err.lower() and len(err.strip().splitlines()) == 1


def test_step_with_a_shaper(capsys):
    code, out, _ = run(capsys, "step", "--point", "A", "--shaper", "ei", "--json")
    d = json.loads(out)["shaped"]
    r = d["residual"]["mode 1"]
    assert code == 0 and r["shaped"] < 0.1 * r["unshaped"]  # the lost mode, shaped away
    assert abs(sum(d["shaper"]["amplitudes"]) - 1) < 1e-12


@pytest.mark.slow
def test_simulate_json_linear_limit(capsys):
    from independent.chain_reference import ChainReference

    from flexmodel.dynamics.nonlinear import matrix_pencil

    code, out, _ = run(
        capsys, "simulate", "--theta2", "25", "--theta3", "-60", "--law", "none",
        "--set", "g=0", "--initial", "w2=1e-6", "--initial", "w3=-2e-6",
        "--duration", "4", "--dt", "0.001", "--rtol", "1e-12", "--atol", "1e-18", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert code == 0 and set(d) >= {"t", "q", "qdot", "energy", "residual"}
    assert set(d["q"]) == {"theta1", "theta2", "theta3", "v2", "w2", "v3", "w3"}
    E = np.array(d["energy"])
    assert np.max(np.abs(E - E[0])) <= 1e-8 * max(abs(E[0]), 1e-12) + 1e-18
    w, _ = matrix_pencil(np.array(d["q"]["w3"]), 1e-3, 2)
    ref = ChainReference(ROOT / "robots" / "flebot2.toml", params={"g": 0.0})
    expected = ref.free_frequencies(
        {"theta2": np.radians(25), "theta3": np.radians(-60)}, "horizontal"
    )
    assert np.max(np.abs(w - expected) / expected) < 1e-5


def test_vsmfc_json_follows_the_reference(capsys):
    code, out, _ = run(
        capsys, "vsmfc", "--model", "single_link", "--step", "8", "--wn", "4.5", "--zeta", "0.7",
        "--duration", "3", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert code == 0 and set(d) >= {"t", "tip", "reference", "u", "s", "summary"}
    t, ref, tip = (np.array(d[k]) for k in ("t", "reference", "tip"))
    # the second-order step response (closed form, underdamped)
    wn, z = 4.5, 0.7
    wd = wn * np.sqrt(1 - z**2)
    y = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2) * np.sin(wd * t))
    assert np.max(np.abs(ref - np.radians(8) * y)) < 1e-8
    late = t > 2.0
    assert np.max(np.abs(tip[late] - ref[late])) < 0.05 * np.radians(8)


def test_sensitivity_json_against_finite_differences(capsys):
    args = ["sensitivity", "--theta2", "13", "--theta3", "21", "--mode", "2", "--json"]
    code, out, _ = run(capsys, *args)
    d = json.loads(out)
    assert code == 0 and d["line"]["mode"] == 2 and abs(d["line"]["theta3_deg"] - 21) < 5
    base = MODEL.Params()
    h = 1e-5 * base.m3
    theta3 = []
    for sign in (1, -1):
        code, o, _ = run(capsys, *args[:-1], "--set", f"m3={base.m3 + sign * h}", "--json")
        theta3.append(json.loads(o)["line"]["theta3_deg"])
    fd = (theta3[0] - theta3[1]) / (2 * h)
    assert abs(d["line"]["dtheta3_deg"]["m3"] - fd) < 1e-5 * abs(fd)
    assert (
        set(d["frequencies"]) == {"clamped", "free"} and len(d["frequencies"]["free"]["EI2"]) == 2
    )
