"""Designs: condition sets crossed over a base spec (model), their JSON pointers (paths), builds and the command."""

from ..diagnostics import moved_names

# design was one module before the stage folders: its names keep working for one release.
__getattr__ = moved_names(__name__, "model")
