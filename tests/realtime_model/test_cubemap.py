"""The model's cube map: GL's face table, the drjit lookup against the numpy reference, the border."""
import math

import numpy as np
import pytest

from realtime_model import cubemap as cm
from realtime_model._dr import Float, dr, from_numpy, vec3_from_numpy


def _vec(d):
    return vec3_from_numpy(np.asarray(d, np.float32))


def _np(v):
    return np.stack([np.asarray(v[c], np.float64) for c in range(3)], -1)


def _cube_of(func, sides):
    """A bordered cube holding ``func(d)`` (M, 3) -> (M, 3) at every texel centre."""
    d, _ = cm.texel_directions(sides)
    vals = func(d).astype(np.float32)
    rgba = np.zeros((len(d), 4), np.float32)
    rgba[:, :3] = vals
    return cm.from_rgba(from_numpy(rgba.ravel()), sides)


def _random_dirs(n, seed=0):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_face_centres_are_the_axes_and_direction_to_face_inverts_the_table():
    for f in range(6):
        axis = np.eye(3)[f // 2] * (1 - 2 * (f % 2))
        assert cm.face_directions(f, 255)[127, 127] == pytest.approx(axis)
    N = 8
    d = np.concatenate([cm.face_directions(f, N).reshape(-1, 3) for f in range(6)])
    face, u, v = cm.direction_to_face(_vec(d))
    c = 2.0 * (np.arange(N) + 0.5) / N - 1.0
    want_v, want_u = np.meshgrid(c, c, indexing="ij")
    assert np.array_equal(np.asarray(face), np.repeat(np.arange(6), N * N))
    assert np.allclose(np.asarray(u), np.tile(want_u.ravel(), 6), atol=1e-6)
    assert np.allclose(np.asarray(v), np.tile(want_v.ravel(), 6), atol=1e-6)


def test_drjit_lookup_is_the_numpy_bilinear_inside_the_faces():
    """Away from the edges (no tap in the border) the bordered lookup reads the same texels as GL's."""
    N = 16

    def func(d):
        return np.stack([1.0 + d[:, 0] * d[:, 1], 2.0 + np.sin(3 * d[:, 2]), np.exp(d[:, 0])], -1)
    cube = _cube_of(func, (N,))
    faces = cube.level_arrays[0][:, 1:-1, 1:-1].astype(np.float64)  # the border off: GL's faces
    d = _random_dirs(4000)
    face, i0, i1, fu, fv = cm.cube_taps(d, N)
    inside = (i0[0] != i1[0]) & (i0[1] != i1[1]) & (fu > 0) & (fv > 0)
    m = np.max(np.abs(d), axis=1)
    ok = inside & (np.sort(np.abs(d), axis=1)[:, 1] / m < 1 - 2.0 / N)
    got = _np(cm.lookup(cube, _vec(d[ok])))
    assert np.allclose(got, cm.sample_cube(faces, d[ok]), rtol=2e-5, atol=2e-5)


def test_the_border_makes_the_lookup_seamless_across_edges_and_corners():
    """A smooth function read near the edges: the bordered lookup keeps bilinear's O(h^2) error there, the
    clamp-to-edge one of GL without seamless filtering does not."""
    N = 16

    def func(d):
        return np.repeat((1.5 + d @ np.array([0.6, -0.3, 0.5]))[:, None], 3, 1)
    cube = _cube_of(func, (N,))
    faces = cube.level_arrays[0][:, 1:-1, 1:-1].astype(np.float64)
    d = _random_dirs(20000, 1)
    m = np.max(np.abs(d), axis=1)
    near_edge = np.sort(np.abs(d), axis=1)[:, 1] / m > 1 - 1.0 / N
    want = func(d[near_edge])[:, 0]
    ours = np.abs(_np(cm.lookup(cube, _vec(d[near_edge])))[:, 0] - want).max()
    clamped = np.abs(cm.sample_cube(faces, d[near_edge])[:, 0] - want).max()
    h = 2.0 / N
    assert ours < 0.5 * h * h  # |grad| <= 0.85 and the curvature of the face's plane: bilinear's bound
    assert clamped > 4 * ours


def test_trilinear_between_levels_and_texel_solid_angles_sum_to_the_sphere():
    sides = (16, 8, 4)
    cube = _cube_of(lambda d: np.ones((len(d), 3)), sides)
    vals = cube.level_arrays
    for k, n in enumerate(sides):
        vals[k][:] = k + 1.0  # a constant per level
    flat = np.zeros((sum(6 * (n + 2) ** 2 for n in sides), 4), np.float32)
    flat[:, :3] = np.concatenate([v.reshape(-1, 3) for v in vals])
    cube = cm.from_rgba(from_numpy(flat.ravel()), sides)
    d = _vec(_random_dirs(50))
    for lod, want in ((0.0, 1.0), (0.25, 1.25), (1.5, 2.5), (2.0, 3.0), (7.0, 3.0)):
        assert np.allclose(np.asarray(cm.lookup(cube, d, lod)[0]), want, atol=1e-6)
    N = 64
    d = np.concatenate([cm.face_directions(f, N).reshape(-1, 3) for f in range(6)])
    omega = np.asarray(cm.texel_solid_angle(cm.Cube(None, (N,), None), _vec(d)), np.float64)
    assert omega.sum() == pytest.approx(4 * math.pi, rel=2e-4)


def test_from_rgba_refuses_a_wrong_size():
    with pytest.raises(ValueError, match="texels for a cube"):
        cm.from_rgba(dr.zeros(Float, 4 * 10), (4,))
