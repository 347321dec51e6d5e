"""The glimmer fire engine: pure numpy, no bpy.

Import what you need from here; every public name of the engine is re-exported.
"""

from . import shapes
from .density import (
    GRID_NAMES,
    DensitySettings,
    GridSpec,
    SparseVolume,
    brute_force_density,
    brute_force_fields,
    voxelize,
    voxelize_slabs,
)
from .flow import FlowElements, VelocityField, buoyant_speed, element_velocity, radial_profile, vortex_profile
from .frame import GlimmerFrame
from .lights import LightSums, LightTable, LightTableSettings, blackbody_rgb, light_bounds, light_table
from .maps import ImageMap, VolumeMap
from .noise import PerlinNoise, turbulence
from .settings import (
    FieldSettings,
    FireSettings,
    FlowPrimitive,
    GlimmerSettings,
    VortexParticleSettings,
)
from .simulation import Simulation
from .sources import Emission, MeshInsideTest, SourceGeometry, SurfaceSource, VolumeSource
from .validation import FireSettingsError, MeshError, NoInsideError, StateError
from .vortex_particles import VortexParticles, envelope

__all__ = [
    "GRID_NAMES", "DensitySettings", "GridSpec", "LightSums", "LightTable", "LightTableSettings", "SparseVolume",
    "blackbody_rgb", "brute_force_density", "brute_force_fields", "light_bounds", "light_table", "voxelize",
    "voxelize_slabs",
    "Emission", "FieldSettings", "FireSettings", "FireSettingsError", "FlowPrimitive", "GlimmerFrame",
    "GlimmerSettings", "ImageMap", "MeshError", "MeshInsideTest", "NoInsideError", "SourceGeometry", "StateError",
    "PerlinNoise", "Simulation", "SurfaceSource",
    "FlowElements", "VelocityField", "VolumeMap", "VolumeSource", "VortexParticleSettings", "VortexParticles",
    "buoyant_speed", "element_velocity", "envelope", "radial_profile", "shapes", "turbulence", "vortex_profile",
]
