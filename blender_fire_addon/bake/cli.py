"""The ``fire_bake`` command: bake the fire of a .blend from the command line, for batch jobs and render farms.

    blender -c fire_bake scene.blend --domain Fire --frames 41-80 --output /farm/fire/

It opens the file, bakes with the settings saved in it and writes progress and problems to stderr. Exit
codes: 0 when every bake finished, 1 when one failed or was cancelled (or ``--load`` found damaged frames or
could not show them), 2 for a usage error (bad arguments, no such file, domain or ``--load`` folder, or a
``--load`` folder that holds no bake: no bake.json or no frames), 130 after a second Ctrl+C
(``interrupt``). Registered with ``bpy.utils.register_cli_command`` (Blender 4.2+); ``main`` is the handler
and takes the arguments after the command's name.
"""

import argparse
import os
import re
import sys
import time

import bpy

from ..scene.checks import MAX_FRAME
from ..scene.domains import scene_domains
from ..scene.problems import FireProblem
from ..scene.units import metres_per_unit
from . import display
from .interrupt import EXIT_INTERRUPTED
from .session import BakeSession

COMMAND = "fire_bake"
PROG = f"blender -c {COMMAND}"
EXIT_DONE, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
REPLAY_REPORT_SECONDS = 10.0
"""How often a part that simulates the frames before it says how far it is (a part far past the start replays
for hours)."""

DESCRIPTION = """\
Bake Glimmer Fire domains of a .blend file, with the settings saved in it.

Each frame is written as it is baked: fire_NNNN.vdb (the volume), lights_NNNN.npz (the fire's lights) and
state_NNNN.npz (the simulation after that frame). The simulation always starts at the domain's first
frame, so a part of the frame range (--frames 41-80) gives exactly the frames a full bake would: a render
farm splits a bake into parts that run at the same time, all writing into one --output folder. A part
resumes from the saved state of the frame before it when that frame is already in the folder; otherwise
it simulates the frames before it again without writing them."""

EPILOG = f"""\
examples:
  bake every domain into its cache folder (the file is not changed):
    {PROG} shot.blend
  bake one domain, then save the file showing it:
    {PROG} shot.blend --domain Fire --save
  a farm: parts of one bake, on any machines, into one folder; then show them in the file:
    {PROG} shot.blend --domain Fire --frames 1-40 --output //farm_fire/
    {PROG} shot.blend --domain Fire --frames 41-80 --output //farm_fire/
    {PROG} shot.blend --domain Fire --output //farm_fire/ --load --save

exit status:
  {EXIT_DONE}    every bake finished
  {EXIT_FAILED}    a bake failed or was cancelled (the first Ctrl+C), or --load found damaged frames or could
       not show them; the reason is on stderr, and with --save the file is left as it was
  {EXIT_USAGE}    a usage error: bad arguments, no such file, domain or --load folder, or a --load folder
       that holds no bake (no bake.json or no frames)
  {EXIT_INTERRUPTED}  stopped at once by a second Ctrl+C (the frames written before are whole)"""


class UsageError(Exception):
    """Bad arguments or input: the message says what to change."""


