import os

import bpy

from ..bake import display, retention
from ..scene.domains import context_domain
from ..scene.problems import FireProblem
from ..scene.units import metres_per_unit
from ..scene.words import report
from .domain_operand import domain_name_property, idle_domain


class FIRE_OT_load_bake(bpy.types.Operator):
    """Show the frames of a bake folder on the fire domain: a bake made on a render farm or with the fire_bake
    command (its lights are keyframed too). Every frame is checked: damaged ones are named, and the frames
    before the first damaged one are shown"""

    bl_idname = "fire.load_bake"
    bl_label = "Load Baked Fire Frames"
    bl_options = {"REGISTER", "UNDO"}

    directory: bpy.props.StringProperty(
        name="Bake Folder", subtype="DIR_PATH", description="The folder holding the bake's fire_####.vdb frames"
    )
    domain: domain_name_property()

    @classmethod
    def poll(cls, context):
        return context_domain(context) is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        domain = idle_domain(
            self,
            context,
            no_domain="Select the fire domain to show the frames on",
            baking='"{domain}" is baking: wait for the bake or cancel it (Esc)',
        )
        if domain is None:
            return {"CANCELLED"}
        folder = os.path.normpath(bpy.path.abspath(self.directory))
        try:
            shown = display.show_bake_folder(context.scene, domain, folder)
        except FireProblem as exc:  # a bad folder, or lights too many to keyframe
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        retention.note_shown(folder)  # Undo can bring the folder back: it is never deleted while it could
        # Shown at another size than its files' (another unit scale): the artist must hear of it (as the panel says).
        resized = shown.size_report(metres_per_unit(context.scene))
        if shown.damaged:
            # The domain changed (FINISHED: an undo step), and the artist must hear of the damage (ERROR).
            self.report({"ERROR"}, shown.damage_report(folder) + (f" It is {resized}" if resized else ""))
        else:
            message = report(
                '"{domain}" shows frames {first}–{last} from "{folder}"',
                domain=domain.name,
                first=shown.first,
                last=shown.last,
                folder=folder,
            )
            self.report({"WARNING"} if resized else {"INFO"}, f"{message}, {resized}" if resized else message)
        return {"FINISHED"}
