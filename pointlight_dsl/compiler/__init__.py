"""Document -> IR: document.py (the walk), figures, checks, expand, estimate."""

from ..moved import names_from

# pointlight_dsl.compiler was one module before the stage folders: its names keep
# working for one release, from document.py, with a warning.
__getattr__ = names_from(__name__, "document")
