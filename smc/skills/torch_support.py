"""Where smc meets PyTorch: the optional import and the device choice.

PyTorch is the optional extra ``smc[deep]``: the core install and every
tabular command work without it. Everything that needs it calls
:func:`require_torch` first, so a missing install is one clear line that
names the extra, never an ``ImportError`` traceback.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from smc.errors import InputError

__all__ = ["DEVICES", "INSTALL_HINT", "has_torch", "require_torch", "resolve_device"]

#: What ``--device`` accepts.
DEVICES = ("cpu", "cuda", "auto")

#: The one-line fix for a missing PyTorch.
INSTALL_HINT = "pip install 'smc[deep]'"


def has_torch() -> bool:
    """Whether PyTorch (and safetensors) can be imported."""
    try:
        require_torch("check")
    except InputError:
        return False
    return True


def require_torch(what: str) -> ModuleType:
    """``torch``, or an InputError saying that ``what`` needs the ``smc[deep]`` extra."""
    try:
        torch = importlib.import_module("torch")
        importlib.import_module("safetensors")
    except ImportError as error:
        raise InputError(f"{what} needs PyTorch, which is not installed ({error.name} is missing)",
                         hint=INSTALL_HINT) from None
    return torch


def resolve_device(name: str) -> Any:
    """The ``torch.device`` for ``cpu``, ``cuda`` or ``auto`` (cuda when there is one).

    Raises:
        InputError: an unknown name, or ``cuda`` on a machine without CUDA.
    """
    torch = require_torch(f"--device {name}")
    if name not in DEVICES:
        raise InputError(f"unknown device {name!r}; expected one of {', '.join(DEVICES)}")
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError("--device cuda: this PyTorch sees no CUDA device", hint="use --device cpu (the default) or auto")
    return torch.device(name)
