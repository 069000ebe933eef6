r"""A minimal glTF 2.0 file with ``EXT_lights_image_based``: the SH and the prefiltered specular cube.

The extension (KhronosGroup/glTF, ``extensions/2.0/Vendor/EXT_lights_image_based``) holds one light:
``irradianceCoefficients`` (:mod:`.sh`, ``gltf``), ``specularImageSize`` and ``specularImages``,
N mips x 6 faces (+X, -X, +Y, -Y, +Z, -Z), mip k of side ``size >> k`` for roughness k / (N - 1)
("evenly over roughness 0 to 1"), the last one at least 16 texels. Each texel holds the model's own
prefiltered radiance :math:`\tilde L(d, r)` (:func:`realtime_model.split_sum.prefiltered_radiance`,
n = v = d, with the settings' filtered importance sampling of the dual paraboloid, ``specular.prefilter_samples``
samples per texel, as the ``prefiltered`` technique's own prefilter, :mod:`realtime_model.prefiltered`) at the texel's
direction d, in the glTF frame (:mod:`.frames`).

Faces follow OpenGL's cube map table (:mod:`realtime_model.cubemap`: major axis, then s_c, t_c: +X (-z, -y),
-X (+z, -y), +Y (+x, +z), -Y (+x, -z), +Z (+x, -y), -Z (-x, -y)), with image row i at t = (i + 1/2)/size and
column j at s = (j + 1/2)/size: the image as a GL cube map samples it, i.e. flipped from the viewed-from-inside
picture, as the extension asks. The PNG faces are RGBD (the extension's HDR packing, Babylon.js's
``toRGBD``: D = floor(max(255 / max(r, g, b), 1)) / 255, RGB = (colour D)^(1/2.2), 8 bits each);
RGBD holds values up to 255, to 8 bits from 1 up (below 1, D = 1 and the precision falls with the value), so
the light's ``intensity`` is the largest texel / 255 and the stored values are divided by it (the
irradiance coefficients too): texels within 1/255 of the largest keep about 0.6 %. Each face is also written as
float32 EXR beside it (``cube/``), which holds the values themselves. KTX2 is not written: no
maintained KTX2 writer installs here (``pyktx`` builds only against a system libktx).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io.exr import write_exr_rgb
from ..io.files import atomic_write
from ..io.png import png_bytes
from realtime_model.cubemap import FACES, cube_taps, face_directions, sample_cube  # noqa: F401  (the GL layout)

from . import frames, sh

#: The smallest mip of the specular cube (the extension's "say, 16x16" for roughness 1).
MIN_MIP = 16
#: RGBD's largest value (Babylon's ``rgbdMaxRange``).
RGBD_MAX = 255.0


def prefiltered_cube(dp, size: int, specular) -> list:
    """The specular mips ``[(6, size >> k, size >> k, 3) float64, ...]`` down to :data:`MIN_MIP`, glTF frame.

    Mip k is the model's prefiltered radiance for roughness k / (N - 1) at every texel direction
    (``specular``: :class:`realtime_model.settings.SpecularSettings`)."""
    from realtime_model._dr import Array3f
    from realtime_model.split_sum import prefiltered_radiance
    n_mips = max(1, int(math.log2(size // MIN_MIP)) + 1) if size >= MIN_MIP else 1
    to_decorval = frames.FRAMES["gltf"].T
    mips = []
    for k in range(n_mips):
        r = size >> k
        d = np.concatenate([face_directions(f, r).reshape(-1, 3) for f in range(6)]) @ to_decorval.T
        rough = k / (n_mips - 1) if n_mips > 1 else 0.0
        L = prefiltered_radiance(dp, Array3f(*(d[:, i].astype(np.float32) for i in range(3))), rough,
                                 specular.prefilter_samples, specular.lod_bias, specular.sequence, specular.lod_formula)
        mips.append(np.stack([np.asarray(L[c], np.float64) for c in range(3)], -1).reshape(6, r, r, 3))
    return mips


def to_rgbd(rgb: np.ndarray) -> np.ndarray:
    """Babylon.js's ``toRGBD`` of linear ``rgb`` ``(..., 3)`` in [0, 255], as 8-bit RGBA."""
    m = np.maximum(rgb.max(axis=-1, keepdims=True), 1e-7)
    D = np.clip(np.floor(np.maximum(RGBD_MAX / m, 1.0)) / 255.0, 0.0, 1.0)
    enc = np.clip((rgb * D) ** (1.0 / 2.2), 0.0, 1.0)
    return np.round(np.concatenate([enc, D], axis=-1) * 255.0).astype(np.uint8)


