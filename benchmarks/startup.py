"""How long a ``flexmodel`` command takes from start to exit, against the import floor.

Each command runs ``N`` times as a fresh subprocess (``python -m flexmodel ...``,
the interpreter running this script); the table gives the median wall time
and its ratio to the floor, ``python -c "import numpy, scipy.linalg, casadi"``
(what any command that evaluates a model cannot avoid).  The model's compiled
functions are cached after the first run, so the runs are warm.  Not part of
the installed package::

    python benchmarks/startup.py          # N = 5
    python benchmarks/startup.py --runs 9
    python benchmarks/startup.py --before /tmp/old   # also an older source tree

With ``--before DIR`` (a copy of an older ``flexmodel`` source tree, e.g.
``git archive OLD | tar -x -C DIR``), every command also runs with ``DIR``
first on ``PYTHONPATH``, interleaved run by run with the current tree, and
the table has both columns.
"""

from __future__ import annotations

import argparse
import os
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
    ("flexmodel singular --theta2 0", ["-m", "flexmodel", "singular", "--theta2", "0"]),
    ("flexmodel lines --json", ["-m", "flexmodel", "lines", "--json"]),
    ("flexmodel poles", ["-m", "flexmodel", "poles", "--theta2", "30", "--theta3", "40"]),
    ("flexmodel modes --bad (argparse error)", ["-m", "flexmodel", "modes", "--bad"]),
)


def median_seconds(args: list[str], runs: int, env: dict[str, str] | None = None) -> float:
    """The median wall time [s] of ``runs`` runs of ``python ARGS`` (output discarded).

    Parameters
    ----------
    args : list of str
        The interpreter's arguments.
    runs : int
        How many runs.
    env : dict, optional
        The environment of the runs (default: this process's).

    Returns
    -------
    float
        The median [s].
    """
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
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
    parser.add_argument("--before", metavar="DIR", help="an older source tree to compare")
    opts = parser.parse_args(argv)
    envs = {"after": None}
    if opts.before:
        old = dict(os.environ)
        old["PYTHONPATH"] = os.pathsep.join([opts.before, *filter(None, [old.get("PYTHONPATH")])])
        envs = {"before": old, "after": None}
    for _, args in CASES:  # warm: compiled functions cached, files in the page cache
        for env in envs.values():
            subprocess.run(
                [sys.executable, *args],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
    # round by round, every command once in each tree: a busy spell of the machine falls on all
    samples: dict[tuple[str, str], list[float]] = {}
    for _ in range(opts.runs):
        for label, args in CASES:
            for k, env in envs.items():
                if args is FLOOR[1] and k != "after":
                    continue  # the floor is the same in both
                samples.setdefault((label, k), []).append(median_seconds(args, 1, env))
    floor = statistics.median(samples[(FLOOR[0], "after")])
    heads = " | ".join(f"{k} [s] | {k} / floor" for k in envs)
    print(f"| command (median of {opts.runs}) | {heads} |")
    print("|---|" + "---:|---:|" * len(envs))
    for label, _ in CASES:
        cells = [
            statistics.median(samples.get((label, k), samples[(label, "after")])) for k in envs
        ]
        row = " | ".join(f"{t:.2f} | {t / floor:.2f}" for t in cells)
        print(f"| `{label}` | {row} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