class _ParserExit(Exception):
    def __init__(self, status):
        super().__init__(status)
        self.status = status


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of ending the process: the command runs inside Blender."""

    def error(self, message):
        raise UsageError(message)

    def exit(self, status=0, message=None):
        if message:
            self._print_message(message, sys.stderr)
        raise _ParserExit(status)


def _frame_range(text):
    match = re.fullmatch(r"\s*(-?\d+)\s*(?:-\s*(-?\d+)\s*)?", text)
    if not match:
        raise argparse.ArgumentTypeError(f'"{text}" is not a frame range: write FIRST-LAST (e.g. 41-80) or one frame')
    first = int(match.group(1))
    last = int(match.group(2)) if match.group(2) is not None else first
    if last < first:
        raise argparse.ArgumentTypeError(f"the range {text} ends before it starts")
    if last > MAX_FRAME:
        raise argparse.ArgumentTypeError(f"the range {text} ends after Blender's last frame ({MAX_FRAME})")
    return first, last


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG, description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("blend", metavar="FILE.blend", help="the .blend file to bake")
    parser.add_argument(
        "--domain",
        action="append",
        default=[],
        metavar="NAME",
        help="the fire domain to bake (repeat for several; default: every fire domain of the file's scene)",
    )
    parser.add_argument(
        "--frames",
        type=_frame_range,
        metavar="FIRST-LAST",
        help="the frames to write (default: each domain's frame range); frames before the "
        "domain's first one cannot be baked, frames after its last one can",
    )
    parser.add_argument(
        "--output",
        metavar="DIR",
        help="write the frames straight into DIR (made when missing; // is the .blend's folder). "
        "Every part of one bake uses the same DIR; a changed bake needs a new one. Needs a "
        "single domain. Default: a new bake_NNNN folder in the domain's cache folder",
    )
    parser.add_argument(
        "--save",
        action="store_true",
        help="afterwards, save the .blend with the domain showing its new frames and its lights "
        "keyframed, if every bake finished (without it the file is not changed)",
    )
    parser.add_argument(
        "--load",
        action="store_true",
        help="do not bake: show the frames already in the --output folder on the domain (after "
        "a farm bake's parts); needs --save",
    )
    return parser


def _say(message):
    try:
        print(f"{COMMAND}: {message}", file=sys.stderr, flush=True)
    except OSError:  # a closed stderr (a farm's log pipe gone) must not stop a bake
        pass


def _open(path):
    if not os.path.isfile(path):
        raise UsageError(f'there is no file "{path}"')
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as exc:
        raise UsageError(f'Blender cannot open "{path}": {exc}') from None


def _chosen_domains(scene, names):
    available = scene_domains(scene)
    if not available:
        raise UsageError(f'the scene "{scene.name}" has no fire domain')
    if not names:
        return available
    by_name = {ob.name: ob for ob in available}
    missing = [name for name in names if name not in by_name]
    if missing:
        listed = ", ".join(f'"{ob.name}"' for ob in available)
        raise UsageError(
            f"no fire domain named {', '.join(repr(n) for n in missing)} in the scene "
            f'"{scene.name}" (its domains: {listed})'
        )
    return [by_name[name] for name in dict.fromkeys(names)]


def _check_combination(args, domains):
    if (args.output or args.load) and len(domains) != 1:
        raise UsageError("--output and --load need a single domain: name it with --domain")
    if args.load and not args.output:
        raise UsageError("--load needs --output DIR, the folder whose frames to show")
    if args.load and not args.save:
        raise UsageError("--load needs --save: without it nothing would be kept")
    if args.load and args.frames:
        raise UsageError("--load shows the frames in the folder; it takes no --frames")
    for domain in domains if args.frames else ():
        start, _end = domain.fire.domain.frame_range(bpy.context.scene)
        if args.frames[0] < start:
            raise UsageError(
                f'--frames {args.frames[0]}-{args.frames[1]} starts before "{domain.name}"\'s first '
                f"frame ({start}), where its simulation starts"
            )
        if args.frames[0] > start and not args.output:
            raise UsageError(
                f'--frames {args.frames[0]}-{args.frames[1]} is a part of "{domain.name}"\'s bake (it '
                f"starts at frame {start}): give --output DIR, the folder every part writes into"
            )


def _bake(domain, frames, output) -> bool:
    """Bake one domain; True when every frame was written. Every failure is said on one line (what stopped it,
    which frames are kept), never as a traceback."""
    name = domain.name
    settings = domain.fire.domain
    start, end = settings.frame_range(bpy.context.scene)
    first, last = frames or (start, end)
    total = last - first + 1
    written = []

    def report_frame(frame_output):
        written.append(frame_output.frame)
        seconds = sum(frame_output.seconds.values())
        _say(
            f'"{name}": frame {frame_output.frame} written ({len(written)} of {total}, {seconds:.2f} s, '
            f"{frame_output.glimmers} glimmers)"
        )

    replay_reported = [time.monotonic()]

    def report_replay(replayed, to_replay):
        now = time.monotonic()
        if now - replay_reported[0] < REPLAY_REPORT_SECONDS and replayed < to_replay:
            return
        replay_reported[0] = now
        _say(
            f'"{name}": simulated frame {start + replayed - 1} of {start}–{first - 1} first (not written, '
            f"{replayed / to_replay:.0%})"
        )

    try:
        session = BakeSession.start(
            bpy.context,
            domain,
            threaded=False,
            frames=(first, last),
            output=output,
            on_frame=report_frame,
            on_replay=report_replay,
            keep_older_bakes=True,
        )
    except FireProblem as exc:
        _say(f'error: "{name}": {exc}')
        return False
    except Exception as exc:  # noqa: BLE001 - nothing was baked: say why in one line
        _say(f'error: "{name}": the bake could not start ({type(exc).__name__}: {exc}); no frame was written')
        return False
    _say(f'"{name}": baking frames {first}–{last} into {session.folder}')
    for warning in session.start_warnings():
        _say(f'warning: "{name}": {warning}')
    if session.resumed_from is not None:
        _say(f'"{name}": resuming from the saved state of frame {session.resumed_from}')
    elif first > start:
        because = f" ({session.replay_reason})" if session.replay_reason else ""
        _say(
            f'"{name}": simulating frames {start}–{first - 1} first (not written): the simulation starts at '
            f"frame {start}{because}"
        )
    try:
        outcome = session.run()
    except Exception as exc:  # noqa: BLE001 - session.finish reports its own failures; this is anything else
        kept = f"frames {written[0]}–{written[-1]} are kept" if written else "no frame was written"
        _say(
            f'error: "{name}": the bake stopped at frame {written[-1] + 1 if written else first} '
            f"({type(exc).__name__}: {exc}); {kept}"
        )
        return False
    seconds = session.timings()["total"]
    if outcome.complete:
        _say(f'"{name}": done, frames {outcome.frames[0]}–{outcome.frames[1]} in {seconds:.1f} s')
        for warning in outcome.warnings:
            _say(f'warning: "{name}": finished; {warning}')
        return True
    kept = f"frames {outcome.frames[0]}–{outcome.frames[1]} are kept" if outcome.frames else "no frame was written"
    reason = outcome.problem or f"cancelled at frame {outcome.frames[1] + 1 if outcome.frames else first}"
    _say(f'error: "{name}": {reason.rstrip(".")}; {kept}')
    return False


def _load(scene, domain, folder) -> tuple[int, str]:
    """``--load``: show the folder's frames on the domain; the exit code, and why the file is not saved."""
    try:
        shown = display.show_bake_folder(scene, domain, folder)
    except (display.MissingFolderProblem, display.NotABakeProblem) as exc:
        _say(f'error: "{domain.name}": {exc}')
        return EXIT_USAGE, ""  # run stops here: nothing to save
    except FireProblem as exc:
        _say(f'error: "{domain.name}": {exc}')
        return EXIT_FAILED, "the frames cannot be shown"
    if shown.damaged:
        _say(f'error: "{domain.name}": {shown.damage_report(folder)}')
        return EXIT_FAILED, "frames are damaged"
    resized = shown.size_report(metres_per_unit(scene))
    _say(
        f'"{domain.name}": shows frames {shown.first}–{shown.last} from {folder}' + (f", {resized}" if resized else "")
    )
    return EXIT_DONE, ""


