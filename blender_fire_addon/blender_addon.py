"""The Blender side of Glimmer Fire: registers properties, operators, panels and handlers, in that
order, and undoes them in reverse."""

import bpy
from bpy.app.handlers import persistent

from . import bake_session, cli_bake, live_preview, menus, operators, panels, properties, settings_presets, viewport

_parts = (properties, operators, settings_presets, menus, panels, viewport, live_preview, cli_bake)


@persistent
def _forget_bake_on_load(*_args):
    # Loading a file removes the bake's modal handler: stop its worker, or no bake could ever start again.
    session = bake_session.active_session()
    if session is not None:
        bake_session.forget_session(session)


def register():
    for part in _parts:
        part.register()
    bpy.app.handlers.load_pre.append(_forget_bake_on_load)


def unregister():
    if _forget_bake_on_load in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_forget_bake_on_load)
    session = bake_session.active_session()
    if session is not None:
        bake_session.forget_session(session)
    for part in reversed(_parts):
        part.unregister()
