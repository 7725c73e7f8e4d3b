"""glTF 2.0 binary data as numpy arrays: accessors and embedded images.

pygltflib parses the JSON and hands back the GLB's binary chunk; it does not
decode accessors, so this does (glTF 2.0 §3.6: buffer views, byte strides,
component types, normalized integers, sparse substitutions). A VRM is a
self-contained GLB: buffers other than its binary chunk (external files,
data: URIs) are refused, as are out-of-range views, with ``GltfDataError``.
"""
from __future__ import annotations

import io
from typing import Any

import numpy as np

from live.errors import LiveMotionError

# componentType -> little-endian dtype (glTF 2.0 §3.6.2.2)
COMPONENT_DTYPES: dict[int, str] = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2",
                                    5125: "<u4", 5126: "<f4"}
TYPE_SIZES: dict[str, int] = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4,
                              "MAT2": 4, "MAT3": 9, "MAT4": 16}
# A normalized integer maps its type's maximum to 1 (§3.11, signed ones clamp at -1).
_NORMALIZED_MAX = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


class GltfDataError(LiveMotionError, ValueError):
    """Binary glTF data that cannot be decoded; one line saying where."""


def binary_chunk(gltf: Any) -> bytes:
    blob = gltf.binary_blob()
    return bytes(blob) if blob is not None else b""


def _view_bytes(gltf: Any, blob: bytes, view_index: int, what: str) -> tuple[bytes, int | None]:
    """(the bytes of buffer view ``view_index``, its byteStride or None)."""
    if not 0 <= view_index < len(gltf.bufferViews or ()):
        raise GltfDataError(f"{what} names buffer view {view_index}, which does not exist")
    view = gltf.bufferViews[view_index]
    buffer_index = view.buffer or 0
    buffers = gltf.buffers or ()
    if buffer_index != 0 or not buffers or buffers[0].uri is not None:
        raise GltfDataError(f"{what} lives in a buffer outside the GLB's binary chunk, "
                            f"which a VRM does not use")
    start = view.byteOffset or 0
    end = start + (view.byteLength or 0)
    if end > len(blob):
        raise GltfDataError(f"{what}: buffer view {view_index} ends at byte {end}, past the "
                            f"binary chunk's {len(blob)}")
    return blob[start:end], view.byteStride


def _strided(data: bytes, offset: int, count: int, width: int, dtype: np.dtype[Any],
             stride: int | None, what: str) -> np.ndarray:
    """``count`` elements of ``width`` components from ``data`` at ``offset``."""
    item = width * dtype.itemsize
    step = stride or item
    need = offset + (count - 1) * step + item if count else 0
    if need > len(data):
        raise GltfDataError(f"{what} reads {need} bytes from a buffer view of {len(data)}")
    if step == item:
        return np.frombuffer(data, dtype=dtype, count=count * width,
                             offset=offset).reshape(count, width)
    rows = np.frombuffer(data, dtype=np.uint8, count=need - offset, offset=offset)
    rows = np.lib.stride_tricks.as_strided(rows, shape=(count, item), strides=(step, 1))
    return np.ascontiguousarray(rows).view(dtype).reshape(count, width)


def read_accessor(gltf: Any, blob: bytes, index: int) -> np.ndarray:
    """Accessor ``index`` as an array (count, components), float64 when it is
    normalized or float, else its integer type. Matrices come as 16 columns-
    first numbers per row, as stored."""
    what = f"accessor {index}"
    if not 0 <= index < len(gltf.accessors or ()):
        raise GltfDataError(f"{what} does not exist")
    acc = gltf.accessors[index]
    if acc.componentType not in COMPONENT_DTYPES or acc.type not in TYPE_SIZES:
        raise GltfDataError(f"{what} has an unknown component type {acc.componentType} "
                            f"or type {acc.type!r}")
    dtype = np.dtype(COMPONENT_DTYPES[acc.componentType])
    width, count = TYPE_SIZES[acc.type], int(acc.count or 0)
    if acc.bufferView is None:           # all zeros until sparse values say otherwise
        out = np.zeros((count, width), dtype=dtype)
    else:
        data, stride = _view_bytes(gltf, blob, acc.bufferView, what)
        out = _strided(data, acc.byteOffset or 0, count, width, dtype, stride, what).copy()
    if acc.sparse is not None and acc.sparse.count:
        out = _apply_sparse(gltf, blob, acc, out, what)
    if acc.componentType == 5126:
        return out.astype(np.float64)
    if acc.normalized:
        return np.maximum(out.astype(np.float64) / _NORMALIZED_MAX[acc.componentType], -1.0)
    return out


def _apply_sparse(gltf: Any, blob: bytes, acc: Any, out: np.ndarray, what: str) -> np.ndarray:
    sparse = acc.sparse
    n = int(sparse.count)
    idx_type = COMPONENT_DTYPES.get(sparse.indices.componentType)
    if idx_type is None:
        raise GltfDataError(f"{what}: sparse indices of component type "
                            f"{sparse.indices.componentType}")
    data, _ = _view_bytes(gltf, blob, sparse.indices.bufferView, what)
    rows = _strided(data, sparse.indices.byteOffset or 0, n, 1, np.dtype(idx_type), None,
                    what)[:, 0].astype(np.intp)
    data, _ = _view_bytes(gltf, blob, sparse.values.bufferView, what)
    values = _strided(data, sparse.values.byteOffset or 0, n, out.shape[1], out.dtype, None, what)
    if len(rows) and (rows.min() < 0 or rows.max() >= len(out)):
        raise GltfDataError(f"{what}: a sparse index is past the accessor's {len(out)} elements")
    out = out.copy()
    out[rows] = values
    return out


def image_bytes(gltf: Any, blob: bytes, index: int) -> bytes:
    """The encoded bytes (PNG or JPEG) of image ``index``, embedded in a buffer view."""
    what = f"image {index}"
    if not 0 <= index < len(gltf.images or ()):
        raise GltfDataError(f"{what} does not exist")
    image = gltf.images[index]
    if image.bufferView is None:
        raise GltfDataError(f"{what} is not embedded in the GLB (uri {str(image.uri)[:40]!r})")
    return _view_bytes(gltf, blob, image.bufferView, what)[0]


def decode_rgba(data: bytes, what: str = "image") -> np.ndarray:
    """An encoded image as (h, w, 4) uint8, top row first, as glTF's texture
    coordinates take it. Decoding waits until a texture is uploaded: a VRoid
    avatar's dozen 2048x2048 textures take a second, which a headless rig
    load should not pay."""
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(io.BytesIO(data)) as img:
            return np.asarray(img.convert("RGBA"), dtype=np.uint8).copy()
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise GltfDataError(f"{what} cannot be decoded: {err}") from None
