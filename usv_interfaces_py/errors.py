"""Exceptions of ``usv_interfaces_py``: one base class, one subclass per concern."""

from __future__ import annotations

__all__ = ['BagError', 'ConversionError', 'InterfacesError', 'RecorderError']


class InterfacesError(Exception):
    """Base class of every error raised by ``usv_interfaces_py``."""


class ConversionError(InterfacesError, ValueError):
    """A message or array does not have the layout a conversion expects."""


class RecorderError(InterfacesError):
    """Recording to a bag failed (bad path, unknown message type, ...)."""


class BagError(InterfacesError):
    """A bag cannot be read back (missing directory, unknown message type, ...)."""
