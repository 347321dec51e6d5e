"""Shared test set-up. Core tests need only numpy; Blender tests live in tests/blender/."""
