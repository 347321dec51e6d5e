"""A domain's bake identity (written into its bake folders' markers, so they stay its own through a rename),
kept through Undo.

Undo puts a domain's properties back as they were before a bake, its identity too when the bake gave it one,
while the folder that bake wrote stays. So this session remembers the identities it saw on each domain, by the
object's ``session_uid`` (which Undo and Redo keep): a rebake after Undo takes the domain's identity back
instead of making a new one, and the domain's own folders load as its own.
"""

import secrets

import bpy

from ..scene.domains import is_fire_domain

_seen: dict[int, list[str]] = {}  # an object's session_uid → the identities it held in this session, oldest first


def _note(domain_obj, identity: str):
    if identity:
        held = _seen.setdefault(domain_obj.session_uid, [])
        if identity not in held:
            held.append(identity)


def _held_by_another(domain_obj, identity: str) -> bool:
    return any(
        ob != domain_obj and is_fire_domain(ob) and ob.fire.domain.bake_identity == identity for ob in bpy.data.objects
    )


def ensure(domain_obj) -> str:
    """Give ``domain_obj`` an identity of its own before it bakes, and return it: its own, else the newest it
    held in this session (one Undo took away), else a new one. A copy of a domain (Shift+D) starts with its
    original's: the one baked gets another."""
    settings = domain_obj.fire.domain
    mine = settings.bake_identity
    if not mine or _held_by_another(domain_obj, mine):
        earlier = [i for i in _seen.get(domain_obj.session_uid, ()) if not _held_by_another(domain_obj, i)]
        settings.bake_identity = earlier[-1] if earlier else secrets.token_hex(8)
    _note(domain_obj, settings.bake_identity)
    return settings.bake_identity


def note(domain_obj):
    """``domain_obj``'s identity as it is now is its own (it was read from a bake it shows)."""
    _note(domain_obj, domain_obj.fire.domain.bake_identity)


def is_own(domain_obj, identity: str) -> bool:
    """``identity`` is ``domain_obj``'s now, or one it held earlier in this session."""
    return bool(identity) and (
        identity == domain_obj.fire.domain.bake_identity or identity in _seen.get(domain_obj.session_uid, ())
    )
