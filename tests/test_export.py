"""Export of a model's Functions: .casadi, generated C, metadata.json (flexmodel.export)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import flexmodel
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.loading import load_model
from flexmodel.core.model import Model
from flexmodel.core.util import jsonable
from flexmodel.face import export
from flexmodel.face.export import export_model, exported_functions

GENERATED_FULL = (
    "M_full",
    "h_full",
    "g_full",
    "elastic_force_full",
    "K_full",
    "M_lin_full",
    "compliance",
    "points",
    "node_positions",
    "root_moments",
    "forward_dynamics",
    "energy",
)
GENERATED_PER_SUBSYSTEM = ("M", "K", "compliance", "g", "e0", "Y")
DERIVED_PER_SUBSYSTEM = ("state_space", "Gc", "sigma", "design_plant")


def expected_names(model: Model) -> set[str]:
    names = set(GENERATED_FULL)
    for s in model.subsystem_names:
        names |= {f"{k}_{s}" for k in GENERATED_PER_SUBSYSTEM + DERIVED_PER_SUBSYSTEM}
    return names


def random_inputs(model: Model, f: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    """Random, physically sensible arguments of a (q, qd, theta, tau, p) Function."""
    nj = len(model.joints)
    args = []
    for i in range(f.n_in()):
        name, shape = f.name_in(i), (f.size1_in(i), f.size2_in(i))
        if name == "p":
            x = model.pvec(None) * rng.uniform(0.8, 1.2, len(model.Params.NAMES))
        elif name == "theta":
            x = rng.uniform(-np.pi, np.pi, shape[0])
        elif name in ("q", "qd"):
            x = np.concatenate(
                [rng.uniform(-np.pi, np.pi, nj), rng.uniform(-0.01, 0.01, shape[0] - nj)]
            )
        else:
            x = rng.standard_normal(shape[0] * shape[1])
        args.append(np.asarray(x, dtype=float).reshape(shape, order="F"))
    return args


def evaluate(f: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    out = f.call([ca.DM(a) for a in args])
    return [np.array(ca.DM(o).full()) for o in out]


def assert_same(ref: list[np.ndarray], got: list[np.ndarray], rtol: float, what: str) -> None:
    assert len(ref) == len(got), what
    for k, (a, b) in enumerate(zip(ref, got)):
        assert a.shape == b.shape, f"{what} output {k}"
        finite = a[np.isfinite(a)]
        scale = float(np.max(np.abs(finite))) if finite.size else 0.0
        np.testing.assert_allclose(
            b, a, rtol=rtol, atol=rtol * scale, equal_nan=True, err_msg=f"{what} output {k}"
        )


def leftovers(folder: Path) -> list[str]:
    """Hidden temporary folders an export could have left beside its target."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture(scope="module")
def flebot2_export(tmp_path_factory: pytest.TempPathFactory) -> tuple[Model, Path, list[Path]]:
    model = load_model("flebot2")
    out = tmp_path_factory.mktemp("export") / "flebot2"
    paths = export_model(model, out)
    return model, out, paths


def test_files(flebot2_export: tuple[Model, Path, list[Path]]) -> None:
    model, out, paths = flebot2_export
    names = {f.name for f in exported_functions(model)[0]}
    assert names == expected_names(model)
    files = {p.name for p in out.iterdir()}
    want = {f"{n}.{ext}" for n in names for ext in ("casadi", "c", "h")} | {"metadata.json"}
    assert files == want
    assert [p.name for p in paths][-1] == "metadata.json"
    assert {p.name for p in paths} == want and len(paths) == len(want)
    assert all(p.parent == out and p.is_file() for p in paths)
    assert leftovers(out.parent) == []


