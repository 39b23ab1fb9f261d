"""The one progress reporter: a tqdm bar, timed steps and notes, all on stderr.

Long work in flexmodel (maps, sweeps, the nonlinear simulation, the
reproduction, designs) reports through :class:`Progress`, so a user sees one
style everywhere and ``progress=False`` silences all of it.  Results never
depend on it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["Progress"]

T = TypeVar("T")


class Progress:
    """Progress of a piece of work, on stderr.

    Parameters
    ----------
    total : int or None
        How many units of work there are (``None``: unknown; no bar).
    desc : str
        What the work is (``"sweep"``).
    unit : str
        What one unit is (``"set"``, ``"%"``).
    enabled : bool
        ``False`` reports nothing.
    delay : float
        Show the bar only once the work has taken this long [s] (quick work
        stays silent).

    Notes
    -----
    :meth:`update` drives a `tqdm <https://tqdm.github.io>`_ bar (rate, time
    left); :meth:`step` runs a labelled step and prints ``[k/total] label ...
    t s`` (for a few long steps of different kinds, where a bar says little);
    :meth:`note` prints a line without breaking a bar.
    """

    def __init__(
        self,
        total: int | None,
        desc: str,
        unit: str = "it",
        enabled: bool = True,
        delay: float = 0.0,
    ) -> None:
        self.total, self.desc, self.unit, self.enabled = total, desc, unit, enabled
        self.delay = delay
        self.k = 0
        self.times: dict[str, float] = {}
        self._bar: Any = None

    def _ensure_bar(self) -> Any:
        if self._bar is None and self.enabled:
            from tqdm import tqdm  # imported with the first bar: most runs show none

            self._bar = tqdm(
                total=self.total, desc=self.desc, unit=self.unit, file=sys.stderr,
                dynamic_ncols=True, leave=True, delay=self.delay,
            )  # fmt: skip
        return self._bar

    def update(self, n: float = 1, postfix: str | None = None) -> None:
        """Advance the bar by ``n`` units.

        Parameters
        ----------
        n : float, optional
            Units of work done (default 1).
        postfix : str, optional
            A short note shown after the bar.
        """
        bar = self._ensure_bar()
        if bar is not None:
            if postfix is not None:
                bar.set_postfix_str(postfix, refresh=False)
            bar.update(n)

    def start(self) -> None:
        """Start the bar's clock now (before the first unit is done)."""
        self._ensure_bar()

    def step(self, label: str, fn: Callable[[], T]) -> T:
        """Run ``fn()`` as the next labelled step; its time goes into :attr:`times` [s].

        Parameters
        ----------
        label : str
            What the step does.
        fn : callable
            The step, called without arguments.

        Returns
        -------
        object
            What ``fn()`` returns.
        """
        self.k += 1
        if self.enabled:
            print(f"[{self.k}/{self.total}] {label} ...", end="", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        self.times[label] = round(dt, 3)
        if self.enabled:
            print(f" {dt:.1f} s", file=sys.stderr, flush=True)
        return out

    def note(self, msg: str) -> None:
        """Print ``desc: msg`` on its own line (above a running bar).

        Parameters
        ----------
        msg : str
            The note.
        """
        if self.enabled:
            from tqdm import tqdm  # as in _ensure_bar

            tqdm.write(f"{self.desc}: {msg}", file=sys.stderr)

    def close(self) -> None:
        """End the bar (a no-op without one)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Timed:
    """``with Timed(label, enabled):`` prints ``label ... t s`` around a block on stderr."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label, self.enabled = label, enabled

    def __enter__(self) -> Timed:
        if self.enabled:
            print(f"{self.label} ...", end="", file=sys.stderr, flush=True)
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.enabled:
            print(f" {time.perf_counter() - self.t0:.1f} s", file=sys.stderr, flush=True)


__all__ += ["Timed"]
