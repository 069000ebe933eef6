"""Engine SH conventions: each export, read as its engine reads it and evaluated with the engine's own shader
formula in the engine's frame, is decorval's irradiance; each reads back to decorval's coefficients."""
import json
import math

import numpy as np
import pytest

from validation.engine import frames, sh
from validation.engine.gltf import write_gltf

MAPS = ("interior", "sunrise", "city")


@pytest.fixture(scope="module")
def model(equirect):
    """The model's order-3 precomputation of each map (rotated, so the frame change is not a symmetry)."""
    from realtime_model import pipeline
    from realtime_model.settings import RealtimeSettings
    out = {}
    for name in MAPS:
        env = equirect(name, 37.0)
        out[name] = pipeline.precompute(env, RealtimeSettings(), stages=("sh",))
    return out


def _model_irradiance(pre, n):
    """decorval's own irradiance E(n) at decorval-frame normals: the model's formula (RH01 eq. 12 with its
    matrices) in float64. (Its float32 kernel rounds where bright lobes cancel: 1.4e-5 of E at sunrise's
    darkest normal; the kernel is held to this formula in tests/realtime_model/test_sh_irradiance.py.)"""
    nt = np.concatenate([n, np.ones((len(n), 1))], axis=1)
    return np.einsum("ni,cij,nj->nc", nt, pre.irradiance_matrices, nt)


def _engine_reads(fmt, path):
    """The coefficients as the engine itself takes them from the file."""
    if fmt == "gltf":
        light = json.loads(path.read_text())["extensions"]["EXT_lights_image_based"]["lights"][0]
        return np.array(light["irradianceCoefficients"]), light["intensity"]
    if fmt == "filament":
        return np.array([[float(v) for v in ln.split(";")[0].strip("() ").split(",")]
                         for ln in path.read_text().splitlines()]), 1.0
    doc = json.loads(path.read_text())
    return np.array(doc["sh"] if fmt == "unity" else doc["coefficients"]), 1.0


def _write(fmt, E, tmp_path):
    if fmt == "gltf":
        mips = [np.full((6, 16, 16, 3), 300.0)]  # bright enough that the light's intensity is not 1
        write_gltf(tmp_path, E, mips, "t")
        return tmp_path / "ibl.gltf"
    p = tmp_path / sh.FILE_NAMES[fmt]
    p.write_text(sh.file_text(E, fmt))
    return p


def _evaluate(fmt, c, intensity, n):
    n_e = n @ frames.FRAMES[fmt].T
    if fmt == "gltf":
        return sh.irradiance_babylon(c, n_e, intensity)
    if fmt == "filament":
        return sh.irradiance_filament(c, n_e)
    if fmt == "unity":
        return sh.irradiance_unity(c, n_e)
    return sh.irradiance_decorval(c, n_e)


@pytest.mark.parametrize("fmt", sh.FORMATS)
@pytest.mark.parametrize("name", MAPS)
def test_export_evaluated_by_the_engine_is_decorvals_irradiance(model, fmt, name, tmp_path):
    pre = model[name]
    n = frames.fibonacci_directions(1000)
    E_model = _model_irradiance(pre, n)
    c, intensity = _engine_reads(fmt, _write(fmt, sh.model_irradiance_sh(pre), tmp_path))
    E_engine = _evaluate(fmt, c, intensity, n)
    # where the SH rings below zero Filament's shader clamps to 0 and the model does not: compared where E > 0
    lit = E_model > 0
    assert lit.mean() > 0.9
    rel = np.abs(E_engine - E_model)[lit] / E_model[lit]
    assert rel.max() <= 1e-5, f"{fmt}/{name}: max relative difference {rel.max():.2e}"
    # and it is the irradiance of decorval sh's coefficients, RH01 eq. 7 in float64
    E_sh = sh.irradiance_decorval(pre.sh_coeffs, n)
    assert (np.abs(E_engine - E_sh)[lit] / E_sh[lit]).max() <= 1e-5


@pytest.mark.parametrize("fmt", sh.FORMATS)
def test_import_of_each_export_gives_decorvals_coefficients(model, fmt, tmp_path):
    E = sh.model_irradiance_sh(model["interior"])
    got, read_as = sh.read_sh(_write(fmt, E, tmp_path))
    assert read_as == fmt
    np.testing.assert_allclose(got, E, rtol=0, atol=1e-12 * np.abs(E).max())


def test_matrix_form_as_sh_is_exact_and_equals_the_convolved_coefficients(model):
    """RH01's matrix form is a quadratic polynomial: its SH coefficients reproduce it to float64 rounding, and
    (its constants in full precision) equal A_l L_lm, the irradiance of decorval sh's coefficients."""
    from realtime_model.sh_irradiance import irradiance_matrices
    rng = np.random.default_rng(5)
    M = irradiance_matrices(rng.normal(size=(9, 3)))
    n = frames.fibonacci_directions(300)
    nt = np.concatenate([n, np.ones((len(n), 1))], axis=1)
    quad = np.einsum("ni,cij,nj->nc", nt, M, nt)
    np.testing.assert_allclose(frames.basis(n) @ sh.matrix_to_sh(M), quad, atol=1e-12)
    pre = model["interior"]
    E = sh.model_irradiance_sh(pre)
    assert np.abs(E - pre.irradiance_sh).max() <= 1e-13 * np.abs(pre.irradiance_sh).max()


