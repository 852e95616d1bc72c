"""Use a compiled step module only while its source is the one it was compiled from.

Installing compiles the simulation's per-step modules with Cython (``setup.py``, ``STEP_MODULES``)
and records the SHA-256 of each source in ``compiled_sources.json`` beside this file. Python
prefers a compiled module to its ``.py``, so in a checkout installed for development (``pip install
-e``) a module edited after the build would still run its old compiled code. :func:`install` puts
a finder in front of the import system that loads such a module from its source instead, so a
checkout always runs what its sources say; reinstalling (``make compile``) compiles it again.

``HARVEST_BT_PURE_PYTHON=1`` in the environment runs every one of them from its source (to step
through a model in a debugger, or to compare the two).
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

MANIFEST = Path(__file__).with_name("compiled_sources.json")
PURE_PYTHON = "HARVEST_BT_PURE_PYTHON"


def recorded_sources(manifest: Path = MANIFEST) -> dict[str, str]:
    """Module name -> SHA-256 of the source it was compiled from (empty: nothing was compiled)."""
    try:
        return dict(json.loads(manifest.read_text(encoding="utf-8")))
    except (OSError, ValueError):
        return {}


def _digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


class FreshCompiledOnly(importlib.abc.MetaPathFinder):
    """Finds a compiled module of the package as usual, but from its ``.py`` where that is not the
    source it was compiled from (a module no longer recorded: any source), or, with ``pure``, always."""

    def __init__(self, recorded: dict[str, str], pure: bool = False) -> None:
        self.recorded, self.pure = recorded, pure

    def find_spec(self, fullname: str, path: Sequence[str] | None, target: object = None):
        if path is None or not fullname.startswith("harvest_bt."):
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        if spec is None or not isinstance(spec.loader, importlib.machinery.ExtensionFileLoader):
            return None                     # not compiled: the usual import finds the .py
        source = Path(spec.origin).with_name(fullname.rpartition(".")[2] + ".py")
        digest = _digest(source)
        if digest is None or (not self.pure and digest == self.recorded.get(fullname)):
            return None                     # compiled from this very source (or shipped without it)
        return importlib.util.spec_from_file_location(fullname, source)


def install() -> None:
    """Put the finder first in ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, FreshCompiledOnly) for finder in sys.meta_path):
        pure = os.environ.get(PURE_PYTHON) == "1"
        sys.meta_path.insert(0, FreshCompiledOnly(recorded_sources(), pure))


def compiled_modules() -> dict[str, bool]:
    """Each recorded step module: is it running compiled now? (imports them)"""
    state = {}
    for name in recorded_sources():
        module = importlib.import_module(name)
        state[name] = isinstance(getattr(module, "__loader__", None), importlib.machinery.ExtensionFileLoader)
    return state
