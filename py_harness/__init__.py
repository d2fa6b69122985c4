"""footprint's Python harness: drives the renderer, computes references and metrics, draws the
charts and builds the report.

Layers, each importing only those before it: :mod:`.core` (paths, the renderer client, timing,
scenes, metrics, image comparison, charts and sheets), :mod:`.oracles` (NumPy ground truth and
analytic models), :mod:`.families` (one module or folder per technique family: its scenes,
measurements and chart), :mod:`.report` (the static site, one module per page) and
``__main__`` (the command line)."""
