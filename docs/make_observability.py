"""Sensor placement for FLEBOT II (``python docs/make_observability.py``, from the repository root).

Writes ``docs/figures/flebot2_observability.png`` (the controllability lines and the
unobservable lines of the encoder and of the root strain gauges, horizontal subsystem) and
``docs/figures/flebot2_sensor_placement.json``: for each candidate sensor set, where it is
blind to a vibration mode on the whole workspace (both subsystems; the horizontal one on
the torus of (theta2, theta3), the vertical one along theta3), as
docs/user-guide/observability.md reports it.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "figures"

import flexmodel  # noqa: E402
from flexmodel.analysis.lines import lines_json  # noqa: E402
from flexmodel.analysis.observability import (  # noqa: E402
    unobservable_lines,
    unobservable_points,
    unobservable_set_points,
)
from flexmodel.core.sensors import output_matrices  # noqa: E402
from flexmodel.face.figures import observability_lines_figure  # noqa: E402

ENCODERS = ["coord:theta1", "coord:theta2", "coord:theta3"]
STRAIN = ["strain:link2:y", "strain:link2:x", "strain:link3:y", "strain:link3:x"]
ACCEL = ["accel:link3:x", "accel:link3:y", "accel:link3:z"]
#: The candidate sets: a root strain gauge per flexible link measures both bending planes.
SETS = {
    "encoders": ENCODERS,
    "encoders + root strain gauges": ENCODERS + STRAIN,
    "encoders + root strain gauges + tip accelerometer": ENCODERS + STRAIN + ACCEL,
}


def _moving(sub: flexmodel.Subsystem, specs: list[str]) -> list[str]:
    """The sensors of a set that move in the subsystem (a nonzero row at a generic point)."""
    Cq, Cv, Ca = output_matrices(sub, specs, sub.model.plane().theta(0.37, 1.13))
    return [s for s, r in zip(specs, abs(Cq) + abs(Cv) + abs(Ca)) if r.any()]


def placement(model: flexmodel.Model) -> dict[str, object]:
    """Where each candidate set is blind, per subsystem."""
    h, v = model.subsystem("horizontal"), model.subsystem("vertical")
    out: dict[str, object] = {}
    for name, specs in SETS.items():
        hs, vs = _moving(h, specs), _moving(v, specs)
        row: dict[str, object] = {"horizontal_sensors": hs, "vertical_sensors": vs}
        if len(hs) == 1:
            # every 10th point of each piece: the figure holds the full lines
            row["horizontal_lines"] = [
                {k: (np.round(v[::10], 3).tolist() if k != "mode" else v) for k, v in pc.items()}
                for pc in lines_json(unobservable_lines(h, hs[0]))
            ]
            row["horizontal_points"] = []
        else:
            row["horizontal_lines"] = []
            row["horizontal_points"] = [
                {"mode": p.mode, "theta2_deg": math.degrees(p.angles[0]),
                 "theta3_deg": math.degrees(p.angles[1])}
                for p in unobservable_set_points(h, hs)
            ]  # fmt: skip
        row["vertical_points"] = [
            {"mode": p.mode, "theta3_deg": math.degrees(p.angles[0])}
            for p in unobservable_points(v, vs)
        ]
        row["sees_every_mode_everywhere"] = not (
            row["horizontal_lines"] or row["horizontal_points"] or row["vertical_points"]
        )
        out[name] = row
    return out


def main() -> int:
    model = flexmodel.load_model("flebot2")
    OUT.mkdir(exist_ok=True)
    res = placement(model)
    (OUT / "flebot2_sensor_placement.json").write_text(json.dumps(res, indent=1) + "\n")
    for name, row in res.items():
        print(
            f"{name}: every mode everywhere = {row['sees_every_mode_everywhere']}; "  # type: ignore[index]
            f"{len(row['horizontal_lines'])} line pieces, "  # type: ignore[index, arg-type]
            f"{len(row['horizontal_points'])} horizontal points, "  # type: ignore[index, arg-type]
            f"{len(row['vertical_points'])} vertical points"  # type: ignore[index, arg-type]
        )
    fig = observability_lines_figure(
        model.subsystem("horizontal"),
        ["coord:theta1", "strain:link2:y", "strain:link3:y"],
        sets={"encoder + link-2 gauge": ["coord:theta1", "strain:link2:y"]},
    )
    fig.savefig(OUT / "flebot2_observability.png", dpi=110, bbox_inches="tight")
    return 0


if __name__ == "__main__":
    sys.exit(main())
