import bpy

from ..bake import retention
from ..bake import state as bake_state
from ..build import light_rig
from ..scene import paths
from ..scene.domains import context_domain


class FIRE_OT_free_bake(bpy.types.Operator):
    """Delete this domain's baked fire frames and its lights' keyframes (other domains' bakes are kept). Frames
    Undo could bring back are deleted when the file is closed"""

    bl_idname = "fire.free_bake"
    bl_label = "Free Fire Bake"
    bl_options = {"REGISTER", "UNDO"}

    domain: bpy.props.StringProperty(
        name="Domain", default="", options={"SKIP_SAVE"},
        description="Name of the fire domain (empty: the active object's domain)")

    @classmethod
    def poll(cls, context):
        return context_domain(context) is not None

    def execute(self, context):
        domain = context_domain(context, self.domain)
        if domain is None:
            self.report({"ERROR"}, "Select the fire domain whose bake to free")
            return {"CANCELLED"}
        if bake_state.is_baking(domain.name):
            self.report({"ERROR"}, f"\"{domain.name}\" is baking: cancel the bake (Esc) before freeing it")
            return {"CANCELLED"}
        settings = domain.fire.domain
        folders = retention.replaced_bakes(domain, None)
        if settings.bake_directory:
            folders.append(paths.absolute_path(settings.bake_directory))
        cleared = light_rig.clear_light_keyframes(domain)
        volume = domain.data
        volume.filepath = ""
        volume.is_sequence = False
        settings.bake_directory = ""
        settings.baked_frame_start, settings.baked_frame_end = 0, -1
        # After the domain stopped showing them: what Undo can bring back is kept until the file is closed.
        condemned = retention.condemn(domain, folders)
        them = "it" if condemned.kept == 1 else "them"
        kept = (f", {condemned.kept} kept until the file is closed (Undo can bring {them} back)" if condemned.kept
                else "")
        message = (f"Freed the fire bake of \"{domain.name}\": {condemned.deleted} bake folder"
                   f"{'' if condemned.deleted == 1 else 's'} deleted{kept}, {cleared} lights cleared")
        if condemned.problems:
            self.report({"WARNING"}, f"{message}; " + "; ".join(condemned.problems))
        else:
            self.report({"INFO"}, message)
        return {"FINISHED"}
