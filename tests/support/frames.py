"""Hand-made GlimmerFrames for the density and light tests, and a placed, turned domain for the smoke's."""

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


def simulated_sphere_frame(seed: int, steps: int) -> GlimmerFrame:
    """The frame after ``steps`` steps of a fire on a sphere of radius 0.15 (3–5 glimmers a step, fixed size, the
    given seed): real chains of many lengths, with flares among them, for the density tests."""
    from blender_fire_addon.core import FireSettings, FireSizeSettings, Simulation, SurfaceSource, shapes

    sim = Simulation(
        FireSettings(seed=seed, size=FireSizeSettings(mode="FIXED")),
        [SurfaceSource(*shapes.sphere(0.15)[:2], glimmers_per_step=(3, 5))],
    )
    for _ in range(steps):
        sim.step()
    return sim.frame()


def awkward_frame() -> GlimmerFrame:
    """Glimmers at the density kernel's edge cases: a point, a zero-length segment, joints, partly outside the
    box, wholly outside it, detached; several ages, masses and fire sizes."""
    chains = [
        [[0.0, 0.0, 0.0]],  # a point glimmer
        [[0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.12, 0.01, 0.08]],  # a zero-length first segment
        [[-0.1, 0.05, 0.0], [-0.05, 0.05, 0.05], [-0.1, 0.05, 0.1], [-0.05, 0.06, 0.15]],  # zig-zag (joints)
        [[0.25, 0.0, 0.0], [0.33, 0.0, 0.05]],  # partly outside the domain
        [[2.0, 2.0, 2.0], [2.0, 2.0, 2.1]],  # wholly outside
        vertical_chain(0.0, -0.1, 0.0, 0.2, 6),  # long and straight, detached
    ]
    return make_frame(
        chains,
        detached=[False, True, False, False, False, True],
        ages=[0.0, 0.3, 0.6, 0.2, 0.0, 0.9],
        masses=[1.0, 0.7, 1.2, 1.0, 1.0, 0.8],
        velocities=[(0, 0, 1), (1, 0, 0), (0, 1, 2), (0, 0, 1), (0, 0, 1), (-1, 0, 0.5)],
        scales=[1.0, 0.5, 1.5, 1.0, 1.0, 0.8],  # glimmers of fires of several sizes
    )


def turned_domain_matrix() -> np.ndarray:
    """A domain's box-to-world matrix away from the origin and turned 30° about z, scaled 0.8 × 0.8 × 1.2 (as
    every preset's is placed: centred above its fire): for ``GridSpec.oriented``."""
    turn = np.radians(30.0)
    return np.array(
        [
            [0.8 * np.cos(turn), -0.8 * np.sin(turn), 0.0, 0.3],
            [0.8 * np.sin(turn), 0.8 * np.cos(turn), 0.0, -0.2],
            [0.0, 0.0, 1.2, 1.2],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
