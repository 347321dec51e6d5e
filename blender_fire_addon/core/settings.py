"""Simulation settings (paper §3.1–3.3), validated at construction.

Every class is a frozen dataclass: a bake builds a fresh one per step from the animated values, so a
setting can change over time without the simulation holding mutable configuration.
Units: metres and seconds; +Z is up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from dataclasses import field as dataclass_field

from .embers import EmberSettings
from .force_fields import FieldWeights, ForceField
from .smoke import SmokeSettings
from .validation import FireSettingsError, check_choice, check_number, check_range, check_vector

PRIMITIVE_KINDS = ("SOURCE", "SINK", "VORTEX")
MAX_SUBSTEPS = 256
"""Most sub-steps a step may take (see FireSettings.substeps): beyond it, a step is too long for the
shortest length interval, and the settings say so instead of silently slowing a bake a thousandfold."""


def _normalise(obj, name, value):
    object.__setattr__(obj, name, value)


def substeps_for(time_step: float, shortest_interval: float) -> int:
    """Sub-steps a step of ``time_step`` seconds takes when glimmers change length every ``shortest_interval``
    seconds or more (see FireSettings.substeps)."""
    return max(1, math.ceil(time_step / shortest_interval - 1e-9))


@dataclass(frozen=True)
class GlimmerSettings:
    """How glimmers are born, grow, shrink and move (paper §3.1)."""

    max_length: tuple = (5, 10)
    """Range of a glimmer's maximum chain length, in particles."""
    length_interval: tuple = (0.03, 0.05)
    """Range of the time between two changes of a glimmer's length, seconds. Sets the fire's pace."""
    attached_fraction: float = 0.4
    """Share of glimmers that stay attached to the surface all their life (the rest detach as they shrink)."""
    speed_multiplier: tuple = (0.8, 1.25)
    """Range of each glimmer's own velocity multiplier: keeps glimmers from moving in lockstep."""
    mass: tuple = (0.6, 1.0)
    """Range of glimmer mass (scaled by the fuel map); density amplitude follows it."""
    base_speed: float = 1.0
    """Global coefficient on the speed of detached glimmers' bases."""
    chain_step: float = 0.08
    """Euler step h along a chain, seconds: a segment is h × velocity long (with the chain length, it sets
    how tall the flame tongues are: about 1 m for the defaults' reference fire, 1 m across)."""
    flare_drag_time: float = 0.25
    """Seconds for a detached glimmer to forget its emitter's motion and drift with the air."""

    def __post_init__(self):
        _normalise(self, "max_length", check_range("max_length", self.max_length, low=1, high=64, integer=True))
        _normalise(
            self, "length_interval", check_range("length_interval", self.length_interval, low=0, high=60, low_open=True)
        )
        _normalise(self, "attached_fraction", check_number("attached_fraction", self.attached_fraction, low=0, high=1))
        _normalise(self, "speed_multiplier", check_range("speed_multiplier", self.speed_multiplier, low=0, high=100))
        _normalise(self, "mass", check_range("mass", self.mass, low=0, high=1e6))
        _normalise(self, "base_speed", check_number("base_speed", self.base_speed, low=0, high=100))
        _normalise(self, "chain_step", check_number("chain_step", self.chain_step, low=0, high=10, low_open=True))
        _normalise(
            self,
            "flare_drag_time",
            check_number("flare_drag_time", self.flare_drag_time, low=0, high=1e3, low_open=True),
        )


@dataclass(frozen=True)
class FlowPrimitive:
    """A source, sink or vortex (Wejchert & Haumann 1991).

    Source/sink: radial speed ±power·(1 − d/radius) for d < radius (d: distance from the centre).
    Vortex: tangential speed power·r/r_c inside the core radius r_c, power·exp(−(r − r_c)/falloff)
    outside it (r: distance from the axis), faded to zero at ``radius`` (exact profile in flow.py).
    """

    kind: str
    position: tuple = (0.0, 0.0, 0.0)
    power: float = 1.0
    radius: float = 1.0
    axis: tuple = (0.0, 0.0, 1.0)
    core_radius: float = 0.2
    falloff: float = 0.3

    def __post_init__(self):
        check_choice("flow primitive kind", self.kind, PRIMITIVE_KINDS)
        _normalise(self, "position", check_vector("flow primitive position", self.position))
        _normalise(self, "power", check_number("flow primitive power", self.power, low=-1e4, high=1e4))
        _normalise(self, "radius", check_number("flow primitive radius", self.radius, low=0, high=1e5, low_open=True))
        axis = check_vector("flow primitive axis", self.axis)
        norm = math.sqrt(sum(a * a for a in axis))
        if norm == 0:
            raise FireSettingsError("flow primitive axis must be a non-zero vector, got (0, 0, 0)")
        _normalise(self, "axis", tuple(a / norm for a in axis))
        _normalise(
            self,
            "core_radius",
            check_number("vortex core_radius", self.core_radius, low=0, high=self.radius, low_open=True),
        )
        _normalise(self, "falloff", check_number("vortex falloff", self.falloff, low=0, high=1e5, low_open=True))


