"""A file saved before one of the add-on's defaults changed keeps the fire it had, as Blender's own versioning
keeps an old file's look.

Blender stores only the properties that were set: one never touched reads its current default, so changing a
default would silently change every older file's fire (its flame heights, say) the next time it is baked.
Each object carries the defaults version it was made with (``FireObjectSettings.defaults_version``, stamped
when it gets its role); as a file loads, an object from before a change gets the old default back for each
property it never set, and is stamped with the current version. Properties that were set keep their values.
"""

import bpy
from bpy.app.handlers import persistent

DEFAULTS_VERSION = 1
"""The add-on's defaults now. 1: a new fire burns Heat Release 500 kW/m², following Heskestad's law (issue 27;
0 before, the flames in proportion to the fire's width)."""

CHANGES = ((1, ("domain", "size"), "heat_release", 0.0),)
"""(the version that changed it, the settings group's path under ``Object.fire``, property, its default before)."""


def upgrade(obj) -> list[str]:
    """Give ``obj`` the defaults of the version it was made with where it never set them; stamp it. The
    properties given back, as ``group.property`` names."""
    settings = obj.fire
    made_with = settings.defaults_version
    restored = []
    for version, path, name, before in CHANGES:
        if made_with >= version:
            continue
        group = settings
        for part in path:
            group = getattr(group, part)
        if not group.is_property_set(name):
            setattr(group, name, before)
            restored.append(".".join([*path, name]))
    if made_with < DEFAULTS_VERSION:
        settings.defaults_version = DEFAULTS_VERSION
    return restored


def upgrade_file() -> int:
    """Upgrade every local object of the open file; how many got an old default back."""
    upgraded = 0
    for obj in bpy.data.objects:
        # Objects that are nothing to the fire are left alone (no data written on every object of a big set);
        # one that gets a role later is a new one (properties._role_changed stamps it).
        if obj.library is None and obj.fire.role != "NONE" and obj.fire.defaults_version < DEFAULTS_VERSION:
            upgraded += bool(upgrade(obj))
    return upgraded


@persistent
def _on_load_post(*_args):
    upgrade_file()


def register():
    bpy.app.handlers.load_post.append(_on_load_post)
    try:
        upgrade_file()  # the file that is open as the extension is enabled
    except AttributeError:  # bpy.data restricted while Blender starts: load_post comes with the file
        pass


def unregister():
    while _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
