"""``python -m derive [--check] [--out DIR]``.

Without ``--check``: derive the model and (re)write ``generated/``.
With ``--check``: generate into a temporary folder and compare byte for byte
with the committed files; exit 1 naming every stale, missing or unexpected
file.  Run from the repository root.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import casadi
import sympy as sp

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "generated"


def _write(sources: dict[str, str], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, text in sources.items():
        (out / name).write_text(text, encoding="utf-8", newline="\n")


def _stamp_versions(path: Path) -> dict[str, str]:
    m = re.search(r"generator (\S+) \| sympy (\S+) \| casadi (\S+)", path.read_text())
    if not m:
        return {}
    return dict(zip(("generator", "sympy", "casadi"), m.groups()))


def check(out: Path) -> int:
    from .generate import GENERATOR_VERSION, build_sources

    with tempfile.TemporaryDirectory() as tmp:
        fresh_dir = Path(tmp)
        _write(build_sources(), fresh_dir)
        fresh = {p.name for p in fresh_dir.glob("*.py")}
        committed = {p.name for p in out.glob("*.py")} if out.is_dir() else set()
        problems = []
        for name in sorted(fresh | committed):
            if name not in committed:
                problems.append(f"{out / name}: missing")
            elif name not in fresh:
                problems.append(f"{out / name}: not produced by the generator")
            elif (fresh_dir / name).read_bytes() != (out / name).read_bytes():
                problems.append(f"{out / name}: stale (differs from a fresh generation)")
    if problems:
        for p in problems:
            print(f"derive --check: {p}", file=sys.stderr)
        stamp = _stamp_versions(out / "flebot2.py") if (out / "flebot2.py").exists() else {}
        now = {
            "generator": GENERATOR_VERSION,
            "sympy": sp.__version__,
            "casadi": casadi.__version__,
        }
        if stamp and stamp != now:
            print(
                f"derive --check: the committed files were made with {stamp}, this "
                f"environment has {now}; install the pinned versions "
                "(pip install -e '.[derive]') before judging freshness",
                file=sys.stderr,
            )
        print("derive --check: run `python -m derive` and commit generated/", file=sys.stderr)
        return 1
    print(f"derive --check: {out} is fresh ({len(fresh)} files)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="verify generated/ is fresh")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    args = parser.parse_args(argv)
    if args.check:
        return check(args.out)
    from .generate import build_sources

    _write(build_sources(verbose=True), args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
