"""The live preview's volume: the fire at the Preview Resolution on a Volume object beside the domain, with the
domain's material, so the viewport's Material Preview and Rendered modes (EEVEE and Cycles) show the fire about
as its bake will look.

Per frame shown: the engine's glimmers → ``core.preview_density`` (the fast approximation of the bake's density
on the preview's own grid, and its smoke on the smoke's coarser grid); both written as one small .vdb
with the bake's grid names and space (``bake.vdb_io``'s) into a temporary folder of the session, which the Volume
reloads. Writing a file was chosen by measurement: neither Blender 4.5 nor 5.2 lets
Python fill a Volume's grids, and a Geometry Nodes Points to Volume from the chains has no flame-versus-density,
no width profile along a chain and no smoke (see the README's benchmark).

The object shares the domain's material, so edits to it (colour ramp, density, smoke) show at once with no work
here; the look's settings the material reads from its object (the glimmers' thickness, the fire's size, the
temperature range) are copied onto the preview object with every frame. Everything made is marked as preview
data (``display.MARKER``) and removed with the preview; before the file is saved the Volume forgets its
temporary file (``forget_files``), and the folder goes when no domain shows a volume any more.
"""

import os
import shutil
import tempfile

import bpy
import numpy as np

from ..bake import vdb_io
from ..content import material
from ..core import GridSpec, smoke_grid
from ..core.preview_density import preview_grids, preview_smoke
from ..scene.meshes import matrix_array
from . import display

KEPT_FILES = 2
"""Files kept per domain: the one shown and the one before it (a viewport may still be reading it)."""

_folder: str | None = None


def folder() -> str:
    """The session's temporary folder for the preview's files (made when first needed)."""
    global _folder
    if _folder is None or not os.path.isdir(_folder):
        _folder = tempfile.mkdtemp(prefix="glimmer_fire_preview_")
    return _folder


def remove_folder():
    """The temporary folder and every file in it (no domain shows a volume any more)."""
    global _folder
    if _folder is not None:
        shutil.rmtree(_folder, ignore_errors=True)
    _folder = None


def new_object(domain, scene):
    """A Volume object beside ``domain`` (in its collection in ``scene``) with the domain's material."""
    name = f"{domain.name} Volume Preview"
    volume = bpy.data.volumes.new(name)
    volume[display.MARKER] = True
    volume.render.space = "WORLD"  # as the domain's (material.set_up_domain): density per world unit
    obj = bpy.data.objects.new(name, volume)
    obj[display.MARKER] = True
    obj.hide_select = True  # it follows the domain: moving it would misplace the fire
    obj.visible_diffuse = obj.visible_shadow = False  # as the domain (material.set_up_domain says why)
    display.link_beside(scene, domain, obj)
    return obj


def remove_object(obj):
    """The object and its Volume (never the domain's material, which it only borrows)."""
    volume = obj.data
    bpy.data.objects.remove(obj, do_unlink=True)
    if volume.users == 0:
        bpy.data.volumes.remove(volume)


class VolumeWriter:
    """One domain's preview files: a new name for every frame (a Volume reloads only when its path changes),
    the older ones removed."""

    def __init__(self, domain_name: str):
        self.prefix = "".join(c if c.isalnum() else "_" for c in domain_name)
        self.count = 0
        self.written: list[str] = []

    def next_path(self) -> str:
        self.count += 1
        return os.path.join(folder(), f"{self.prefix}_{self.count:06d}.vdb")

    def drop_old(self):
        while len(self.written) > KEPT_FILES:
            try:
                os.remove(self.written.pop(0))
            except FileNotFoundError:
                pass

    def remove_all(self):
        for path in self.written:
            try:
                os.remove(path)
            except FileNotFoundError:
                pass
        self.written.clear()


def preview_grid(domain, units, resolution: int) -> GridSpec:
    """The preview's grid: the domain's box (as ``scene.domains.domain_grid``) at ``resolution``."""
    return GridSpec.oriented(units.matrix_to_metres(matrix_array(domain.matrix_world)), resolution)


