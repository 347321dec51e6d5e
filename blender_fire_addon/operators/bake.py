import bpy

from ..bake.session import BakeSession
from ..bake.shown import can_resume
from ..scene import paths
from ..scene.domains import context_domain, scene_domains
from ..scene.problems import FireProblem
from ..scene.words import report

TIMER_INTERVAL = 0.05
GATHER_BUDGET = 0.03
"""Seconds of scene gathering per timer tick: the worker stays fed and the interface stays responsive."""


def _report_outcome(op, outcome, domain_name="") -> set:
    """Report how the bake went. FINISHED whenever the domain now shows new frames (so the bake is a step Undo
    can take back), even when it stopped early: the report then says why (an ERROR still fails a script)."""

    def say(kind, message, **values):
        text = report(message, **values)
        op.report(kind, report('"{domain}": {text}', domain=domain_name, text=text) if domain_name else text)

    changed = {"FINISHED"} if outcome.frames else {"CANCELLED"}
    frames = {"first": outcome.frames[0], "last": outcome.frames[1]} if outcome.frames else {}
    if outcome.problem:
        if frames:
            say({"ERROR"}, "{problem}. Frames {first}–{last} are kept.", problem=outcome.problem.rstrip("."), **frames)
        else:
            say({"ERROR"}, "{problem}. No frame was finished.", problem=outcome.problem.rstrip("."))
        return changed
    if outcome.cancelled:
        if frames:
            say({"WARNING"}, "Fire bake cancelled: frames {first}–{last} are kept (Resume continues it)", **frames)
        else:
            say({"WARNING"}, "Fire bake cancelled: no frame was finished")
        return changed
    if paths.is_temporary(outcome.folder):
        say(
            {"WARNING"},
            "Fire baked: frames {first}–{last}, into a temporary folder (the file is not saved): "
            "save the file to keep the bake beside it",
            **frames,
        )
    elif domain_name:  # one of a batch: the domain's name leads
        kind = {"WARNING"} if outcome.warnings else {"INFO"}
        text = report('"{domain}" baked: frames {first}–{last}', domain=domain_name, **frames)
        op.report(kind, "; ".join((text, *outcome.warnings)))
    else:
        kind = {"WARNING"} if outcome.warnings else {"INFO"}
        op.report(kind, "; ".join((report("Fire baked: frames {first}–{last}", **frames), *outcome.warnings)))
    return {"FINISHED"}


class _FireBake:
    """What Bake and Resume share: the modal bake, its progress and its reports (a mixin: Blender does not
    let one registered operator class derive from another)."""

    # Hidden: an "Adjust Last Operation" panel would rebake on every change of it.
    domain: bpy.props.StringProperty(
        name="Domain",
        default="",
        options={"SKIP_SAVE", "HIDDEN"},
        description="Name of the fire domain to bake (empty: the active object's domain; headless: every "
        "fire domain of the scene)",
    )

    def _start(self, context, threaded):
        domain = context_domain(context, self.domain)
        if domain is None:
            self.report(
                {"ERROR"},
                report('"{name}" is not a fire domain in this scene', name=self.domain)
                if self.domain
                else report("Select the fire domain to bake"),
            )
            return None
        try:
            session = BakeSession.start(context, domain, threaded=threaded, resume=self.resume)
        except FireProblem as exc:
            self.report({"ERROR"}, str(exc))
            return None
        if paths.is_temporary(session.folder):
            self.report(
                {"WARNING"},
                report(
                    'The file is not saved: "{domain}" bakes into the temporary folder "{folder}", which Blender '
                    "deletes when it quits. Saving the file moves the bake beside it",
                    domain=domain.name,
                    folder=session.folder,
                ),
            )
        elif session.resumed_from is not None:
            self.report(
                {"INFO"},
                report(
                    '"{domain}": resuming from the saved state of frame {frame}',
                    domain=domain.name,
                    frame=session.resumed_from,
                ),
            )
        for warning in session.start_warnings():
            self.report({"WARNING"}, warning)
        return session

    def execute(self, context):
        # Headless (blender -b, the bpy module) and EXEC calls: bake to the end right here, the engine on
        # this thread too (no interface to keep responsive).
        if bpy.app.background and not self.domain and not self.resume:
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
                self.report({"ERROR"}, report('"{domain}": {problem}', domain=domain.name, problem=str(exc)))
                results.append({"CANCELLED"})
                continue
            for warning in session.start_warnings():
                self.report({"WARNING"}, report('"{domain}": {warning}', domain=domain.name, warning=warning))
            outcome = session.run()
            results.append(_report_outcome(self, outcome, domain_name=domain.name))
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
            session.show_progress()
            context.workspace.status_text_set(session.status_text())
            _redraw_fire_panels(context)
            if not session.done:
                return {"RUNNING_MODAL"}
            outcome = session.finish()
        except Exception as exc:  # never leave a bake running without its operator
            session.abandon()
            self._end(context)
            self.report({"ERROR"}, report("The fire bake failed: {error}", error=f"{type(exc).__name__}: {exc}"))
            return {"CANCELLED"}
        self._end(context)
        return _report_outcome(self, outcome)

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)
        _redraw_fire_panels(context)


class FIRE_OT_bake(_FireBake, bpy.types.Operator):
    """Bake the fire domain: simulate, write one OpenVDB file per frame and keyframe the lights. Esc cancels.
    Headless (blender -b) without a domain name: bakes every fire domain of the scene"""

    bl_idname = "fire.bake"
    bl_label = "Bake Fire"
    # An undo step: Ctrl+Z shows the previous bake again (its folder is kept while Undo can show it, see
    # bake/retention.py), Ctrl+Shift+Z this one.
    bl_options = {"REGISTER", "UNDO"}

    resume: bpy.props.BoolProperty(
        name="Resume",
        default=False,
        options={"SKIP_SAVE"},
        description="Continue the domain's cancelled bake from its newest saved state, into the same folder "
        "(the Resume Fire Bake operator)",
    )

    @classmethod
    def poll(cls, context):
        if bpy.app.background:
            return bool(scene_domains(context.scene))
        return context_domain(context) is not None


class FIRE_OT_resume_bake(_FireBake, bpy.types.Operator):
    """Resume the fire bake: continue the domain's cancelled bake from its newest saved state, into the same
    folder, up to its last frame"""

    bl_idname = "fire.resume_bake"
    bl_label = "Resume Fire Bake"
    bl_options = {"REGISTER", "UNDO"}

    resume: bpy.props.BoolProperty(name="Resume", default=True, options={"HIDDEN", "SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        domain = context_domain(context)
        return domain is not None and can_resume(context.scene, domain)


def _redraw_fire_panels(context):
    screen = context.screen
    if screen is None:
        return
    for area in screen.areas:
        if area.type in {"PROPERTIES", "VIEW_3D"}:
            area.tag_redraw()