def test_casadi_files_load_back(flebot2_export: tuple[Model, Path, list[Path]]) -> None:
    model, out, _ = flebot2_export
    rng = np.random.default_rng(1)
    for item in exported_functions(model)[0]:
        f = item.function
        g = ca.Function.load(str(out / f"{item.name}.casadi"))
        assert g.name() == f.name()
        assert g.name_in() == f.name_in() and g.name_out() == f.name_out()
        for _ in range(3):
            args = random_inputs(model, f, rng)
            assert_same(evaluate(f, args), evaluate(g, args), 1e-14, item.name)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_generated_c_compiles_and_matches(
    flebot2_export: tuple[Model, Path, list[Path]], tmp_path: Path
) -> None:
    model, out, _ = flebot2_export
    names = ["M_horizontal", "sigma_horizontal", "forward_dynamics"]
    driver = tmp_path / "driver.c"
    driver.write_text(
        "".join(f'#include "{n}.h"\n' for n in names)
        + "int export_check(void) {\n    return (int)("
        + " + ".join(f"{n}_n_in()" for n in names)
        + ");\n}\n"
    )
    lib = tmp_path / "libexport.so"
    cmd = ["gcc", "-shared", "-fPIC", "-O1", "-ffp-contract=off", f"-I{out}"]
    cmd += [str(out / f"{n}.c") for n in names] + [str(driver), "-o", str(lib), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    fns = {item.name: item.function for item in exported_functions(model)[0]}
    rng = np.random.default_rng(2)
    for n in names:
        ext = ca.external(n, str(lib))
        assert ext.name_in() == fns[n].name_in() and ext.name_out() == fns[n].name_out()
        for _ in range(5):
            args = random_inputs(model, fns[n], rng)
            assert_same(evaluate(fns[n], args), evaluate(ext, args), 1e-12, f"C {n}")


def test_metadata(flebot2_export: tuple[Model, Path, list[Path]]) -> None:
    model, out, _ = flebot2_export
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["format"] == export.EXPORT_FORMAT
    assert meta["model"] == "flebot2"
    assert meta["model_hash"] == model.hash
    assert meta["flexmodel_version"] == flexmodel.__version__
    assert meta["casadi_version"] == ca.CasadiMeta.version()
    assert meta["formats"] == ["casadi", "c"]
    assert meta["notes"] == []
    assert meta["metadata"] == json.loads(
        json.dumps(jsonable(dict(flexmodel.generated.flebot2.METADATA)))
    )
    functions = {item.name: item for item in exported_functions(model)[0]}
    assert [e["name"] for e in meta["functions"]] == list(functions)
    for entry in meta["functions"]:
        f = functions[entry["name"]].function
        assert entry["files"] == {
            "casadi": f"{f.name()}.casadi",
            "c": f"{f.name()}.c",
            "h": f"{f.name()}.h",
        }
        assert [i["name"] for i in entry["inputs"]] == f.name_in()
        assert [o["name"] for o in entry["outputs"]] == f.name_out()
        assert [i["shape"] for i in entry["inputs"]] == [
            list(f.size_in(i)) for i in range(f.n_in())
        ]
        assert [o["shape"] for o in entry["outputs"]] == [
            list(f.size_out(i)) for i in range(f.n_out())
        ]
        assert [o["nnz"] for o in entry["outputs"]] == [f.nnz_out(i) for i in range(f.n_out())]
    fd = next(e for e in meta["functions"] if e["name"] == "forward_dynamics")
    assert fd["kind"] == "generated" and fd["doc"].startswith("Forward dynamics")
    labels = {i["name"]: i.get("labels") for i in fd["inputs"]}
    assert labels["q"] == list(model.coordinates)
    assert labels["tau"] == list(model.joints)
    assert labels["p"] == list(model.Params.NAMES)
    sig = next(e for e in meta["functions"] if e["name"] == "sigma_vertical")
    assert sig["kind"] == "sigma" and sig["subsystem"] == "vertical"


def test_bad_out_dir_raises_and_writes_nothing(tmp_path: Path) -> None:
    model = load_model("flebot2")
    a_file = tmp_path / "a_file"
    a_file.write_text("keep")
    with pytest.raises(ConfigurationError, match="a_file"):
        export_model(model, a_file)
    with pytest.raises(ConfigurationError, match="a_file"):
        export_model(model, a_file / "sub" / "out")
    assert a_file.read_text() == "keep"
    with pytest.raises(ConfigurationError, match="'matlab'"):
        export_model(model, tmp_path / "out", formats=("casadi", "matlab"))
    with pytest.raises(ConfigurationError, match="no export format"):
        export_model(model, tmp_path / "out", formats=())
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ConfigurationError, match="not a flexmodel export"):
        export_model(model, other)
    assert [p.name for p in other.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "other"]


def test_failure_midway_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    model = load_model("flebot2")
    calls = {"n": 0}
    write_c = export._WRITERS["c"]

    def failing(f: ca.Function, folder: Path) -> list[Path]:
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("disk full")
        return write_c(f, folder)

    monkeypatch.setitem(export._WRITERS, "c", failing)
    with pytest.raises(RuntimeError, match="disk full"):
        export_model(model, tmp_path / "a" / "b" / "out")
    assert list(tmp_path.iterdir()) == []  # the parents this call made are gone too