def run(argv) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv))
        blend = os.path.abspath(args.blend)
        _open(blend)
        _say(f"opened {blend}")
        scene = bpy.context.scene
        domains = _chosen_domains(scene, args.domain)
        _check_combination(args, domains)
    except _ParserExit as done:  # --help
        return done.status
    except UsageError as exc:
        parser.print_usage(sys.stderr)
        _say(f"error: {exc}")
        return EXIT_USAGE

    output = os.path.normpath(bpy.path.abspath(args.output)) if args.output else None
    ok, not_saved_because = True, "a bake failed"
    if args.load:
        code, not_saved_because = _load(scene, domains[0], output)
        if code == EXIT_USAGE:
            return code
        ok = code == EXIT_DONE
    else:
        for domain in domains:
            ok = _bake(domain, args.frames, output) and ok
    if args.save and not ok:
        _say(f"not saved: {bpy.data.filepath} is left as it was, as {not_saved_because}")
    elif args.save:
        try:
            bpy.ops.wm.save_mainfile()
            _say(f"saved {bpy.data.filepath}")
        except RuntimeError as exc:
            _say(f"error: cannot save {bpy.data.filepath}: {exc}")
            ok = False
    return EXIT_DONE if ok else EXIT_FAILED


def main(argv) -> int:
    """The command's handler: never raises, always an exit code (an unexpected error is one too)."""
    try:
        return run(argv)
    except Exception as exc:  # noqa: BLE001 - Blender would print a traceback and exit 0 otherwise
        import traceback

        traceback.print_exc()
        _say(f"error: {type(exc).__name__}: {exc}")
        return EXIT_FAILED


_handles = []


def register():
    _handles.append(bpy.utils.register_cli_command(COMMAND, main))


def unregister():
    while _handles:
        bpy.utils.unregister_cli_command(_handles.pop())
