"""Lazy re-exports for package ``__init__`` modules: a name's module is imported on first use.

It sits beside the root package, below every layer, so that ``import roadss`` loads nothing
else.
"""

import importlib

__all__ = ["attach"]


def attach(package: str, exports: dict):
    """``(__getattr__, __dir__, __all__)`` for ``package``, re-exporting ``exports``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict
        ``{submodule: [names]}``, submodules relative to the package.

    Returns
    -------
    __getattr__, __dir__ : callable
        The package's module-level hooks.
    __all__ : list of str
        Every exported name.
    """
    where = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name):
        if name in where:
            value = getattr(importlib.import_module(f".{where[name]}", package), name)
            setattr(importlib.import_module(package), name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(vars(importlib.import_module(package))) | set(where))

    return __getattr__, __dir__, list(where)
