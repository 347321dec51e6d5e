"""Whether a bake runs (one at a time), for everyone who must keep out of its way or show its progress:
the live preview's handlers, the panels, the operators. It knows nothing of how a bake works (no bpy)."""

from ..scene.problems import FireProblem

_running = None


def current():
    """The running bake (it has ``domain_name``, ``progress`` and ``progress_text()``), or None."""
    return _running


def is_baking(domain_name: str | None = None) -> bool:
    """A bake runs (of the domain named ``domain_name``, when given)."""
    bake = _running
    return bake is not None and (domain_name is None or bake.domain_name == domain_name)


def begin(bake):
    """Mark ``bake`` as the running one; a FireProblem when another runs."""
    global _running
    if _running is not None and _running is not bake:
        raise FireProblem(
            f'A fire bake is already running (domain "{_running.domain_name}"): wait for it to '
            f"finish or press Esc to cancel it"
        )
    _running = bake


def end(bake):
    """``bake`` no longer runs (nothing happens if another one is the running one)."""
    global _running
    if _running is bake:
        _running = None
