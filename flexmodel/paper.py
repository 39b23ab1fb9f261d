"""Numbers quoted by the paper that the reproduction checks against."""

from __future__ import annotations

#: The configurations of the experiments of Section 5, (theta2, theta3) [deg]:
#: A near a line where mode 1 is uncontrollable, B near one of mode 2.
POINTS: dict[str, tuple[float, float]] = {"A": (-10.0, 41.0), "B": (13.0, 20.0)}
