"""The toolkit: descriptions, the generic derivation, load_model, caches, user robots.

* the generic derivation of robots/flebot2.toml reproduces the Functions of
  the FLEBOT II-specific derivation it replaced (``tests/legacy/``, the
  committed output of generator 1) at random configurations and parameters;
* a description that appears nowhere else in the repository is derived from
  a temporary folder with ``flexmodel derive`` and analysed with
  ``--model PATH``, against the independent lumped-mass reference;
* bad descriptions are refused with errors that name the element and key.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from flexmodel.derive.description import DescriptionError, parse_description
from independent.chain_reference import ChainReference, singular_points_scan

import flexmodel
from flexmodel.face.cli import main

LEGACY = ROOT / "tests" / "legacy" / "flebot2_generator1.py"

#: generator-1 name -> generator-2 name
RENAMED = {
    "M_full": "M_full", "h_full": "h_full", "g_full": "g_full",
    "elastic_force_full": "elastic_force_full", "K_full": "K_full",
    "M_lin_full": "M_lin_full", "compliance": "compliance",
    "M_h": "M_horizontal", "K_h": "K_horizontal", "g_h": "g_horizontal",
    "e0_h": "e0_horizontal", "Y_h": "Y_horizontal", "M_v": "M_vertical",
    "K_v": "K_vertical", "g_v": "g_vertical", "e0_v": "e0_vertical", "Y_v": "Y_vertical",
}  # fmt: skip


def _load_legacy():
    spec = importlib.util.spec_from_file_location("flebot2_generator1", LEGACY)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("old_name", sorted(RENAMED))
def test_generic_derivation_reproduces_the_flebot2_derivation(old_name):
    old = _load_legacy()
    model = flexmodel.load_model("flebot2")
    assert old.PARAM_NAMES == model.Params.NAMES
    assert old.COORDINATE_NAMES == model.coordinates
    f_old = getattr(old, old_name)()
    f_new = model.function(RENAMED[old_name])
    rng = np.random.default_rng(hash(old_name) % 2**32)
    p0 = model.Params().vector()
    worst = 0.0
    for _ in range(40):
        p = p0 * np.exp(rng.uniform(-0.7, 0.7, p0.size))
        q = np.concatenate([rng.uniform(-np.pi, np.pi, 3), rng.normal(0, 0.05, 4)])
        qd = rng.normal(0, 1, 7)
        names = f_old.name_in()
        args = {"q": q, "qd": qd, "theta": q[:3], "p": p}
        a = np.array(f_old(*[args[n] for n in names]))
        b = np.array(f_new(*[args[n] for n in names]))
        worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300)))
    assert worst < 1e-12, worst


def test_metadata_of_flebot2():
    m = flexmodel.load_model("flebot2")
    meta = m.metadata
    assert m.joints == ("theta1", "theta2", "theta3")
    assert m.coordinates == ("theta1", "theta2", "theta3", "v2", "w2", "v3", "w3")
    w3 = meta.coordinate("w3")
    assert w3.replaces == "w3r" and w3.direction == "y" and w3.mass == "m3"
    assert m.subsystem("horizontal").configuration == ("theta2", "theta3")
    assert m.subsystem("vertical").configuration == ("theta3",)
    assert m.configuration == ("theta2", "theta3")
    assert meta.subsystems["horizontal"].moments == ("link2 y-bending", "link3 y-bending")
    assert len(meta.description_sha256) == 64


# ---------------------------------------------------------------------------
# A user's description, not in the repository
# ---------------------------------------------------------------------------

USER_ARM = """
name = "crane_arm"
title = "a test arm: slewing base, a tilted flexible boom in two segments, a wrist"
gravity = "g0"

