"""The Blender side of Glimmer Fire: registers properties, operators, panels, handlers and the command, in
that order, and undoes them in reverse."""

from . import operators, panels, properties, versioning
from .bake import cli, retention, session, unsaved
from .content import settings_presets
from .preview import live

_parts = (properties, versioning, operators, settings_presets, panels, live, session, retention, unsaved, cli)


def register():
    for part in _parts:
        part.register()


def unregister():
    for part in reversed(_parts):
        part.unregister()
