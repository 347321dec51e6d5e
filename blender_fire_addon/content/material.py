"""The domain's fire material: a glowing, absorbing gas whose colour follows how much young gas it holds.

    flame grid ─ Map Range "Fire Threshold" ─ Color Ramp "Fire Colour" ───────────────┐
        │                                                                   Mix "Fire Blue" ─ emission colour
        │   near "Fire Blue Base"'s object × youth (temperature grid) × thin ─┘
        └─ × "Fire Density" ÷ glimmer thickness × "Fire Sheet" = σ ─┬─ density (absorbs, neutral, no scatter)
                                                                     └─ × "Fire Brightness" ─ emission strength

σ is stepped at the flame sheet's edge ("Fire Sheet", SHEET_EDGE): thin gas keeps only HALO of its opacity
and GLOW_HALO of its glow, a faint transparent veil of dark red, and the flame proper starts abruptly there,
as soot glows in a thin zone and stops (issue 23: a tongue's edge is sharp however soft the tongue). The glow
per unit of flame is strongest in that sheet and falls to RIM_CORE of it in the dense gas inside ("Sheet
Rim", RIM), while the opacity does not: the fire is lit by luminous sheets round its tongues, folds show in
the core where sheets overlap, and the core stays as translucent as before (the logs show through it). The
step is a smoothstep of the grid's interpolated flame, so it is anti-aliased, not stair-stepped at the voxels;
the detail inside each glimmer (core/flame_detail.py) folds that edge into licks and sheets.

The gas emits glow · B · colour per metre and absorbs σ per metre (glow = σ in the sheet), so a ray's
radiance builds up as the flame thickens and levels off at about B · colour where the flame is opaque
(a thick flame glows like a surface at its temperature, as a black body does). That keeps the look the same
however many glimmers overlap: dense, young gas reaches the ramp's pale yellow and stops there instead of
burning out to white, thin edges stay dim and red, old gas (little ``flame``) fades to transparent tips.

σ is Density × flame / thickness, the thickness the glimmers have: the domain's (``fire.domain.density.thickness``,
through an Object attribute) times the size of the baked fire over the reference fire's
(``fire.domain.baked_fire_scale``, Fire Size), and the domain's volume is set to world units (``set_up_domain``):
a candle and a bonfire made of glimmers of their own sizes look equally solid, and a fire scaled up or down
looks as it did.

The ramp is chosen for Blender's default view, AgX, which desaturates bright colours and shows bright
saturated orange as salmon-pink: its bright end is yellower than the colour it shows and its stops climb
steeply in brightness (dark red edges about 50 times dimmer than the core). Filmic shows the same ramp a
little more yellow. A candle's base glows faint blue where its gas is young (youth 0 oldest … 1 newest,
from the temperature grid and the domain's temperature range) and near the wick: ``set_blue_base``; off
by default, and then nothing reads the temperature grid, so the bake does not write it (``reads_temperature``).

Smoke (the ``density`` grid, when the fire smokes) is a second volume added to the fire's: it absorbs and
scatters a little ("Smoke Colour" is its albedo: dark soot), "Smoke Density" scales it. Its extinction is per
metre, so "Metres per Unit" (``set_scene_units``, when frames are shown) turns it into the scene's units; the
flame's needs no such node, as the thickness it divides by is stored in scene units. Nodes are those EEVEE
supports too. Artists edit the ramp and the named nodes; the panel shows them.
"""

import bpy

MATERIAL_NAME = "Fire"
THRESHOLD_NODE = "Fire Threshold"
COLOUR_NODE = "Fire Colour"
BRIGHTNESS_NODE = "Fire Brightness"
DENSITY_NODE = "Fire Density"
BLUE_YOUTH_NODE = "Fire Blue Youth"
BLUE_BASE_NODE = "Fire Blue Base"
BLUE_HEIGHT_NODE = "Fire Blue Height"
BLUE_NODE = "Fire Blue"
TEMPERATURE_NODE = "Temperature Grid"
VOLUME_NODE = "Fire Volume"
SMOKE_DENSITY_NODE = "Smoke Density"
SMOKE_VOLUME_NODE = "Smoke Volume"
SCENE_UNITS_NODE = "Metres per Unit"
SHEET_NODE = "Fire Sheet"

