"""Optional dependencies: import them with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

#: The extra of ``pyproject.toml`` that carries each optional module.
EXTRA_OF = {
    "torch": "learn",
    "scipy": "reproduce",
    "matplotlib": "reproduce",
}


def require(module: str) -> ModuleType:
    """Import ``module`` or raise an ImportError naming the extra that provides it.

    Parameters
    ----------
    module
        A top-level or dotted module name, e.g. ``"torch"`` or ``"matplotlib.pyplot"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as err:
        top = module.split(".")[0]
        extra = EXTRA_OF.get(top, "reproduce")
        raise ImportError(
            f"hrc needs '{top}' for this feature; install it with "
            f"pip install 'hrc[{extra}]' (or pip install {top})"
        ) from err
