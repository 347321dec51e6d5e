import bpy

from ..scene.emission_shown import baked_fire_scale, default_rate_for_size
from ..scene.words import report


class FIRE_OT_rate_for_size(bpy.types.Operator):
    """Set the emitter's glimmer rate to the default's for its fire as big as it is now (the look of the domain's
    reference fire: a larger fire's larger glimmers need fewer per m²), as Quick Fire sets it"""

    bl_idname = "fire.rate_for_size"
    bl_label = "Rate for This Size"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        ob = context.object
        if ob is None or ob.fire.role != "EMITTER":
            return False
        domain = ob.fire.emitter.domain
        return domain is not None and domain.fire.role == "DOMAIN"

    def execute(self, context):
        ob = context.object
        e = ob.fire.emitter
        k = baked_fire_scale(context, e.domain)
        volume = e.emission == "VOLUME"
        rate = default_rate_for_size(k, volume)
        if volume:
            e.volume_glimmer_rate = rate
        else:
            e.glimmer_rate = rate
        per = "m³" if volume else "m²"
        self.report(
            {"INFO"},
            report("A fire {k}× its reference: {rate} per {per} and second", k=f"{k:.3g}", rate=f"{rate:.4g}", per=per),
        )
        return {"FINISHED"}