TEMPERATURE_GRID = "temperature"
"""The temperature grid's name in the frame files (bake/vdb_io.py), as Cycles' Attribute node reads it."""

DOMAIN_THICKNESS = "fire.domain.density.thickness"
DOMAIN_FIRE_SCALE = "fire.domain.baked_fire_scale"
DOMAIN_TEMPERATURE_OLD = "fire.domain.density.temperature_old"
DOMAIN_TEMPERATURE_YOUNG = "fire.domain.density.temperature_young"

# Colour ramp stops over the thresholded flame: (position, linear RGBA). The thick-flame radiance is
# Brightness × colour, so the colours carry the relative brightness: dark red at thin edges, red-orange,
# orange in the body, then a steep climb to the core's pale yellow, which AgX shows as yellow-white.
COLOUR_STOPS = (
    (0.0, (0.02, 0.0007, 0.0, 1.0)),
    (0.25, (0.07, 0.005, 0.0005, 1.0)),
    (0.5, (0.16, 0.022, 0.0, 1.0)),
    (0.72, (0.3, 0.075, 0.001, 1.0)),
    (0.87, (0.55, 0.18, 0.002, 1.0)),
    (1.0, (1.0, 0.47, 0.008, 1.0)),
)
FLAME_RANGE = (0.02, 0.47)
"""Flame density where the ramp starts and where it reaches the core's colour (issue 23: reached sooner than
at 0.6, so a tongue's body is its bright colour right behind its edge instead of a wide orange glow; sooner
still washes the small pictures out)."""
BRIGHTNESS = 5.1
"""Radiance of an opaque flame sheet (linear; its glow over its opacity is GLOW_HALO … 1 … RIM_CORE of this):
under AgX a pale yellow, under Filmic a full yellow."""
OPACITY = 2.0
"""Optical depth per glimmer thickness of fully young gas (flame 1)."""
SHEET_EDGE = (0.2, 0.3)
"""Flame density over which a flame sheet's glow and opacity rise from their halo shares to full (a smoothstep).
From 0.12–0.2 (issue 23, s39): the gas between 0.12 and 0.2 glowed as a dim orange shoulder outside each
tongue and the faint wisps above the fire were lit with it, so the 10–90 % climb at a hero row's edge
started far out (tests/blender/test_hero_look.py); starting higher puts the edge where the tongue's body is."""
HALO = 0.15
"""Share of the opacity thin gas below SHEET_EDGE keeps: a faint, transparent dark-red veil."""
GLOW_HALO = 0.2
"""Share of the glow thin gas below SHEET_EDGE keeps: the veil is much dimmer than the sheet (0.1 leaves the
floor right round the Planks looking salmon-lit in the look test, as the veil no longer covers it)."""
RIM = (0.25, 0.55)
"""Flame density over which the glow per unit of flame falls from the sheet's full glow to RIM_CORE of it (a
smoothstep): the luminous zone is the flame sheet itself, just inside its edge, as soot glows in a thin zone.
It starts inside SHEET_EDGE, so the sheet is at full glow right behind its edge; the dim side licks of a
tongue's upper part (gas of flame 0.3–0.5) glow closer to the core's brightness beside them (issue 23)."""
RIM_CORE = 0.2
"""Share of the sheet's glow per unit of flame that the dense gas inside keeps (its opacity stays full): the
core is lit by the sheets it is folded of, brighter where they overlap, and stays translucent. From 0.35 with
the sheet above (s39): a dimmer core keeps the side licks near its brightness and keeps the small pictures'
colours saturated under AgX (tests/blender/test_look.py: the brighter sheet alone washed the Overhang, the
Planks and the default cube out, median saturation 0.48–0.57 < 0.6). The ramp's top two stops lost a little
green with it, so the dimmer core reads golden rather than khaki under AgX."""
BLUE_COLOUR = (0.01, 0.03, 0.15, 1.0)
"""Emission colour of the thin young gas at a candle's base (relative, like the ramp's): a faint blue."""
BLUE_IN_CORE = 0.6
"""Share of the blue lost where the flame is dense (1: none in a dense core)."""
BLUE_YOUTH = (0.4, 0.6)
"""Youth over which a candle's base turns from no blue to full blue (old gas near the wick stays warm)."""
SMOKE_DENSITY = 0.005
"""Extinction per metre per unit of the smoke grid (its puffs' mass per m³): a Smoke amount of 1 gives a dark
plume that thins out as it spreads."""
SMOKE_COLOUR = (0.12, 0.11, 0.1, 1.0)
"""The smoke's scattering albedo: dark, a little brown (soot)."""


