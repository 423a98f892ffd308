"""Whether an optional package is installed, without importing it."""

from __future__ import annotations

import importlib.util

__all__ = ["installed"]


def installed(package: str) -> bool:
    """True when ``package`` can be imported here (:func:`importlib.util.find_spec`; the
    package itself is not imported).

    Parameters
    ----------
    package : str
        An importable top-level name.

    Returns
    -------
    bool

    Examples
    --------
    >>> installed("numpy"), installed("no_such_package_here")
    (True, False)
    """
    try:
        return importlib.util.find_spec(package) is not None
    except (ImportError, ValueError):
        return False
