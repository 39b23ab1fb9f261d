"""The command-line interface."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import flexmodel
from flexmodel.cli import main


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
    assert data["subsystem"] == "horizontal"
    assert data["theta2_deg"] == -10 and data["theta3_deg"] == 41
    assert data["params"] == flexmodel.Flebot2Params().to_dict()
    modes = flexmodel.subsystem("horizontal").modes(np.radians(-10), np.radians(41))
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
    par = flexmodel.Flebot2Params(EI2=30, m3=0.5)
    assert data["params"]["EI2"] == 30 and data["params"]["m3"] == 0.5
    modes = flexmodel.subsystem("vertical").modes(np.radians(13), np.radians(20), par)
    np.testing.assert_allclose(data["clamped_rad_s"], modes.clamped_rad_s, rtol=1e-15)


def test_modes_table(capsys):
    code, out, _ = run(capsys, "modes", "--theta2", "13", "--theta3", "20", "--set", "GJ2=20")
    assert code == 0
    assert "clamped [rad/s]" in out and "GJ2=20" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "EI4=1"], "unknown parameter 'EI4'"),
        (["--set", "m2=0"], "m2 must be > 0 kg"),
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
