"""Typed errors of flexmodel (all are ``ValueError`` subclasses)."""

from __future__ import annotations

__all__ = ["FlexmodelError", "ParameterError", "ConfigurationError"]


class FlexmodelError(ValueError):
    """Base class of the errors flexmodel raises for bad input."""


class ParameterError(FlexmodelError):
    """A robot parameter is unknown, non-finite or out of range."""


class ConfigurationError(FlexmodelError):
    """A configuration (joint angles) or a model option is invalid."""
