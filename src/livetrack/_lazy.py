"""Lazy public names for a package (PEP 562): import a name's module on first access.

A package lists ``name -> module`` in one dict and gets a module-level
``__getattr__`` and ``__dir__`` from :func:`lazy_exports`, so importing the
package imports none of the modules behind its names (numpy, OpenCV, ...).
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False  # not typing.TYPE_CHECKING: importing typing costs milliseconds at startup
if TYPE_CHECKING:
    from collections.abc import Callable, Mapping
    from typing import Any


def lazy_exports(
    package: str, namespace: dict[str, Any], exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package`` that load ``exports`` on demand.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (named in the ``AttributeError``).
    namespace : dict
        The package's ``globals()``; a loaded object is cached there, so the
        next access does not reach ``__getattr__``.
    exports : mapping of str to str
        Public name -> the module that defines it under that name.

    Returns
    -------
    __getattr__, __dir__ : callable
        Assign them to the package's module-level names of the same spelling.
    """

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__
