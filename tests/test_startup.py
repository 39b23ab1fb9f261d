"""Plumbing tests of the import structure: a command loads only what it uses.

``flexmodel COMMAND`` builds the parser of that command only and imports its
group module then (``flexmodel.face.cli``); the layers load their re-exports
on first use (``flexmodel.core.lazy``).  These tests check the structure
(which modules a run imports, that every re-exported name is still there and
is the same object, that one command's parser is the full parser's), not the
speed (``benchmarks/startup.py`` measures that).
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys

import pytest

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.lazy import static_exports
from flexmodel.core.loading import load_model
from flexmodel.face.cli import COMMANDS, build_parser

LAZY_LAYERS = ("core", "numerics", "analysis", "control", "dynamics", "shaping", "vsmfc")
GROUPS = ("info", "singular", "loop", "shaper", "simulate", "vsmfc", "studies", "outputs",
          "observe", "identify", "explore", "urdf")  # fmt: skip


def _modules_after(code: str) -> list[str]:
    """The modules a fresh interpreter has imported after running ``code``."""
    script = f"import io, contextlib, json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    )
    return json.loads(out.stdout.splitlines()[-1])


def test_modes_imports_only_what_it_uses_plumbing() -> None:
    mods = _modules_after(
        "from flexmodel.face.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['modes', '--theta2', '30', '--theta3', '40']) == 0"
    )
    heavy = [
        m
        for m in mods
        if m == "scipy.optimize"
        or m.startswith("scipy.optimize.")
        or m.split(".")[0] in ("matplotlib", "sympy", "dask")
    ]
    assert heavy == []
    groups = {f"flexmodel.face.cli.{g}" for g in GROUPS}
    assert sorted(groups & set(mods)) == ["flexmodel.face.cli.info"]
    assert "flexmodel.analysis.controllability" in mods  # the command ran
    # the rest of the library layers are not loaded
    for m in ("flexmodel.control", "flexmodel.dynamics", "flexmodel.shaping", "flexmodel.studies"):
        assert m not in mods
    assert "flexmodel.analysis.singular_trace" not in mods


def test_one_name_loads_its_module_only_plumbing() -> None:
    mods = _modules_after("from flexmodel.analysis import sigma\nimport flexmodel.control")
    assert "flexmodel.analysis.controllability" in mods
    for m in (
        "flexmodel.analysis.singular_trace",
        "flexmodel.analysis.observability",
        "flexmodel.control.pole_maps",
        "flexmodel.control.estimation",
        "scipy.optimize",
    ):
        assert m not in mods


@pytest.mark.parametrize("layer", LAZY_LAYERS)
def test_lazy_reexports_are_complete_plumbing(layer: str) -> None:
    pkg = importlib.import_module(f"flexmodel.{layer}")
    exports = static_exports(pkg.__file__)
    # every name the __init__ imports for mypy is public, and every public name is there
    assert set(exports) <= set(pkg.__all__)
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        if name in exports:
            module, attr = exports[name]
            assert obj is getattr(importlib.import_module(module), attr), name
        assert name in dir(pkg)
    namespace: dict[str, object] = {}
    exec(f"from flexmodel.{layer} import *", namespace)  # noqa: S102 - the star import
    assert set(pkg.__all__) <= set(namespace)
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        pkg.no_such_name  # noqa: B018


def test_submodule_is_an_attribute_plumbing() -> None:
    mods = _modules_after(
        "import flexmodel.analysis as A\nimport flexmodel.core as C\n"
        "assert A.lines.__name__ == 'flexmodel.analysis.lines'\n"
        "assert callable(C.servo_loop) and C.servo_loop.__module__ == 'flexmodel.core.servo_loop'"
    )
    assert "flexmodel.analysis.lines" in mods


def test_one_command_parser_is_the_full_parsers_plumbing() -> None:
    model = load_model("flebot2")
    full = build_parser(model)
    sub = next(a for a in full._actions if a.dest == "command")
    assert list(sub.choices) == list(COMMANDS)
    for name in COMMANDS:
        one = build_parser(model, name)
        one_sub = next(a for a in one._actions if a.dest == "command")
        assert list(one_sub.choices) == [name]
        assert one_sub.choices[name].format_help() == sub.choices[name].format_help(), name
    with pytest.raises(ConfigurationError, match="command must be one of"):
        build_parser(model, "nonsense")


def test_every_command_is_in_the_group_that_defines_it_plumbing() -> None:
    from flexmodel.face import cli

    defined = {
        name: group
        for group in GROUPS
        for name in importlib.import_module(f"flexmodel.face.cli.{group}").COMMANDS
    }
    assert defined == cli._GROUP
    assert sorted(defined) == sorted(COMMANDS)
