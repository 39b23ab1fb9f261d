"""Every option of the file-writing and long-running commands changes the answer or is refused.

The quick commands are in :mod:`test_cli_inputs` (``VARIANTS``); the same rule here
for ``lines``, ``subspace``, ``crossings``, ``simulate``, ``vsmfc``, ``figures``,
``export``, ``sweep``, ``design`` and ``derive`` (each run on its cheapest case:
one traced mode, a tenth of a second of simulation, two parameter sets, a
one-segment link), and plumbing tests for ``reproduce``, ``bench`` and ``explore``
(the library call they make is replaced by one that records what it was given).

Each run happens in a fresh folder; its *outcome* is what the command answers:
the exit status, the JSON on stdout (without the run times, which differ from
run to run) or, for a command without ``--json``, its stdout, and the files it
wrote (their relative paths; the content of JSON and CSV files, again without
times; the bytes of PNG files).  An option given another value must change the
outcome or exit 2.  ``--quiet`` and ``--verbose`` change only what is reported
while the command runs: for them the outcome is whether progress was reported
(every progress display goes through :mod:`flexmodel.core.progress`, whose
``enabled`` flag is recorded) or stderr was written.
"""

from __future__ import annotations

import hashlib
import json
import sys
import types
from pathlib import Path
from typing import Any

import pytest
from test_cli_inputs import FORMAT_ONLY, _options

from flexmodel.core import progress
from flexmodel.face.cli import main

#: Keys of a JSON answer or file that hold times (never the same twice).
VOLATILE = {"run_time_s", "seconds", "created", "elapsed_s", "date", "time_s"}

#: A one-link arm on a hub: the cheapest description to derive (one segment).
TINY = """
name = "tiny"
[parameters]
J = { value = 0.1, unit = "kg m^2", doc = "hub inertia" }
K = { value = 5.0, unit = "N m s/rad", doc = "servo gain" }
[[chain]]
joint = "q1"
axis = "z"
inertia = "J"
servo_gain = "K"
[[chain]]
link = "arm"
length = 0.5
EI = 10.0
tip_mass = 0.5
"""


