"""Bad input on the command line: one line on stderr, exit 2 (3 for a numerical failure),
no traceback, nothing written; and options that used to be parsed and then ignored.

Every case runs ``flexmodel.face.cli.main`` in a fresh working folder; a Python
exception escaping ``main`` (a traceback for a user) fails the test.  Outputs
are pointed into that folder, which must hold nothing but the inputs the test
wrote when the command has answered.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import ROOT

import flexmodel
from flexmodel.face.cli import main

CRANE = """
name = "crane2"
title = "slewing luffing crane, two-segment boom"
gravity = "g"
[parameters]
L = { value = 2.0, unit = "m", doc = "boom length" }
EI = { value = 400.0, unit = "N m^2", doc = "boom bending stiffness" }
GJ = { value = 300.0, unit = "N m^2", doc = "boom torsional stiffness" }
rho = { value = 1.5, unit = "kg/m", doc = "boom mass per length" }
mt = { value = 2.0, unit = "kg", doc = "hook mass" }
J1 = { value = 5.0, unit = "kg m^2", doc = "slew inertia" }
J2 = { value = 3.0, unit = "kg m^2", doc = "luff inertia" }
L1 = { value = 200.0, unit = "N m s/rad", doc = "slew servo gain" }
L2 = { value = 200.0, unit = "N m s/rad", doc = "luff servo gain" }
g = { value = 9.81, unit = "m/s^2", doc = "gravity", allow_zero = true }
[[chain]]
joint = "slew"
axis = "z"
inertia = "J1"
servo_gain = "L1"
[[chain]]
joint = "luff"
axis = "y"
inertia = "J2"
servo_gain = "L2"
[[chain]]
link = "boom"
length = "L"
EI = "EI"
GJ = "GJ"
mass_per_length = "rho"
tip_mass = "mt"
segments = 2
"""

SMALL = """
name = "{name}"
[parameters]
J = {{ value = 0.1, unit = "kg m^2", doc = "hub inertia" }}
[[chain]]
joint = "q1"
axis = "z"
inertia = "J"
{extra}
[[chain]]
link = "arm"
length = 0.5
EI = 10.0
tip_mass = 0.5
{link_extra}
"""

INPUTS = {
    # a Latin-1 e-acute in a comment
    "latin.toml": b'name = "latin"\n# caf\xe9\n',
    "empty.toml": b'name = "empty"\nchain = []\n[parameters]\n'
    b'J = { value = 0.1, unit = "kg m^2", doc = "hub inertia" }\n',
    "fixnone.toml": SMALL.format(
        name="fixnone", extra='[[chain]]\nfixed = "y"', link_extra=""
    ).encode(),
    "huge.toml": SMALL.format(
        name="huge", extra="", link_extra="segments = 100000\nmass_per_length = 0.1"
    ).encode(),
}

A = ["--theta2", "-10", "--theta3", "41"]
SWEEP = ["sweep", "--vary", "m3=0.1:0.2:2", "--at", "10,20", "--out", "sw", "--serial", "--quiet"]
SIM = ["simulate", *A, "--duration", "0.1", "--dt", "0.01", "--law", "none"]

#: (arguments, a fragment of the one-line message, exit status)
BAD = [
    (["modes", *A, "--set", "EI2=1e-300"], r"EI2 must be in \[4.182e-05, 4.182e\+07\] \[N m\^2\]", 2),
    (["modes", *A, "--set", "l2=1e300"], r"l2 must be in .* \[m\]", 2),
    (["modes", *A, "--set", "EI2=1e300"], r"EI2 must be in", 2),
    (["modes", *A, "--set", "EI2=nan"], r"EI2 must be finite \[N m\^2\]", 2),
    (["modes", *A, "--set", "EI2=ten"], r"EI2 must be a number \[N m\^2\]", 2),
    (["modes", *A, "--set", "nope=1"], r"unknown parameter 'nope'", 2),
    (["modes", "--theta2", "1e300", "--theta3", "41"], r"--theta2 must be in \[-1e\+06, 1e\+06\] \[deg\]", 2),
    (["modes", "--theta2", "inf", "--theta3", "41"], r"--theta2 must be finite \[deg\]", 2),
    (["modes", "--theta2", "x", "--theta3", "41"], r"--theta2: invalid float value", 2),
    (["reproduce", "--set", "EI2=1e-300", "--out", "r"], r"EI2 must be in", 2),
    (["derive", str(ROOT / "robots" / "single_link.toml"), "--out", "/proc/x"], r"--out '/proc/x' is not writable", 2),
    (["derive", "latin.toml", "--out", "d"], r"must be UTF-8 text; byte 0xe9 at line 2, column 6", 2),
    (["modes", "--model", "latin.toml"], r"must be UTF-8 text; byte 0xe9 at line 2", 2),
    (["derive", "empty.toml", "--out", "d"], r"chain must be a non-empty array", 2),
    (["derive", "fixnone.toml", "--out", "d"], r"chain element 2 \(fixed rotation about y\): the key angle_deg is missing", 2),
    (["derive", "huge.toml", "--out", "d"], r"segments = 100000 would give the link 200000 coordinates .* derivation would take "
     r"about [0-9.e+]+ days", 2),
    (["step", *A, "--plot", "x.xyz"], r"--plot 'x.xyz': unknown figure format 'xyz'; Matplotlib writes .*png", 2),
    (["step", *A, "--plot", "/proc/x.png"], r"--plot '/proc/x.png': folder '/proc' is not writable", 2),
    ([*SIM, "--plot", "/proc/x.png"], r"--plot '/proc/x.png': folder", 2),
    ([*SIM, "--move-time", "5"], r"--move-time 5 s is longer than --duration 0.1 s", 2),
    ([*SIM, "--initial", "theta2=0.1"], r"--initial theta2 and --theta2 both set", 2),
    ([*SIM, "--vary", "theta2,theta3"], r"--vary and --fix choose the plane of a move", 2),
    ([*SWEEP, "--workers", "-3"], r"--workers must be >= 1", 2),
    ([*SWEEP, "--workers", "0"], r"--workers must be >= 1", 2),
    ([*SWEEP, "--scheduler", "not-an-address"], r"scheduler address must be \[tcp://\]HOST:PORT", 2),
    ([*SWEEP, "--scheduler", "localhost"], r"scheduler address must be", 2),
    ([*SWEEP, "--scheduler", "tcp://localhost:99999"], r"a port in 1..65535", 2),
    ([*SWEEP, "--scheduler-timeout", "0"], r"--scheduler-timeout must be > 0 \[s\]", 2),
    ([*SWEEP, "--set", "m3=0.3"], r"m3 is given by both --set and --vary", 2),
    (["figures", "--fig", "7", "--model", "arm3", "--vary", "theta2,theta3", "--fix", "theta4=0", "--out", "f"],
     r"figure 7 needs configurations", 2),
]  # fmt: skip


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    for name, data in INPUTS.items():
        (tmp_path / name).write_bytes(data)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.mark.parametrize("argv, message, status", BAD, ids=[" ".join(b[0])[:60] for b in BAD])
def test_bad_input_one_line_nothing_written(workdir, capsys, argv, message, status):
    before = _files(workdir)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors (Parser.error: one line, status 2)
        code = exc.code
    out, err = capsys.readouterr()
    assert code == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert re.search(message, lines[0]), lines[0]
    assert out == ""
    assert _files(workdir) == before


def test_unreachable_scheduler_is_named_with_its_timeout(workdir, capsys):
    pytest.importorskip("dask.distributed")
    code = main(
        [*SWEEP[:-2], "--quiet", "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "no Dask scheduler answered at tcp://127.0.0.1:9 within 1 s" in err
    assert not (workdir / "sw").exists()


def test_version_and_help_name_the_model(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"flexmodel {flexmodel.__version__}"
    with pytest.raises(SystemExit):
        main(["modes", "--model", "arm3", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "those of model arm3 (joints theta1, theta2, theta3, theta4)" in text
    assert "--theta4" in text


def test_simulate_free_run_of_a_three_angle_arm_needs_no_slice(workdir, capsys):
    """arm3's configuration has three angles; a free run from joint angles needs no --vary."""
    code = main(["simulate", "--model", "arm3", "--theta2", "10", "--theta3", "20", "--theta4", "5",
                 "--duration", "0.05", "--dt", "0.01", "--law", "none", "--set", "g=0", "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    # the joints start where the options put them (rad)
    assert out["q"]["theta2"][0] == pytest.approx(math.radians(10), abs=1e-12)
    assert out["q"]["theta4"][0] == pytest.approx(math.radians(5), abs=1e-12)


def test_plot_written_with_json_too(workdir, capsys):
    code = main(["step", *A, "--duration", "0.5", "--plot", "out/step.png", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["plot"] == "out/step.png"
    assert (workdir / "out" / "step.png").stat().st_size > 1000


def test_sensitivity_text_for_a_two_input_subsystem(capsys):
    """FLEBOT II's vertical subsystem has two inputs and no lines: the frequency and the
    closed-loop tables are printed all the same, and their numbers are the JSON's."""
    argv = ["sensitivity", "--subsystem", "vertical", "--theta2", "13", "--theta3", "20"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert main([*argv, "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert "clamped frequencies, d omega / d p:" in text and "d Re(s) / d p:" in text
    row = next(ln for ln in text.splitlines() if ln.split()[:1] == ["EI3"])
    assert [float(x) for x in row.split()[-2:]] == pytest.approx(
        js["frequencies"]["clamped"]["EI3"], rel=1e-5
    )


def test_lines_json_has_one_schema_for_every_subsystem_shape(capsys):
    keys = {
        "model",
        "subsystem",
        "inputs",
        "plane",
        "modes",
        "lines",
        "untraced",
        "note",
        "workers",
        "min_sigma_ratio",
    }
    shapes = {}
    for argv in (["lines", "--subsystem", "vertical"], ["lines", "--model", "single_link"]):
        assert main([*argv, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert set(out) == keys, argv
        shapes[argv[-1]] = out
    assert shapes["vertical"]["inputs"] == 2 and shapes["vertical"]["lines"] == []
    assert "no singular lines" in shapes["vertical"]["note"]
    # two inputs: sigma_min/sigma_max stays away from zero (the subsystem is controllable)
    assert shapes["vertical"]["min_sigma_ratio"]["ratio"] > 1e-3
    assert (
        shapes["single_link"]["plane"] == [] and "no joint angle" in shapes["single_link"]["note"]
    )


def test_fig4_draws_the_papers_marks_only_for_flebot2():
    from matplotlib.figure import Figure

    from flexmodel.face import figures

    def squares(model: str, **kw) -> int:
        m = flexmodel.load_model(model)
        plane = m.plane(("theta2", "theta3"), {"theta4": 0.0}) if model == "arm3" else None
        fig = figures.fig4(m.subsystem("horizontal"), lines=[], plane=plane, fig=Figure(), **kw)
        return sum(1 for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "s")

    assert squares("arm3") == 0
    assert squares("flebot2", axis_points=True) == 9  # (0|+-180) x (0|+-180)


@pytest.mark.slow
def test_poles_reports_every_uncontrollable_pair(tmp_path, capsys):
    """A crane whose boom stands vertical (luff = 0): slewing moves no bending mode.

    The number of uncontrollable pairs the CLI reports equals half the rank
    deficiency of Kalman's controllability matrix [B, AB, ..., A^(n-1) B] of the
    design plant, computed here (a different test from the PBH one the module uses).
    """
    path = tmp_path / "crane2.toml"
    path.write_text(CRANE)
    model = flexmodel.load_model(str(path))
    sub = model.subsystem("slew")
    from flexmodel.control import design_plant

    counts = []
    for luff in (0.0, 30.0):
        A, B = (np.asarray(x) for x in design_plant(sub, model.theta({"luff": math.radians(luff)})))
        n = A.shape[0]
        # scale the state so that the Krylov blocks are of comparable size
        s = max(np.abs(np.linalg.eigvals(A)).max(), 1.0)
        blocks, X = [], B / np.linalg.norm(B)
        for _ in range(n):
            blocks.append(X)
            X = (A / s) @ X
        rank = np.linalg.matrix_rank(np.hstack(blocks), tol=1e-9)
        code = main(
            ["poles", "--model", str(path), "--subsystem", "slew", f"--luff={luff}", "--json"]
        )
        out = json.loads(capsys.readouterr().out)
        assert code == 0
        reported = [p for p in out["uncontrollable"] if p[1] > 0]
        assert len(reported) == (n - rank) // 2, (luff, rank, n)
        assert out["stabilizable"] == (rank == n)
        counts.append(len(reported))
    # vertical boom: both bending modes of the slew subsystem lost; at 30 deg none
    assert counts == [2, 0]


# ---------------------------------------------------------------------------
# Every option of the quick commands changes the answer or is refused
# ---------------------------------------------------------------------------

A_JSON = ["--theta2", "-10", "--theta3", "41", "--json"]
#: a short step (its options change the answer within half a second)
STEP = [*A_JSON[:-1], "--duration", "0.5", "--json"]
#: command -> (baseline arguments, {option: arguments with another value of that option}); a
#: pair (arguments, reference arguments) compares with its own reference instead
VARIANTS: dict[str, tuple[list[str], dict[str, Any]]] = {
    "modes": (["modes", *A_JSON], {
        "--subsystem": ["modes", "--subsystem", "vertical", *A_JSON],
        "--theta1": ["modes", "--theta1", "30", *A_JSON],
        "--theta2": ["modes", "--theta2", "-12", "--theta3", "41", "--json"],
        "--theta3": ["modes", "--theta2", "-10", "--theta3", "45", "--json"],
        "--set": ["modes", "--set", "EI2=40", *A_JSON],
        "--model": ["modes", "--model", "arm3", "--theta4", "0", *A_JSON],
    }),
    "singular": (["singular", "--theta2", "10", "--json"], {
        "--subsystem": ["singular", "--subsystem", "vertical", "--theta2", "10", "--json"],
        "--theta1": ["singular", "--theta1", "5", "--theta2", "10", "--json"],
        "--theta2": ["singular", "--theta2", "20", "--json"],
        "--theta3": ["singular", "--theta2", "10", "--theta3", "3", "--json"],
        "--vary": ["singular", "--vary", "theta3,theta2", "--theta3", "40", "--json"],
        # arm3's horizontal subsystem depends on theta4: its --fix moves the points
        "--fix": (
            ["singular", "--model", "arm3", "--vary", "theta2,theta3", "--fix", "theta4=30",
             "--theta2", "10", "--json"],
            ["singular", "--model", "arm3", "--vary", "theta2,theta3", "--fix", "theta4=10",
             "--theta2", "10", "--json"],
        ),
        "--set": ["singular", "--set", "m3=0.5", "--theta2", "10", "--json"],
        "--modes": ["singular", "--modes", "1", "--theta2", "10", "--json"],
        "--sensor": ["singular", "--sensor", "coord:w3", "--theta2", "10", "--json"],
        "--model": ["singular", "--model", "arm3", "--vary", "theta2,theta3", "--fix",
                    "theta4=10", "--theta2", "10", "--json"],
    }),
    "observe": (["observe", "--sensor", "coord:theta1", *A_JSON], {
        "--subsystem": ["observe", "--subsystem", "vertical", "--sensor", "coord:theta2",
                        *A_JSON],
        "--theta1": ["observe", "--sensor", "accel:link3:x", "--theta1", "30", *A_JSON],
        "--theta2": ["observe", "--sensor", "coord:theta1", "--theta2", "-12", "--theta3",
                     "41", "--json"],
        "--theta3": ["observe", "--sensor", "coord:theta1", "--theta2", "-10", "--theta3",
                     "45", "--json"],
        "--sensor": ["observe", "--sensor", "strain:link2:y", *A_JSON],
        "--set": ["observe", "--sensor", "coord:theta1", "--set", "m3=0.5", *A_JSON],
        "--model": ["observe", "--model", "arm3", "--sensor", "coord:theta1", "--theta2",
                    "10", "--theta3", "20", "--theta4", "30", "--json"],
    }),
    "poles": (["poles", *A_JSON], {
        "--subsystem": ["poles", "--subsystem", "vertical", *A_JSON],
        "--theta1": ["poles", "--theta1", "30", *A_JSON],
        "--theta2": ["poles", "--theta2", "-12", "--theta3", "41", "--json"],
        "--theta3": ["poles", "--theta2", "-10", "--theta3", "45", "--json"],
        "--law": ["poles", "--law", "structured", *A_JSON],
        "--bryson": ["poles", "--bryson", "e=0.01", *A_JSON],
        "--set": ["poles", "--set", "EI2=40", *A_JSON],
        "--model": ["poles", "--model", "arm3", "--theta4", "0", *A_JSON],
    }),
    "shaper": (["shaper", "--type", "ei", "--omega", "10", "--json"], {
        "--type": ["shaper", "--type", "zv", "--omega", "10", "--json"],
        "--omega": ["shaper", "--type", "ei", "--omega", "12", "--json"],
        "--zeta": ["shaper", "--type", "ei", "--omega", "10", "--zeta", "0.1", "--json"],
        "--vtol": ["shaper", "--type", "ei", "--omega", "10", "--vtol", "0.02", "--json"],
        "--band": ["shaper", "--type", "si", "--omega", "10", "--band", "8,12", "--json"],
        "--ts": ["shaper", "--type", "ei", "--omega", "10", "--ts", "0.01", "--json"],
    }),
    "sensitivity": (["sensitivity", *A_JSON], {
        "--subsystem": ["sensitivity", "--subsystem", "vertical", *A_JSON],
        "--theta1": ["sensitivity", "--theta1", "30", *A_JSON],
        "--theta2": ["sensitivity", "--theta2", "-12", "--theta3", "41", "--json"],
        "--theta3": ["sensitivity", "--theta2", "-10", "--theta3", "45", "--json"],
        "--mode": ["sensitivity", "--mode", "2", *A_JSON],
        "--bryson": ["sensitivity", "--bryson", "de=0.3", *A_JSON],
        "--set": ["sensitivity", "--set", "EI2=40", *A_JSON],
        "--model": ["sensitivity", "--model", "arm3", "--theta4", "0", *A_JSON],
    }),
    "models": (["models", "--json"], {"--model": ["models", "--model", "arm3", "--json"]}),
    "step": (["step", *STEP], {
        "--subsystem": ["step", "--subsystem", "vertical", *STEP],
        "--theta1": ["step", "--theta1", "30", *STEP],
        "--theta2": ["step", "--theta2", "-12", "--theta3", "41", "--duration", "0.5", "--json"],
        "--theta3": ["step", "--theta2", "-10", "--theta3", "45", "--duration", "0.5", "--json"],
        "--point": ["step", "--point", "B", "--duration", "0.5", "--json"],
        "--law": ["step", "--law", "lqr", *STEP],
        "--duration": ["step", "--theta2", "-10", "--theta3", "41", "--duration", "0.6", "--json"],
        "--shaper": ["step", "--shaper", "zv", *STEP],
        "--vtol": (["step", "--shaper", "zv", "--vtol", "0.02", *STEP],
                   ["step", "--shaper", "zv", *STEP]),
        "--bryson": ["step", "--bryson", "e=0.01", *STEP],
        "--set": ["step", "--set", "EI2=40", *STEP],
        "--plot": ["step", "--plot", "PLOT.png", *STEP],
        "--model": ["step", "--model", "arm3", "--theta4", "0", *STEP],
    }),
}  # fmt: skip
#: Options that change how the answer is printed, not what it is; and ``--flexible``, the
#: annotation file of a URDF ``--model``, read with the model before the command's options
#: (tests/test_urdf.py: with any other model it exits 2, with a URDF it changes the model).
FORMAT_ONLY = {"--json", "--flexible"}


def _options(command: str) -> set[str]:
    from flexmodel.face.cli import build_parser

    parser = build_parser(flexmodel.load_model("flebot2"))
    sub = next(
        a for a in parser._actions if isinstance(a, type(parser._subparsers._group_actions[0]))
    )
    return {
        a.option_strings[0]
        for a in sub.choices[command]._actions
        if a.option_strings and a.option_strings[0] != "-h"
    }


def _answer(capsys, argv: list[str]) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr().out


@pytest.mark.parametrize("command", sorted(VARIANTS))
def test_every_option_changes_the_answer_or_is_refused(capsys, command, tmp_path, monkeypatch):
    """Each option of the command, given a different value, changes its JSON (or exits 2).

    The table must name every option the command has, so a new option that is
    parsed and then ignored makes this test fail until it is added here.
    """
    base_argv, variants = VARIANTS[command]
    monkeypatch.chdir(tmp_path)  # (a --plot writes there)
    assert set(variants) | FORMAT_ONLY == _options(command) | FORMAT_ONLY, (
        "every option in the table"
    )
    code, base = _answer(capsys, base_argv)
    assert code == 0
    for option, argv in variants.items():
        ref = base
        if isinstance(argv, tuple):
            argv, ref_argv = argv
            code, ref = _answer(capsys, ref_argv)
            assert code == 0, ref_argv
        code, out = _answer(capsys, argv)
        assert code == 2 or (code == 0 and json.loads(out) != json.loads(ref)), option


def test_shaped_step_reports_each_modes_damping(capsys):
    """At A both closed-loop modes are lightly damped, differently (structured law): the
    shaper's JSON gives each mode's zeta -- those of ``poles`` -- and each mode's
    insensitivity band is where the residual vibration of *that* damping, computed
    here from the impulses (the standard formula), equals vtol."""
    assert main(["poles", "--law", "structured", *A_JSON]) == 0
    zetas = [m["zeta"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert main(["step", *A, "--shaper", "ei", "--duration", "1", "--json"]) == 0
    sh = json.loads(capsys.readouterr().out)["shaped"]["shaper"]
    assert sh["zeta_per_mode"] == pytest.approx(zetas, rel=1e-9)
    assert abs(zetas[0] - zetas[1]) > 0.1  # damped very differently
    t, amp = np.array(sh["times_s"]), np.array(sh["amplitudes"])

    def V(w: float, z: float) -> float:
        wd = w * math.sqrt(1 - z * z)
        e = amp * np.exp(z * w * (t - t[-1]))
        return float(math.hypot(e @ np.cos(wd * t), e @ np.sin(wd * t)))

    for k, (band, z) in enumerate(zip(sh["insensitivity"], zetas)):
        lo, hi = band["band_rad_s"]
        assert V(lo, z) == pytest.approx(sh["vtol"], abs=1e-6), k
        if hi is not None:
            assert V(hi, z) == pytest.approx(sh["vtol"], abs=1e-6), k