def _grid_location(x, y):
    return (x * 220.0, y * -180.0)


class _Tree:
    def __init__(self, tree):
        self.nodes, self.links = tree.nodes, tree.links

    def node(self, kind, name, x, y, **settings):
        node = self.nodes.new(kind)
        node.name = node.label = name
        node.location = _grid_location(x, y)
        for key, value in settings.items():
            setattr(node, key, value)
        return node

    def attribute(self, name, attribute, x, y, kind="GEOMETRY"):
        return self.node("ShaderNodeAttribute", name, x, y, attribute_name=attribute, attribute_type=kind)

    def math(self, name, operation, a, b, x, y):
        """Math node ``a (operation) b``; a and b are sockets or numbers."""
        node = self.node("ShaderNodeMath", name, x, y, operation=operation)
        for index, value in enumerate((a, b)):
            if isinstance(value, (int, float)):
                node.inputs[index].default_value = value
            else:
                self.links.new(value, node.inputs[index])
        return node

    def map_range(self, name, value, from_min, from_max, x, y, to_max=1.0):
        node = self.node("ShaderNodeMapRange", name, x, y, clamp=True)
        node.inputs["From Min"].default_value = from_min
        node.inputs["From Max"].default_value = from_max
        node.inputs["To Max"].default_value = to_max
        self.links.new(value, node.inputs["Value"])
        return node


