"""Parameter identification from measured frequencies (flexmodel.studies.identify).

The "measurements" come from the independent lumped-mass reference of
tests/independent/chain_reference.py (not from flexmodel), at seeded random
configurations, for seeded random parameter sets; the noise tests compare the
reported standard deviations with the spread of many repeated noisy fits.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODEL, ROOT
from independent.chain_reference import ChainReference

import flexmodel
from flexmodel.core.errors import ConfigurationError, NumericalError, ParameterError
from flexmodel.face.cli import main
from flexmodel.studies import (
    Measurement,
    Prior,
    design,
    identify,
    measurements_csv,
    parse_candidates,
    read_measurements,
)
from flexmodel.studies import identification as idn

TOML = ROOT / "robots" / "flebot2.toml"
#: every mass and inertia and every stiffness that the frequencies depend on
SCALE = ("EI2", "EI3", "GJ2", "m2", "m3", "Ia1", "Ia2", "Ia3")


def _truth(rng, names, spread=0.25):
    base = MODEL.Params()
    return {n: getattr(base, n) * float(np.exp(rng.uniform(-spread, spread))) for n in names}


def _measure(values, rng, n_config=3, sigma=None, noise=0.0):
    """Rows measured on the independent reference at random configurations."""
    ref = ChainReference(TOML, params=values)
    rows = []
    for sub in MODEL.subsystem_names:
        conf = MODEL.subsystem(sub).configuration
        for _ in range(n_config):
            cfg = {j: float(rng.uniform(-math.pi, math.pi)) for j in conf}
            th = {j: cfg.get(j, 0.0) for j in MODEL.joints}
            for kind, w in (
                ("clamped", ref.clamped_frequencies(th, sub)),
                ("free", ref.free_frequencies(th, sub)),
            ):
                for k, wk in enumerate(w):
                    s = 0.005 * wk if sigma is None else sigma
                    meas = wk + noise * s * rng.standard_normal()
                    rows.append(Measurement(sub, cfg, kind, k + 1, float(meas), float(s)))
    return rows


@pytest.mark.parametrize("seed", [0, 1])
def test_noise_free_data_are_recovered(seed):
    rng = np.random.default_rng(100 + seed)
    names = ("EI2", "EI3", "GJ2", "m3", "Ia1")
    truth = _truth(rng, names)
    res = identify(MODEL, _measure(truth, rng), names)
    assert res.identifiable and not res.null_directions
    for n in names:
        assert abs(res.estimates[n] / truth[n] - 1) < 1e-6, (n, res.estimates[n], truth[n])
    assert max(abs(r["normalised"]) for r in res.residuals) < 1e-4


def test_through_the_csv_and_the_command(tmp_path, capsys):
    rng = np.random.default_rng(7)
    names = ("EI3", "GJ2", "m2")
    truth = _truth(rng, names, 0.3)
    f = tmp_path / "m.csv"
    f.write_text(measurements_csv(_measure(truth, rng, 2), MODEL, sigma=False))
    assert main(["identify", "--measured", str(f), "--vary", ",".join(names), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {
        "estimates", "std", "correlation", "identifiable", "null_directions",
        "singular_values", "residuals", "cost", "iterations",
    }  # fmt: skip
    for n in names:
        assert abs(out["estimates"][n] / truth[n] - 1) < 1e-6
    assert out["identifiable"] is True
    r0 = out["residuals"][0]
    assert {"subsystem", "kind", "mode", "omega_rad_s", "model_rad_s", "normalised"} <= set(r0)


def test_scaling_is_a_null_direction_and_a_prior_fixes_it(capsys, tmp_path):
    rng = np.random.default_rng(3)
    truth = _truth(rng, SCALE, 0.2)
    rows = _measure(truth, rng)
    res = identify(MODEL, rows, SCALE)
    assert not res.identifiable
    assert len(res.null_directions) == 1
    d = res.null_directions[0]
    assert set(d) == set(SCALE)
    assert all(abs(c - 1) < 1e-6 for c in d.values())  # d ln m = d ln k for all of them
    assert any("cannot determine" in n for n in res.notes)
    assert all(math.isinf(res.std[n]) for n in SCALE)
    # along the null direction the estimate is the start's: the nominal total scale
    nominal = MODEL.Params()
    log_scale = np.mean([math.log(res.estimates[n] / getattr(nominal, n)) for n in SCALE])
    assert abs(log_scale) < 1e-8
    # the ratios the data do determine are the truth's
    for n in SCALE[1:]:
        ratio = (res.estimates[n] / res.estimates["m2"]) / (truth[n] / truth["m2"])
        assert abs(ratio - 1) < 1e-6, n
    # a prior on one mass at its true value determines the rest
    res2 = identify(MODEL, rows, SCALE, priors={"m2": Prior(truth["m2"], 0.01 * truth["m2"])})
    assert res2.identifiable and not res2.null_directions
    assert all(math.isfinite(res2.std[n]) for n in SCALE)
    for n in SCALE:
        assert abs(res2.estimates[n] / truth[n] - 1) < 1e-6, n
    # the command flags it
    f = tmp_path / "m.csv"
    f.write_text(measurements_csv(rows, MODEL))
    assert main(["identify", "--measured", str(f), "--vary", ",".join(SCALE), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["identifiable"] is False and set(out["null_directions"][0]) == set(SCALE)
    prior = f"--prior=m2={truth['m2']}:{0.01 * truth['m2']}"
    assert main(["identify", "--measured", str(f), "--vary", ",".join(SCALE), prior, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["identifiable"] is True


def test_a_parameter_no_frequency_depends_on_is_its_own_null_direction():
    rng = np.random.default_rng(4)
    res = identify(MODEL, _measure(_truth(rng, ("EI2",)), rng, 2), ("EI2", "Lambda1"))
    assert res.null_directions == [{"Lambda1": 1.0}]
    assert math.isfinite(res.std["EI2"]) and math.isinf(res.std["Lambda1"])
    assert res.estimates["Lambda1"] == pytest.approx(MODEL.Params().Lambda1, rel=1e-14)  # start


SINGLE = flexmodel.load_model("single_link")


def _single_rows(params, rng, sigma_rel=0.005, modes=4):
    md = SINGLE.subsystem("horizontal").modes({}, params)
    rows = []
    for kind, w in (("clamped", md.clamped_rad_s), ("free", md.free_rad_s)):
        for k in range(modes):
            s = sigma_rel * w[k]
            rows.append(
                Measurement(
                    "horizontal", {}, kind, k + 1, float(w[k] + s * rng.standard_normal()), s
                )
            )
    return rows


@pytest.mark.slow
def test_reported_std_matches_the_spread_of_repeated_noisy_fits():
    rng = np.random.default_rng(11)
    names = ("EI", "m_tip")
    truth = SINGLE.Params().with_values({"EI": 10.1, "m_tip": 0.13})
    start = {n: getattr(truth, n) for n in names}
    est, std = [], []
    for _ in range(300):
        res = identify(SINGLE, _single_rows(truth, rng), names, start=start)  # cheap: near
        est.append([res.estimates[n] for n in names])
        std.append([res.std[n] for n in names])
    est, std = np.array(est), np.array(std)
    spread = est.std(axis=0, ddof=1)
    reported = np.median(std, axis=0)
    # 300 fits: the sample std is within ~4 % (1 sigma) of the true one
    assert np.all(np.abs(reported / spread - 1) < 0.15), (reported, spread)
    z = np.abs(est - [truth.EI, truth.m_tip]) / std
    inside3 = np.mean(z < 3, axis=0)
    inside1 = np.mean(z < 1, axis=0)
    assert np.all(inside3 >= 0.98), inside3  # 99.7 % expected
    assert np.all((inside1 > 0.60) & (inside1 < 0.76)), inside1  # 68.3 % expected


def test_design_beats_random_choices_and_predicts_the_achieved_spread():
    names = ("EI", "m_tip", "Ih")
    cands = parse_candidates("kind=clamped+free", SINGLE)
    assert len(cands) == 24
    d = design(SINGLE, cands, names, 4)
    assert d.identifiable and len(d.rows) == 4
    rng = np.random.default_rng(5)
    # a D-optimal choice has a larger information determinant than random choices
    pred = idn.predict(SINGLE, cands, SINGLE.Params(), names)
    J = pred.dlog / (0.005 * pred.omega[:, None])
    for _ in range(50):
        pick = rng.choice(len(cands), 4, replace=False)
        sign, ld = np.linalg.slogdet(J[pick].T @ J[pick])
        assert sign <= 0 or ld <= d.log_det + 1e-9
    # the predicted std is what repeated fits at the chosen rows achieve
    nominal = SINGLE.Params()
    est = []
    for _ in range(200):
        rows = [
            Measurement(r.subsystem, r.config, r.kind, r.mode,
                        r.omega + r.sigma * rng.standard_normal(), r.sigma)
            for r in d.rows
        ]  # fmt: skip
        res = identify(SINGLE, rows, names)
        est.append([res.estimates[n] for n in names])
    spread = np.array(est).std(axis=0, ddof=1)
    predicted = np.array([d.std[n] for n in names])
    assert np.all(np.abs(predicted / spread - 1) < 0.2), (predicted, spread)
    assert all(d.std[n] < getattr(nominal, n) for n in names)


def test_grid_candidates_and_the_design_command(tmp_path, capsys):
    c = parse_candidates("theta2=0:90:45,theta3=-90:90:90", MODEL)
    # horizontal: 3 x 3 configurations, vertical: 3; two kinds, two modes each
    assert len(c) == (9 + 3) * 2 * 2
    assert len(parse_candidates("theta3=0:90:45,kind=free,mode=1", MODEL)) == 3
    out = tmp_path / "plan.csv"
    argv = ["identify", "--design", "--vary", "EI2,m3", "--candidates",
            "theta2=0:180:45,theta3=-90:90:45", "--count", "3", "--out", str(out), "--json"]  # fmt: skip
    assert main(argv) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["identifiable"] and len(js["rows"]) == 3 and set(js["std"]) == {"EI2", "m3"}
    assert len(read_measurements(out, MODEL)) == 3  # the plan is a measurement template
    cands = tmp_path / "cands.csv"
    cands.write_text(
        "# candidates\nsubsystem,theta2_deg,theta3_deg,kind,mode\n"
        "horizontal,0,0,free,1\nhorizontal,30,60,clamped,2\nvertical,,45,free,3\n"
    )
    with pytest.raises(ConfigurationError, match="line 5: mode 3 does not exist"):
        parse_candidates(str(cands), MODEL)
    cands.write_text(cands.read_text().replace("free,3", "free,2"))
    assert [(c.subsystem, c.kind, c.mode) for c in parse_candidates(str(cands), MODEL)] == [
        ("horizontal", "free", 1), ("horizontal", "clamped", 2), ("vertical", "free", 2),
    ]  # fmt: skip


def test_ambiguous_assignment_is_flagged():
    """Plumbing: the flag follows the measurement's uncertainty (3 sigma)."""
    th = {"theta2": 0.3, "theta3": -0.5}
    w = MODEL.subsystem("horizontal").modes(th).free_rad_s
    gap = w[1] - w[0]
    rows = [Measurement("horizontal", th, "free", 1, float(w[0]), gap / 2)]
    assert idn.predict(MODEL, rows, MODEL.Params(), ("EI2",)).ambiguous[0]
    rows = [Measurement("horizontal", th, "free", 1, float(w[0]), gap / 4)]
    assert not idn.predict(MODEL, rows, MODEL.Params(), ("EI2",)).ambiguous[0]


