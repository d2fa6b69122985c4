"""References the renderer is measured against, computed without it: the NumPy ground truth of
textured quads and planes (:mod:`.ground_truth`), analytic models of cameras, hits and light
(:mod:`.analytic`) and the bare-driver baseline of the benchmark (:mod:`.bare_plane`)."""