def test_frames_are_the_engines_own():
    """decorval's +Z up is +Y in glTF, Filament and Unity; decorval's -Y (towards a viewer at phi = 270) is glTF's
    front +Z (Blender's exporter); Unity is glTF with x mirrored (UnityGLTF); only Unity's flips handedness."""
    up, front, right = np.array([0, 0, 1.0]), np.array([0, -1.0, 0]), np.array([1.0, 0, 0])
    for f in ("gltf", "filament", "unity"):
        M = frames.FRAMES[f]
        assert M @ up == pytest.approx([0, 1, 0]) and M @ front == pytest.approx([0, 0, 1])
    assert frames.FRAMES["gltf"] @ right == pytest.approx([1, 0, 0])
    assert frames.FRAMES["unity"] @ right == pytest.approx([-1, 0, 0])
    assert np.linalg.det(frames.FRAMES["gltf"]) == pytest.approx(1) and np.linalg.det(frames.FRAMES["unity"]) == pytest.approx(-1)


def test_sh_transform_is_exact_for_rotations_and_mirrors():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(9, 3))
    n = frames.fibonacci_directions(500)
    q = rng.normal(size=4)
    for M in (frames.FRAMES["unity"], frames.quaternion_matrix(q), -np.eye(3)):
        np.testing.assert_allclose(frames.basis(n @ M.T) @ (frames.sh_transform(M) @ c), frames.basis(n) @ c, atol=1e-12)


def test_published_identities_of_each_convention():
    """Constant radiance L: Filament's sh0 and Unity's sh[c, 0] are L (the Lambertian radiance E/pi, as
    SphericalHarmonicsL2.AddAmbientLight adds a colour to coefficient 0); glTF's L00 is the irradiance
    coefficient pi * sqrt(4 pi) L. A light along decorval's +X gives Babylon's L11 the Condon-Shortley minus."""
    L = 2.0
    E = np.zeros((9, 3))
    E[0] = math.pi * math.sqrt(4 * math.pi) * L
    assert sh.to_engine(E, "filament")[0] == pytest.approx([L] * 3)
    assert sh.to_engine(E, "unity")[:, 0] == pytest.approx([L] * 3)
    assert sh.to_engine(E, "gltf")[0] == pytest.approx(E[0])
    assert sh.to_engine(E, "decorval")[0] == pytest.approx([math.sqrt(4 * math.pi) * L] * 3)
    x = np.zeros((9, 3))
    x[3] = 1.0  # E ~ +x
    assert sh.to_engine(x, "gltf")[3, 0] < 0 and sh.to_engine(x, "filament")[3, 0] > 0
    assert sh.to_engine(x, "unity")[0, 3] < 0  # Unity's x is mirrored


def test_gltf_rotation_and_intensity_are_applied_on_import(model, tmp_path):
    E = sh.model_irradiance_sh(model["city"])
    p = _write("gltf", E, tmp_path)
    doc = json.loads(p.read_text())
    light = doc["extensions"]["EXT_lights_image_based"]["lights"][0]
    s = math.sqrt(0.5)
    light["rotation"] = [0.0, s, 0.0, s]  # 90 degrees about glTF's +Y: decorval's +Z
    light["intensity"] *= 2.0
    p.write_text(json.dumps(doc))
    got, _ = sh.read_sh(p)
    R = frames.quaternion_matrix([0.0, 0.0, s, s])  # the same turn in decorval's frame
    np.testing.assert_allclose(got, 2.0 * frames.sh_transform(R) @ E, atol=1e-10 * np.abs(E).max())


@pytest.mark.parametrize("text,needle", [
    ("(1, 2, 3);\n" * 8, "8 coefficient lines"),
    ("(1, 2, 3); // L00\n(1, 2, 3); // L10\n" + "(1, 2, 3);\n" * 7, "L10 where L1-1 belongs"),
    ("(1, 2, x); // L00\n" + "(1, 2, 3);\n" * 8, "not a number"),
    ("hello\n", "as cmgen --sh-shader writes"),
])
def test_bad_filament_files_are_one_line(tmp_path, text, needle):
    from validation.io.errors import InputError
    p = tmp_path / "sh.txt"
    p.write_text(text)
    with pytest.raises(InputError, match=needle):
        sh.read_sh(p)


@pytest.mark.parametrize("doc,needle", [
    ({"sh": [[1] * 9] * 2}, "sh: expected 3 x 9"),
    ({"coefficients": [[1, 2, 3]] * 9, "order": 4}, "order 4"),
    ({"coefficients": [[1, 2, None]] + [[1, 2, 3]] * 8}, "coefficients: expected 9 x 3 finite"),
    ({"extensions": {"EXT_lights_image_based": {"lights": []}}}, "no image-based light"),
    ({"something": 1}, "no SH coefficients found"),
])
def test_bad_json_sh_files_are_one_line(tmp_path, doc, needle):
    from validation.io.errors import InputError
    p = tmp_path / "sh.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=needle):
        sh.read_sh(p)
