"""The artist's words through Blender's translation: a whole sentence is one message, its values filled in after
it is translated (``{name}`` fields), so a translator sees every sentence whole and no piece is cut out of one.

    layout.label(text=iface("Baked frames {first}–{last}", first=1, last=48), translate=False)
    self.report({"INFO"}, report("Fire baked: frames {first}–{last}", first=1, last=48))

Text Blender draws as it is (``text="Bake"``) is translated by the interface itself; only text with values in
it goes through here, and is then drawn with ``translate=False``.
"""

from bpy.app import translations

_iface = translations.pgettext_iface
_report = getattr(translations, "pgettext_rpt", translations.pgettext_tip)
_tip = translations.pgettext_tip


def iface(message: str, **values) -> str:
    """An interface label (panels, buttons, progress), translated, then its ``{fields}`` filled in."""
    return _iface(message).format(**values) if values else _iface(message)


def report(message: str, **values) -> str:
    """An operator's report, translated, then filled in."""
    return _report(message).format(**values) if values else _report(message)


def tip(message: str, **values) -> str:
    """A tooltip or description, translated, then filled in."""
    return _tip(message).format(**values) if values else _tip(message)
