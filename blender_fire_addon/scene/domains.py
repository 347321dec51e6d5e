"""Which objects make a fire: domains, their emitters and flow primitives, found the way an artist expects,
and the domain's box as the engine's grid."""

import numpy as np

from ..core import FireSettingsError, GridSpec
from .meshes import matrix_array
from .problems import FireProblem, problem_from
from .units import METRES, SceneUnits

UNIT_CUBE_CORNERS = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])


def is_fire_domain(obj) -> bool:
    return obj is not None and obj.type == "VOLUME" and obj.fire.role == "DOMAIN"


def linked_domain(obj):
    """The domain ``obj`` is, or belongs to (as an emitter, flow primitive or ignition), or None."""
    if obj is None:
        return None
    if is_fire_domain(obj):
        return obj
    role = obj.fire.role
    if role == "EMITTER" and is_fire_domain(obj.fire.emitter.domain):
        return obj.fire.emitter.domain
    if role == "FLOW" and is_fire_domain(obj.fire.flow.domain):
        return obj.fire.flow.domain
    if role == "IGNITION" and is_fire_domain(obj.fire.ignition.domain):
        return obj.fire.ignition.domain
    return None


def context_domain(context, name: str = ""):
    """The domain named ``name``, else the active object's domain, else the scene's only domain."""
    scene = context.scene
    if name:
        obj = scene.objects.get(name)
        return obj if is_fire_domain(obj) else None
    domain = linked_domain(context.active_object)
    if domain is not None:
        return domain
    domains = [ob for ob in scene.objects if is_fire_domain(ob)]
    return domains[0] if len(domains) == 1 else None


def scene_domains(scene) -> list:
    """Every fire domain in the scene, by name."""
    return sorted((ob for ob in scene.objects if is_fire_domain(ob)), key=lambda ob: ob.name)


def emitters_of(scene, domain_obj) -> list:
    """The domain's emitters in the scene, by name (a stable order keeps bakes reproducible)."""
    found = [ob for ob in scene.objects if ob.fire.role == "EMITTER" and ob.fire.emitter.domain == domain_obj]
    return sorted(found, key=lambda ob: ob.name)


MAX_SWEEP_SAMPLES = 200
"""Frames at most that ``moving_sweep`` visits: every frame of a shorter range, else evenly spaced ones."""


def may_move(obj) -> bool:
    """Whether ``obj`` may move or change shape over time: it, or an object it is parented to, has animation
    data (keyframes, drivers) or constraints, or it is deformed by an armature or animated shape keys."""
    keys = getattr(obj.data, "shape_keys", None)
    if keys is not None and keys.animation_data is not None:
        return True
    if any(modifier.type in {"ARMATURE", "HOOK"} for modifier in obj.modifiers):
        return True
    while obj is not None:
        if obj.animation_data is not None or obj.constraints:
            return True
        obj = obj.parent
    return False


def moving_sweep(scene, view_layer, objects, first: int, last: int) -> np.ndarray:
    """(N, 3) world points (scene units) the ``objects`` that may move cover over frames ``first``–``last``:
    every corner of their ``moving_paths``. Empty when none may move."""
    return path_points(moving_paths(scene, view_layer, objects, first, last))


def path_points(paths: dict) -> np.ndarray:
    """(N, 3) every corner of ``moving_paths``' boxes; empty when there are none."""
    return np.concatenate([corners.reshape(-1, 3) for _, corners in paths.values()]) if paths else np.zeros((0, 3))


def moving_paths(scene, view_layer, objects, first: int, last: int) -> dict:
    """{name: (frames (F,), corners (F, 8, 3))}: where each of the ``objects`` that may move (``may_move``) is over
    frames ``first``–``last``, as its bounding box's world corners (scene units) at each frame (or at
    MAX_SWEEP_SAMPLES evenly spaced ones). Sets the scene's frame: the caller sets it back."""
    moving = [ob for ob in objects if may_move(ob)]
    if not moving or last < first:
        return {}
    frames = np.unique(np.round(np.linspace(first, last, min(last - first + 1, MAX_SWEEP_SAMPLES))).astype(int))
    corners = {ob.name: [] for ob in moving}
    for frame in frames:
        scene.frame_set(int(frame))
        depsgraph = view_layer.depsgraph  # evaluated by frame_set, as the bake's reader reads it
        for ob in moving:
            evaluated = ob.evaluated_get(depsgraph)  # its deformed shape's box, not the original mesh's
            local = np.c_[np.array([tuple(c) for c in evaluated.bound_box], np.float64), np.ones(8)]
            corners[ob.name].append((local @ matrix_array(evaluated.matrix_world).T)[:, :3])
    return {name: (frames, np.array(boxes)) for name, boxes in corners.items()}


def still_boxes(view_layer, objects) -> dict:
    """``moving_paths``' record for the ``objects`` that cannot move: their boxes' world corners now (frame 0)."""
    depsgraph = view_layer.depsgraph
    found = {}
    for ob in objects:
        if may_move(ob):
            continue
        evaluated = ob.evaluated_get(depsgraph)
        local = np.c_[np.array([tuple(c) for c in evaluated.bound_box], np.float64), np.ones(8)]
        found[ob.name] = (np.zeros(1, int), ((local @ matrix_array(evaluated.matrix_world).T)[:, :3])[None])
    return found


def frames_outside(domain_obj, paths: dict) -> dict:
    """{name: first frame}: the objects of ``moving_paths`` whose box's centre is outside the domain's box at some
    frame, and the first such frame."""
    inverse = np.linalg.inv(matrix_array(domain_obj.matrix_world))
    outside = {}
    for name, (frames, corners) in paths.items():
        centres = np.c_[corners.mean(axis=1), np.ones(len(frames))] @ inverse.T  # in the box's own [-1, 1]³
        beyond = np.flatnonzero((np.abs(centres[:, :3]) > 1.0 + 1e-6).any(axis=1))
        if beyond.size:
            outside[name] = int(frames[beyond[0]])
    return outside


def flow_objects_of(scene, domain_obj) -> list:
    found = [ob for ob in scene.objects if ob.fire.role == "FLOW" and ob.fire.flow.domain == domain_obj]
    return sorted(found, key=lambda ob: ob.name)


def domain_bounds(domain_obj):
    """World-axis-aligned bounds (min, max) of the domain's box: its local cube [-1, 1]³ in the world."""
    corners = UNIT_CUBE_CORNERS @ matrix_array(domain_obj.matrix_world).T
    return corners[:, :3].min(axis=0), corners[:, :3].max(axis=0)


def domain_grid(domain_obj, units: SceneUnits = METRES) -> GridSpec:
    """The engine's grid over the domain's box (its local cube [-1, 1]³, turned, scaled and placed as the domain
    is now) at its resolution, in metres: a rotated domain holds only what is inside its box. Raises
    FireProblem, also for a box thinner than one voxel along an axis (no voxel's centre would lie inside it)."""
    try:
        grid = GridSpec.oriented(
            units.matrix_to_metres(matrix_array(domain_obj.matrix_world)), domain_obj.fire.domain.resolution
        )
    except FireSettingsError as exc:
        raise problem_from(exc, "The domain box") from None
    thin = [axis for axis, n in zip("XYZ", grid.inside_shape) if n < 1]
    if thin:
        raise FireProblem(
            f'The domain "{domain_obj.name}" is thinner than one voxel ({grid.voxel_size:.3g} m) along '
            f"{' and '.join(thin)}: make its box thicker there, or raise its Resolution"
        )
    return grid