def up_from_gravity(gravity) -> tuple:
    """The unit direction hot gas rises along under ``gravity`` (m/s², a 3-vector): against it, +Z without."""
    norm = math.sqrt(sum(g * g for g in gravity))
    return tuple(-g / norm for g in gravity) if norm > 0 else (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class FieldSettings:
    """The velocity field's global parts (paper §3.3)."""

    buoyancy: float = 9.0
    """Upward acceleration of hot gas, m/s²."""
    buoyancy_max_speed: float = 3.0
    """Terminal rising speed, m/s: buoyant speed approaches it as drag balances the lift."""
    wind: tuple = (0.0, 0.0, 0.0)
    """Global wind, m/s."""
    noise_amplitude: float = 1.0
    """Perlin turbulence speed, m/s."""
    noise_scale: float = 0.25
    """Size of turbulence features, metres."""
    noise_rate: float = 1.5
    """How fast the turbulence changes: noise-field units travelled per second along Z."""
    noise_octaves: int = 1
    """Perlin octaves summed (each half the size and amplitude of the previous)."""
    primitives: tuple = ()
    """Flow primitives (sources, sinks, vortices) of this step."""
    force_fields: tuple = ()
    """Blender force fields (ForceField: Wind, Force, Vortex, Turbulence, Drag) of this step."""
    field_weights: FieldWeights = dataclass_field(default_factory=FieldWeights)
    """How much each kind of force field acts (Mantaflow's Field Weights)."""
    force_response_time: float = 1.0
    """Seconds: a force field of flow 0 moves the gas at this time × its force (force_fields.py)."""
    rise_stretch: float = 1.0
    """Factor on the fire's own motion along up (buoyancy, turbulence, vortex particles, puffing rings; not the
    wind, primitives or fields): fire_size.scaled_settings sets it for Heskestad's flame heights."""
    gravity: tuple = (0.0, 0.0, -9.81)
    """The scene's gravity, m/s² (Blender's Scene › Gravity; zero when it is off): hot gas rises against it,
    with buoyancy in proportion to its strength over 9.81 (core/gravity.py)."""

    def __post_init__(self):
        _normalise(self, "buoyancy", check_number("buoyancy", self.buoyancy, low=-1e3, high=1e3))
        _normalise(
            self,
            "buoyancy_max_speed",
            check_number("buoyancy_max_speed", self.buoyancy_max_speed, low=0, high=1e3, low_open=True),
        )
        _normalise(self, "wind", check_vector("wind", self.wind))
        _normalise(self, "noise_amplitude", check_number("noise_amplitude", self.noise_amplitude, low=0, high=1e3))
        _normalise(self, "noise_scale", check_number("noise_scale", self.noise_scale, low=0, high=1e5, low_open=True))
        _normalise(self, "noise_rate", check_number("noise_rate", self.noise_rate, low=0, high=1e3))
        _normalise(
            self, "noise_octaves", check_number("noise_octaves", self.noise_octaves, low=1, high=6, integer=True)
        )
        prims = tuple(self.primitives)
        for p in prims:
            if not isinstance(p, FlowPrimitive):
                raise FireSettingsError(f"primitives must hold FlowPrimitive values, got {type(p).__name__}")
        _normalise(self, "primitives", prims)
        force_fields = tuple(self.force_fields)
        for f in force_fields:
            if not isinstance(f, ForceField):
                raise FireSettingsError(f"force_fields must hold ForceField values, got {type(f).__name__}")
        _normalise(self, "force_fields", force_fields)
        if not isinstance(self.field_weights, FieldWeights):
            raise FireSettingsError(f"field_weights must be a FieldWeights, got {type(self.field_weights).__name__}")
        _normalise(
            self,
            "force_response_time",
            check_number("force_response_time", self.force_response_time, low=0, high=1e3, low_open=True),
        )
        _normalise(self, "gravity", check_vector("gravity", self.gravity))
        _normalise(
            self, "rise_stretch", check_number("rise_stretch", self.rise_stretch, low=0, high=100, low_open=True)
        )

    @property
    def up(self) -> tuple:
        """The unit direction hot gas rises along: against gravity (+Z when there is none)."""
        return up_from_gravity(self.gravity)


@dataclass(frozen=True)
class VortexParticleSettings:
    """Short-lived vortices emitted by the fire and carried by the field (paper §3.3, last paragraph)."""

    rate: float = 1.5
    """Vortex particles born per second per m² of emitter surface, for the reference fire (FireSizeSettings:
    a fire k times larger gets vortices k times larger and k^−2.5 times as many per m² and second, so it
    holds as many). Births per step are Poisson-drawn from rate · area · time step: independent of the
    step. 0 switches the system off."""
    per_step: tuple | None = None
    """A set (min, max) range of vortex particles born per step, uniform, whatever the step and the emitters'
    size (``rate`` is then ignored): for a known number of vortices. None: use ``rate``."""
    strength: float = 1.2
    """Tangential speed at the core edge of a vortex of multiplier 1, m/s."""
    power_multiplier: tuple = (0.5, 1.5)
    """Range of each vortex's random power multiplier."""
    radius: tuple = (0.15, 0.35)
    """Range of the radius of influence, metres."""
    lifetime: tuple = (0.3, 0.8)
    """Range of lifetimes, seconds."""
    core_fraction: float = 0.3
    """Core radius as a fraction of the radius of influence."""
    falloff_fraction: float = 0.3
    """Exponential falloff length as a fraction of the radius of influence."""
    wander_rate: float = 2.0
    """How fast noise turns a vortex's axis and varies its power, per second."""
    power_variation: float = 0.5
    """Relative amplitude of the noise on a vortex's power (0 = constant)."""
    max_count: int = 256
    """Live vortex cap; births beyond it are skipped."""

    def __post_init__(self):
        _normalise(self, "rate", check_number("vortex rate", self.rate, low=0, high=1e9))
        if self.per_step is not None:
            _normalise(self, "per_step", check_range("vortex per_step", self.per_step, low=0, high=10000, integer=True))
        _normalise(self, "strength", check_number("vortex strength", self.strength, low=0, high=1e4))
        _normalise(
            self, "power_multiplier", check_range("vortex power_multiplier", self.power_multiplier, low=0, high=1e3)
        )
        _normalise(self, "radius", check_range("vortex radius", self.radius, low=0, high=1e4, low_open=True))
        _normalise(self, "lifetime", check_range("vortex lifetime", self.lifetime, low=0, high=1e4, low_open=True))
        _normalise(
            self,
            "core_fraction",
            check_number("vortex core_fraction", self.core_fraction, low=0, high=1, low_open=True),
        )
        _normalise(
            self,
            "falloff_fraction",
            check_number("vortex falloff_fraction", self.falloff_fraction, low=0, high=100, low_open=True),
        )
        _normalise(self, "wander_rate", check_number("vortex wander_rate", self.wander_rate, low=0, high=1e3))
        _normalise(self, "power_variation", check_number("vortex power_variation", self.power_variation, low=0, high=1))
        _normalise(
            self, "max_count", check_number("vortex max_count", self.max_count, low=0, high=100000, integer=True)
        )


SIZE_MODES = ("FUEL", "FLAME_HEIGHT", "FIXED")


@dataclass(frozen=True)
class FireSizeSettings:
    """How big the fire is (Froude similarity, core/fire_size.py).

    The other settings describe a *reference fire* ``reference_diameter`` across. A fire k times larger
    looks the same, k times larger and √k times slower: every length of the settings is scaled by k,
    every speed and time by √k (buoyancy, an acceleration, stays), and emission rates per m² by k^−2.5 so
    that the fire holds as many glimmers. Its puffing slows as 1/√k, as real fires' do (f ∝ 1/√D).
    Wind, flow primitives and the simulation step are the scene's own and are never scaled.
    """

    mode: str = "FUEL"
    """FUEL: k = D / reference_diameter, D the emitters' horizontal size (fire_size.footprint); FLAME_HEIGHT:
    k = flame_height / reference_flame_height; FIXED: k = 1, the settings taken as they are."""
    reference_diameter: float = 1.0
    """Horizontal size D of the fire the settings describe, metres."""
    reference_flame_height: float = 1.5
    """Mean flame height of that reference fire, metres (measured: it turns a Flame Height into k)."""
    flame_height: float = 1.5
    """The flame height asked for in FLAME_HEIGHT mode, metres."""
    heat_release: float = 500.0
    """The fuel's heat release per m² of its footprint, kW/m² (fire_size.heskestad_height; a pool fire or wood
    pile burns at 500–1000; its walls, the emitters' faces that face sideways, add fire_size.WALL_SHARE of it per
    m²). Following the fuel, flame heights follow Heskestad's law across sizes with it: small fires are
    relatively taller, large ones relatively shorter, a solid taller than a plane of its footprint. 500 (the
    default): a 1 m plane's flames 1.54 m, the reference fire's 1.5; Blender's 2 m default cube's 1.25 times
    Froude's from its base (its sides burn too), so they stand more than a cube height above it. 0: flames in
    proportion to the fire (Froude similarity alone), as the presets keep their tuned proportions."""

    def __post_init__(self):
        check_choice("size mode", self.mode, SIZE_MODES)
        _normalise(
            self,
            "reference_diameter",
            check_number("reference_diameter", self.reference_diameter, low=0, high=1e4, low_open=True),
        )
        _normalise(
            self,
            "reference_flame_height",
            check_number("reference_flame_height", self.reference_flame_height, low=0, high=1e4, low_open=True),
        )
        _normalise(
            self, "flame_height", check_number("flame_height", self.flame_height, low=0, high=1e4, low_open=True)
        )
        _normalise(self, "heat_release", check_number("heat_release", self.heat_release, low=0, high=1e5))


@dataclass(frozen=True)
class PuffSettings:
    """Puffing (core/puffing.py): the fire sheds a ring vortex near its base once per period; it rises with
    the plume and pinches the flame, so the upper flame pulses at f = frequency / √(D / 1 m) (Cetegen &
    Ahmed 1993: 1.5 Hz at 1 m). Lengths are fractions of the fire's size D, times fractions of the period."""

    strength: float = 3.0
    """Swirl speed at the ring's core edge for the reference fire, m/s (scaled ∝ √k); 0 = no puffing."""
    frequency: float = 1.5
    """Puffing frequency of a fire 1 m across, Hz."""
    ring_radius: float = 0.65
    """Radius of the ring, as a fraction of D (wider than the fire: the ring rolls up at the flame's edge)."""
    core_radius: float = 0.5
    """Core radius of the ring's swirl, as a fraction of the ring radius."""
    falloff: float = 0.5
    """Exponential decay length of the swirl outside the core, as a fraction of the ring radius."""
    reach: float = 0.9
    """Distance from the ring's core circle where its swirl has faded to zero, as a fraction of the ring
    radius (at most 1: the swirl never reaches the axis, where its direction would be undefined)."""
    birth_height: float = 0.1
    """Where a ring forms, as a fraction of D above the emitters' lowest point."""
    lifetime: float = 1.0
    """A ring's life, in periods (its strength fades in and out over it)."""
    jitter: float = 0.1
    """Random shift of each shedding time, as a fraction of the period (uniform ±)."""
    draught: float = 0.0
    """Swirl speed added to ``strength`` per m/s of draught across the fire (the wind and Blender's force
    fields at its footprint), so a flame steady in still air flickers when disturbed, as a candle does at
    about 10 Hz (simulation.draught_speed); 0: the draught does not change the puffing."""

    def __post_init__(self):
        _normalise(self, "strength", check_number("puff strength", self.strength, low=0, high=1e4))
        _normalise(self, "frequency", check_number("puff frequency", self.frequency, low=0, high=1e3, low_open=True))
        _normalise(
            self, "ring_radius", check_number("puff ring_radius", self.ring_radius, low=0, high=100, low_open=True)
        )
        _normalise(self, "reach", check_number("puff reach", self.reach, low=0, high=1, low_open=True))
        _normalise(
            self,
            "core_radius",
            check_number("puff core_radius", self.core_radius, low=0, high=self.reach, low_open=True),
        )
        _normalise(self, "falloff", check_number("puff falloff", self.falloff, low=0, high=100, low_open=True))
        _normalise(self, "birth_height", check_number("puff birth_height", self.birth_height, low=-100, high=100))
        _normalise(self, "lifetime", check_number("puff lifetime", self.lifetime, low=0, high=100, low_open=True))
        _normalise(self, "jitter", check_number("puff jitter", self.jitter, low=0, high=0.5))
        _normalise(self, "draught", check_number("puff draught", self.draught, low=0, high=1e3))


_GROUPS = (
    ("glimmers", "GlimmerSettings"),
    ("field", "FieldSettings"),
    ("vortices", "VortexParticleSettings"),
    ("size", "FireSizeSettings"),
    ("puffing", "PuffSettings"),
    ("smoke", "SmokeSettings"),
    ("embers", "EmberSettings"),
)


@dataclass(frozen=True)
class FireSettings:
    """Everything a simulation step needs besides the sources' geometry."""

    time_step: float = 1.0 / 48.0
    """Seconds per simulation step (a 24 fps frame holds two steps by default)."""
    seed: int = 0
    """Seed of the one random generator of a bake: same scene and seed, same fire."""
    glimmers: GlimmerSettings = dataclass_field(default_factory=GlimmerSettings)
    field: FieldSettings = dataclass_field(default_factory=FieldSettings)
    vortices: VortexParticleSettings = dataclass_field(default_factory=VortexParticleSettings)
    smoke: SmokeSettings = dataclass_field(default_factory=SmokeSettings)
    embers: EmberSettings = dataclass_field(default_factory=EmberSettings)
    size: FireSizeSettings = dataclass_field(default_factory=FireSizeSettings)
    puffing: PuffSettings = dataclass_field(default_factory=PuffSettings)
    max_glimmers: int = 100_000
    """Live glimmer cap: births beyond it are skipped (keeps a runaway emitter from eating memory)."""

    def __post_init__(self):
        _normalise(self, "time_step", check_number("time_step", self.time_step, low=0, high=10, low_open=True))
        _normalise(self, "seed", check_number("seed", self.seed, low=0, high=2**63 - 1, integer=True))
        _normalise(
            self, "max_glimmers", check_number("max_glimmers", self.max_glimmers, low=0, high=10_000_000, integer=True)
        )
        for name, cls_name in _GROUPS:
            if not isinstance(getattr(self, name), globals()[cls_name]):
                raise FireSettingsError(f"{name} must be a {cls_name}, got {type(getattr(self, name)).__name__}")
        if self.substeps > MAX_SUBSTEPS:
            shortest = self.glimmers.length_interval[0]
            raise FireSettingsError(
                f"length_interval min ({shortest:g} s) must be at least time_step / {MAX_SUBSTEPS} "
                f"({self.time_step / MAX_SUBSTEPS:.3g} s): take more steps per frame or a longer interval"
            )

    @property
    def substeps(self) -> int:
        """Sub-steps per step: ⌈time_step / shortest length interval⌉ (1 for the defaults).

        A glimmer changes length once per interval, and lives 2·max − 1 intervals. When intervals are shorter
        than a step, a whole life would fit inside one step and never be seen; so the simulation splits the
        step into this many sub-steps, each no longer than the shortest interval. Every length change then
        gets a sub-step of its own, births spread over the sub-steps, and each frame shows glimmers at every
        stage of their lives. The cost of a step grows with the sub-steps (chains are traced once per step,
        the rest of the update once per sub-step). The interval is the settings' own: a fire scaled larger
        (FireSizeSettings) has longer intervals, so it never needs more sub-steps.
        """
        return substeps_for(self.time_step, self.glimmers.length_interval[0])

    def replace(self, **changes) -> FireSettings:
        """A copy with some values changed; nested groups accept dicts, e.g. ``field={"wind": (1, 0, 0)}``."""
        for name, _ in _GROUPS:
            if isinstance(changes.get(name), dict):
                changes[name] = replace(getattr(self, name), **changes[name])
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """Plain nested dict (for hashing and metadata)."""

        def convert(value):
            if hasattr(value, "__dataclass_fields__"):
                return {f.name: convert(getattr(value, f.name)) for f in fields(value)}
            if isinstance(value, (tuple, list)):
                return [convert(v) for v in value]
            return value

        return convert(self)