def _strip(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _strip(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_strip(v) for v in x]
    return x


def _files(folder: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for p in sorted(folder.rglob("*")):
        if not p.is_file():
            continue
        key = str(p.relative_to(folder))
        if p.suffix == ".json":
            out[key] = _strip(json.loads(p.read_text()))
        elif p.suffix in (".csv", ".md", ".py"):
            out[key] = [ln for ln in p.read_text().splitlines() if "seconds" not in ln]
        elif p.suffix == ".png":
            out[key] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            out[key] = None  # its name only (archives and SVG carry dates)
    return out


class Runner:
    """Runs ``main`` in a fresh folder under ``root`` and returns the outcome of one facet."""

    def __init__(self, root: Path, capsys: Any, monkeypatch: Any) -> None:
        self.root, self.capsys, self.k = root, capsys, 0
        self.cache: dict[tuple[str, ...], tuple[Any, ...]] = {}
        self.progress: list[bool] = []
        seen = self.progress
        init, timed = progress.Progress.__init__, progress.Timed.__init__

        def p_init(obj: Any, *a: Any, **kw: Any) -> None:
            init(obj, *a, **kw)
            seen.append(bool(obj.enabled))

        def t_init(obj: Any, *a: Any, **kw: Any) -> None:
            timed(obj, *a, **kw)
            seen.append(bool(obj.enabled))

        monkeypatch.setattr(progress.Progress, "__init__", p_init)
        monkeypatch.setattr(progress.Timed, "__init__", t_init)
        self.monkeypatch = monkeypatch

    def __call__(self, argv: list[str], facet: str) -> Any:
        """The exit status and the outcome's ``facet`` (None on failure); each argv runs once."""
        key = tuple(argv)
        if key not in self.cache:
            self.k += 1
            folder = self.root / f"run{self.k}"
            folder.mkdir()
            self.monkeypatch.chdir(folder)
            self.progress.clear()
            try:
                code = main(argv)
            except SystemExit as exc:
                code = int(exc.code or 0)
            out, err = self.capsys.readouterr()
            self.cache[key] = (code, out, err, folder, tuple(self.progress))
        code, out, err, folder, seen = self.cache[key]
        if code != 0:
            return code, None
        if facet == "json":
            return code, _strip(json.loads(out))
        if facet == "files":
            return code, _files(folder)
        if facet == "stdout":
            return code, out.replace(str(folder), "")
        if facet == "progress":
            return code, seen
        if facet == "stderr":
            return code, bool(err.strip())
        raise AssertionError(facet)


def check_table(run: Runner, command: str, base: list[str], variants: dict[str, Any],
                facets: dict[str, str], default: str) -> None:  # fmt: skip
    """Every option of ``command`` in ``variants``; each changes its facet's outcome or exits 2."""
    assert set(variants) | FORMAT_ONLY == _options(command) | FORMAT_ONLY, "every option"
    base_out: dict[str, Any] = {}
    for option, argv in variants.items():
        facet = facets.get(option, default)
        if isinstance(argv, tuple):
            argv, ref_argv = argv
            ref = run(ref_argv, facet)
        else:
            if facet not in base_out:
                base_out[facet] = run(base, facet)
            ref = base_out[facet]
        assert ref[0] == 0, (option, "reference failed")
        code, got = run(argv, facet)
        assert code == 2 or (code == 0 and got != ref[1]), (option, got)


@pytest.fixture
def run(tmp_path, capsys, monkeypatch) -> Runner:
    return Runner(tmp_path, capsys, monkeypatch)


# ---------------------------------------------------------------------------
# lines, subspace, crossings: one traced mode of FLEBOT II
# ---------------------------------------------------------------------------

L1 = ["--modes", "1", "--json"]


@pytest.mark.slow
def test_lines_options(run):
    check_table(run, "lines", ["lines", *L1], {
        "--subsystem": ["lines", "--subsystem", "vertical", *L1],
        "--vary": ["lines", "--vary", "theta3,theta2", *L1],
        "--fix": ["lines", "--fix", "theta1=10", *L1],
        "--modes": ["lines", "--modes", "2", "--json"],
        "--sensor": ["lines", "--sensor", "coord:w3", *L1],
        "--set": ["lines", "--set", "m3=0.5", *L1],
        "--model": ["lines", "--model", "single_link", *L1],
        # the lines are the same (tests/test_singular.py): the record of who traced them is not
        "--workers": (["lines", "--workers", "2", "--modes", "1-2", "--json"],
                      ["lines", "--modes", "1-2", "--json"]),
    }, {}, "json")  # fmt: skip


S = ["--theta2", "-10", "--theta3", "41"]


@pytest.mark.slow
def test_subspace_options(run):
    check_table(run, "subspace", ["subspace", *S, *L1], {
        "--subsystem": ["subspace", "--subsystem", "vertical", *S, *L1],
        "--theta1": ["subspace", "--theta1", "30", *S, *L1],
        "--theta2": ["subspace", "--theta2", "-30", "--theta3", "41", *L1],
        "--theta3": ["subspace", "--theta2", "-10", "--theta3", "60", *L1],
        "--vary": ["subspace", "--vary", "theta3,theta2", *S, *L1],
        "--fix": ["subspace", "--fix", "theta1=10", *S, *L1],
        "--modes": ["subspace", *S, "--modes", "1-2", "--json"],
        "--set": ["subspace", "--set", "m3=0.5", *S, *L1],
        "--model": ["subspace", "--model", "single_link", *L1],
    }, {}, "json")  # fmt: skip


def test_crossings_options(run):
    seg = ["--from=-10,41", "--to=170,-170"]  # one crossing of a mode-1 line
    check_table(run, "crossings", ["crossings", *seg, *L1], {
        "--from": ["crossings", "--from=-10,30", "--to=170,-170", *L1],
        "--to": ["crossings", "--from=-10,41", "--to=170,-160", *L1],
        "--subsystem": ["crossings", "--subsystem", "vertical", *seg, *L1],
        "--vary": ["crossings", "--vary", "theta3,theta2", *seg, *L1],
        "--fix": ["crossings", "--fix", "theta1=10", *seg, *L1],
        "--modes": ["crossings", *seg, "--modes", "1-2", "--json"],
        "--set": ["crossings", "--set", "m3=0.5", *seg, *L1],
        "--model": ["crossings", "--model", "single_link", *seg, *L1],
    }, {}, "json")  # fmt: skip


# ---------------------------------------------------------------------------
# simulate: a tenth of a second of FLEBOT II on its servos
# ---------------------------------------------------------------------------

RUN = ["--duration", "0.1", "--dt", "0.02", "--move-time", "0.05", "--json"]
MOVE = ["--from=-10,41", "--to=-8,43", *RUN]


@pytest.mark.slow
def test_simulate_options(run, monkeypatch):
    """(``--quiet``: a run this short shows no progress either way, so its facet is the
    ``progress`` argument that reaches :func:`~flexmodel.dynamics.simulate_nonlinear`:
    None, shown for a long run, or False.)"""
    from flexmodel.dynamics import scenarios

    integrate = scenarios.simulate_nonlinear

    def spy(*a: Any, **kw: Any) -> Any:
        run.progress.append(kw.get("progress"))
        return integrate(*a, **kw)

    monkeypatch.setattr(scenarios, "simulate_nonlinear", spy)
    sim = ["simulate", *S, *RUN]
    lqr = ["simulate", "--law", "lqr", "--theta1-step", "5", *S, *RUN]  # a step to shape
    check_table(run, "simulate", sim, {
        "--from": (["simulate", "--from=-10,41", "--to=-8,43", *RUN],
                   ["simulate", "--from=-12,41", "--to=-8,43", *RUN]),
        "--to": (["simulate", "--from=-10,41", "--to=-8,43", *RUN],
                 ["simulate", "--from=-10,41", "--to=-8,45", *RUN]),
        "--theta1": ["simulate", "--theta1", "30", *S, *RUN],
        "--theta2": ["simulate", "--theta2", "-12", "--theta3", "41", *RUN],
        "--theta3": ["simulate", "--theta2", "-10", "--theta3", "45", *RUN],
        "--theta1-step": ["simulate", "--theta1-step", "1", *S, *RUN],
        "--law": ["simulate", "--law", "none", *S, *RUN],
        "--sensor": ["simulate", "--sensor", "coord:theta1", *S, *RUN],
        "--noise": ["simulate", "--noise", "0.001", *S, *RUN],
        "--seed": ["simulate", "--seed", "3", *S, *RUN],
        "--schedule": (["simulate", "--law", "lqr", "--schedule", *MOVE],
                       ["simulate", "--law", "lqr", *MOVE]),
        "--shaper": (["simulate", "--shaper", "zv", *lqr[1:]], lqr),
        "--vtol": (["simulate", "--shaper", "ei", "--vtol", "0.2", *lqr[1:]],  # (zv has none)
                   ["simulate", "--shaper", "ei", *lqr[1:]]),
        "--initial": ["simulate", "--initial", "w3=0.001", *S, *RUN],
        "--gravity-deflection": ["simulate", "--gravity-deflection", *S, *RUN],
        "--no-gravity-compensation": (["simulate", "--no-gravity-compensation", *lqr[1:]],
                                      lqr),
        "--move-time": ["simulate", *S, *RUN[:-3], "0.08", "--json"],
        "--control-period": (["simulate", "--control-period", "0.04", *lqr[1:]], lqr),
        "--duration": ["simulate", *S, "--duration", "0.12", *RUN[2:]],
        "--dt": ["simulate", *S, "--duration", "0.1", "--dt", "0.025", *RUN[4:]],
        "--rtol": ["simulate", "--rtol", "1e-4", *S, *RUN],
        "--atol": ["simulate", "--atol", "1e-4", *S, *RUN],
        "--plot": ["simulate", "--plot", "run.png", *S, *RUN],
        "--quiet": ["simulate", "--quiet", *S, *RUN],
        "--vary": (["simulate", "--vary", "theta3,theta2", *MOVE], ["simulate", *MOVE]),
        "--fix": (["simulate", "--fix", "theta1=20", *MOVE], ["simulate", *MOVE]),
        "--bryson": (["simulate", "--bryson", "e=0.01", *lqr[1:]], lqr),
        "--set": ["simulate", "--set", "EI2=40", *S, *RUN],
        "--model": ["simulate", "--model", "single_link", *RUN],
    }, {"--plot": "files", "--quiet": "progress"}, "json")  # fmt: skip


def test_simulate_lqg_refuses_the_other_laws_options(run):
    """``--law lqg`` runs its own loop: each option it does not use exits 2, not ignored."""
    lqg = ["simulate", "--law", "lqg", "--sensor", "coord:theta1", *S, *RUN[:4], "--json"]
    assert run(lqg, "json")[0] == 0
    for extra in (["--shaper", "zv"], ["--vtol", "0.1"], ["--from=-10,41", "--to=-8,43"],
                  ["--control-period", "0.01"], ["--schedule"], ["--initial", "w3=0.001"],
                  ["--gravity-deflection"], ["--no-gravity-compensation"],
                  ["--move-time", "0.05"], ["--bryson", "e=0.01"], ["--vary", "theta2,theta3"],
                  ["--fix", "theta1=0"], ["--plot", "x.png"]):  # fmt: skip
        assert run([*lqg, *extra], "json")[0] == 2, extra
    for extra in (["--seed", "4"], ["--noise", "0.01"]):
        assert run([*lqg, *extra], "json") != run(lqg, "json"), extra


# ---------------------------------------------------------------------------
# vsmfc: a fifth of a second of the single link, one mode in the design
# ---------------------------------------------------------------------------

V = ["--duration", "0.2", "--modes", "1", "--json"]


def test_vsmfc_options(run):
    check_table(run, "vsmfc", ["vsmfc", *V], {
        "--step": ["vsmfc", "--step", "5", *V],
        "--wn": ["vsmfc", "--wn", "3", *V],
        "--zeta": ["vsmfc", "--zeta", "0.5", *V],
        "--phi": ["vsmfc", "--phi", "0.5", *V],
        "--modes": ["vsmfc", "--duration", "0.2", "--modes", "2", "--json"],
        "--disturbance": ["vsmfc", "--disturbance", "0.2", *V],
        "--friction": ["vsmfc", "--friction", "0.05", *V],
        "--duration": ["vsmfc", "--duration", "0.25", *V[2:]],
        "--dt": ["vsmfc", "--dt", "0.002", *V],
        "--plot": ["vsmfc", "--plot", "run.png", *V],
        "--set": ["vsmfc", "--set", "m_tip=0.2", *V],
        "--model": ["vsmfc", "--model", "flebot2", *V],
    }, {"--plot": "files"}, "json")  # fmt: skip


# ---------------------------------------------------------------------------
# figures: fig 4 and 7 of FLEBOT II (PNG only)
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_figures_options(run):
    f4 = ["figures", "--fig", "4", "--format", "png"]
    check_table(run, "figures", f4, {
        "--fig": ["figures", "--fig", "7", "--format", "png"],
        "--out": ["figures", "--out", "elsewhere", "--fig", "4", "--format", "png"],
        "--at": [*f4, "--at", "C=20,-60"],
        "--format": ["figures", "--fig", "4", "--format", "svg"],
        "--subsystem": [*f4, "--subsystem", "vertical"],
        "--vary": [*f4, "--vary", "theta3,theta2"],
        "--fix": [*f4, "--fix", "theta1=10"],
        "--set": [*f4, "--set", "m3=0.5"],
        "--model": [*f4, "--model", "single_link"],
    }, {}, "files")  # fmt: skip


# ---------------------------------------------------------------------------
# export, derive: the one-segment link of TINY
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_export_and_derive_options(run, tmp_path):
    tiny = tmp_path / "tiny.toml"
    tiny.write_text(TINY)
    ex = ["export", "--out", "ex", "--model", str(tiny), "--format", "casadi", "--json"]
    check_table(run, "export", ex, {
        "--out": ["export", "--out", "ex2", "--model", str(tiny), "--format", "casadi"],
        "--format": ["export", "--out", "ex", "--model", str(tiny), "--format", "c"],
        "--set": [*ex, "--set", "J=0.2"],
        "--model": ["export", "--out", "ex", "--model", "single_link", "--format", "casadi"],
    }, {}, "files")  # fmt: skip
    check_table(run, "derive", ["derive", str(tiny), "--out", "d"], {
        "--out": ["derive", str(tiny), "--out", "d2"],
        "--verbose": ["derive", str(tiny), "--out", "d", "--verbose"],
    }, {"--verbose": "stderr"}, "files")  # fmt: skip


# ---------------------------------------------------------------------------
# sweep, design: two parameter sets of FLEBOT II
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_sweep_options(run, monkeypatch):
    """The sweep's results are its files (results.csv, manifest.json: compared); its JSON
    summary counts the warm starts (``--cold``).  (``--serial``: starting a Dask cluster
    costs seconds, so its facet is the ``distributed`` argument that reaches
    :func:`flexmodel.studies.sweep`, which then runs serially all the same.)"""
    import flexmodel.studies as studies

    real = studies.sweep

    def spy(*a: Any, **kw: Any) -> Any:
        run.progress.append(("distributed", kw["distributed"]))
        return real(*a, **{**kw, "distributed": False})

    monkeypatch.setattr(studies, "sweep", spy)
    sw = ["sweep", "--vary", "m3=0.1:0.2:2", "--at", "10,20", "--out", "sw", "--serial",
          "--quiet", "--step", "2", "--json"]  # fmt: skip
    check_table(run, "sweep", sw, {
        "--vary": ["sweep", "--vary", "m3=0.1:0.3:2", *sw[3:]],
        "--at": ["sweep", *sw[1:3], "--at", "-10,41", *sw[5:]],
        # with --serial the Dask options are refused (test_cli_inputs: an unreachable
        # --scheduler is named with its timeout, a worker count < 1 refused)
        "--scheduler": [*sw, "--scheduler", "tcp://127.0.0.1:9"],
        "--scheduler-timeout": [*sw, "--scheduler-timeout", "5"],
        "--workers": [*sw, "--workers", "2"],
        "--serial": ["sweep", *sw[1:7], *sw[8:]],
        "--cold": [*sw, "--cold"],
        "--step": [*sw[:-3], "--step", "1", "--json"],
        "--out": ["sweep", *sw[1:5], "--out", "sw2", *sw[7:]],
        "--quiet": ["sweep", *sw[1:8], *sw[9:]],
        "--subsystem": [*sw, "--subsystem", "vertical"],
        "--set": [*sw, "--set", "EI2=20"],
        "--model": [*sw, "--model", "arm3"],
    }, {"--quiet": "progress", "--serial": "progress"}, "files")  # fmt: skip


def test_design_options_plumbing(run, monkeypatch):
    """A plumbing test: a design (an optimisation verified by tracing the lines afresh)
    costs seconds a run, so :func:`flexmodel.studies.design_clearance` is replaced by a
    recorder of its arguments (the facet compared), which answers the real design of the
    first call for every call."""
    import flexmodel.studies as studies

    real, result = studies.design_clearance, []

    def fake(sub: Any, keep: Any, bounds: Any, margin: Any, params: Any, plane: Any,
             grid: Any = None, progress: bool = False) -> Any:  # fmt: skip
        run.progress.append((sub.model.name, sub.name, [tuple(k) for k in keep], dict(bounds),
                             margin, params.EI2, plane.vary, grid, progress))  # fmt: skip
        if not result:
            result.append(real(sub, keep, bounds, margin, params, plane, grid=0))
        return result[0]

    monkeypatch.setattr(studies, "design_clearance", fake)
    de = ["design", "--keep-clear=-10,41", "--vary", "m3=0.1:0.3", "--quiet", "--json"]
    check_table(run, "design", de, {
        "--keep-clear": ["design", "--keep-clear=-20,41", *de[2:]],
        "--vary": ["design", de[1], "--vary", "m3=0.1:0.2", *de[4:]],
        "--margin": [*de, "--margin", "1"],
        "--grid": [*de, "--grid", "3"],
        "--quiet": [*de[:4], "--json"],
        "--subsystem": [*de, "--subsystem", "vertical"],
        "--set": [*de, "--set", "EI2=20"],
        "--model": [*de, "--model", "arm3"],
    }, {}, "progress")  # fmt: skip


# ---------------------------------------------------------------------------
# reproduce, bench, explore: plumbing tests (their library call recorded)
# ---------------------------------------------------------------------------


def _recorder(monkeypatch, target: Any, name: str, result: Any = None) -> list[dict[str, Any]]:
    calls: list[dict[str, Any]] = []
    params = __import__("inspect").signature(getattr(target, name)).parameters

    def fake(*a: Any, **kw: Any) -> Any:
        calls.append({**dict(zip(params, a)), **kw})
        return result

    monkeypatch.setattr(target, name, fake)
    return calls


def test_reproduce_options_plumbing(run, monkeypatch):
    """A plumbing test: ``reproduce`` (minutes of work) replaced by a recorder; each option
    reaches the call with its value, or is refused."""
    from flexmodel.face import reproduce

    calls = _recorder(monkeypatch, reproduce, "reproduce")

    def got(argv: list[str]) -> Any:
        calls.clear()
        code = run(argv, "stdout")[0]
        if code:
            return code
        c = calls[0]
        return Path(c["out"]).name, c["progress"], c["params"].EI2, c["model"].name

    base = got(["reproduce", "--quiet"])
    assert base == ("reproduce-out", False, base[2], "flebot2")
    assert got(["reproduce", "--out", "r2", "--quiet"])[0] == "r2"
    assert got(["reproduce"])[1] is True
    assert got(["reproduce", "--quiet", "--set", "EI2=20"])[2] == 20.0 != base[2]
    assert got(["reproduce", "--quiet", "--model", "single_link"]) == 2
    assert _options("reproduce") == {"--out", "--quiet", "--set", "--model"}


def test_bench_options_plumbing(run, monkeypatch):
    """A plumbing test: the benchmark (timings) replaced by a recorder of its arguments."""
    from flexmodel.face import bench

    calls = _recorder(monkeypatch, bench, "run", {"fake": 1})
    assert run(["bench", "--json"], "json") == (0, {"fake": 1})
    assert calls[-1] == {"repeats": 5, "quick": False}
    run(["bench", "--repeats", "2", "--quick", "--json"], "json")
    assert calls[-1] == {"repeats": 2, "quick": True}
    assert run(["bench", "--model", "arm3"], "stdout")[0] == 2  # it measures flebot2 only
    assert _options("bench") | FORMAT_ONLY == {
        "--repeats",
        "--quick",
        "--json",
        "--model",
        "--flexible",
    }


def test_explore_options_plumbing(run, monkeypatch):
    """A plumbing test: the server's start replaced by a recorder; each option reaches it."""
    app = types.ModuleType("flexmodel.face.explore.panel_app")
    calls: list[tuple[Any, ...]] = []
    app.serve = lambda model, host, port, show: calls.append((model.name, host, port, show))  # type: ignore[attr-defined]
    import flexmodel.face.explore as package

    monkeypatch.setitem(sys.modules, "flexmodel.face.explore.panel_app", app)
    monkeypatch.setattr(package, "panel_app", app, raising=False)
    assert run(["explore"], "stdout")[0] == 0
    assert calls[-1] == ("flebot2", "127.0.0.1", 0, True)
    run(["explore", "--model", "arm3", "--host", "0.0.0.0", "--port", "8123", "--no-browser"],
        "stdout")  # fmt: skip
    assert calls[-1] == ("arm3", "0.0.0.0", 8123, False)
    assert run(["explore", "--port", "70000"], "stdout")[0] == 2
    assert _options("explore") == {"--model", "--host", "--port", "--no-browser"}


# ---------------------------------------------------------------------------
# CasADi's warnings once per run; angles echoed as given
# ---------------------------------------------------------------------------


def test_casadi_warnings_once_per_run(capsys, monkeypatch):
    """CasADi 3.6+ warns (C++ ``casadi_warning``, written through Python's sys.stderr) each
    time ``integrator`` is given the deprecated option ``tf``; a command that does so three
    times prints the warning once, as one CLI line, and the rest of stderr unchanged."""
    import casadi as ca

    from flexmodel.face.cli import info

    def noisy(args: Any, model: Any) -> int:
        x = ca.SX.sym("x")
        for _ in range(3):
            ca.integrator("F", "cvodes", {"x": x, "ode": -x}, {"tf": 1.0})
        print("a line of its own", file=sys.stderr)
        return 0

    monkeypatch.setattr(info, "_cmd_models", noisy)
    assert main(["models"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err
    assert err[0].startswith("flexmodel models: warning: CasADi: The options 't0', 'tf', 'grid'")
    assert "Backwards compatibility is provided in this release only." in err[0]
    assert err[1] == "a line of its own"


@pytest.mark.parametrize("command", ["modes", "observe", "poles"])
def test_angles_echoed_as_given(capsys, command):
    """30 deg through radians and back is 29.999999999999996: the JSON says 30."""
    extra = ["--sensor", "coord:theta1"] if command == "observe" else []
    argv = [command, *extra, "--theta1", "30", "--theta2", "-10", "--theta3", "41", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    angles = out.get("configuration_deg") or {
        k[:-4]: v for k, v in out.items() if k.endswith("_deg")
    }
    assert angles == {"theta1": 30, "theta2": -10, "theta3": 41}
    assert all(repr(v) in ("30.0", "-10.0", "41.0") for v in angles.values())
