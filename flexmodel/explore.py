"""``flexmodel.explore``: the interactive explorer (see :mod:`flexmodel.face.explore`).

>>> import flexmodel.explore
>>> flexmodel.explore.app("flebot2", theta2=-10, theta3=41)   # doctest: +SKIP

Needs the ``explore`` extra (Panel); :func:`app` and :func:`serve` import it when called.
"""

from __future__ import annotations

from flexmodel.face.explore import app, serve

__all__ = ["app", "serve"]
