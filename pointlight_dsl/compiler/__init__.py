"""Document -> IR: document.py (the walk), figures, checks, expand, estimate."""

from ..diagnostics import moved_names

# compiler was one module before the stage folders: its names keep working for one release.
__getattr__ = moved_names(__name__, "document")
