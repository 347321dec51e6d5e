"""The glimmer fire engine: pure numpy, no bpy (the density kernel also has a compiled version,
``density_compiled``, which imports numba only when a frame is first voxelized, and falls back to numpy).

``__all__`` is the engine's interface, importable from here: the types a fire is made of and read back as
(settings, sources and maps, the flow and force fields, obstacles, the simulation and its frames, the grids
(``grid``), smoke, embers and lights), its errors, and the functions the other layers call on them. The rest of
a module (constants and helpers, e.g. ``grid.TILE``, ``density.reach_on``, ``memory``, ``metrics``, the checks in
``validation``) is imported from the module itself.
"""

from . import shapes
from .density import DensitySettings, voxelize, voxelize_slabs
from .embers import EmberFrame, Embers, EmberSettings
from .fire_size import (
    Footprint,
    bounds_diameter,
    expected_flame_height,
    fire_diameter,
    footprint,
    footprint_of_points,
    rate_scale,
    scale_factor,
    scaled_settings,
    wall_area,
)
from .flow import (
    FlowElements,
    RingVortices,
    VelocityField,
    buoyant_speed,
    element_velocity,
    radial_profile,
    ring_velocity,
    vortex_profile,
)
from .force_fields import FieldWeights, ForceField, ForceFieldSet
from .frame import GlimmerFrame
from .gravity import STANDARD_GRAVITY, gravity_ratio, under_gravity
from .grid import GRID_NAMES, GridSpec, SparseVolume
from .lights import LightSums, LightTable, LightTableSettings, blackbody_rgb, light_bounds, light_table
from .maps import ImageMap, VolumeMap
from .mesh_distance import MeshDistanceField
from .noise import PerlinNoise, turbulence
from .obstacles import Obstacle, ObstacleSettings
from .point_sources import PointGeometry, PointSource
from .puffing import PuffRings, puff_frequency
from .settings import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    GlimmerSettings,
    PuffSettings,
    VortexParticleSettings,
    up_from_gravity,
)
from .simulation import Simulation
from .smoke import SmokeFrame, SmokePuffs, SmokeSettings, SmokeVolume, smoke_grid, voxelize_smoke
from .sources import (
    DEFAULT_GLIMMER_RATE,
    DEFAULT_VOLUME_GLIMMER_RATE,
    Emission,
    MeshInsideTest,
    SourceGeometry,
    SurfaceSource,
    VolumeSource,
)
from .spread import SpreadError, SpreadSettings, SurfaceBurn, SurfaceFront, arrival_times, burn_level
from .validation import FireSettingsError, MeshError, NoInsideError, ScaledSettingsError, StateError
from .vortex_particles import VortexParticles, envelope

__all__ = [
    "GRID_NAMES",
    "DensitySettings",
    "GridSpec",
    "LightSums",
    "LightTable",
    "LightTableSettings",
    "SparseVolume",
    "blackbody_rgb",
    "light_bounds",
    "light_table",
    "voxelize",
    "voxelize_slabs",
    "Emission",
    "FieldSettings",
    "FireSettings",
    "FireSettingsError",
    "ScaledSettingsError",
    "FlowPrimitive",
    "GlimmerFrame",
    "GlimmerSettings",
    "ImageMap",
    "MeshError",
    "MeshInsideTest",
    "NoInsideError",
    "SourceGeometry",
    "StateError",
    "EmberFrame",
    "EmberSettings",
    "Embers",
    "PerlinNoise",
    "Simulation",
    "SmokeFrame",
    "SmokePuffs",
    "SmokeSettings",
    "SmokeVolume",
    "SurfaceSource",
    "PointGeometry",
    "PointSource",
    "FlowElements",
    "VelocityField",
    "VolumeMap",
    "VolumeSource",
    "VortexParticleSettings",
    "VortexParticles",
    "buoyant_speed",
    "element_velocity",
    "envelope",
    "radial_profile",
    "shapes",
    "smoke_grid",
    "turbulence",
    "voxelize_smoke",
    "vortex_profile",
    "FieldWeights",
    "ForceField",
    "ForceFieldSet",
    "MeshDistanceField",
    "Obstacle",
    "ObstacleSettings",
    "DEFAULT_GLIMMER_RATE",
    "DEFAULT_VOLUME_GLIMMER_RATE",
    "FireSizeSettings",
    "Footprint",
    "PuffRings",
    "PuffSettings",
    "RingVortices",
    "fire_diameter",
    "footprint",
    "footprint_of_points",
    "up_from_gravity",
    "under_gravity",
    "gravity_ratio",
    "STANDARD_GRAVITY",
    "puff_frequency",
    "rate_scale",
    "ring_velocity",
    "scale_factor",
    "scaled_settings",
    "bounds_diameter",
    "expected_flame_height",
    "wall_area",
    "SpreadError",
    "SpreadSettings",
    "SurfaceBurn",
    "SurfaceFront",
    "arrival_times",
    "burn_level",
]
