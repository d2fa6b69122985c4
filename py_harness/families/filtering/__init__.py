"""Texture filtering: the methods compared (:mod:`.methods`), the error-against-time chart
(:mod:`.chart`) and the stability sweeps (:mod:`.sweeps`)."""
