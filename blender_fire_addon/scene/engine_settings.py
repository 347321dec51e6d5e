"""The engine's settings from the domain's properties as they are at the current (sub)frame, in metres (main
thread). Lengths, speeds and accelerations are stored in scene units; ``units`` (the scene's, see ``units``)
turns them into metres."""

import numpy as np

from ..core import (
    DensitySettings,
    EmberSettings,
    FieldSettings,
    FieldWeights,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    GlimmerSettings,
    LightTableSettings,
    PuffSettings,
    SmokeSettings,
    VortexParticleSettings,
    artist_controls,
)
from ..core.density import DOMAIN_FLAME_SHELL, DOMAIN_FLAME_SHELL_GAIN
from .meshes import matrix_array
from .units import METRES, SceneUnits


def flow_primitive(flow_obj, units: SceneUnits = METRES) -> FlowPrimitive:
    """The Empty's primitive now: its world position, its local Z axis as the vortex axis, its radii times the
    Empty's world scale (the sphere it draws: scaling the Empty, or a collection holding it, scales its reach;
    its power, a speed, stays as set)."""
    props = units.in_metres(flow_obj.fire.flow)
    world = matrix_array(flow_obj.matrix_world)
    size = abs(np.linalg.det(world[:3, :3])) ** (1.0 / 3.0)  # the mean of a non-uniform scale
    m = units.matrix_to_metres(world)
    axis = m[:3, 2]
    if not np.any(axis):  # a zero scale on Z leaves no axis; any axis will do for a non-vortex
        axis = np.array([0.0, 0.0, 1.0])
    radius = props.radius * size
    return FlowPrimitive(
        kind=props.kind,
        position=tuple(m[:3, 3]),
        power=props.power,
        radius=radius,
        axis=tuple(axis),
        core_radius=min(props.core_radius * size, radius),
        falloff=props.falloff * size,
    )


def emitter_emission(obj) -> float:
    """How many glimmers the emitter makes now: its rate per m² (per m³ inside a volume) and second, times its
    domain's Flame Density (the artist's controls)."""
    e = obj.fire.emitter
    rate = e.volume_glimmer_rate if e.emission == "VOLUME" else e.glimmer_rate
    domain = e.domain
    if domain is None or domain.fire.role != "DOMAIN":
        return rate
    return rate * artist_controls.emission_factor(artist_settings(domain.fire.domain))


def artist_settings(domain_settings) -> artist_controls.ArtistControls:
    """The domain's artist controls now (core/artist_controls.py: how they act on the paper's parameters)."""
    a = domain_settings.artist
    return artist_controls.ArtistControls(
        flame_height=a.flame_height,
        wildness=a.wildness,
        flame_density=a.flame_density,
        temperature=a.temperature,
        flicker_speed=a.flicker_speed,
    )


WEIGHT_NAMES = ("all", "wind", "force", "vortex", "turbulence", "drag")


def field_weights(domain_settings) -> FieldWeights:
    """How much Blender's force fields act on the fire (the domain's Field Weights)."""
    w = domain_settings.field_weights
    return FieldWeights(**{name: getattr(w, name) for name in WEIGHT_NAMES})


def scene_gravity(scene) -> tuple:
    """The scene's gravity (Scene › Gravity), zero when the scene's gravity is off: what the fire rises against
    (core/gravity.py), as Blender's particles and Mantaflow's smoke fall along it. Its numbers are taken as m/s²
    whatever the unit scale: Blender keeps its default −9.81 when the scale changes, and a scene modelled in
    centimetres with it is meant to stand under the Earth's gravity (measured against it in metres, 0.0981 m/s²,
    a candle there would barely rise)."""
    if not scene.use_gravity:
        return (0.0, 0.0, 0.0)
    return tuple(float(g) for g in scene.gravity)


