"""The Methods section: the text, its citations, and Markdown or LaTeX."""

from ..moved import names_from

# pointlight_dsl.methods was one module before the stage folders: its names keep
# working for one release, from text.py, with a warning.
__getattr__ = names_from(__name__, "text")