def new_fire_material(name: str = MATERIAL_NAME):
    """A new material with the fire node tree (set its domain up with ``set_up_domain``)."""
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):  # 5.x always has nodes and warns when use_nodes is set
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    t = _Tree(tree)

    flame = t.attribute("Flame Grid", "flame", 0, 0)
    temperature = t.attribute(TEMPERATURE_NODE, TEMPERATURE_GRID, 0, 2.2)
    reference_thickness = t.attribute("Reference Thickness", DOMAIN_THICKNESS, -1, 1.2, kind="OBJECT")
    fire_scale = t.attribute("Fire Scale", DOMAIN_FIRE_SCALE, -1, 2.0, kind="OBJECT")
    thickness = t.math(
        "Glimmer Thickness", "MULTIPLY", reference_thickness.outputs["Fac"], fire_scale.outputs["Fac"], 0, 1.2
    )
    t_old = t.attribute("Temperature Old", DOMAIN_TEMPERATURE_OLD, 0, 3.2, kind="OBJECT")
    t_young = t.attribute("Temperature Young", DOMAIN_TEMPERATURE_YOUNG, 0, 4.2, kind="OBJECT")

    threshold = t.map_range(THRESHOLD_NODE, flame.outputs["Fac"], *FLAME_RANGE, 1, -0.6)
    ramp = t.node("ShaderNodeValToRGB", COLOUR_NODE, 2, -0.8)
    elements = ramp.color_ramp.elements
    while len(elements) > 1:
        elements.remove(elements[-1])
    elements[0].position, elements[0].color = COLOUR_STOPS[0]
    for position, colour in COLOUR_STOPS[1:]:
        elements.new(position).color = colour
    ramp.color_ramp.interpolation = "LINEAR"
    t.links.new(threshold.outputs["Result"], ramp.inputs["Fac"])

    # Youth from the temperature grid: T = T_old + (T_young − T_old) · youth where gas is, 0 elsewhere.
    above_old = t.math("Above Old", "SUBTRACT", temperature.outputs["Fac"], t_old.outputs["Fac"], 1, 2.4)
    span = t.math("Temperature Span", "SUBTRACT", t_young.outputs["Fac"], t_old.outputs["Fac"], 1, 3.6)
    youth = t.math("Youth", "DIVIDE", above_old.outputs["Value"], span.outputs["Value"], 2, 2.8)
    blue_youth = t.map_range(BLUE_YOUTH_NODE, youth.outputs["Value"], *BLUE_YOUTH, 3, 2.8)
    # Near the base: height above the origin of the base object (set_blue_base), full blue up to From Max,
    # none above From Min; To Max 0 switches the blue off.
    base = t.node("ShaderNodeTexCoord", BLUE_BASE_NODE, 1, 5.2)
    height = t.node("ShaderNodeSeparateXYZ", "Height", 2, 5.2)
    t.links.new(base.outputs["Object"], height.inputs[0])
    near_base = t.map_range(BLUE_HEIGHT_NODE, height.outputs["Z"], 0.01, 0.0, 3, 4.4, to_max=0.0)
    # Blue replaces the ramp's colour in the young gas near the base (no soot there yet): fully where the gas
    # is thin, the skirt round the wick; less in the dense core above it, which so stays white instead of
    # turning lavender.
    thin = t.math("Thin", "MULTIPLY_ADD", threshold.outputs["Result"], -BLUE_IN_CORE, 3, 3.6)
    thin.inputs[2].default_value = 1.0
    young_near_base = t.math(
        "Young Near Base", "MULTIPLY", blue_youth.outputs["Result"], near_base.outputs["Result"], 4, 3.6
    )
    blue_mask = t.math("Blue Mask", "MULTIPLY", young_near_base.outputs["Value"], thin.outputs["Value"], 4, 2.8)
    blue = t.node("ShaderNodeMix", BLUE_NODE, 4.4, -0.4, data_type="RGBA", blend_type="MIX")
    blue.inputs["B"].default_value = BLUE_COLOUR
    t.links.new(blue_mask.outputs["Value"], blue.inputs["Factor"])
    t.links.new(ramp.outputs["Color"], blue.inputs["A"])

    opacity = t.math(DENSITY_NODE, "MULTIPLY", flame.outputs["Fac"], OPACITY, 1, 0.8)
    per_unit = t.math("Per Unit", "DIVIDE", opacity.outputs["Value"], thickness.outputs["Value"], 2, 1.0)
    sigma, glow = _flame_sheet(t, flame.outputs["Fac"], per_unit.outputs["Value"])
    brightness = t.math(BRIGHTNESS_NODE, "MULTIPLY", glow.outputs["Value"], BRIGHTNESS, 3, 0.8)

    volume = t.node("ShaderNodeVolumePrincipled", VOLUME_NODE, 5.4, 0)
    volume.inputs["Density Attribute"].default_value = ""  # density comes from σ instead
    volume.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)  # no scattering: the fire glows, it is no fog
    volume.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)  # absorbs all colours alike
    volume.inputs["Anisotropy"].default_value = 0.0
    volume.inputs["Temperature Attribute"].default_value = TEMPERATURE_GRID
    volume.inputs["Temperature"].default_value = 1.0  # Kelvin come from the grid (Cycles multiplies the two)
    volume.inputs["Blackbody Intensity"].default_value = 0.0
    t.links.new(blue.outputs["Result"], volume.inputs["Emission Color"])
    t.links.new(brightness.outputs["Value"], volume.inputs["Emission Strength"])
    t.links.new(sigma.outputs["Value"], volume.inputs["Density"])

    smoke = t.attribute("Smoke Grid", "density", 3, 6.4)
    smoke_density = t.math(SMOKE_DENSITY_NODE, "MULTIPLY", smoke.outputs["Fac"], SMOKE_DENSITY, 4, 6.4)
    per_unit = t.math(SCENE_UNITS_NODE, "MULTIPLY", smoke_density.outputs["Value"], 1.0, 4.6, 7.2)
    smoke_volume = t.node("ShaderNodeVolumePrincipled", SMOKE_VOLUME_NODE, 5.4, 6.4)
    smoke_volume.inputs["Density Attribute"].default_value = ""
    smoke_volume.inputs["Color"].default_value = SMOKE_COLOUR
    smoke_volume.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    t.links.new(per_unit.outputs["Value"], smoke_volume.inputs["Density"])
    both = t.node("ShaderNodeAddShader", "Fire and Smoke", 6.4, 0)
    t.links.new(volume.outputs["Volume"], both.inputs[0])
    t.links.new(smoke_volume.outputs["Volume"], both.inputs[1])

    output = t.node("ShaderNodeOutputMaterial", "Material Output", 7.4, 0)
    t.links.new(both.outputs["Shader"], output.inputs["Volume"])
    return mat