HEAD = "subsystem,theta2_deg,theta3_deg,kind,mode,omega_rad_s,sigma_rad_s\n"
BAD_CSV = [
    ("subsystem,theta2_deg,theta3_deg,kind,mode,omega,sigma_rad_s\nhorizontal,0,0,free,1,20,\n",
     r"line 1: unknown column 'omega'"),
    ("subsystem,theta2_deg,kind,mode,omega_rad_s\nhorizontal,0,free,1,20\n",
     r"line 2: the horizontal subsystem needs the angle theta3_deg \[deg\]"),
    (HEAD + "horizontal,0,0,free,3,20,\n", r"line 2: mode 3 does not exist.*modes 1 to 2"),
    (HEAD + "horizontal,0,0,free,0,20,\n", r"line 2: mode 0 does not exist"),
    (HEAD + "horizontal,0,400,free,1,20,\n",
     r"line 2: angle theta3_deg must be in \[-360, 360\] \[deg\], got 400"),
    (HEAD + "horizontal,0,0,free,1,20,\nhorizontal,0,0,free,1,-5,\n",
     r"line 3: frequency omega_rad_s must be > 0 \[rad/s\], got -5"),
    (HEAD + "horizontal,0,0,free,1,0,\n", r"line 2: frequency omega_rad_s must be > 0"),
    (HEAD + "horizontal,0,0,free,1,abc,\n", r"omega_rad_s must be a number \[rad/s\]"),
    (HEAD + "horizontal,0,0,free,1,nan,\n", r"omega_rad_s must be finite \[rad/s\]"),
    (HEAD + "horizontal,0,0,free,1,20,0\n", r"sigma_rad_s must be > 0 \[rad/s\]"),
    (HEAD + "horizontal,0,0,locked,1,20,\n", r"line 2: kind must be one of clamped, free"),
    (HEAD + "lateral,0,0,free,1,20,\n", r"line 2: unknown subsystem 'lateral'"),
    (HEAD + "vertical,10,0,free,1,20,\n", r"line 2: the vertical subsystem does not depend on theta2"),
    (HEAD + "horizontal,0,0,free,1.5,20,\n", r"line 2: mode must be an integer"),
    (HEAD + "horizontal,0,0,free,1,20\n", r"line 2: 6 cells, the header has 7 columns"),
    ("subsystem,theta2_deg,theta3_deg,mode,omega_rad_s\nhorizontal,0,0,1,20\n",
     r"line 1: missing column 'kind'"),
    (HEAD, r"no measurement rows after the header"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "message"), BAD_CSV)
