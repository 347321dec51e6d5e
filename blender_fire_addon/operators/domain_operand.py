"""What the operators acting on one fire domain's bake share: the ``domain`` a script may name, and that
domain found idle (not baking) or the operator's report of why not."""

import bpy

from ..bake import state as bake_state
from ..scene.domains import context_domain
from ..scene.words import report


def domain_name_property():
    return bpy.props.StringProperty(
        name="Domain",
        default="",
        options={"SKIP_SAVE"},
        description="Name of the fire domain (empty: the active object's domain)",
    )


def idle_domain(operator, context, *, no_domain: str, baking: str):
    """The domain ``operator`` acts on (its ``domain`` property, else the context's); None, once reported as an
    error, when there is none (``no_domain``) or it is baking (``baking``, its ``{domain}`` the domain's name)."""
    domain = context_domain(context, operator.domain)
    if domain is None:
        operator.report({"ERROR"}, report(no_domain))
        return None
    if bake_state.is_baking(domain.name):
        operator.report({"ERROR"}, report(baking, domain=domain.name))
        return None
    return domain
