"""Module paths of the previous release (before the stage folders), kept
working for one release: importing one warns and gives the module from its
new place.  The old modules that are now folders of the same name
(compiler, design, methods) forward their names with `names_from`.
"""

from __future__ import annotations

import importlib
import sys
import warnings

PACKAGE = __name__.rpartition(".")[0]

MOVED = {
    "apparatus": "spec.apparatus",
    "basic_import": "historical.basic_import",
    "calls": "spec.calls",
    "checks": "compiler.checks",
    "design_build": "design.build",
    "design_cli": "design.cli",
    "design_paths": "design.paths",
    "estimate": "backends.estimate",
    "expand": "compiler.expand",
    "fastcheck": "spec.fastcheck",
    "figures": "compiler.figures",
    "fit_cli": "fit.cli",
    "fit_period": "fit.period",
    "fit_plot": "fit.plot",
    "fit_spec": "fit.spec",
    "limits": "spec.limits",
    "macros": "spec.macros",
    "methods_citations": "methods.citations",
    "methods_format": "methods.format",
    "parser": "spec.parser",
    "recordings": "fit.recordings",
    "recordings.bvh_file": "fit.recordings.bvh_file",
    "recordings.c3d_file": "fit.recordings.c3d_file",
    "recordings.markers": "fit.recordings.markers",
    "recordings.markers_csv": "fit.recordings.markers_csv",
    "schema": "spec.schema",
    "terak_replay": "historical.terak_replay",
}



def _warn(old: str, new: str) -> None:
    warnings.warn(f"{old} moved to {new}; the old path goes in the next release", DeprecationWarning, stacklevel=3)


class _MovedLoader:
    def __init__(self, new: str):
        self.new = new

    def create_module(self, spec):
        _warn(spec.name, self.new)
        return importlib.import_module(self.new)

    def exec_module(self, module):
        pass


class _MovedFinder:
    @staticmethod
    def find_spec(name, path=None, target=None):
        prefix, _, rest = name.partition(".")
        if prefix != PACKAGE or rest not in MOVED:
            return None
        from importlib.machinery import ModuleSpec

        return ModuleSpec(name, _MovedLoader(f"{PACKAGE}.{MOVED[rest]}"))


def install() -> None:
    """Let the old module paths import (once a process)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())


def names_from(package: str, module: str):
    """A package's ``__getattr__`` that gives ``module``'s names, with a warning.

    For a module of the previous release that is now a folder of its own name:
    ``pointlight_dsl.design.Design`` keeps working, from ``design/model.py``.
    """

    def __getattr__(name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        try:
            value = getattr(importlib.import_module(f"{package}.{module}"), name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        warnings.warn(f"{package}.{name} moved to {package}.{module}.{name}; the old path goes in the next release", DeprecationWarning, stacklevel=2)
        return value

    return __getattr__
