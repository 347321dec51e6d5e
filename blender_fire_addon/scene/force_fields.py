"""Blender's force fields (Physics tab › Force Field) as terms of the fire's air (main thread only).

Objects whose field is a Wind, Force, Vortex, Turbulence or Drag act on the fire, each read at every step —
its settings and its world matrix — so keyframed strengths and moving fields hold. A domain's **Effector
Collection**, when set, limits them to that collection's objects (Mantaflow's Field Weights › Effector
Collection); its **Field Weights** scale each kind and all of them (``engine_settings.field_weights``).

Read from each field: strength, flow (Vortex: inflow), shape (Point, Line, Plane), falloff (Sphere, Tube,
Cone), falloff power, min/max distance, radial min/max and radial falloff, Z direction, Gravitation (Force),
size and Global coordinates (Turbulence), linear and quadratic drag (Drag). The engine turns forces into air
speeds (``core.force_fields``: a Wind of strength 5 and flow 1 is a 5 m/s wind).

Not read, because the engine has no counterpart: the Surface and Every Point shapes (a field of either shape
is left out, and the domain's Field Weights panel names it), Noise and Seed (random per-evaluation strength
would make chains jagged), 2D, Absorption, Multiple Springs, the texture mode; and the other kinds of field
(Magnetic, Harmonic, Charge, Lennard-Jones, Texture, Boid, Curve Guide, Fluid Flow), which do not act on the
fire (the panel names those too).
"""

from ..core import FireSettingsError, ForceField
from ..core.force_fields import FIELD_SHAPES, FORCE_FIELD_KINDS
from .meshes import matrix_array
from .problems import problem_from
from .units import METRES, SceneUnits
from .words import iface

_READ = (
    "strength",
    "flow",
    "falloff_type",
    "falloff_power",
    "use_min_distance",
    "distance_min",
    "use_max_distance",
    "distance_max",
    "use_radial_min",
    "radial_min",
    "use_radial_max",
    "radial_max",
    "radial_falloff",
    "z_direction",
    "use_gravity_falloff",
    "size",
    "use_global_coords",
    "linear_drag",
    "quadratic_drag",
)
"""``object.field`` values handed to ForceField (Blender's names are the engine's); those in _LENGTHS in metres."""
_LENGTHS = frozenset({"distance_min", "distance_max", "radial_min", "radial_max", "size"})
"""Distances and the Turbulence's noise size, stored in scene units. Strengths stay as they are (as the flow
primitives' powers do): a Wind of strength 5 is a 5 m/s wind at any unit scale."""


def _candidates(scene, domain):
    collection = domain.fire.domain.effector_collection
    objects = collection.all_objects if collection is not None else scene.objects
    return sorted((ob for ob in objects if ob.field is not None and ob.field.type != "NONE"), key=lambda ob: ob.name)


def why_ignored(obj) -> str | None:
    """Why a force field object does not act on the fire, in the artist's (translated) words; None: it acts."""
    f = obj.field
    if f.type not in FORCE_FIELD_KINDS:
        label = iface(f.bl_rna.properties["type"].enum_items[f.type].name)
        return iface("{kind} fields do not act on fire", kind=label)
    if f.shape not in FIELD_SHAPES:
        label = iface(f.bl_rna.properties["shape"].enum_items[f.shape].name)
        return iface("the {shape} shape is not supported: use Point, Line or Plane", shape=label)
    if f.type == "VORTEX" and f.shape == "LINE":
        return iface("a Vortex of Line shape is not supported: use Point or Plane")
    return None


def field_objects(scene, domain) -> list:
    """The force field objects that act on the domain's fire, by name."""
    return [ob for ob in _candidates(scene, domain) if why_ignored(ob) is None]


def ignored_fields(scene, domain) -> list:
    """(object, reason) for the force fields in the domain's reach that do not act on its fire."""
    return [(ob, reason) for ob in _candidates(scene, domain) if (reason := why_ignored(ob)) is not None]


def force_field(obj, units: SceneUnits = METRES) -> ForceField:
    """The engine's force field of ``obj`` now (its settings and where it is). Raises FireProblem."""
    f = obj.field
    try:
        values = {name: getattr(f, name) for name in _READ}
        if values["size"] == 0 and units.metres != 1.0:
            values["size"] = 1.0  # Blender's Turbulence reads size 0 as 1 unit: that unit in metres
        for name in _LENGTHS:
            values[name] = units.to_metres(values[name])
        return ForceField(
            f.type, transform=units.matrix_to_metres(matrix_array(obj.matrix_world)), shape=f.shape, **values
        )
    except FireSettingsError as exc:
        raise problem_from(exc, f'The force field "{obj.name}"') from None
