"""Texture compression (BC1): the specification's decoder, DDS files and the ``footprint bc1``
commands (:mod:`.bc1`), and the encoders' quality-against-speed chart (:mod:`.chart`)."""
