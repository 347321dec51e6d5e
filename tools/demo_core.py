"""Core-only demo: simulate a burning sphere and draw its glimmer chains (front view) as PNG frames.

.venv/bin/python tools/demo_core.py [OUTDIR]
"""

import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from images import save_png  # noqa: E402  (Blender saves the PNGs: run with the bpy venv)

from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes  # noqa: E402


def draw_chains(frame, size=(360, 480), view=((-1.0, 1.0), (-0.7, 2.0))):
    """Rasterize chain segments into an additive image, coloured from yellow (young) to red (old)."""
    w, h = size
    (x0, x1), (z0, z1) = view
    img = np.zeros((h, w, 3))
    for k in range(frame.positions.shape[1] - 1):
        use = frame.lengths > k + 1
        a, b = frame.positions[use, k], frame.positions[use, k + 1]
        age = frame.age_fraction[use]
        colour = np.stack([np.ones_like(age), 0.9 * (1 - age) + 0.15, 0.3 * (1 - age)], axis=1)
        for t in np.linspace(0, 1, 6):  # a few samples per segment are enough at this size
            p = a + (b - a) * t
            px = ((p[:, 0] - x0) / (x1 - x0) * (w - 1)).astype(int)
            pz = ((z1 - p[:, 2]) / (z1 - z0) * (h - 1)).astype(int)
            ok = (px >= 0) & (px < w) & (pz >= 0) & (pz < h)
            np.add.at(img, (pz[ok], px[ok]), 0.08 * colour[ok])
    return 1 - np.exp(-3 * img)


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "out" / "demo_core")
    out.mkdir(parents=True, exist_ok=True)
    sphere = SurfaceSource(*shapes.sphere(0.4)[:2], glimmers_per_step=(30, 40))
    sim = Simulation(FireSettings(seed=1), [sphere])
    for frame_number in range(1, 49):
        for _ in range(2):  # two steps per 24 fps frame
            sim.step()
        if frame_number % 12 == 0:
            path = out / f"glimmers_{frame_number:04d}.png"
            save_png(path, draw_chains(sim.frame()))
            print(f"wrote {path}  ({len(sim.glimmers)} glimmers)")


if __name__ == "__main__":
    main()