[parameters]
a = { value = 0.7, unit = "m", doc = "boom length" }
b = { value = 0.35, unit = "m", doc = "wrist link length" }
EIa = { value = 55.0, unit = "N m^2", doc = "boom bending stiffness about x" }
EIb = { value = 30.0, unit = "N m^2", doc = "boom bending stiffness about y" }
GJa = { value = 20.0, unit = "N m^2", doc = "boom torsion" }
EIw = { value = 9.0, unit = "N m^2", doc = "wrist bending" }
mu = { value = 0.8, unit = "kg/m", doc = "boom mass per length" }
mb = { value = 1.1, unit = "kg", doc = "elbow mass" }
mw = { value = 0.25, unit = "kg", doc = "payload" }
J1 = { value = 0.4, unit = "kg m^2", doc = "slew inertia" }
J2 = { value = 0.05, unit = "kg m^2", doc = "wrist actuator inertia" }
Lam1 = { value = 120.0, unit = "N m s/rad", doc = "slew servo" }
Lam2 = { value = 20.0, unit = "N m s/rad", doc = "wrist servo" }
g0 = { value = 9.81, unit = "m/s^2", doc = "gravity", allow_zero = true }

[[chain]]
joint = "slew"
axis = "z"
inertia = "J1"
servo_gain = "Lam1"

[[chain]]
fixed = "y"
angle_deg = 35

[[chain]]
link = "boom"
length = "a"
EI = ["EIa", "EIb"]
GJ = "GJa"
mass_per_length = "mu"
tip_mass = "mb"
segments = 2

[[chain]]
joint = "wrist"
axis = "x"
inertia = "J2"
servo_gain = "Lam2"

[[chain]]
link = "hand"
length = "b"
EI = "EIw"
tip_mass = "mw"
"""


@pytest.fixture(scope="module")
def user_arm(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("user")
    path = folder / "crane_arm.toml"
    path.write_text(USER_ARM)
    return path


def test_flexmodel_derive_a_user_description(user_arm, capsys):
    out = user_arm.parent / "gen"
    assert main(["derive", str(user_arm), "--out", str(out)]) == 0
    printed = capsys.readouterr().out.strip()
    assert printed == str(out / "crane_arm.py") and Path(printed).is_file()
    m = flexmodel.load_model(printed)
    assert m.name == "crane_arm" and m.joints == ("slew", "wrist")
    # the same text through load_model(.toml) gives the same model
    m2 = flexmodel.load_model(str(user_arm))
    assert m2.coordinates == m.coordinates


def test_user_description_modes_against_reference(user_arm, capsys):
    m = flexmodel.load_model(str(user_arm))
    ref = ChainReference(user_arm)
    assert set(ref.blocks()) - {"uncoupled"} == set(m.subsystem_names)
    for name in m.subsystem_names:
        sub = m.subsystem(name)
        assert sorted(ref.blocks()[name]) == sorted(sub.coordinates)
        for wrist in (-1.2, 0.3, 2.2):
            theta = {"wrist": wrist}
            mo = sub.modes(theta)
            # the reference orders a block's coordinates its own way: compare frequencies
            c = ref.clamped_frequencies(theta, name)
            f = ref.free_frequencies(theta, name)
            assert np.max(np.abs(mo.clamped_rad_s - c) / c) < 1e-10
            assert np.max(np.abs(mo.free_rad_s - f) / f) < 1e-10
    # the CLI on the description file, joint options named after its joints
    name = m.subsystem_names[0]
    code = main(["modes", "--model", str(user_arm), "--subsystem", name, "--wrist", "40", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "crane_arm" and out["wrist_deg"] == 40
    c = ref.clamped_frequencies({"wrist": math.radians(40)}, name)
    assert np.max(np.abs(np.array(out["clamped_rad_s"]) - c) / c) < 1e-10


LIKE_FLEBOT = """
name = "two_link_like"
title = "a FLEBOT-like arm with other values, other names, unequal bending stiffness"
gravity = 9.81

