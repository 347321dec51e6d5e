"""What the engine reads from the scene for one simulation step (no bpy): the one hand-over type between the
scene reader and whoever steps the engine — the bake's worker and the live preview.

    inputs = reader.read_step()         # on Blender's main thread, at the step's (sub)frame
    apply_step(simulation, inputs)      # anywhere (the worker thread): sources get emission, ignition, geometry
    simulation.step(inputs.settings)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core import DensitySettings, FireSettings, GridSpec, LightTableSettings, SourceGeometry
from .digest import Digest


@dataclass
class StepInput:
    settings: FireSettings
    emissions: list                # per source: its glimmer rate (per m² or m³ and second), or an old
                                   # (min, max) count per step (a tuple), as ``set_emission`` takes it
    geometry: list                 # per source: SourceGeometry (a surface's world mesh, a volume's transform)
    ignition: list = field(default_factory=list)  # per source: (propagation, ignition, burn duration, fuel strength)
    maps: list = field(default_factory=list)      # per source: (fuel, propagation) pixels when they changed, or None
    vortex_geometry: SourceGeometry | None = None  # the separate vortex source's surface, if there is one
    frame: int | None = None       # the frame this step completes, when it is one to write
    density: DensitySettings | None = None
    lights: LightTableSettings | None = None
    grid: GridSpec | None = None               # the frame's grid: the domain's box where it is at that frame
    domain_matrix: np.ndarray | None = None    # the domain's world matrix at that frame (the file's space)

    def digest(self) -> bytes:
        """Equal for equal inputs (the preview compares frames by it)."""
        digest = Digest().add("settings", self.settings).add("emissions", self.emissions)
        digest.add("ignition", self.ignition)
        for index, geometry in enumerate(self.geometry):
            digest.add(f"geometry{index}", geometry.arrays())
        for index, maps in enumerate(self.maps):
            digest.add(f"maps{index}", [m for m in maps if m is not None] if maps is not None else None)
        if self.vortex_geometry is not None:
            digest.add("vortex_geometry", self.vortex_geometry.arrays())
        return digest.digest()


def apply_step(simulation, inputs: StepInput, *, geometry: bool = True):
    """Hand the step's emissions, ignition, maps and (unless ``geometry`` is False: the caller moves the sources
    itself) geometry to the simulation's sources, then call ``simulation.step``."""
    for index, (source, emission) in enumerate(zip(simulation.sources, inputs.emissions)):
        source.set_emission(emission)
        if inputs.ignition:
            source.set_ignition(*inputs.ignition[index])
        if inputs.maps and inputs.maps[index] is not None:
            source.set_maps(*inputs.maps[index])
        if geometry:
            inputs.geometry[index].move(source)
    if geometry and inputs.vortex_geometry is not None and simulation.vortex_source is not None:
        inputs.vortex_geometry.move(simulation.vortex_source)


__all__ = ["SourceGeometry", "StepInput", "apply_step"]