def fire_settings(
    domain_settings,
    time_step: float,
    primitives,
    units: SceneUnits = METRES,
    force_fields=(),
    gravity=(0.0, 0.0, -9.81),
) -> FireSettings:
    """The engine's settings from the domain's (animated) properties as they are now, with the flow primitives
    and Blender's force fields of this step (both already in metres) and the scene's gravity (scene_gravity), the
    artist's controls applied on top of the paper's parameters (core/artist_controls.py)."""
    g, f, v, sm, em, size, puff = (
        units.in_metres(group)
        for group in (
            domain_settings.glimmers,
            domain_settings.field,
            domain_settings.vortices,
            domain_settings.smoke,
            domain_settings.embers,
            domain_settings.size,
            domain_settings.puffing,
        )
    )
    settings = FireSettings(
        time_step=time_step,
        seed=domain_settings.seed,
        max_glimmers=domain_settings.max_glimmers,
        glimmers=GlimmerSettings(
            max_length=(g.length_min, g.length_max),
            length_interval=(g.interval_min, g.interval_max),
            attached_fraction=g.attached_fraction,
            speed_multiplier=(g.speed_min, g.speed_max),
            mass=(g.mass_min, g.mass_max),
            base_speed=g.base_speed,
            chain_step=g.chain_step,
            flare_drag_time=g.flare_drag_time,
        ),
        field=FieldSettings(
            buoyancy=f.buoyancy,
            buoyancy_max_speed=f.buoyancy_max_speed,
            wind=tuple(f.wind),
            noise_amplitude=f.noise_amplitude,
            noise_scale=f.noise_scale,
            noise_rate=f.noise_rate,
            noise_octaves=f.noise_octaves,
            primitives=tuple(primitives),
            force_fields=tuple(force_fields),
            field_weights=field_weights(domain_settings),
            gravity=tuple(gravity),
        ),
        size=FireSizeSettings(
            mode=size.mode,
            reference_diameter=size.reference_diameter,
            reference_flame_height=size.reference_flame_height,
            flame_height=size.flame_height,
            heat_release=size.heat_release,
        ),
        puffing=PuffSettings(
            strength=puff.strength,
            frequency=puff.frequency,
            ring_radius=puff.ring_radius,
            core_radius=min(puff.core_radius, puff.reach),
            falloff=puff.falloff,
            reach=puff.reach,
            birth_height=puff.birth_height,
            lifetime=puff.lifetime,
            jitter=puff.jitter,
            draught=puff.draught,
        ),
        vortices=VortexParticleSettings(
            rate=v.rate,
            strength=v.strength,
            power_multiplier=(v.power_min, v.power_max),
            radius=(v.radius_min, v.radius_max),
            lifetime=(v.lifetime_min, v.lifetime_max),
            core_fraction=v.core_fraction,
            falloff_fraction=v.falloff_fraction,
            wander_rate=v.wander_rate,
            power_variation=v.power_variation,
            max_count=v.max_count,
        ),
        smoke=SmokeSettings(
            amount=sm.amount,
            release_share=sm.release_share,
            lifetime=(sm.lifetime_min, sm.lifetime_max),
            rise=sm.rise,
            cooling_time=sm.cooling_time,
            size=sm.size,
            spread=sm.spread,
            resolution_divisor=sm.resolution_divisor,
        ),
        embers=EmberSettings(
            rate=em.rate,
            lifetime=(em.lifetime_min, em.lifetime_max),
            kick=em.kick,
            drag_time=em.drag_time,
            fall_speed=em.fall_speed,
            cooling_time=em.cooling_time,
            temperature=(em.temperature_min, em.temperature_max),
            size=(em.size_min, em.size_max),
            max_count=em.max_count,
        ),
    )
    return artist_controls.fire_settings(settings, artist_settings(domain_settings))


def density_settings(domain_settings, units: SceneUnits = METRES) -> DensitySettings:
    d = units.in_metres(domain_settings.density)
    density = DensitySettings(
        thickness=d.thickness,
        narrow_width=d.narrow_width,
        sigma=d.sigma,
        sigma_growth=d.sigma_growth,
        amplitude=d.amplitude,
        amplitude_fade=d.amplitude_fade,
        temperature_range=(d.temperature_old, d.temperature_young),
        voxel_filter=d.voxel_filter,
        age_along_chain=d.age_along_chain,
        detail=d.detail,
        flame_shell=DOMAIN_FLAME_SHELL,
        flame_shell_gain=DOMAIN_FLAME_SHELL_GAIN,
    )
    return artist_controls.density_settings(density, artist_settings(domain_settings))


def light_settings(domain_settings) -> LightTableSettings:
    lights = domain_settings.lights
    return LightTableSettings(
        cells=tuple(lights.cells), jitter=lights.jitter, strength=lights.strength, seed=domain_settings.seed
    )


def lights_per_frame(domain_settings) -> int:
    x, y, z = domain_settings.lights.cells
    return x * y * z