def _flame_sheet(t, flame, sigma):
    """(opacity σ, glow) from σ and the flame sheet's step: thin gas below SHEET_EDGE keeps HALO of its opacity
    and GLOW_HALO of its glow (a faint, transparent dark-red veil), gas above it all of them, with a smoothstep
    between (anti-aliased: the grid's interpolated flame crosses it inside a voxel, so the edge is sharp but
    not stair-stepped). The glow is brightest in the sheet just inside that edge and falls to RIM_CORE of it
    per unit of flame in the dense gas (RIM, a smoothstep): a luminous sheet round each tongue, so its edge
    is bright right where it starts while its opacity, and so how much of the logs it hides, stays σ's."""
    sheet = t.node("ShaderNodeMapRange", SHEET_NODE, 1.6, 1.6, clamp=True, interpolation_type="SMOOTHSTEP")
    sheet.inputs["From Min"].default_value, sheet.inputs["From Max"].default_value = SHEET_EDGE
    t.links.new(flame, sheet.inputs["Value"])
    share = t.math("Sheet Share", "MULTIPLY_ADD", sheet.outputs["Result"], 1.0 - HALO, 2.4, 1.6)
    share.inputs[2].default_value = HALO
    opacity = t.math("Sheet Sigma", "MULTIPLY", sigma, share.outputs["Value"], 2.8, 1.0)
    glow_share = t.math("Glow Share", "MULTIPLY_ADD", sheet.outputs["Result"], 1.0 - GLOW_HALO, 2.4, 2.0)
    glow_share.inputs[2].default_value = GLOW_HALO
    rim = t.node("ShaderNodeMapRange", "Sheet Rim", 1.6, 2.4, clamp=True, interpolation_type="SMOOTHSTEP")
    rim.inputs["From Min"].default_value, rim.inputs["From Max"].default_value = RIM
    rim.inputs["To Min"].default_value, rim.inputs["To Max"].default_value = 1.0, RIM_CORE
    t.links.new(flame, rim.inputs["Value"])
    rim_share = t.math("Rim Share", "MULTIPLY", glow_share.outputs["Value"], rim.outputs["Result"], 2.4, 2.4)
    glow = t.math("Sheet Glow", "MULTIPLY", sigma, rim_share.outputs["Value"], 2.8, 2.0)
    return opacity, glow


def set_up_domain(domain_obj):
    """What the material expects of its domain: density measured per world metre, not per unit of the
    domain's scaled box (σ is per metre); and the fire's light on the set left to its point lights. The
    volume stays visible to the camera and in reflections and refractions, but is kept off diffuse rays
    (an emissive volume lighting diffuse surfaces renders as fireflies and counts the fire's light twice)
    and off shadow rays: its lights sit inside it, and shadow linking does not keep a volume from
    shadowing them (4.5 and 5.2: the floor round a campfire gets a fifth less light with the domain on
    shadow rays, linking or not); a flame's own shadow is faint anyway."""
    domain_obj.data.render.space = "WORLD"
    domain_obj.visible_diffuse = False
    domain_obj.visible_shadow = False


def set_scene_units(mat, metres_per_unit: float):
    """Let the smoke's extinction per metre act per scene unit (an artist's own material may have no such node)."""
    if mat is not None and mat.node_tree is not None and SCENE_UNITS_NODE in mat.node_tree.nodes:
        mat.node_tree.nodes[SCENE_UNITS_NODE].inputs[1].default_value = metres_per_unit