def test_bad_measurement_files_are_refused(tmp_path, capsys, text, message):
    with pytest.raises(ConfigurationError, match=message):
        read_measurements(text, MODEL)
    f = tmp_path / "bad.csv"
    f.write_text(text)
    assert main(["identify", "--measured", str(f), "--vary", "EI2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ("bad.csv line" in err or "bad.csv:" in err), err


def test_good_file_details(tmp_path):
    text = (
        "# measured on the bench\n"
        "subsystem,theta3_deg,theta2_deg,kind,mode,omega_rad_s\n"
        "vertical,30,,Free,2,60\n"
        "\n"
        "horizontal,41,-10,clamped,1,17.5\n"
    )
    rows = read_measurements(text, MODEL, relative_sigma=0.01)
    assert [r.line for r in rows] == [3, 5]
    assert rows[0].kind == "free" and rows[0].config == {"theta3": math.radians(30)}
    assert rows[0].sigma == pytest.approx(0.6) and not rows[0].sigma_given
    assert rows[1].config == {"theta2": math.radians(-10), "theta3": math.radians(41)}


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"vary": ("EI9",)}, ParameterError, "unknown parameter 'EI9'"),
        ({"vary": ("EI2",), "start": {"m3": 1.0}}, ParameterError, "start m3 is not a varied"),
        ({"vary": ("EI2",), "priors": {"EI2": Prior(-1, 1)}}, ParameterError, r"> 0 \[N m\^2\]"),
        ({"vary": ("EI2", "EI2")}, ParameterError, "repeated"),
    ],
)
def test_bad_fit_options(kwargs, error, message):
    rows = [Measurement("vertical", {"theta3": 0.0}, "free", 1, 30.0, 0.1)]
    with pytest.raises(error, match=message):
        identify(MODEL, rows, **kwargs)