def from_rgbd(rgba8: np.ndarray) -> np.ndarray:
    """Babylon.js's ``fromRGBD`` of 8-bit RGBA: linear RGB."""
    a = rgba8.astype(np.float64) / 255.0
    return a[..., :3] ** 2.2 / np.maximum(a[..., 3:], 1.0 / 255.0)


def write_gltf(folder, E: np.ndarray, mips: list, name: str) -> list:
    """``ibl.gltf`` with its RGBD PNG faces (and float EXR copies in ``cube/``); the paths written.

    ``E``: decorval's irradiance coefficients; ``mips``: :func:`prefiltered_cube`'s."""
    import pygltflib
    folder = Path(folder)
    (folder / "cube").mkdir(parents=True, exist_ok=True)
    intensity = max(float(max(m.max() for m in mips)), 1e-30) / RGBD_MAX
    images, table, written = [], [], []
    for k, mip in enumerate(mips):
        row = []
        for f, fname in enumerate(FACES):
            png = f"cube/specular_m{k}_{fname}.png"
            atomic_write(folder / png, png_bytes(to_rgbd(mip[f] / intensity)))
            write_exr_rgb(folder / f"cube/specular_m{k}_{fname}.exr", mip[f].astype(np.float32))
            written += [folder / png, folder / f"cube/specular_m{k}_{fname}.exr"]
            row.append(len(images))
            images.append(pygltflib.Image(uri=png, mimeType="image/png"))
        table.append(row)
    from .images import write_sidecar
    written.append(write_sidecar(folder / "cube", {
        "quantity": "the model's prefiltered radiance (filtered importance sampling of its dual paraboloid, n = v = d)",
        "files": "specular_m<k>_<face>.png (RGBD: radiance = fromRGBD(png) * intensity) and .exr (float32 radiance)",
        "mips": [{"mip": k, "size": int(m.shape[1]), "roughness": k / max(len(mips) - 1, 1)} for k, m in enumerate(mips)],
        "faces": "px, nx, py, ny, pz, nz: OpenGL cube map layout (major axis, then s_c, t_c of GL 4.6 section "
                 "8.13); row i at t = (i + 0.5) / size, column j at s = (j + 0.5) / size; glTF frame",
        "rgbd": "D = floor(max(255 / max(r, g, b), 1)) / 255, RGB = (colour D)^(1/2.2), 8 bits; colour = RGB^2.2 / D",
        "intensity": intensity}))
    light = {"name": name, "intensity": intensity, "rotation": [0.0, 0.0, 0.0, 1.0],
             "irradianceCoefficients": (sh.to_engine(E, "gltf") / intensity).tolist(),
             "specularImageSize": int(mips[0].shape[1]), "specularImages": table}
    g = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0", generator="decorval export"), scene=0,
                        scenes=[pygltflib.Scene(name=name, nodes=[],
                                                extensions={"EXT_lights_image_based": {"light": 0}})],
                        images=images, extensionsUsed=["EXT_lights_image_based"],
                        extensions={"EXT_lights_image_based": {"lights": [light]}})
    atomic_write(folder / "ibl.gltf", g.gltf_to_json().encode())
    return [folder / "ibl.gltf"] + written
