"""Fire › Look › Flame Colour: a wood fire's ramp or premixed gas's blue one (``content.flame_colour``)."""

import bpy

from ..content import flame_colour, material
from ..scene.words import report
from .domain_operand import domain_name_property, idle_domain


class FIRE_OT_flame_colour(bpy.types.Operator):
    """Colour the fire's flame as wood burns (glowing soot) or as premixed gas does (blue)"""

    bl_idname = "fire.flame_colour"
    bl_label = "Flame Colour"
    bl_options = {"REGISTER", "UNDO"}

    domain: domain_name_property()
    colour: bpy.props.EnumProperty(name="Flame Colour", items=flame_colour.FLAME_COLOUR_ITEMS, default="WOOD")

    def execute(self, context):
        domain = idle_domain(
            self, context, no_domain="Select a fire domain", baking='"{domain}" is baking: wait for it or cancel it'
        )
        if domain is None:
            return {"CANCELLED"}
        mat = material.domain_material(domain)
        if material.COLOUR_NODE not in material.look_nodes(mat):
            self.report({"ERROR"}, report('"{domain}" has no fire material to colour', domain=domain.name))
            return {"CANCELLED"}
        flame_colour.set_flame_colour(mat, self.colour)
        return {"FINISHED"}
