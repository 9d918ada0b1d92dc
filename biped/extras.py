"""The project's optional dependencies (pyproject extras): a module imported, or one line on how to install it."""

from __future__ import annotations

import importlib
from types import ModuleType


def require(module: str, extra: str, user: str) -> ModuleType:
    """`module` imported; where its package is missing, ModuleNotFoundError saying that `user` needs `extra`.

    A module missing that the package imports from elsewhere is the package's own error, raised as it is.
    """
    package = module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        if (error.name or "").split(".")[0] != package:
            raise
        message = f"{user} needs the {extra} extra: pip install 'biped-lab[{extra}]'"
        raise ModuleNotFoundError(message, name=package) from None
