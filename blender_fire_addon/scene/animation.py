"""An ID's keyframes as Blender 4.5 and 5.2 both hold them (slotted actions from 4.4), for values a bake must
know over its whole range before it steps (an Ignition Empty's Lit and Lit At)."""


def fcurves_of(id_data) -> list:
    """The F-curves of ``id_data``'s active action (its slot's, in Blender 4.4+)."""
    animation = getattr(id_data, "animation_data", None)
    action = animation.action if animation is not None else None
    if action is None:
        return []
    slot = getattr(animation, "action_slot", None)
    if slot is not None and hasattr(action, "layers"):  # Blender 4.4+: slotted actions
        from bpy_extras import anim_utils

        bag = anim_utils.action_get_channelbag_for_slot(action, slot)
        return list(bag.fcurves) if bag is not None else []
    return list(getattr(action, "fcurves", ()))


def driven_paths(id_data) -> set:
    """The data paths of ``id_data`` a driver sets."""
    animation = getattr(id_data, "animation_data", None)
    return {d.data_path for d in animation.drivers} if animation is not None else set()
