"""Designs: condition sets crossed over a base spec (model), their JSON pointers (paths), builds and the command."""

from ..moved import names_from

# pointlight_dsl.design was one module before the stage folders: its names keep
# working for one release, from model.py, with a warning.
__getattr__ = names_from(__name__, "model")