def test_replaces_a_previous_export(tmp_path: Path) -> None:
    model = load_model("flebot2")
    out = tmp_path / "out"
    export_model(model, out, formats="casadi")
    assert {p.suffix for p in out.iterdir()} == {".casadi", ".json"}
    paths = export_model(model, str(out), formats=("c", "c"))
    assert {p.suffix for p in out.iterdir()} == {".c", ".h", ".json"}
    assert {p.name for p in paths} == {p.name for p in out.iterdir()}
    assert json.loads((out / "metadata.json").read_text())["formats"] == ["c"]
    assert leftovers(tmp_path) == []
    empty = tmp_path / "empty"
    empty.mkdir()
    export_model(model, empty, formats=["casadi"])
    assert (empty / "M_full.casadi").is_file()


@pytest.mark.slow
def test_single_link(tmp_path: Path) -> None:
    """The generic path: a model with m = 12 elastic coordinates and an uncoupled block."""
    model = load_model("single_link")
    out = tmp_path / "single_link"
    paths = export_model(model, out)
    items = exported_functions(model)[0]
    assert {item.name for item in items} == expected_names(model)
    assert {p.name for p in paths} == {p.name for p in out.iterdir()}
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["model"] == "single_link" and meta["model_hash"] == model.hash
    assert len(meta["functions"]) == len(items)
    rng = np.random.default_rng(3)
    for item in items:
        assert (out / f"{item.name}.c").is_file() and (out / f"{item.name}.h").is_file()
        g = ca.Function.load(str(out / f"{item.name}.casadi"))
        args = random_inputs(model, item.function, rng)
        assert_same(evaluate(item.function, args), evaluate(g, args), 1e-14, item.name)


def test_subsystem_without_elastic_coordinates(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A mast on a turntable: the joint's block has no elastic coordinate, so no sigma."""
    pytest.importorskip("sympy")
    monkeypatch.setenv("FLEXMODEL_CACHE", str(tmp_path / "cache"))
    desc = tmp_path / "mast.toml"
    desc.write_text(
        'name = "mast"\n'
        'title = "A flexible mast on a turntable"\n'
        "[parameters]\n"
        'l1 = { value = 0.5, unit = "m", doc = "length of the mast" }\n'
        'EI1 = { value = 10.0, unit = "N m^2", doc = "bending stiffness" }\n'
        'm1 = { value = 1.0, unit = "kg", doc = "tip mass" }\n'
        'Ia1 = { value = 0.1, unit = "kg m^2", doc = "turntable inertia" }\n'
        'Lambda1 = { value = 10.0, unit = "N m s/rad", doc = "servo gain" }\n'
        "[[chain]]\n"
        'joint = "theta1"\naxis = "z"\ninertia = "Ia1"\nservo_gain = "Lambda1"\n'
        "[[chain]]\n"
        'link = "link1"\nlength = "l1"\nEI = "EI1"\ntip_mass = "m1"\n'
    )
    model = load_model(desc)
    (s,) = model.subsystem_names
    assert model.subsystem(s).n_elastic == 0 and len(model.uncoupled) == 2
    out = tmp_path / "mast"
    export_model(model, out)
    meta = json.loads((out / "metadata.json").read_text())
    names = {e["name"] for e in meta["functions"]}
    assert names == expected_names(model) - {f"sigma_{s}"}
    assert not (out / f"sigma_{s}.casadi").exists()
    assert len(meta["notes"]) == 1 and f"sigma_{s}" in meta["notes"][0]
    rng = np.random.default_rng(4)
    for item in exported_functions(model)[0]:
        g = ca.Function.load(str(out / f"{item.name}.casadi"))
        args = random_inputs(model, item.function, rng)
        assert_same(evaluate(item.function, args), evaluate(g, args), 1e-14, item.name)


def test_export_notes_the_sigma_of_many_modes():
    """Plumbing: beyond SX_SVD_MODES the exported sigma comes with a note on its sweeps."""
    from flexmodel.analysis.maps import SX_SVD_MODES
    from flexmodel.face.export import exported_functions

    model = flexmodel.load_model("single_link")
    assert model.subsystem("horizontal").n_elastic > SX_SVD_MODES
    _, notes = exported_functions(model)
    assert any("sigma_horizontal" in n and "not to be read" in n for n in notes)
    _, notes = exported_functions(flexmodel.load_model("flebot2"))
    assert notes == []
