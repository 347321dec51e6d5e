"""Dev tools: scripts that make the shipped generated files (presets, maps), the README's pictures, the demo and
the extension's zip, and the modules they share (``fire_render``, ``images``). Never part of the extension.

A package, so the tests and benchmarks import it as ``from tools import images``; run a script as a module
from the repository's root: ``.venv/bin/python -m tools.make_pictures``.
"""
