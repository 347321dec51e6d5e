"""What the engine reads from the scene for one simulation step (no bpy): the one hand-over type between the
scene reader and whoever steps the engine — the bake's worker and the live preview.

    inputs = reader.read_step()         # on Blender's main thread, at the step's (sub)frame
    apply_step(simulation, inputs)      # anywhere (the worker thread): sources get their counts and geometry
    simulation.step(inputs.settings)
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core import DensitySettings, FireSettings, LightTableSettings, SourceGeometry
from .digest import Digest


@dataclass
class StepInput:
    settings: FireSettings
    glimmer_counts: list           # per source: (min, max) glimmers this step
    geometry: list                 # per source: SourceGeometry (a surface's world mesh, a volume's transform)
    frame: int | None = None       # the frame this step completes, when it is one to write
    density: DensitySettings | None = None
    lights: LightTableSettings | None = None

    def digest(self) -> bytes:
        """Equal for equal inputs (the preview compares frames by it)."""
        digest = Digest().add("settings", self.settings).add("counts", self.glimmer_counts)
        for index, geometry in enumerate(self.geometry):
            digest.add(f"geometry{index}", geometry.arrays())
        return digest.digest()


def apply_step(simulation, inputs: StepInput):
    """Hand the step's counts and geometry to the simulation's sources (then call ``simulation.step``)."""
    for source, counts, geometry in zip(simulation.sources, inputs.glimmer_counts, inputs.geometry):
        source.glimmers_per_step = counts
        geometry.move(source)


__all__ = ["SourceGeometry", "StepInput", "apply_step"]
