import bpy

from ..bake import retention
from ..bake import state as bake_state
from ..content import embers as ember_object
from ..content import light_rig, shown_size
from ..scene import paths
from ..scene.domains import context_domain
from ..scene.words import report
from .domain_operand import domain_name_property, idle_domain


class FIRE_OT_free_bake(bpy.types.Operator):
    """Delete this domain's baked fire frames, its lights' keyframes and its Embers object (other domains' bakes
    are kept). Frames Undo could bring back are deleted when the file is closed"""

    bl_idname = "fire.free_bake"
    bl_label = "Free Fire Bake"
    bl_options = {"REGISTER", "UNDO"}

    domain: domain_name_property()

    @classmethod
    def poll(cls, context):
        # Greyed out when there is nothing to free (a script naming another domain still may call it).
        domain = context_domain(context)
        return domain is not None and domain.fire.domain.has_bake and not bake_state.is_baking(domain.name)

    def execute(self, context):
        domain = idle_domain(
            self,
            context,
            no_domain="Select the fire domain whose bake to free",
            baking='"{domain}" is baking: cancel the bake (Esc) before freeing it',
        )
        if domain is None:
            return {"CANCELLED"}
        settings = domain.fire.domain
        folders = retention.replaced_bakes(domain, None)
        if settings.bake_directory:
            folders.append(paths.absolute_path(settings.bake_directory))
        cleared = light_rig.clear_light_keyframes(domain)
        volume = domain.data
        volume.filepath = ""
        volume.is_sequence = False
        shown_size.show_at_scale(domain, 1.0)
        ember_object.remove_embers(domain)
        settings.baked_shown_scale, settings.baked_metres_per_unit = 1.0, 0.0
        settings.bake_directory = ""
        settings.baked_frame_start, settings.baked_frame_end = 0, -1
        # After the domain stopped showing them: what Undo can bring back is kept until the file is closed.
        condemned = retention.condemn(domain, folders)
        if condemned.kept:
            message = report(
                'Freed the fire bake of "{domain}": {deleted} bake folders deleted, {kept} kept until '
                "the file is closed (Undo can bring them back), {cleared} lights cleared",
                domain=domain.name,
                deleted=condemned.deleted,
                kept=condemned.kept,
                cleared=cleared,
            )
        else:
            message = report(
                'Freed the fire bake of "{domain}": {deleted} bake folders deleted, {cleared} lights cleared',
                domain=domain.name,
                deleted=condemned.deleted,
                cleared=cleared,
            )
        if condemned.problems:
            self.report({"WARNING"}, f"{message}; " + "; ".join(condemned.problems))
        else:
            self.report({"INFO"}, message)
        return {"FINISHED"}
