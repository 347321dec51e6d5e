"""The fire material's flame colour: a wood fire's (soot glowing red, orange and yellow: the ramp
``material.COLOUR_STOPS``) or premixed gas's (a gas stove, a Bunsen burner, a blowtorch: gas already mixed with
air burns hot and clean, with no soot to glow, so it shows the blue of its excited radicals, CH and C₂, dim
at the edges and brightest, pale blue, in its inner cone).

The choice is the colour ramp itself: ``set_flame_colour`` writes the ramp's stops and ``flame_colour`` reads
which one it holds, so it renders in Cycles and EEVEE with no shader of its own, and an artist's edits of the
ramp stay theirs. It builds on the candle's blue base (``material.set_blue_base``): that tints the young, thin
gas near a wick faint blue (``material.BLUE_COLOUR``, the premixed ramp's thin edge); a premixed flame is
blue throughout, so the blue base is switched off with it.
"""

from . import material

PREMIXED_STOPS = (
    (0.0, (0.003, 0.006, 0.04, 1.0)),
    (0.25, material.BLUE_COLOUR),
    (0.5, (0.02, 0.07, 0.35, 1.0)),
    (0.75, (0.05, 0.18, 0.8, 1.0)),
    (1.0, (0.16, 0.42, 1.2, 1.0)),
)
"""The premixed flame's ramp over the thresholded flame (linear RGBA, relative like COLOUR_STOPS): deep blue
at thin edges, the blue base's faint blue, a saturated blue body, a pale bright blue core (AgX keeps it blue
at this brightness; brighter, it drifts to white)."""

FLAME_COLOURS = {"WOOD": material.COLOUR_STOPS, "PREMIXED": PREMIXED_STOPS}

FLAME_COLOUR_ITEMS = (
    ("WOOD", "Wood", "Glowing soot: dark red edges, orange body, yellow-white core (wood, wax, paper)"),
    ("PREMIXED", "Premixed Gas", "Gas mixed with air before it burns: a blue flame (gas stove, Bunsen burner)"),
)


def set_flame_colour(mat, colour: str):
    """Give the fire material ``mat`` the ramp of ``colour`` ("WOOD" or "PREMIXED"). Raises KeyError for a
    material without the fire's colour ramp."""
    nodes = mat.node_tree.nodes
    ramp = nodes[material.COLOUR_NODE].color_ramp
    stops = FLAME_COLOURS[colour]
    elements = ramp.elements
    while len(elements) > 1:
        elements.remove(elements[-1])
    elements[0].position, elements[0].color = stops[0]
    for position, rgba in stops[1:]:
        elements.new(position).color = rgba
    if colour == "PREMIXED" and material.BLUE_HEIGHT_NODE in nodes:
        nodes[material.BLUE_HEIGHT_NODE].inputs["To Max"].default_value = 0.0  # all of it is blue already


def flame_colour(mat) -> str | None:
    """Which flame colour the material's ramp holds ("WOOD", "PREMIXED"), or None (edited, or no fire ramp)."""
    nodes = mat.node_tree.nodes if mat is not None and mat.node_tree is not None else {}
    if material.COLOUR_NODE not in nodes:
        return None
    elements = nodes[material.COLOUR_NODE].color_ramp.elements
    held = [(round(e.position, 4), tuple(round(c, 4) for c in e.color)) for e in elements]
    for name, stops in FLAME_COLOURS.items():
        if held == [(round(p, 4), tuple(round(c, 4) for c in rgba)) for p, rgba in stops]:
            return name
    return None
