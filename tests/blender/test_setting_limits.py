"""Every value the panels allow either bakes or is refused with a message, never a traceback (issue 28,
finding 5): the settings are checked by the engine once scaled to the fire's size, where a Turbulence Rate of
1000 on a fire smaller than its Reference Size, or a Reference Size of a tenth of a micrometre, left the
engine's ranges and raised at the bake's start."""

import pytest

from tests.support.blender_scenes import add_plane, bake, quick_fire

DOMAIN_GROUPS = ("glimmers", "field", "vortices", "size", "puffing", "density", "smoke", "embers", "field_weights")
"""The domain's setting groups walked; the domain's own numbers are too, but for what only sets a bake's length
(the frames and steps: a bake of a million frames is a choice, not a fault) or its voxels (Resolution, checked
against the memory), and the numbers the add-on keeps for itself (the baked range, the last bake's number)."""
NOT_WALKED = {"frame_start", "frame_end", "steps_per_frame", "resolution", "map_frame_start", "last_bake_number"}


def _limits(group):
    """(property name, label, value) for each hard limit of ``group``'s number settings."""
    for prop in group.bl_rna.properties:
        walked = prop.identifier not in NOT_WALKED and not prop.identifier.startswith("baked_")
        if prop.type not in {"FLOAT", "INT"} or prop.is_readonly or not walked:
            continue
        for value in (prop.hard_min, prop.hard_max):
            yield prop.identifier, prop.name, value


def _bake_outcome(domain):
    """'baked', or the message the bake was refused with."""
    try:
        assert bake(domain) == {"FINISHED"}
        return "baked"
    except RuntimeError as exc:
        return str(exc)


def test_every_hard_limit_of_the_panels_bakes_or_is_refused_with_a_message(empty_scene, cache_dir):
    emitter = add_plane(0.5)
    domain = quick_fire(emitter, cache_dir=cache_dir, resolution=8, frames=(1, 1))
    settings = domain.fire.domain
    groups = [(f"domain.{name}", getattr(settings, name)) for name in DOMAIN_GROUPS]
    groups += [("domain", settings), ("emitter", emitter.fire.emitter)]
    tracebacks = []
    for where, group in groups:
        for name, label, value in _limits(group):
            before = getattr(group, name)
            if group.bl_rna.properties[name].is_array:
                setattr(group, name, [value] * len(before))
            else:
                setattr(group, name, value)
            outcome = _bake_outcome(domain)
            setattr(group, name, before)
            if "Traceback" in outcome:
                tracebacks.append(f"{where}.{name} ({label}) = {value:g}: {outcome.splitlines()[-2:]}")
    assert not tracebacks, "\n".join(tracebacks)


@pytest.mark.parametrize(
    "group, name, value, named",
    [
        ("field", "noise_rate", 1000.0, "Turbulence Rate"),
        ("vortices", "wander_rate", 1000.0, "Wander Rate"),
        ("size", "reference_diameter", 1e-7, "Fire Size"),
    ],
)
def test_a_setting_that_leaves_the_engines_range_at_the_fires_size_is_named(
    empty_scene, cache_dir, group, name, value, named
):
    domain = quick_fire(add_plane(0.5), cache_dir=cache_dir, resolution=8, frames=(1, 1))
    setattr(getattr(domain.fire.domain, group), name, value)
    outcome = _bake_outcome(domain)
    assert "Traceback" not in outcome and named in outcome and "for this fire" in outcome
