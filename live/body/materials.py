"""A VRM avatar's materials as the view draws them: glTF's base colour
(factor, texture, sampler wrap modes), alpha mode and cutoff, sides, and
whether it is unlit (``KHR_materials_unlit`` or one of VRM 0.x's unlit
shaders). MToon's own parameters (shade colour, rim, outline) are not read:
the view approximates MToon from the base colour (docs/VIEW.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from live.body.gltf import image_bytes

ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")


@dataclass(frozen=True, slots=True)
class Material:
    """What the view draws a primitive with: glTF's base colour (factor times
    texture times vertex colour), approximating MToon and unlit ones."""

    base_colour: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    texture: int | None = None          # image index into SkinnedModel.images
    wrap: tuple[int, int] = (10497, 10497)   # GL wrap modes s, t (REPEAT)
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float = 0.5
    double_sided: bool = False
    unlit: bool = False                 # KHR_materials_unlit or an unlit VRM 0.x shader
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)


_UNLIT_SHADERS = ("VRM/UnlitTexture", "VRM/UnlitCutout", "VRM/UnlitTransparent",
                  "VRM/UnlitTransparentZWrite")


def material(gltf: Any, index: int) -> Material:
    """Material ``index`` of the file, as the view draws it."""
    m = gltf.materials[index]
    pbr = m.pbrMetallicRoughness
    factor = tuple(float(v) for v in (pbr.baseColorFactor if pbr is not None
                                      and pbr.baseColorFactor else (1.0, 1.0, 1.0, 1.0)))
    texture = wrap = None
    info = pbr.baseColorTexture if pbr is not None else None
    if info is not None and info.index is not None and 0 <= info.index < len(gltf.textures or ()):
        tex = gltf.textures[info.index]
        if tex.source is not None and 0 <= tex.source < len(gltf.images or ()):
            texture = int(tex.source)
            if tex.sampler is not None and 0 <= tex.sampler < len(gltf.samplers or ()):
                s = gltf.samplers[tex.sampler]
                wrap = (int(s.wrapS or 10497), int(s.wrapT or 10497))
    ext = m.extensions or {}
    unlit = "KHR_materials_unlit" in ext or _vrm0_shader(gltf, m.name) in _UNLIT_SHADERS
    mode = m.alphaMode if m.alphaMode in ALPHA_MODES else "OPAQUE"
    emissive = tuple(float(v) for v in (m.emissiveFactor or (0.0, 0.0, 0.0)))[:3]
    return Material(base_colour=(factor + (1.0, 1.0, 1.0, 1.0))[:4],  # type: ignore[arg-type]  # four by construction
                    texture=texture, wrap=wrap or (10497, 10497), alpha_mode=mode,
                    alpha_cutoff=float(m.alphaCutoff if m.alphaCutoff is not None else 0.5),
                    double_sided=bool(m.doubleSided), unlit=unlit,
                    emissive=(emissive + (0.0, 0.0, 0.0))[:3])  # type: ignore[arg-type]  # three by construction


def _vrm0_shader(gltf: Any, name: str | None) -> str:
    """The VRM 0.x shader of a material (its materialProperties entry), or ''."""
    props = ((gltf.extensions or {}).get("VRM") or {}).get("materialProperties") or ()
    for p in props:
        if isinstance(p, dict) and p.get("name") == name:
            return str(p.get("shader", ""))
    return ""


def used_images(gltf: Any, blob: bytes, materials: tuple[Material, ...]) -> list[bytes]:
    """Every image's encoded bytes where a material uses it (else b"")."""
    used = {m.texture for m in materials if m.texture is not None}
    return [image_bytes(gltf, blob, i) if i in used else b""
            for i in range(len(gltf.images or ()))]