[parameters]
la = { value = 0.62, unit = "m", doc = "upper arm" }
lb = { value = 0.31, unit = "m", doc = "forearm" }
Ex = { value = 60.0, unit = "N m^2", doc = "upper arm EI about x" }
Ey = { value = 25.0, unit = "N m^2", doc = "upper arm EI about y" }
G = { value = 18.0, unit = "N m^2", doc = "upper arm GJ" }
Eb = { value = 7.5, unit = "N m^2", doc = "forearm EI" }
ma = { value = 2.2, unit = "kg", doc = "elbow mass" }
mb = { value = 0.45, unit = "kg", doc = "tip mass" }
I1 = { value = 0.5, unit = "kg m^2", doc = "base actuator" }
I2 = { value = 0.5, unit = "kg m^2", doc = "shoulder actuator" }
I3 = { value = 0.06, unit = "kg m^2", doc = "elbow actuator" }

[[chain]]
joint = "q1"
axis = "z"
inertia = "I1"

[[chain]]
joint = "q2"
axis = "y"
inertia = "I2"

[[chain]]
link = "upper"
length = "la"
EI = ["Ex", "Ey"]
GJ = "G"
tip_mass = "ma"

[[chain]]
joint = "q3"
axis = "y"
inertia = "I3"

[[chain]]
link = "fore"
length = "lb"
EI = "Eb"
tip_mass = "mb"
"""


@pytest.mark.slow
def test_flebot_like_description_singular_points(tmp_path, capsys):
    path = tmp_path / "two_link_like.toml"
    path.write_text(LIKE_FLEBOT)
    m = flexmodel.load_model(str(path))
    ref = ChainReference(path)
    single = [s for s in m.subsystem_names if m.subsystem(s).n_joints == 1]
    assert single == ["q1"]  # no [subsystems] table: named after its joint
    assert m.subsystem("q1").configuration == ("q2", "q3")
    for cut in (-40.0, 15.0, 100.0):
        args = ["singular", "--model", str(path), "--subsystem", "q1", "--q2", str(cut), "--json"]
        assert main(args) == 0
        pts = json.loads(capsys.readouterr().out)["points"]
        ours = sorted(math.radians(p["q3_deg"]) for p in pts)
        theirs = np.sort(singular_points_scan(ref, "q1", "q3", {"q2": math.radians(cut)}))
        assert len(ours) == len(theirs) > 0
        assert np.max(np.abs(np.array(ours) - theirs)) < 1e-8
        for p in pts:  # and the frequencies there
            th = {"q2": math.radians(cut), "q3": math.radians(p["q3_deg"])}
            c = ref.clamped_frequencies(th, "q1")
            mo = m.subsystem("q1").modes(th)
            assert np.max(np.abs(mo.clamped_rad_s - c) / c) < 1e-10


def test_derive_without_sympy_names_the_extra(user_arm, tmp_path):
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules["sympy"] = None  # as if the derive extra were not installed
        from flexmodel.face.cli import main
        sys.exit(main(["derive", {str(user_arm)!r}, "--out", {str(tmp_path)!r}]))
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2
    assert "flexmodel[derive]" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("*.py"))


def test_models_json_lists_the_shipped_models(capsys):
    assert main(["models", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = [m["name"] for m in out["models"]]
    assert (
        names == sorted(flexmodel.shipped_models()) == ["arm3", "flebot2", "reach3", "single_link"]
    )
    fl = next(m for m in out["models"] if m["name"] == "flebot2")
    assert fl["subsystems"]["horizontal"]["coordinates"] == ["theta1", "w2", "w3"]
    assert fl["subsystems"]["horizontal"]["configuration_dimension"] == 2
    assert {p["name"]: p["unit"] for p in fl["parameters"]}["EI2"] == "N m^2"


# ---------------------------------------------------------------------------
# Bad descriptions
# ---------------------------------------------------------------------------

MINIMAL = """
name = "tiny"
[parameters]
l = { value = 1.0, unit = "m", doc = "length" }
EI = { value = 2.0, unit = "N m^2", doc = "stiffness" }
m = { value = 0.5, unit = "kg", doc = "mass" }
J = { value = 0.1, unit = "kg m^2", doc = "hub inertia" }
[[chain]]
joint = "q1"
axis = "z"
inertia = "J"
[[chain]]
fixed = "y"
angle_deg = 90
[[chain]]
link = "arm"
length = "l"
EI = "EI"
tip_mass = "m"
"""


def test_minimal_description_parses():
    d = parse_description(MINIMAL)
    assert d.name == "tiny" and [j.name for j in d.joints] == ["q1"]


@pytest.mark.parametrize(
    "edit,message",
    [
        (('length = "l"', 'lenght = "l"'), "unknown key 'lenght'"),
        (('EI = "EI"', 'EI = "EJ"'), "names 'EJ', which is not in \\[parameters\\]"),
        (("value = 2.0", "value = -2.0"), "parameter 'EI': value must be finite and > 0 N m\\^2"),
        (('axis = "z"', 'axis = "w"'), "axis must be 'x', 'y', 'z' or a vector"),
        (('name = "tiny"', 'name = "2fast"'), "name must be a Python identifier"),
        (('tip_mass = "m"', 'tip_mass = "m"\nsegments = 3'), "segments = 3 needs mass_per_length"),
        (("angle_deg = 90", 'angle_deg = "ninety"'), "angle_deg must be a number \\[deg\\]"),
    ],
)
def test_bad_descriptions_are_refused(edit, message):
    text = MINIMAL.replace(*edit)
    assert text != MINIMAL
    with pytest.raises(DescriptionError, match=message):
        parse_description(text, where="tiny.toml")


def test_subsystem_that_is_not_a_block(tmp_path):
    text = (ROOT / "robots" / "flebot2.toml").read_text()
    text = text.replace('horizontal = ["theta1"]', 'horizontal = ["theta1", "theta2"]')
    text = text.replace('vertical = ["theta2", "theta3"]', 'vertical = ["theta3"]')
    text = text.replace('name = "flebot2"', 'name = "bad_blocks"')
    path = tmp_path / "bad_blocks.toml"
    path.write_text(text)
    with pytest.raises(flexmodel.ConfigurationError, match="not a decoupled block"):
        flexmodel.load_model(str(path))


def test_load_model_errors(tmp_path):
    with pytest.raises(flexmodel.ConfigurationError, match="unknown model 'nope'"):
        flexmodel.load_model("nope")
    with pytest.raises(flexmodel.ConfigurationError, match="no description file"):
        flexmodel.load_model(str(tmp_path / "missing.toml"))
    with pytest.raises(flexmodel.ParameterError, match=r"EI2 must be > 0 \[N m\^2\], got 0"):
        flexmodel.load_model("flebot2").Params(EI2=0.0)
    with pytest.raises(flexmodel.ParameterError, match="parameters of model flebot2"):
        flexmodel.load_model("flebot2").subsystem("horizontal").modes(
            (0.1, 0.2), flexmodel.load_model("arm3").Params()
        )


def test_cli_model_errors_exit_2(capsys):
    assert main(["modes", "--model", "nope", "--theta2", "1", "--theta3", "2"]) == 2
    assert "unknown model 'nope'" in capsys.readouterr().err
    assert main(["modes", "--model", "single_link", "--set", "EI2=3"]) == 2
    assert "unknown parameter 'EI2'" in capsys.readouterr().err
    assert main(["modes", "--model", "arm3", "--theta2", "10", "--theta3", "20"]) == 2
    assert "needs --theta4 [deg]" in capsys.readouterr().err
    assert main(["lines", "--model", "arm3"]) == 2
    assert "--vary" in capsys.readouterr().err


def test_cli_single_link_needs_no_angle(capsys):
    assert main(["modes", "--model", "single_link", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["clamped_rad_s"]) == 12
    assert main(["singular", "--model", "single_link", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["points"] == [] and out["configuration_dimension"] == 0
    assert 0 < out["controllability"]["ratio_scaled"]


def test_cli_arm3_slice_lines(capsys):
    args = ["lines", "--model", "arm3", "--vary", "theta2,theta3", "--fix", "theta4=30", "--json"]
    assert main(args) == 0
    lines = json.loads(capsys.readouterr().out)["lines"]
    assert lines and set(lines[0]) == {"mode", "theta2_deg", "theta3_deg"}
    assert {ln["mode"] for ln in lines} <= {1, 2, 3}


# ---------------------------------------------------------------------------
# Caches
# ---------------------------------------------------------------------------


def test_cache_dir_honours_xdg(monkeypatch, tmp_path):
    from flexmodel.core.util import cache_dir

    monkeypatch.delenv("FLEXMODEL_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir("x") == tmp_path / "flexmodel" / "x"
    monkeypatch.setenv("FLEXMODEL_CACHE", str(tmp_path / "own"))
    assert cache_dir() == tmp_path / "own"


def test_description_cache_follows_the_meaning(tmp_path, monkeypatch):
    """A comment, a reordered table or a number spelt differently re-uses the derived module;
    a changed value, and a changed order of the parameter table, derive afresh."""
    from flexmodel.derive import generate

    from flexmodel.core import loading

    calls = []
    build = generate.build_module

    def counted(*args, **kwargs):
        calls.append(1)
        return build(*args, **kwargs)

    monkeypatch.setattr(generate, "build_module", counted)
    monkeypatch.setenv("FLEXMODEL_CACHE", str(tmp_path / "cache"))

    def derive(text: str, name: str) -> Path:
        path = tmp_path / name / "tiny.toml"
        path.parent.mkdir()
        path.write_text(text)
        return loading._derive_cached(path)

    first = derive(MINIMAL, "a")
    assert len(calls) == 1
    commented = "# a tiny arm\n" + MINIMAL.replace(
        'axis = "z"', 'axis = "z"   # about the vertical'
    )
    reordered = MINIMAL.replace(
        'link = "arm"\nlength = "l"\nEI = "EI"', 'EI = "EI"\nlink = "arm"\nlength = "l"'
    ).replace("value = 1.0", "value = 1")
    assert reordered != MINIMAL and commented != MINIMAL
    assert derive(commented, "b") == first
    assert derive(reordered, "c") == first
    assert len(calls) == 1  # nothing derived again
    changed = derive(MINIMAL.replace("value = 2.0", "value = 2.5"), "d")
    assert changed != first and len(calls) == 2
    swapped = MINIMAL.replace(
        'm = { value = 0.5, unit = "kg", doc = "mass" }\nJ = { value = 0.1, unit = "kg m^2", '
        'doc = "hub inertia" }',
        'J = { value = 0.1, unit = "kg m^2", doc = "hub inertia" }\nm = { value = 0.5, '
        'unit = "kg", doc = "mass" }',
    )
    assert swapped != MINIMAL
    assert derive(swapped, "e") not in (first, changed) and len(calls) == 3  # the order of p


def test_description_cache_follows_the_text(tmp_path):
    """An edited description is derived afresh (the cache is keyed by its meaning)."""
    path = tmp_path / "tiny.toml"
    path.write_text(MINIMAL)
    m1 = flexmodel.load_model(str(path))
    w1 = m1.subsystem(m1.subsystem_names[0]).modes({}).clamped_rad_s
    path2 = tmp_path / "sub" / "tiny.toml"
    path2.parent.mkdir()
    path2.write_text(MINIMAL.replace("value = 2.0", "value = 8.0"))
    m2 = flexmodel.load_model(str(path2))
    w2 = m2.subsystem(m2.subsystem_names[0]).modes({}).clamped_rad_s
    assert m1.hash != m2.hash  # the default EI is part of the generated module
    assert np.allclose(w2, 2 * w1, rtol=1e-12)  # omega ~ sqrt(EI)
    # a cantilever with a tip mass: omega = sqrt(3 EI / (m l^3))
    assert np.allclose(w1, math.sqrt(3 * 2.0 / (0.5 * 1.0)), rtol=1e-12)
