import bpy

from ..bake.session import BakeSession
from ..scene.domains import context_domain, scene_domains
from ..scene.problems import FireProblem

TIMER_INTERVAL = 0.05
GATHER_BUDGET = 0.03
"""Seconds of scene gathering per timer tick: the worker stays fed and the interface stays responsive."""


def _report_outcome(op, outcome, domain_name=None) -> set:
    """Report how the bake went. FINISHED whenever the domain now shows new frames (so the bake is a step
    Undo can take back), even when it stopped early: the report then says why (an ERROR still fails a script)."""
    changed = {"FINISHED"} if outcome.frames else {"CANCELLED"}
    prefix = f"\"{domain_name}\": " if domain_name else ""
    if outcome.problem:
        kept = (f" Frames {outcome.frames[0]}–{outcome.frames[1]} are kept." if outcome.frames
                else " No frame was finished.")
        op.report({"ERROR"}, prefix + outcome.problem.rstrip(".") + "." + kept)
        return changed
    if outcome.cancelled:
        kept = (f"frames {outcome.frames[0]}–{outcome.frames[1]} are kept" if outcome.frames
                else "no frame was finished")
        op.report({"WARNING"}, f"{prefix}Fire bake cancelled: {kept}")
        return changed
    done = (f"\"{domain_name}\" baked" if domain_name else "Fire baked") + \
        f": frames {outcome.frames[0]}–{outcome.frames[1]}"
    if outcome.warnings:
        op.report({"WARNING"}, f"{done}; " + "; ".join(outcome.warnings))
    else:
        op.report({"INFO"}, done)
    return {"FINISHED"}


class FIRE_OT_bake(bpy.types.Operator):
    """Bake the fire domain: simulate, write one OpenVDB file per frame and keyframe the lights. Esc cancels.
    Headless (blender -b) without a domain name: bakes every fire domain of the scene"""

    bl_idname = "fire.bake"
    bl_label = "Bake Fire"
    # An undo step: Ctrl+Z shows the previous bake again (its folder is kept while Undo can show it, see
    # bake/retention.py), Ctrl+Shift+Z this one.
    bl_options = {"REGISTER", "UNDO"}

    # Hidden: an "Adjust Last Operation" panel would rebake on every change of it.
    domain: bpy.props.StringProperty(
        name="Domain", default="", options={"SKIP_SAVE", "HIDDEN"},
        description="Name of the fire domain to bake (empty: the active object's domain; headless: every "
                    "fire domain of the scene)")

    @classmethod
    def poll(cls, context):
        if bpy.app.background:
            return bool(scene_domains(context.scene))
        return context_domain(context) is not None

    def _start(self, context, threaded):
        domain = context_domain(context, self.domain)
        if domain is None:
            self.report({"ERROR"}, f"\"{self.domain}\" is not a fire domain in this scene" if self.domain
                        else "Select the fire domain to bake")
            return None
        try:
            return BakeSession.start(context, domain, threaded=threaded)
        except FireProblem as exc:
            self.report({"ERROR"}, str(exc))
            return None

    def execute(self, context):
        # Headless (blender -b, the bpy module) and EXEC calls: bake to the end right here, the engine on
        # this thread too (no interface to keep responsive).
        if bpy.app.background and not self.domain:
            return self._bake_every_domain(context)
        session = self._start(context, threaded=False)
        if session is None:
            return {"CANCELLED"}
        return _report_outcome(self, session.run())

    def _bake_every_domain(self, context):
        """A batch bake (``blender -b file.blend --python-expr "bpy.ops.fire.bake()"``): every domain with the
        settings saved in the file, each reported; a failed one does not stop the others."""
        results = []
        for domain in scene_domains(context.scene):
            try:
                session = BakeSession.start(context, domain, threaded=False)
            except FireProblem as exc:
                self.report({"ERROR"}, f"\"{domain.name}\": {exc}")
                results.append({"CANCELLED"})
                continue
            outcome = session.run()
            results.append(_report_outcome(self, outcome, domain.name))
            if outcome.cancelled:  # Ctrl+C stops the whole batch
                break
        # FINISHED when any domain changed (one undo step for the batch); failures are ERROR reports.
        return {"FINISHED"} if any(r == {"FINISHED"} for r in results) else {"CANCELLED"}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        self._session = self._start(context, threaded=True)
        if self._session is None:
            return {"CANCELLED"}
        self._timer = context.window_manager.event_timer_add(TIMER_INTERVAL, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        session = self._session
        if event.type == "ESC" and event.value == "PRESS":
            session.cancel()
        elif event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            if not session.all_gathered:
                session.gather(time_budget=GATHER_BUDGET)
            context.workspace.status_text_set(session.status_text())
            _redraw_fire_panels(context)
            if not session.done:
                return {"RUNNING_MODAL"}
            outcome = session.finish()
        except Exception as exc:  # never leave a bake running without its operator
            session.abandon()
            self._end(context)
            self.report({"ERROR"}, f"The fire bake failed: {type(exc).__name__}: {exc}")
            return {"CANCELLED"}
        self._end(context)
        return _report_outcome(self, outcome)

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)
        _redraw_fire_panels(context)


def _redraw_fire_panels(context):
    screen = context.screen
    if screen is None:
        return
    for area in screen.areas:
        if area.type in {"PROPERTIES", "VIEW_3D"}:
            area.tag_redraw()
