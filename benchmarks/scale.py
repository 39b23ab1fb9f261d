"""How the cost of a model grows with its segments: derive, modes, singular, lines.

``python benchmarks/scale.py [--n 4,8,16,32] [--out FILE.json]`` derives and
analyses three families of descriptions at N segments per link and prints one
table, with every time also as a ratio to FLEBOT II's in the same run:

* ``link``: the shipped single flexible link on its hub (robots/single_link.toml)
  with N segments: 2N elastic coordinates, no configuration (``modes`` only);
* ``boom``: a slewing, luffing crane with one boom of N segments (joints
  about z and y, a tip mass): the slew subsystem has N elastic coordinates
  and depends on the luff angle (singular points, no lines);
* ``jib``: the same crane with a luffing jib of N segments at the boom's tip
  (three joints, 2N elastic coordinates in the slew subsystem, which depends
  on the luff and jib angles: singular lines).

Per model: ``derive`` (a fresh process, wall time and peak memory), then in a
fresh process with an empty cache (``first``) and again in another with the
cache it left (``warm``, what a user sees from the second command on): the
work of ``flexmodel modes`` at one configuration, of ``flexmodel singular``
(the boom: every luff angle; the jib: one cut) and of ``flexmodel lines
--modes 1-3`` (jib only).  Times are wall-clock seconds of the library calls
(the interpreter's start and imports, the same for every model, are not in
them); note the machine's load (printed) when reading them.  No timed
assertions: this is a benchmark.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

BOOM = """
name = "{name}"
title = "slewing luffing crane, boom of {n} segments (benchmark)"
gravity = 9.80665

[parameters]
L1 = {{ value = 10.0, unit = "m", doc = "boom length" }}
EI1 = {{ value = 2.0e6, unit = "N m^2", doc = "boom bending stiffness" }}
GJ1 = {{ value = 1.5e6, unit = "N m^2", doc = "boom torsional stiffness" }}
rho1 = {{ value = 20.0, unit = "kg/m", doc = "boom mass per length" }}
m_j = {{ value = 80.0, unit = "kg", doc = "mass at the boom tip" }}
I1 = {{ value = 500.0, unit = "kg m^2", doc = "slew inertia" }}
I2 = {{ value = 400.0, unit = "kg m^2", doc = "luff inertia" }}
Lambda1 = {{ value = 5000.0, unit = "N m s/rad", doc = "slew servo gain" }}

[[chain]]
joint = "slew"
axis = "z"
inertia = "I1"
servo_gain = "Lambda1"

[[chain]]
joint = "luff"
axis = "y"
inertia = "I2"

[[chain]]
link = "boom"
length = "L1"
EI = "EI1"
GJ = "GJ1"
mass_per_length = "rho1"
tip_mass = "m_j"
segments = {n}
"""

JIB = """
L2 = {{ value = 6.0, unit = "m", doc = "jib length" }}
EI2 = {{ value = 8.0e5, unit = "N m^2", doc = "jib bending stiffness" }}
rho2 = {{ value = 12.0, unit = "kg/m", doc = "jib mass per length" }}
m_tip = {{ value = 50.0, unit = "kg", doc = "hook mass" }}
I3 = {{ value = 100.0, unit = "kg m^2", doc = "jib inertia" }}
"""

JIB_CHAIN = """
[[chain]]
joint = "jibq"
axis = "y"
inertia = "I3"

