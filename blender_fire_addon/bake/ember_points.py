"""A frame's embers as a CSV point cloud, ``embers_####.csv``, which Geometry Nodes' Import CSV node reads
(content/embers.py makes the node group): one row per ember, numeric columns that become point attributes.

Columns (``EMBER_COLUMNS``): ``x, y, z`` the position, ``vx, vy, vz`` the velocity per second, ``age`` in seconds,
``temperature`` in Kelvin, ``size`` the radius. Space: that of the frame's VDB file (bake/vdb_io.py): with the
domain's world matrix (in metres, ``SceneUnits.matrix_to_metres``), the domain's local space in its units, so an
object parented to the domain without an offset shows the embers where they flew, as its Volume shows the
fire; without one, world space in metres. A frame without embers is a file with the header alone (the node
reads it as an empty point cloud).

The text is the same for the same embers, byte for byte (fixed formats), whichever process writes it.
"""

from __future__ import annotations

import io

import numpy as np

from ..core.embers import EmberFrame
from . import folder as bake_folder

EMBER_COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "age", "temperature", "size")
_FORMATS = ("%.7g",) * 6 + ("%.5g", "%.6g", "%.5g")


def ember_table(frame: EmberFrame, object_matrix=None) -> np.ndarray:
    """(N, 9) rows of ``EMBER_COLUMNS`` in the file's space (module docstring)."""
    positions = np.asarray(frame.positions, np.float64).reshape(-1, 3)
    velocities = np.asarray(frame.velocities, np.float64).reshape(-1, 3)
    sizes = np.asarray(frame.sizes, np.float64)
    if object_matrix is not None:
        m = np.asarray(object_matrix, np.float64)
        inverse = np.linalg.inv(m)
        positions = positions @ inverse[:3, :3].T + inverse[:3, 3]
        velocities = velocities @ inverse[:3, :3].T
        sizes = sizes * abs(np.linalg.det(inverse[:3, :3])) ** (1.0 / 3.0)
    return np.column_stack([positions, velocities, frame.ages, frame.temperatures, sizes])


def ember_text(frame: EmberFrame, object_matrix=None) -> str:
    buffer = io.StringIO()
    buffer.write(",".join(EMBER_COLUMNS) + "\n")
    table = ember_table(frame, object_matrix)
    if len(table):
        np.savetxt(buffer, table, fmt=_FORMATS, delimiter=",")
    return buffer.getvalue()


def write_embers(path: str, frame: EmberFrame, object_matrix=None):
    """Write ``frame``'s embers to ``path`` atomically (bake/folder.py)."""
    bake_folder.write_text(path, ember_text(frame, object_matrix))


def read_embers(path: str) -> dict:
    """The columns of an ember file by name (N,) each (loading a bake checks every frame's with it). Raises
    DamagedFileError when the file cannot be read, is not an ember file, or holds values no bake writes."""
    try:
        with open(path, encoding="utf-8") as handle:
            header = handle.readline().strip().split(",")
            lines = [line for line in handle if line.strip()]
        rows = np.loadtxt(lines, delimiter=",", ndmin=2) if lines else np.zeros((0, len(EMBER_COLUMNS)))
    except FileNotFoundError:
        raise bake_folder.DamagedFileError(f'"{path}" is missing') from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise bake_folder.DamagedFileError(f'"{path}" is damaged ({exc})') from None
    if tuple(header) != EMBER_COLUMNS or (rows.size and rows.shape[1] != len(EMBER_COLUMNS)):
        raise bake_folder.DamagedFileError(f'"{path}" is not an ember file (columns {header})')
    rows = rows.reshape(-1, len(EMBER_COLUMNS))
    problem = _value_problem(rows)
    if problem:
        raise bake_folder.DamagedFileError(f'"{path}" is damaged ({problem})')
    return {name: rows[:, i] for i, name in enumerate(EMBER_COLUMNS)}


def _value_problem(rows: np.ndarray) -> str | None:
    """Why rows of ``EMBER_COLUMNS`` are no embers a bake writes: a value that is not finite, or a negative
    age, temperature or size (the first such row, counted from 1 after the header)."""
    bad = ~np.isfinite(rows)
    for name in ("age", "temperature", "size"):
        bad[:, EMBER_COLUMNS.index(name)] |= rows[:, EMBER_COLUMNS.index(name)] < 0
    if not bad.any():
        return None
    row, column = np.argwhere(bad)[0]
    return f"row {row + 1} has {EMBER_COLUMNS[column]} = {float(rows[row, column])!r}"
