"""The texture-filtering methods the charts and sweeps compare, as sampler descriptions.

Which methods exist is the renderer's to say: ``footprint info --json`` has a ``vocabulary``
generated from the Rust enums, with ``sampler_method`` (and ``reconstruction``) once the
renderer has shader methods. A renderer without the list knows only ``hardware`` (the wgpu
sampler). Nothing else in the harness lists method names: the charts, the sweeps and the tests
all ask :func:`available`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Iterable, Mapping

HARDWARE = "hardware"

_NEAREST = {"mag_filter": "nearest", "min_filter": "nearest", "mipmap_filter": "nearest", "lod_max_clamp": 0.0}
_BILINEAR = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "nearest", "lod_max_clamp": 0.0}
_NEAREST_MIP = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "nearest", "lod_max_clamp": 32.0}
_TRILINEAR = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear", "lod_max_clamp": 32.0}
# Fields a method sets; the scene's sampler keeps the rest (address modes, border colour, LOD
# bias, lod_min_clamp).
_METHOD_FIELDS = ("mag_filter", "min_filter", "mipmap_filter", "lod_max_clamp", "max_anisotropy", "method",
                  "reference_samples", "reconstruction")


@dataclass(frozen=True)
class Method:
    """One point of a chart: a label, the renderer's method name and the sampler fields."""

    label: str
    method: str  # the renderer's name (vocabulary.sampler_method)
    fields: Mapping = field(default_factory=dict)  # sampler fields besides ``method``
    family: str = "hardware"  # hardware | shader | reference (colours in the charts)
    reconstruction: str | None = None  # needs this vocabulary.reconstruction name
    taps: str = ""  # what the method reads per pixel (a tap-counting build measures it: docs/filtering.md)

    def sampler(self, base: Mapping | None = None) -> dict:
        """``base`` (a scene sampler) with this method's fields. ``method`` is written only for
        non-hardware methods, so scenes stay valid for a renderer that predates the field."""
        s = {k: v for k, v in dict(base or {}).items() if k not in _METHOD_FIELDS}
        s.update(copy.deepcopy(dict(self.fields)))
        s.setdefault("max_anisotropy", 1)
        if self.method != HARDWARE:
            s["method"] = self.method
        if self.reconstruction is not None:
            s["reconstruction"] = self.reconstruction
        return s


def _hw(label, fields, taps, **kw) -> Method:
    return Method(label, HARDWARE, fields, "hardware", taps=taps, **kw)


def reference(samples: int = 16) -> Method:
    """The renderer's supersampled ground truth with ``samples`` × ``samples`` per pixel."""
    return Method(f"reference-{samples}" if samples != 16 else "reference", "reference",
                  {**_BILINEAR, "reference_samples": int(samples)}, "reference",
                  taps=f"{int(samples) ** 2} bilinear samples of level 0")


# Every method of the charts, in chart order.
METHODS: list[Method] = [
    _hw("nearest", _NEAREST, "1 texel"),
    _hw("bilinear", _BILINEAR, "4 texels"),
    _hw("nearest-mip", _NEAREST_MIP, "4 texels"),
    _hw("trilinear", _TRILINEAR, "8 texels"),
    *[_hw(f"aniso-{n}", {**_TRILINEAR, "max_anisotropy": n}, f"up to {n} trilinear probes (the driver's)")
      for n in (2, 4, 8, 16)],
    *[Method(f"fa-{n}", "footprint_assembly", {**_TRILINEAR, "max_anisotropy": n}, "shader",
             taps=f"min(Pmax/Pmin, {n}) trilinear probes") for n in (2, 4, 8, 16)],
    Method("ewa", "ewa", {**_TRILINEAR, "max_anisotropy": 16}, "shader",
           taps="the texels of the pixel box's parallelogram at one level, four per bilinear probe"),
    Method("summed_area", "summed_area", dict(_TRILINEAR), "shader",
           taps="16 table entries per rectangle, 1 to 9 rectangles (wrapped tiles)"),
    Method("ripmap", "ripmap", {**_TRILINEAR, "max_anisotropy": 16}, "shader", taps="16 atlas texels"),
    reference(16),
]

# Magnification reconstructions beyond bilinear, shown on a shader method.
RECONSTRUCTION_HOST = "fa-16"


def reconstruction_methods(vocab: Mapping) -> list[Method]:
    """``fa-16/<reconstruction>`` for every reconstruction the renderer knows besides
    bilinear (none for a renderer without the list)."""
    host = next(m for m in METHODS if m.label == RECONSTRUCTION_HOST)
    return [Method(f"{host.label}/{r}", host.method, host.fields, "shader", reconstruction=r, taps=host.taps)
            for r in vocab.get("reconstruction", []) if r != "bilinear"]


def known_methods(vocab: Mapping) -> list[str]:
    """The renderer's sampler methods; ``["hardware"]`` for a renderer without the list."""
    return list(vocab.get("sampler_method") or [HARDWARE])


def is_known(m: Method, vocab: Mapping) -> bool:
    if m.method not in known_methods(vocab):
        return False
    return m.reconstruction is None or m.reconstruction in vocab.get("reconstruction", [])


def available(vocab: Mapping, methods: Iterable[Method] | None = None) -> tuple[list[Method], list[tuple[Method, str]]]:
    """(methods the renderer knows, [(method, why skipped)])."""
    ok, skipped = [], []
    for m in METHODS if methods is None else methods:
        if is_known(m, vocab):
            ok.append(m)
        elif m.method not in known_methods(vocab):
            skipped.append((m, f"the renderer has no sampler method {m.method!r} "
                               f"(footprint info --json lists {known_methods(vocab)})"))
        else:
            skipped.append((m, f"the renderer has no reconstruction {m.reconstruction!r}"))
    return ok, skipped


def by_label(label: str) -> Method:
    for m in METHODS:
        if m.label == label:
            return m
    if label.startswith("reference-"):
        return reference(int(label.split("-", 1)[1]))
    raise KeyError(label)


def textured_samplers(scene: Mapping) -> list[str]:
    """Names of the samplers the scene's used materials read their textures through."""
    used = {o["material"] for o in scene.get("objects", [])}
    names = []
    for name, mat in (scene.get("materials") or {}).items():
        tu = mat.get("base_color_texture") if name in used else None
        if tu and tu["sampler"] not in names:
            names.append(tu["sampler"])
    return names


def apply(scene: Mapping, m: Method, samplers: Iterable[str] | None = None) -> dict:
    """A copy of ``scene`` whose textured samplers (or ``samplers``) use method ``m``."""
    out = copy.deepcopy(dict(scene))
    for name in (textured_samplers(out) if samplers is None else samplers):
        out["samplers"][name] = m.sampler(out["samplers"].get(name))
    return out


def vocabulary(renderer) -> dict:
    """``footprint info --json``'s vocabulary, asked once per renderer."""
    cached = getattr(renderer, "_footprint_vocabulary", None)
    if cached is None:
        cached = renderer.info().get("vocabulary", {})
        try:
            renderer._footprint_vocabulary = cached
        except AttributeError:
            pass
    return cached


def unknown_method_error(message: str) -> bool:
    """Whether a renderer's bad-input message says the scene used a sampler method (or field)
    it does not know — serde's ``unknown variant`` / ``unknown field`` at a sampler."""
    m = message or ""
    return ("/samplers/" in m and ("unknown variant" in m or "unknown field" in m)
            and any(w in m for w in ("method", "reference_samples", "reconstruction")))
