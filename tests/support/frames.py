"""Hand-made GlimmerFrames for the density and light tests."""

import numpy as np

from blender_fire_addon.core import GlimmerFrame


def make_frame(chains, *, detached=None, ages=None, masses=None, velocities=None, scales=None) -> GlimmerFrame:
    """A GlimmerFrame from a list of particle chains (each (n, 3)); rows padded by repeating the last one."""
    count = len(chains)
    width = max(len(c) for c in chains)
    positions = np.zeros((count, width, 3), np.float32)
    vel = np.zeros((count, width, 3), np.float32)
    for g, chain in enumerate(chains):
        chain = np.asarray(chain, np.float32)
        positions[g, : len(chain)] = chain
        positions[g, len(chain) :] = chain[-1]
        if velocities is not None:
            v = np.broadcast_to(np.asarray(velocities[g], np.float32), chain.shape)
            vel[g, : len(chain)] = v
            vel[g, len(chain) :] = v[-1]
    return GlimmerFrame(
        time=0.0,
        step=0,
        positions=positions,
        velocities=vel,
        lengths=np.array([len(c) for c in chains], np.int32),
        detached=np.zeros(count, bool) if detached is None else np.asarray(detached, bool),
        age_fraction=np.zeros(count, np.float32) if ages is None else np.asarray(ages, np.float32),
        mass=np.ones(count, np.float32) if masses is None else np.asarray(masses, np.float32),
        ident=np.arange(count, dtype=np.int64),
        scale=np.ones(count, np.float32) if scales is None else np.asarray(scales, np.float32),
    )


def vertical_chain(x=0.0, y=0.0, z0=0.0, length=0.4, particles=5):
    z = np.linspace(z0, z0 + length, particles)
    return np.stack([np.full_like(z, x), np.full_like(z, y), z], axis=-1)
