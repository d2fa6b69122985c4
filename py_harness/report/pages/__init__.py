"""The report's pages, one module each (named by its slug), in :data:`PAGES`: each module's
``SPEC`` (a :class:`~..page.PageSpec`: title, lecture slides, text, the scenes it renders, the
chart it needs) and the measure function that calls its family's chart and sweep code
(:mod:`py_harness.families`) through the report's service and adds what they wrote to the page;
they compute nothing those modules already do (what they add are references the charts lack:
the multitexture product, the blend scenes per operation, perspective against affine, the
remedies' times). What several pages share is in :mod:`.common`.

A page without a measure function gets ``python -m py_harness chart <chart>`` run and its
outputs shown (``show``), so adding a family that has a chart command and a scenes folder is one
module and one entry here. A page whose scenes folder or chart command does not exist yet is
listed on the index as "not built yet" with what is missing, and appears once they land.
"""

from __future__ import annotations

from ..page import PageSpec
from . import (
               ambient_occlusion,
               antialiasing,
               blending,
               compression,
               filtering,
               mip_generation,
               multipass,
               multitexturing,
               projective_texturing,
               shading,
               texture_coordinates,
               texture_spaces,
               texture_types,
               threejs_peer,
               wrap_modes,
)

PAGES: list[PageSpec] = [
    shading.SPEC,
    texture_spaces.SPEC,
    wrap_modes.SPEC,
    filtering.SPEC,
    mip_generation.SPEC,
    antialiasing.SPEC,
    multitexturing.SPEC,
    ambient_occlusion.SPEC,
    texture_coordinates.SPEC,
    projective_texturing.SPEC,
    compression.SPEC,
    multipass.SPEC,
    blending.SPEC,
    texture_types.SPEC,
    threejs_peer.SPEC,
]