def test_bad_command_options(tmp_path, capsys):
    f = tmp_path / "m.csv"
    f.write_text(HEAD + "vertical,,0,free,1,30,\n")
    for argv, msg in [
        (["--vary", "EI2"], "needs --measured"),
        (["--measured", str(f), "--vary", "EI2", "--prior", "EI2=3"], "NAME=VALUE:SD"),
        (["--measured", str(f), "--vary", "EI2", "--sigma-rel", "0"], "--sigma-rel"),
        (["--design", "--vary", "EI2", "--count", "2"], "--candidates"),
        (["--design", "--vary", "EI2", "--candidates", "theta9=0:1:1", "--count", "1"],
         "unknown name 'theta9'"),
        (["--design", "--vary", "EI2", "--candidates", "theta3=0:90:45", "--count", "99"],
         "--count"),
    ]:  # fmt: skip
        assert main(["identify", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, (argv, err)


def test_a_fit_that_does_not_converge_is_a_numerical_failure(tmp_path, capsys, monkeypatch):
    rng = np.random.default_rng(9)
    rows = _measure(_truth(rng, ("EI2", "m3"), 0.4), rng, 2)
    monkeypatch.setattr(idn, "MAX_ITERATIONS", 1)
    with pytest.raises(NumericalError, match="did not converge"):
        identify(MODEL, rows, ("EI2", "m3"))
    f = tmp_path / "m.csv"
    f.write_text(measurements_csv(rows, MODEL))
    assert main(["identify", "--measured", str(f), "--vary", "EI2,m3"]) == 3
    assert "numerical failure" in capsys.readouterr().err


@pytest.mark.slow
def test_nonlinear_free_decay_is_identified_back():
    """Frequencies of the full nonlinear model's free decay (matrix pencil), not the linear model's."""
    from flexmodel.dynamics import matrix_pencil, simulate_nonlinear

    nominal = MODEL.params(g=0.0)
    truth = nominal.with_values({"EI2": 46.0, "EI3": 12.0, "m3": 0.34})
    rows, dt = [], 4e-3
    for deg in ((-63.0, 117.0), (151.0, -32.0)):
        th = {"theta2": math.radians(deg[0]), "theta3": math.radians(deg[1])}
        sm_run = simulate_nonlinear(
            MODEL, 3.0, dt, params=truth,
            initial={**th, "w2": 1e-6, "w3": -2e-6, "v2": 1e-6, "v3": -1e-6},
            modes={j: "free" for j in MODEL.joints}, rtol=1e-12, atol=1e-18, progress=False,
        )  # fmt: skip
        for sub, coord in (("horizontal", "w3"), ("vertical", "v3")):
            w, _ = matrix_pencil(sm_run.coordinate(coord), dt, 2)
            cfg = {j: th[j] for j in MODEL.subsystem(sub).configuration}
            rows += [
                Measurement(sub, cfg, "free", k + 1, float(x), 0.005 * x) for k, x in enumerate(w)
            ]
    res = identify(MODEL, rows, ("EI2", "EI3", "m3"), params=nominal)
    assert res.identifiable
    # the pencil reads the decay to a few 1e-6 (relative): the parameters follow to 1e-4
    for n in ("EI2", "EI3", "m3"):
        assert abs(res.estimates[n] / getattr(truth, n) - 1) < 1e-4, (n, res.estimates[n])


@pytest.mark.slow
def test_every_identify_option_changes_the_answer_or_is_refused(tmp_path, capsys):
    """As tests/test_cli_inputs.py does for the other commands: no option is parsed and ignored."""
    from test_cli_inputs import _answer, _options

    rng = np.random.default_rng(21)
    rows = _measure(_truth(rng, ("EI2", "m3")), rng, 1, noise=1.0)
    f = tmp_path / "m.csv"
    f.write_text(measurements_csv(rows, MODEL, sigma=False))
    grid = "theta2=0:90:45,theta3=0:90:45"
    fit = ["identify", "--measured", str(f), "--vary", "EI2,m3", "--json"]
    des = [
        "identify",
        "--design",
        "--vary",
        "EI2,m3",
        "--candidates",
        grid,
        "--count",
        "3",
        "--json",
    ]
    plan = tmp_path / "plan.csv"
    variants = {
        "--measured": (fit, [*fit[:2], str(tmp_path / "none.csv"), *fit[3:]]),
        "--vary": (fit, ["identify", "--measured", str(f), "--vary", "EI2", "--json"]),
        "--start": (fit, [*fit, "--start", "EI2=30"]),
        "--prior": (fit, [*fit, "--prior", "m3=0.2:0.001"]),
        "--sigma-rel": (fit, [*fit, "--sigma-rel", "0.02"]),
        "--plot": (fit, [*fit, "--plot", str(tmp_path / "fit.png")]),
        "--set": (fit, [*fit, "--set", "EI3=20"]),
        "--model": (fit, [*fit, "--model", "arm3"]),
        "--design": (fit, [*fit, "--design"]),
        "--candidates": (des, [*des[:5], "theta2=0:90:30,theta3=0:90:30", *des[6:]]),
        "--count": (des, [*des[:7], "4", "--json"]),
        "--out": (des, [*des, "--out", str(plan)]),
    }
    assert set(variants) | {"--json", "--flexible"} == _options("identify") | {"--flexible"}
    refs = {}
    for argv in (fit, des):
        code, refs[id(argv)] = _answer(capsys, argv)
        assert code == 0, argv
    for option, (ref_argv, argv) in variants.items():
        ref = refs[id(ref_argv)]
        code, out = _answer(capsys, argv)
        assert code == 2 or (code == 0 and json.loads(out) != json.loads(ref)), option
    assert (tmp_path / "fit.png").stat().st_size > 0 and plan.is_file()
