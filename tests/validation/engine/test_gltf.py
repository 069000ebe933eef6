"""The glTF export: a structurally valid EXT_lights_image_based file whose cube faces are the model's prefiltered
radiance (within bilinear error), in OpenGL's cube map layout, RGBD-packed as the extension asks."""
import json

import numpy as np
import pytest

from validation.engine import frames, gltf, sh


@pytest.fixture(scope="module")
def exported(equirect, tmp_path_factory):
    from realtime_model import pipeline
    from realtime_model.settings import RealtimeSettings
    settings = RealtimeSettings().with_overrides({"dp.resolution": 64, "dp.supersample": 4})
    pre = pipeline.precompute(equirect("interior", 20.0), settings)
    mips = gltf.prefiltered_cube(pre.dp, 64, settings.specular)
    folder = tmp_path_factory.mktemp("gltf")
    gltf.write_gltf(folder, sh.model_irradiance_sh(pre), mips, "interior")
    return pre, settings, mips, folder


def test_pygltflib_loads_it_with_the_extensions_required_fields(exported):
    import pygltflib
    _, _, mips, folder = exported
    g = pygltflib.GLTF2().load(str(folder / "ibl.gltf"))
    assert g.asset.version == "2.0" and "EXT_lights_image_based" in g.extensionsUsed
    light = g.extensions["EXT_lights_image_based"]["lights"][g.scenes[g.scene].extensions["EXT_lights_image_based"]["light"]]
    assert np.array(light["irradianceCoefficients"]).shape == (9, 3)
    assert light["specularImageSize"] == 64 and len(light["specularImages"]) == len(mips) == 3
    from validation.io.png import read_png
    for k, faces in enumerate(light["specularImages"]):
        assert len(faces) == 6
        for idx in faces:
            img = g.images[idx]
            assert img.mimeType == "image/png"
            a, depth = read_png(folder / img.uri)
            assert a.shape == (64 >> k, 64 >> k, 4) and depth == 8  # RGBA: RGBD by the extension's rule
    assert 64 >> (len(mips) - 1) == gltf.MIN_MIP


def test_faces_follow_opengls_cube_map_table():
    """Corners from the table of OpenGL 4.6 section 8.13 (s_c, t_c per face; row 0 at t = 0, column 0 at s = 0)."""
    r3 = 1 / np.sqrt(3)
    corner = {0: (1, 1, 1), 1: (-1, 1, -1), 2: (-1, 1, -1), 3: (-1, -1, 1), 4: (-1, 1, 1), 5: (1, 1, -1)}
    for f, want in corner.items():
        d = gltf.face_directions(f, 256)[0, 0]
        assert d == pytest.approx(np.array(want) * r3, abs=1e-2), (gltf.FACES[f], d)
        assert gltf.face_directions(f, 255)[127, 127] == pytest.approx(np.eye(3)[f // 2] * (1 - 2 * (f % 2)))


def test_cube_faces_are_the_prefiltered_levels_within_bilinear_error(exported):
    from realtime_model._dr import Array3f
    from realtime_model.split_sum import prefiltered_radiance
    from validation.io.exr import read_exr_rgb
    pre, settings, mips, folder = exported
    d = frames.fibonacci_directions(1000)
    sp = settings.specular
    for k, mip in enumerate(mips):
        N = mip.shape[1]
        faces = np.stack([read_exr_rgb(folder / f"cube/specular_m{k}_{f}.exr") for f in gltf.FACES]).astype(np.float64)
        rough = k / (len(mips) - 1)
        dec = d @ frames.FRAMES["gltf"]  # glTF-frame directions in decorval's frame
        exact = prefiltered_radiance(pre.dp, Array3f(*(dec[:, i].astype(np.float32) for i in range(3))), rough,
                                     sp.prefilter_samples, sp.lod_bias, sp.sequence, sp.lod_formula)
        exact = np.stack([np.asarray(exact[c], np.float64) for c in range(3)], -1)
        got = gltf.sample_cube(faces, d)
        face, (i0, j0), (i1, j1), _, _ = gltf.cube_taps(d, N)
        taps = [faces[face, i, j] for i in (i0, i1) for j in (j0, j1)]
        texel_dirs = np.stack([gltf.face_directions(f, N) for f in range(6)])
        # the taps are the texels around d (at most two texels, 2 x 2/N radians, away) ...
        cos = [np.einsum("ij,ij->i", texel_dirs[face, i, j], d) for i in (i0, i1) for j in (j0, j1)]
        assert np.min(cos) > np.cos(4.0 / N)
        # ... and the bilinear value lies within the taps' spread around the exact value
        bound = np.max([np.abs(t - exact) for t in taps], axis=0) + 1e-5 * np.abs(exact)
        assert (np.abs(got - exact) <= bound).all(), k
        assert np.median(np.abs(got - exact) / exact) < 0.05, k


def test_rgbd_faces_decode_to_the_float_faces(exported):
    """Where the stored value (radiance / intensity) is 1 to 255, RGBD keeps 8 bits: within 1 %."""
    from validation.io.exr import read_exr_rgb
    from validation.io.png import read_png
    _, _, mips, folder = exported
    light = json.loads((folder / "ibl.gltf").read_text())["extensions"]["EXT_lights_image_based"]["lights"][0]
    f = int(np.argmax([m.max() for m in mips[0]]))  # the face with the brightest texel
    a, _ = read_png(folder / f"cube/specular_m0_{gltf.FACES[f]}.png")
    got = gltf.from_rgbd(a) * light["intensity"]
    want = read_exr_rgb(folder / f"cube/specular_m0_{gltf.FACES[f]}.exr")
    top = want.max(axis=-1)
    rel = np.abs(got.max(axis=-1) - top) / top
    in_range = top >= light["intensity"]
    assert in_range.sum() >= 4 and rel[in_range].max() < 0.01  # 8 bits after the 1/2.2 power: 0.6 % at worst


def test_rgbd_keeps_the_range_through_the_lights_intensity():
    rgb = np.array([[[1e-3, 2e-3, 5e-4], [3.0, 1.0, 0.5], [200.0, 250.0, 100.0]]])
    back = gltf.from_rgbd(gltf.to_rgbd(rgb))
    np.testing.assert_allclose(back.max(axis=-1), rgb.max(axis=-1), rtol=0.02)
    assert gltf.from_rgbd(gltf.to_rgbd(np.array([[[1000.0, 0, 0]]])))[0, 0, 0] <= 255.5  # why write_gltf scales
    small = gltf.from_rgbd(gltf.to_rgbd(np.array([[[0.004, 0, 0]]])))[0, 0, 0]
    assert abs(small / 0.004 - 1) > 0.02  # below 1 RGBD loses precision: why it scales the brightest to 255
