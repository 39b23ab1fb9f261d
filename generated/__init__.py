"""Generated CasADi model code (do not edit; regenerate with `python -m derive`).

Installed as ``flexmodel.generated``; there is no top-level ``generated``.
"""
