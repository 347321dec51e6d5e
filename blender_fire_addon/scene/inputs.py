"""What the engine reads from the scene for one simulation step (no bpy): the one hand-over type between the
scene reader and whoever steps the engine — the bake's worker and the live preview.

    inputs = reader.read_step()         # on Blender's main thread, at the step's (sub)frame
    apply_step(simulation, inputs)      # anywhere (the worker thread): sources get emission, ignition, geometry;
    simulation.step(inputs.settings)    # obstacles their place and shape

Blender's force fields need no hand-over of their own: they are part of the step's settings
(``FieldSettings.force_fields``), read at every step, so keyframes hold.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core import DensitySettings, FireSettings, GridSpec, LightTableSettings, SourceGeometry
from ..core.jets import set_jet
from .digest import Digest


@dataclass
class ObstacleGeometry:
    """Where an obstacle is at one step: its world matrix and, for a mesh that deforms, its local vertices (and
    triangles). ``move`` hands over only what differs from what the obstacle holds, so a still obstacle never
    rebuilds its distance field, and the same inputs do the same to the same state (a resumed bake goes on as
    the uninterrupted one)."""

    transform: np.ndarray
    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None

    def arrays(self) -> tuple:
        """The arrays it holds, in a fixed order (for fingerprints)."""
        return tuple(a for a in (self.transform, self.vertices, self.triangles) if a is not None)

    def _new_mesh(self, obstacle) -> bool:
        if self.vertices is None:
            return False
        if self.triangles is not None and not np.array_equal(self.triangles, obstacle.triangles):
            return True
        return not np.array_equal(self.vertices, obstacle.local_vertices)

    def move(self, obstacle):
        """The obstacle goes here during its next step (``set_transform`` / ``set_geometry``, when changed)."""
        if self._new_mesh(obstacle):
            obstacle.set_geometry(self.vertices, self.triangles)
        if not np.array_equal(self.transform, obstacle.transform):
            obstacle.set_transform(self.transform)

    def put(self, obstacle):
        """The obstacle is here now, at rest (``place``)."""
        new_mesh = self._new_mesh(obstacle)
        obstacle.place(self.transform, self.vertices if new_mesh else None, self.triangles if new_mesh else None)


@dataclass
class StepInput:
    settings: FireSettings
    emissions: list  # per source: its glimmer rate (per m² or m³ and second), or a (min, max) count per step
    # (a tuple), as ``set_emission`` takes it
    geometry: list  # per source: SourceGeometry (a surface's world mesh, a volume's transform)
    ignition: list = field(default_factory=list)  # per source: (propagation, ignition, burn duration, fuel strength)
    maps: list = field(default_factory=list)  # per source: (fuel, propagation) pixels when they changed, or None
    vortex_geometry: SourceGeometry | None = None  # the separate vortex source's surface, if there is one
    obstacles: list = field(default_factory=list)  # per obstacle: ObstacleGeometry
    frame: int | None = None  # the frame this step completes, when it is one to write
    density: DensitySettings | None = None
    lights: LightTableSettings | None = None
    grid: GridSpec | None = None  # the frame's grid: the domain's box where it is at that frame
    domain_matrix: np.ndarray | None = None  # the domain's world matrix at that frame (the file's space)
    vertex_maps: list = field(default_factory=list)  # per source: (fuel, propagation) per vertex, or None
    jets: list = field(default_factory=list)  # per source: its core.jets.Jet now, or None

    def digest(self) -> bytes:
        """Equal for equal inputs (the preview compares frames by it)."""
        digest = Digest().add("settings", self.settings).add("emissions", self.emissions)
        digest.add("ignition", self.ignition)
        for index, geometry in enumerate(self.geometry):
            digest.add(f"geometry{index}", geometry.arrays())
        for index, maps in enumerate(self.maps):
            digest.add(f"maps{index}", [m for m in maps if m is not None] if maps is not None else None)
        for index, values in enumerate(self.vertex_maps):
            digest.add(f"vertex_maps{index}", [v for v in values if v is not None] if values is not None else None)
        digest.add("jets", self.jets)
        if self.vortex_geometry is not None:
            digest.add("vortex_geometry", self.vortex_geometry.arrays())
        for index, obstacle in enumerate(self.obstacles):
            digest.add(f"obstacle{index}", obstacle.arrays())
        return digest.digest()


def apply_step(simulation, inputs: StepInput, *, geometry: bool = True):
    """Hand the step's emissions, ignition, maps (per vertex too) and (unless ``geometry`` is False: the caller
    moves the sources and obstacles itself) geometry to the simulation's sources and obstacles, before
    ``simulation.step``."""
    for index, (source, emission) in enumerate(zip(simulation.sources, inputs.emissions)):
        source.set_emission(emission)
        if inputs.ignition:
            source.set_ignition(*inputs.ignition[index])
        if inputs.maps and inputs.maps[index] is not None:
            source.set_maps(*inputs.maps[index])
        if inputs.vertex_maps and inputs.vertex_maps[index] is not None:
            source.set_vertex_maps(*inputs.vertex_maps[index])
        if inputs.jets:
            set_jet(source, inputs.jets[index])
        if geometry:
            inputs.geometry[index].move(source)
    if geometry and inputs.vortex_geometry is not None and simulation.vortex_source is not None:
        inputs.vortex_geometry.move(simulation.vortex_source)
    if geometry:
        for obstacle, place in zip(simulation.obstacles, inputs.obstacles):
            place.move(obstacle)


__all__ = ["ObstacleGeometry", "SourceGeometry", "StepInput", "apply_step"]
