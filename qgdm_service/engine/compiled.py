"""Importing a module of compiled loops (numba, the ``fast`` extra) on request, timed.

The engine's QRE loops and the world's payoff loops are each loaded once per process, before
a request's clock starts; without numba each side keeps its Python or numpy formulation.
"""

from __future__ import annotations

import importlib
from time import perf_counter
from types import ModuleType


def import_compiled(name: str, package: str) -> tuple[ModuleType | bool, float]:
    """The module ``name`` (relative to ``package``), or False if it cannot be imported (no
    numba), and the seconds the import took."""
    started = perf_counter()
    try:
        module: ModuleType | bool = importlib.import_module(name, package)
    except ImportError:
        module = False
    return module, perf_counter() - started
