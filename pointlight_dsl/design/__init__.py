"""Designs: condition sets crossed over a base spec (model), their JSON pointers (paths), builds and the command."""


def __getattr__(name: str):
    # pointlight_dsl.design was one module before the stage folders: its names
    # keep working for one release, from model.py, with a warning.
    if name.startswith("__"):
        raise AttributeError(name)
    import importlib
    import warnings

    try:
        value = getattr(importlib.import_module(f"{__name__}.model"), name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    warnings.warn(f"{__name__}.{name} moved to {__name__}.model.{name}; the old path goes in the next release", DeprecationWarning, stacklevel=2)
    return value
