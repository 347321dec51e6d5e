import bpy
from mathutils import Vector

from ..build import domain as domain_setup
from ..scene.words import report


def _world_bounds(objects):
    lo = Vector((float("inf"),) * 3)
    hi = -lo
    for obj in objects:
        for corner in obj.bound_box:
            co = obj.matrix_world @ Vector(corner)
            lo = Vector(map(min, lo, co))
            hi = Vector(map(max, hi, co))
    return lo, hi


class FIRE_OT_quick_fire(bpy.types.Operator):
    """Set the selected meshes on fire: a fire domain around them, with its material and lights, ready to bake
    (like Quick Smoke)"""

    bl_idname = "fire.quick_fire"
    bl_label = "Quick Fire"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        selected = list(context.selected_objects)
        meshes = [ob for ob in selected if ob.type == "MESH" and len(ob.data.polygons) > 0]
        skipped = [ob for ob in selected if ob not in meshes]
        if not meshes:
            if len(skipped) == 1:
                self.report({"ERROR"}, report("Nothing to set on fire: \"{name}\" is not a mesh with faces",
                                              name=skipped[0].name))
            elif skipped:
                self.report({"ERROR"}, report("Nothing to set on fire: {names} are not meshes with faces",
                                              names=", ".join(f"\"{ob.name}\"" for ob in skipped[:4])))
            else:
                self.report({"ERROR"}, report("Select at least one mesh object to set on fire"))
            return {"CANCELLED"}

        lo, hi = _world_bounds(meshes)
        # Sized like Quick Smoke: a margin around the emitters and room for the flames above them.
        domain = domain_setup.new_domain(context, context.collection, "Fire",
                                         location=(lo + hi) / 2 + Vector((0.0, 0.0, 1.0)),
                                         scale=(hi - lo) / 2 + Vector((1.0, 1.0, 2.0)), emitters=meshes)

        for ob in selected:
            ob.select_set(False)
        domain.select_set(True)
        context.view_layer.objects.active = domain
        if skipped:
            names = ", ".join(f"\"{ob.name}\"" for ob in skipped[:4]) + (" …" if len(skipped) > 4 else "")
            self.report({"WARNING"}, report("Only meshes with faces can burn; skipped {names}", names=names))
        return {"FINISHED"}
