"""Helpers the tests share: scene builders (scenes_lib), the Phong model in NumPy
(shading_model), the headless Chromium driver (browser), and per-family helpers used by more
than one test file."""
