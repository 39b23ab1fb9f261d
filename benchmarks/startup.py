"""How long a ``flexmodel`` command takes from start to exit, against the import floor.

Each command runs ``N`` times as a fresh subprocess (``python -m flexmodel ...``,
the interpreter running this script); the table gives the median wall time
and its ratio to the floor, ``python -c "import numpy, scipy.linalg, casadi"``
(what any command that evaluates a model cannot avoid).  The model's compiled
functions are cached after the first run, so the runs are warm.  Not part of
the installed package::

    python benchmarks/startup.py          # N = 5
    python benchmarks/startup.py --runs 9
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

__all__ = ["CASES", "FLOOR", "median_seconds", "main"]

#: The floor: the imports every model-evaluating command needs.
FLOOR = ("floor: import numpy, scipy.linalg, casadi", ["-c", "import numpy, scipy.linalg, casadi"])

#: (label, arguments of ``python``) of each timed command, FLEBOT II's defaults.
CASES: tuple[tuple[str, list[str]], ...] = (
    FLOOR,
    ("python -c pass", ["-c", "pass"]),
    ("flexmodel --version", ["-m", "flexmodel", "--version"]),
    ("flexmodel models", ["-m", "flexmodel", "models"]),
    ("flexmodel modes", ["-m", "flexmodel", "modes", "--theta2", "30", "--theta3", "40"]),
    ("flexmodel singular", ["-m", "flexmodel", "singular"]),
    ("flexmodel lines --json", ["-m", "flexmodel", "lines", "--json"]),
    ("flexmodel poles", ["-m", "flexmodel", "poles", "--theta2", "30", "--theta3", "40"]),
    ("flexmodel modes --bad (argparse error)", ["-m", "flexmodel", "modes", "--bad"]),
)


def median_seconds(args: list[str], runs: int) -> float:
    """The median wall time [s] of ``runs`` runs of ``python ARGS`` (output discarded).

    Parameters
    ----------
    args : list of str
        The interpreter's arguments.
    runs : int
        How many runs.

    Returns
    -------
    float
        The median [s].
    """
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    """Print the table (Markdown).

    Parameters
    ----------
    argv : list of str, optional
        ``--runs N`` (default 5).

    Returns
    -------
    int
        0.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per command (default 5)")
    runs = parser.parse_args(argv).runs
    for _, args in CASES:  # warm: compiled functions cached, files in the page cache
        subprocess.run(
            [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    floor = median_seconds(FLOOR[1], runs)
    print(f"| command (median of {runs}) | wall [s] | / floor |")
    print("|---|---:|---:|")
    for label, args in CASES:
        t = floor if args is FLOOR[1] else median_seconds(args, runs)
        print(f"| `{label}` | {t:.2f} | {t / floor:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