def set_blue_base(mat, base_object, full_below: float, none_above: float, amount: float = 1.0):
    """Let young gas glow faint blue near ``base_object`` (a candle's wick): full blue below the height
    ``full_below``, none above ``none_above`` (the object's local Z, in its units)."""
    if not none_above > full_below:
        raise ValueError(f"none_above ({none_above}) must be above full_below ({full_below})")
    nodes = mat.node_tree.nodes
    nodes[BLUE_BASE_NODE].object = base_object
    near_base = nodes[BLUE_HEIGHT_NODE]
    near_base.inputs["From Min"].default_value = none_above
    near_base.inputs["From Max"].default_value = full_below
    near_base.inputs["To Max"].default_value = amount


def blue_base_on(mat) -> bool:
    """Whether the fire material ``mat`` shows its blue base (``set_blue_base``; off in a new material)."""
    nodes = mat.node_tree.nodes if mat is not None and mat.node_tree is not None else {}
    if BLUE_HEIGHT_NODE not in nodes:
        return False
    amount = nodes[BLUE_HEIGHT_NODE].inputs["To Max"]
    return amount.is_linked or amount.default_value != 0.0


def _input_used(node, name) -> bool:
    socket = node.inputs.get(name)
    return socket is not None and (socket.is_linked or socket.default_value != 0.0)


def _tree_reads_temperature(tree, blue_base: bool, seen) -> bool:
    for node in tree.nodes:
        if node.mute:
            continue
        if (
            node.bl_idname == "ShaderNodeAttribute"
            and node.attribute_name == TEMPERATURE_GRID
            and node.attribute_type == "GEOMETRY"
        ):
            # The fire material's own Temperature Grid node feeds only the blue base.
            if node.name != TEMPERATURE_NODE or blue_base:
                return True
        elif node.bl_idname == "ShaderNodeVolumePrincipled":
            if node.inputs["Temperature Attribute"].default_value == TEMPERATURE_GRID and _input_used(
                node, "Blackbody Intensity"
            ):
                return True
        elif node.bl_idname == "ShaderNodeVolumeInfo":
            if node.outputs["Temperature"].is_linked:
                return True
        elif node.bl_idname == "ShaderNodeGroup" and node.node_tree is not None and node.node_tree not in seen:
            seen.add(node.node_tree)
            if _tree_reads_temperature(node.node_tree, True, seen):
                return True
    return False


def reads_temperature(mat) -> bool:
    """Whether the domain material ``mat`` reads the temperature grid, so the bake must write it: the fire
    material's blue base when it is on, a Principled Volume's Blackbody, a Volume Info's Temperature, an
    Attribute node reading ``temperature`` (node groups too). A new fire material does not: its Temperature
    Grid node feeds only the blue base, and its Blackbody Intensity is 0."""
    if mat is None or mat.node_tree is None:
        return False
    return _tree_reads_temperature(mat.node_tree, blue_base_on(mat), set())


def domain_material(domain_obj):
    """The domain's first material, or None."""
    materials = domain_obj.data.materials
    return next((m for m in materials if m is not None), None)


def ensure_fire_material(domain_obj):
    """Give the domain a fire material unless it already has a material."""
    mat = domain_material(domain_obj)
    if mat is None:
        mat = new_fire_material(MATERIAL_NAME)
        domain_obj.data.materials.append(mat)
        set_up_domain(domain_obj)
    return mat


def look_nodes(mat) -> dict:
    """The named nodes of a fire material that are still there (artists may have removed some)."""
    if mat is None or mat.node_tree is None:
        return {}
    nodes = mat.node_tree.nodes
    names = (
        THRESHOLD_NODE,
        COLOUR_NODE,
        BRIGHTNESS_NODE,
        DENSITY_NODE,
        BLUE_BASE_NODE,
        BLUE_HEIGHT_NODE,
        BLUE_YOUTH_NODE,
        BLUE_NODE,
        VOLUME_NODE,
        SMOKE_DENSITY_NODE,
        SMOKE_VOLUME_NODE,
    )
    return {name: nodes[name] for name in names if name in nodes}
