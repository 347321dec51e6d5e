import bpy

from ..scene.words import report
from .new_map_texture import EmitterMapOperator


def show_in_texture_properties(screen, texture) -> bool:
    """Pin ``texture`` in a Properties editor of ``screen`` and turn it to the Texture tab (Blender's Texture
    tab lists only the textures of its own users — modifiers, brushes, force fields — so an add-on's texture
    is shown by pinning it). False when the screen has no Properties editor."""
    areas = [area for area in screen.areas if area.type == "PROPERTIES"] if screen is not None else []
    if not areas:
        return False
    # Another Properties editor than the one showing this button, when there are several.
    area = areas[-1]
    space = area.spaces.active
    space.pin_id = texture
    space.use_pin_id = True
    try:
        space.context = "TEXTURE"
    except TypeError:  # the tabs are recomputed at the next redraw, which falls back to the pinned texture's
        pass
    area.tag_redraw()
    return True


class FIRE_OT_edit_map_texture(EmitterMapOperator, bpy.types.Operator):
    """Show the emitter's 3D map texture in the Texture properties (pinned there: unpin to go back)"""

    bl_idname = "fire.edit_map_texture"
    bl_label = "Edit Fire Map in Texture Properties"
    bl_options = {"REGISTER"}

    def execute(self, context):
        emitter = context.object.fire.emitter
        texture = emitter.fuel_texture if self.target == "FUEL" else emitter.propagation_texture
        if texture is None:
            self.report({"ERROR"}, report("The emitter has no such map texture: make one with New"))
            return {"CANCELLED"}
        if not show_in_texture_properties(context.screen, texture):
            self.report(
                {"ERROR"}, report('Open a Properties editor to edit the texture "{name}" in', name=texture.name)
            )
            return {"CANCELLED"}
        return {"FINISHED"}
