"""The preview settings' update callbacks. ``properties`` imports this module, never the reverse: the preview
knows the settings only as the objects' ``fire`` attributes."""

from . import live


def preview_toggled(settings, context):
    live.preview_toggled(settings.id_data, context)


def preview_display_changed(settings, context):
    live.display_changed(settings.id_data, context)


def preview_cache_limit_changed(settings, _context):
    live.cache_limit_changed(settings.id_data)
