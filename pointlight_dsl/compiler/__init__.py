"""Document -> IR: document.py (the walk), figures, checks, expand, estimate."""


def __getattr__(name: str):
    # pointlight_dsl.compiler was one module before the stage folders: its names
    # keep working for one release, from document.py, with a warning.
    if name.startswith("__"):
        raise AttributeError(name)
    import importlib
    import warnings

    try:
        value = getattr(importlib.import_module(f"{__name__}.document"), name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    warnings.warn(f"{__name__}.{name} moved to {__name__}.document.{name}; the old path goes in the next release", DeprecationWarning, stacklevel=2)
    return value
