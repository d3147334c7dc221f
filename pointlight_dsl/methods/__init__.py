"""The Methods section: the text, its citations, and Markdown or LaTeX."""

from ..diagnostics import moved_names

# methods was one module before the stage folders: its names keep working for one release.
__getattr__ = moved_names(__name__, "text")
