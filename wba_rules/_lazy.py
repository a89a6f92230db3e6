"""Package attributes resolved on first use (PEP 562), for the packages whose ``__init__`` would otherwise
import everything they name: a command or a plugin that needs one light module does not pay for the rest."""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any, Callable


def lazy_attribute(namespace: dict[str, Any], name: str, lazy: dict[str, str]) -> Any:
    """``name`` of the package whose globals are ``namespace``: from its submodule ``lazy[name]`` (a name
    relative to the package, or absolute when it has a dot), or the submodule ``name`` itself; cached in the
    package. AttributeError otherwise, as for any module."""
    package = namespace["__name__"]
    if name in lazy:
        module = lazy[name] if "." in lazy[name] else f"{package}.{lazy[name]}"
        value = getattr(importlib.import_module(module), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}") is not None:
        value = importlib.import_module(f"{package}.{name}")
    else:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    namespace[name] = value
    return value


def lazy_module(namespace: dict[str, Any],
                lazy: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The package's ``__getattr__`` (see :func:`lazy_attribute`) and ``__dir__`` (its globals and the lazy names):
    ``__getattr__, __dir__ = lazy_module(globals(), _LAZY)``."""

    def __getattr__(name: str) -> Any:
        return lazy_attribute(namespace, name, lazy)

    def __dir__() -> list[str]:
        return sorted({*namespace, *lazy})

    return __getattr__, __dir__
