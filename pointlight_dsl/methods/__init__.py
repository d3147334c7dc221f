"""The Methods section: the text, its citations, and Markdown or LaTeX."""


def __getattr__(name: str):
    # pointlight_dsl.methods was one module before the stage folders: its names
    # keep working for one release, from text.py, with a warning.
    if name.startswith("__"):
        raise AttributeError(name)
    import importlib
    import warnings

    try:
        value = getattr(importlib.import_module(f"{__name__}.text"), name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    warnings.warn(f"{__name__}.{name} moved to {__name__}.text.{name}; the old path goes in the next release", DeprecationWarning, stacklevel=2)
    return value
