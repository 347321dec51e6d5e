"""Problems in the artist's words, and the one place that turns the engine's errors into them (no bpy).

Every check and every reading of the scene raises ``FireProblem`` with a sentence an artist understands; the
engine raises its own exception classes (``core.validation``), which ``problem_from`` maps by class, never by
their text. Operators report a problem as it is, the command line prints it, the preview's panel shows it.
"""

from ..core.validation import FireSettingsError, MeshError, NoInsideError


class FireProblem(Exception):
    """Why a bake (or the live preview) cannot start or go on, in words for the artist."""


def problem_from(error: BaseException, subject: str) -> FireProblem:
    """``error``, raised by the engine while it took ``subject`` (what the scene handed it: "the fire settings",
    "the domain box", or an object's name in quotes), as a problem for the artist."""
    if isinstance(error, FireProblem):
        return error
    if isinstance(error, NoInsideError):
        return FireProblem(f"{subject} has no inside to burn: volume emission needs a closed mesh with some thickness")
    if isinstance(error, MeshError):
        return FireProblem(f"{subject} cannot burn: {error}")
    if isinstance(error, FireSettingsError):
        verdict = "are out of range" if subject.endswith("settings") else "cannot be used"
        return FireProblem(f"{subject} {verdict}: {error}")
    return FireProblem(f"{subject}: {type(error).__name__}: {error}")


def stopped_by(error: BaseException, frame: int) -> str:
    """Why a running bake stopped at ``frame`` (an error from its worker: engine, disk or memory)."""
    if isinstance(error, FireProblem):
        reason = str(error)
    elif isinstance(error, FireSettingsError):
        reason = str(error)
    elif isinstance(error, OSError):
        reason = f"cannot write to the cache folder ({error.strerror or error})"
    elif isinstance(error, MemoryError):
        reason = "out of memory; lower the resolution"
    else:
        reason = f"{type(error).__name__}: {error}"
    return f"The bake stopped at frame {frame}: {reason}"
