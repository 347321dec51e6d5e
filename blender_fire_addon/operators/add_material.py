import bpy

from ..content import material
from ..scene.domains import context_domain


class FIRE_OT_add_material(bpy.types.Operator):
    """Give the fire domain a new fire material (glowing gas, dark red where thin to yellow-white where dense
    and young)"""

    bl_idname = "fire.add_material"
    bl_label = "New Fire Material"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context_domain(context) is not None

    def execute(self, context):
        domain = context_domain(context)
        mat = material.new_fire_material()
        materials = domain.data.materials
        if len(materials):
            materials[0] = mat
        else:
            materials.append(mat)
        material.set_up_domain(domain)
        return {"FINISHED"}
