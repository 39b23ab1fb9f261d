"""Generated CasADi model code (do not edit; regenerate with `python -m derive`).

Installed as ``flexmodel.generated``; there is no top-level ``generated``.
"""

#: The shipped robot models, one module each.
MODELS = ('arm3', 'flebot2', 'reach3', 'single_link')
