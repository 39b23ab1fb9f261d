"""Symbolic derivation of the flexmodel robot models (development tool).

``python -m derive`` writes the committed modules in ``generated/``;
``python -m derive --check`` verifies that they are fresh.  Needs SymPy (the
``derive`` extra); the runtime package ``flexmodel`` does not.
"""
