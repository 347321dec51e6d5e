import bpy

from ..scene.domains import linked_domain
from ..scene.words import report

TARGETS = (
    ("FUEL", "Fuel", "The emitter's fuel texture: how much each point inside burns"),
    ("PROPAGATION", "Propagation", "The emitter's propagation texture: when each point inside ignites"),
)


class EmitterMapOperator:
    """What the map texture operators share: which of the active emitter's maps they act on."""

    target: bpy.props.EnumProperty(name="Map", items=TARGETS, default="FUEL")

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.fire.role == "EMITTER"


class FIRE_OT_new_map_texture(EmitterMapOperator, bpy.types.Operator):
    """Give the volume emitter a new procedural 3D texture as its fuel or propagation map (Clouds; change its
    type and settings in the emitter's panel)"""

    bl_idname = "fire.new_map_texture"
    bl_label = "New Fire Map Texture"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        ob = context.object
        label = "Fuel" if self.target == "FUEL" else "Propagation"
        # Procedural, so Blender can evaluate it in 3D (an IMAGE texture without an image would be blank).
        texture = bpy.data.textures.new(f"{ob.name} {label}", "CLOUDS")
        texture.noise_scale = 0.5  # over the emitter's bounds mapped to [-1, 1]: a few blobs across it
        emitter = ob.fire.emitter
        if self.target == "FUEL":
            emitter.fuel_texture = texture
        else:
            emitter.propagation_texture = texture
            emitter.propagation_mode = "TEXTURE"
        emitter.show_map = self.target
        if linked_domain(ob) is None:
            self.report({"WARNING"}, report('"{name}" feeds no fire domain yet', name=ob.name))
        return {"FINISHED"}
