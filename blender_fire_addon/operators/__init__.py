"""The fire's operators, one per module; Bake and Resume Fire Bake, one modal bake, share ``bake``.

May import ``properties``, ``bake``, ``preview``, ``content``, ``scene`` and ``core``.
"""

import bpy

from .add_flow_primitive import FIRE_OT_add_flow_primitive
from .add_ignition import FIRE_OT_add_ignition
from .add_material import FIRE_OT_add_material
from .add_preset_fire import FIRE_OT_add_preset_fire
from .bake import FIRE_OT_bake, FIRE_OT_resume_bake
from .domain_preset import FIRE_OT_domain_preset_add
from .edit_map_texture import FIRE_OT_edit_map_texture
from .flame_colour import FIRE_OT_flame_colour
from .free_bake import FIRE_OT_free_bake
from .load_bake import FIRE_OT_load_bake
from .new_map_texture import FIRE_OT_new_map_texture
from .quick_fire import FIRE_OT_quick_fire
from .rate_for_size import FIRE_OT_rate_for_size

classes = (
    FIRE_OT_quick_fire,
    FIRE_OT_add_flow_primitive,
    FIRE_OT_add_ignition,
    FIRE_OT_add_material,
    FIRE_OT_add_preset_fire,
    FIRE_OT_bake,
    FIRE_OT_resume_bake,
    FIRE_OT_free_bake,
    FIRE_OT_load_bake,
    FIRE_OT_new_map_texture,
    FIRE_OT_edit_map_texture,
    FIRE_OT_domain_preset_add,
    FIRE_OT_flame_colour,
    FIRE_OT_rate_for_size,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