[[chain]]
link = "jib"
length = "L2"
EI = "EI2"
mass_per_length = "rho2"
tip_mass = "m_tip"
segments = {n}
"""


def description(kind: str, n: int) -> str:
    """The TOML text of the ``link``, the ``boom`` or ``jib`` crane with ``n`` segments per link."""
    if kind == "link":
        text = (ROOT / "robots" / "single_link.toml").read_text(encoding="utf-8")
        text = text.replace("segments = 12", f"segments = {n}")
        return text.replace('name = "single_link"', f'name = "link{n}"', 1)
    text = BOOM.format(name=f"{kind}{n}", n=n)
    if kind == "jib":
        text = text.replace("\n[[chain]]", JIB.format() + "\n[[chain]]", 1)
        text += JIB_CHAIN.format(n=n)
        text = text.replace("boom of", "boom and jib of")
    return text


CHILD = textwrap.dedent(
    """
    import json, math, resource, sys, time
    import flexmodel
    from flexmodel.analysis import modal_coupling, sigma, singular_lines, singular_points
    model = flexmodel.load_model(sys.argv[1])
    kind = sys.argv[2]
    out = {}
    def timed(name, fn):
        t = time.perf_counter(); r = fn(); out[name] = time.perf_counter() - t; return r
    if kind == "flebot2":
        sub, cfg = model.subsystem("horizontal"), {"theta2": math.radians(-10), "theta3": math.radians(41)}
        cut, lines_plane = math.radians(-10), None
    elif kind == "link":  # no configuration: modes only
        sub, cfg, cut = model.subsystem("horizontal"), {}, None
    else:
        sub = model.subsystem("slew")
        cfg = {j: math.radians(30) for j in sub.configuration}
        cut = math.radians(30) if kind == "jib" else None
    def modes():
        sub.modes(cfg); sigma(sub, cfg); modal_coupling(sub, cfg)
    timed("modes", modes)
    if kind != "link":
        timed("singular", lambda: singular_points(sub, cut))
    if kind not in ("boom", "link"):
        modes_ = None if kind == "flebot2" else (1, 2, 3)
        lines = timed("lines", lambda: singular_lines(sub, modes=modes_))
        out["untraced"] = sum(ln.failure is not None for ln in lines)
    out["m"] = sub.n_elastic
    out["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(out))
    """
)

DERIVE = textwrap.dedent(
    """
    import resource, runpy, sys, time
    sys.argv = ["derive", sys.argv[1], "--out", sys.argv[2]]
    t = time.perf_counter()
    try:
        runpy.run_module("derive", run_name="__main__")
    except SystemExit:
        pass
    dt = time.perf_counter() - t
    print(dt, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    """
)


def _env(cache: Path) -> dict[str, str]:
    env = dict(os.environ, FLEXMODEL_CACHE=str(cache), OMP_NUM_THREADS="1")
    env["OPENBLAS_NUM_THREADS"] = "1"
    return env


def _child(args: list[str], cache: Path) -> str:
    r = subprocess.run(
        [sys.executable, "-c", *args], capture_output=True, text=True, env=_env(cache), cwd=ROOT
    )
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    return r.stdout.strip().splitlines()[-1]


def measure(kind: str, n: int | None, work: Path) -> dict[str, object]:
    """Derive (unless FLEBOT II) and analyse one model: first and warm."""
    cache = work / f"cache-{kind}{n or ''}"
    row: dict[str, object] = {"model": kind if n is None else f"{kind} N={n}"}
    if n is None:
        target = "flebot2"
    else:
        toml = work / f"{kind}{n}.toml"
        toml.write_text(description(kind, n))
        dt, rss = map(float, _child([DERIVE, str(toml), str(work)], cache).split())
        row["derive_s"], row["derive_mb"] = dt, rss
        target = str(work / f"{kind}{n}.py")
    for phase in ("first", "warm"):
        out = json.loads(_child([CHILD, target, kind], cache))
        row["m"] = out.pop("m")
        for k, v in out.items():
            row[f"{k}_{phase}" if k not in ("untraced",) else k] = v
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="4,8,16,32", help="segments per link (comma-separated)")
    ap.add_argument("--kinds", default="link,boom,jib", help="model families (link, boom, jib)")
    ap.add_argument("--out", type=Path, help="also write the rows as JSON")
    args = ap.parse_args(argv)
    print(f"load average: {os.getloadavg()[0]:.2f} (2-core machine)", flush=True)
    with tempfile.TemporaryDirectory(prefix="flexmodel-scale-") as tmp:
        work = Path(tmp)
        rows = [measure("flebot2", None, work)]
        ref = rows[0]
        for kind in args.kinds.split(","):
            for n in map(int, args.n.split(",")):
                rows.append(measure(kind, n, work))
                _print_row(rows[-1], ref)
    _print_table(rows, ref)
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))
    return 0


COLS = ["derive_s", "derive_mb", "modes_first", "modes_warm", "singular_first", "singular_warm"]
COLS += ["lines_first", "lines_warm", "rss_mb_warm"]


def _fmt(row: dict[str, object], ref: dict[str, object], col: str) -> str:
    v = row.get(col)
    if not isinstance(v, (int, float)):
        return "-"
    r = ref.get(col)
    ratio = f" ({v / r:.1f}x)" if isinstance(r, (int, float)) and r > 0 and row is not ref else ""
    return f"{v:.2f}{ratio}" if "mb" not in col else f"{v:.0f}"


def _print_row(row: dict[str, object], ref: dict[str, object]) -> None:
    print(
        f"{row['model']}: m = {row['m']}, "
        + ", ".join(f"{c} {_fmt(row, ref, c)}" for c in COLS if c in row),
        flush=True,
    )


def _print_table(rows: list[dict[str, object]], ref: dict[str, object]) -> None:
    head = ["model", "m", *COLS]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        cells = [str(row["model"]), str(row["m"])] + [_fmt(row, ref, c) for c in COLS]
        print("| " + " | ".join(cells) + " |")
    print("(times in s, memory in MB; in brackets the ratio to FLEBOT II's time in this run;")
    print(" lines of the jib: modes 1-3; 'untraced' branches are reported in the JSON)")


if __name__ == "__main__":
    sys.exit(main())
