"""Ctrl+C (SIGINT) while a bake runs on Blender's main thread: headless bakes and the ``fire_bake`` command.

A real ``blender -b`` installs its own SIGINT handler: the first Ctrl+C only sets an internal break flag that
a Python bake never sees, and the second prints "Blender killed" and exits with code 2 — the command's code
for a usage error. So while a bake runs, ``cancel_on_interrupt`` puts its own handler in place (no bpy):

* the first Ctrl+C cancels the bake at the end of the step it is in: the frames written so far are kept and
  shown, and the command says "cancelled" and exits 1;
* a second Ctrl+C ends the process at once with exit code 130 (128 + SIGINT, as shells report it): every
  frame already written is whole (each file is renamed into place), the frame in progress is lost, the
  .blend is not saved and a temporary file may be left (it is never taken for a frame).

Afterwards the handler that was there before — Blender's, or Python's — is put back exactly. Python cannot
hand back a handler it did not install (Blender sets its own with C ``signal()`` after Python installed
Python's, so ``signal.getsignal`` names Python's while Blender's is the one in force): on POSIX the raw
``sigaction`` is saved before and restored after, besides Python's own record of the handler.
"""

import contextlib
import ctypes
import os
import signal
import sys
import threading

EXIT_INTERRUPTED = 130
"""Exit code after a second Ctrl+C."""


class _RawDisposition:
    """The process's SIGINT disposition as opaque bytes, saved and restored through libc's ``sigaction``."""

    SIZE = 1024  # room for ``struct sigaction`` on every POSIX system

    def __init__(self):
        self._libc = ctypes.CDLL(None, use_errno=True)
        self._saved = ctypes.create_string_buffer(self.SIZE)
        if self._libc.sigaction(signal.SIGINT, None, self._saved) != 0:
            raise OSError(ctypes.get_errno(), "sigaction")

    def restore(self):
        self._libc.sigaction(signal.SIGINT, self._saved, None)


def _say(message):
    try:
        print(message, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # a closed stderr must not stop a bake
        pass


@contextlib.contextmanager
def cancel_on_interrupt(cancel, what: str):
    """While the block runs, the first Ctrl+C calls ``cancel()`` and the second exits the process (code 130).
    ``what`` names the work for the messages ("the bake of \"Fire\""). Does nothing off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)  # Python's record (None: it never installed one)
    try:
        raw = _RawDisposition()  # the handler really in force, which may be Blender's
    except (OSError, AttributeError):  # no sigaction (Windows): Python's record comes back alone
        raw = None
    presses = 0

    def on_interrupt(_signum, _frame):
        nonlocal presses
        presses += 1
        if presses == 1:
            _say(
                f"Ctrl+C: cancelling {what} after this step (the frames written so far are kept); press Ctrl+C "
                f"again to stop at once"
            )
            cancel()
            return
        _say(
            f"Ctrl+C again: stopped at once (exit code {EXIT_INTERRUPTED}); the frames written before are whole, "
            f"the frame in progress is lost and the .blend is not saved"
        )
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(EXIT_INTERRUPTED)

    signal.signal(signal.SIGINT, on_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
        if raw is not None:
            raw.restore()