def make_volume(sim, grid: GridSpec, density, *, temperature: bool):
    """(fire grids, (smoke grid, smoke density) or None) of the simulation's current frame on ``grid``:
    ``preview_grids``' and ``preview_smoke``'s dense arrays, the smoke on its own coarser grid as the bake's."""
    fire = preview_grids(sim.frame(), grid, density, temperature=temperature)
    smoke = None
    if sim.settings.smoke.enabled:
        spec = smoke_grid(grid, sim.settings.smoke)
        smoke = (spec, preview_smoke(sim.smoke_frame(), spec, sim.settings.smoke))
    return fire, smoke


def write_volume(writer: VolumeWriter, grid: GridSpec, fire: dict, smoke, object_matrix) -> str:
    """Write the frame's grids to a new file, named and placed as a bake's (``bake.vdb_io``: ``flame``, ``heat``
    for the fire's density, ``temperature``, the smoke's ``density``; voxel index to the preview object's space,
    ``object_matrix`` its world matrix in metres). Each grid goes in with one dense copy (the bake's writer
    copies tile runs and rounds to half floats: twice the time for a file this small)."""
    vdb = vdb_io.load_openvdb()
    inverse = np.linalg.inv(np.asarray(object_matrix, np.float64))

    def new_grid(name, values, spec, origin=(0, 0, 0)):
        out = vdb.FloatGrid()
        out.name = name
        out.gridClass = vdb.GridClass.FOG_VOLUME
        out.transform = vdb.createLinearTransform((inverse @ spec.index_to_world()).T.tolist())
        out.copyFromArray(np.ascontiguousarray(values, np.float32), ijk=tuple(int(v) for v in origin), tolerance=0.0)
        return out

    names = {"flame": "flame", "density": vdb_io.FILE_GRID_NAMES["density"], "temperature": "temperature"}
    grids = [new_grid(names[key], values, grid) for key, values in fire.items()]
    if smoke is not None:
        grids.append(new_grid(vdb_io.SMOKE_GRID, smoke[1], smoke[0]))
    path = writer.next_path()
    try:
        vdb.write(path, grids)
    finally:
        del grids  # free the grids now (nanobind warns about openvdb objects alive at exit)
    writer.written.append(path)
    return path


def show_file(obj, domain, path: str, fire_scale: float, metres_per_unit: float):
    """Point the preview object at ``path``, where the domain is, with the domain's material and look settings."""
    obj.matrix_world = domain.matrix_world
    mat = material.domain_material(domain)
    volume = obj.data
    if list(volume.materials) != [mat]:
        volume.materials.clear()
        volume.materials.append(mat)
    units = mat.node_tree.nodes.get(material.SCENE_UNITS_NODE) if mat is not None and mat.node_tree else None
    if units is not None and units.inputs[1].default_value != metres_per_unit:  # unchanged: no material update
        material.set_scene_units(mat, metres_per_unit)  # as a shown bake does (bake/display.py)
    _copy_look(domain, obj, fire_scale)
    volume.filepath = path
    volume.grids.load()


def show_nothing(obj):
    volume = obj.data
    if volume.filepath:
        volume.filepath = ""


def _copy_look(domain, obj, fire_scale: float):
    """What the material reads from its object (``material.DOMAIN_THICKNESS`` and the rest), onto the preview
    object; only what differs, so an unchanged look sends no update."""
    source, target = domain.fire.domain, obj.fire.domain
    values = (
        (target.density, "thickness", source.density.thickness),
        (target.density, "temperature_old", source.density.temperature_old),
        (target.density, "temperature_young", source.density.temperature_young),
        (target, "baked_fire_scale", fire_scale),
    )
    for group, name, value in values:
        if not np.isclose(getattr(group, name), value, rtol=1e-6, atol=0.0):
            setattr(group, name, value)


def forget_files(objects):
    """Before a save: the preview Volumes keep no path to a temporary file in the .blend."""
    for obj in objects:
        show_nothing(obj)
