"""The prefiltered split sum: lod mappings, furnace, the chain's levels, its two storages, its limit."""
import numpy as np
import pytest

from realtime_model import dual_paraboloid as dp
from realtime_model import prefiltered as pf
from realtime_model import split_sum as ss
from realtime_model._dr import vec3_from_numpy


def _vec(d):
    return vec3_from_numpy(np.asarray(d, np.float32))


def _np(v):
    return np.stack([np.asarray(v[c], np.float64) for c in range(3)], -1)


def _upper_dirs(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.1
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("mapping", pf.LOD_MAPPINGS)
def test_each_level_is_prefiltered_for_the_roughness_its_lod_reads(mapping):
    for levels in (2, 5, 9):
        r = pf.level_roughness(levels, mapping)
        assert r[0] == 0.0 and r[-1] == pytest.approx(1.0) and np.all(np.diff(r) > 0)
        assert np.allclose(pf.roughness_to_lod(r, levels, mapping), np.arange(levels), atol=1e-12)


def test_the_mappings_are_the_engines():
    assert pf.roughness_to_lod(0.5, 5, "linear") == pytest.approx(2.0)            # glTF Sample Viewer
    assert pf.roughness_to_lod(0.25, 5, "sqrt") == pytest.approx(2.0)             # Filament < 1.9
    assert pf.roughness_to_lod(0.5, 5, "quadratic") == pytest.approx(4 * 0.75)    # Filament: r (2 - r)
    # Filament's lodToPerceptualRoughness: (sqrt(a^2 + 4 b lod) - a) / (2 b), a = 2, b = -1
    lod = 0.3
    assert pf.level_roughness(11, "quadratic")[3] == pytest.approx((np.sqrt(4 - 4 * lod) - 2) / -2)


@pytest.mark.parametrize("storage", pf.STORAGES)
def test_white_furnace_every_texel_and_lookup_is_the_constant(storage, equirect):
    from realtime_model.envmap import Equirect
    env = Equirect.from_array(np.full((32, 64, 3), 0.7, np.float32))
    chain = pf.prefilter(dp.build(env, 32, supersample=2), storage, 5, "quadratic", 16)
    for lv in chain.texture.level_arrays:
        assert np.allclose(lv, 0.7, rtol=2e-6)
    L = _np(pf.lookup(chain, _vec(_upper_dirs(200, 0)), np.linspace(0, 1, 200)))
    assert np.allclose(L, 0.7, rtol=2e-6)


def test_level_zero_of_the_dp_store_is_the_source_and_a_level_is_the_prefilter_at_its_texels(equirect):
    src = dp.build(equirect("courtyard"), 64, supersample=4)
    chain = pf.prefilter(src, "dp", 4, "linear", 32, min_side=8)
    assert chain.texture.level_sides == (64, 32, 16, 8)
    assert np.allclose(chain.texture.level_arrays[0], src.level_arrays[0], rtol=1e-5, atol=1e-6)
    d, lvl = pf.dp_texel_directions(chain.texture.level_sides)
    upper = np.arange(len(d)) < len(d) // 2
    in_disk = np.where(upper, d[:, 2], -d[:, 2]) > 0.02  # a border texel's direction is read from the other paraboloid
    pick = np.flatnonzero((lvl == 2) & in_disk)[::3]
    want = _np(ss.prefiltered_radiance(src, _vec(d[pick]), chain.roughness[2], 32))
    got = _np(pf.lookup(chain, _vec(d[pick]), chain.roughness[2]))
    assert np.allclose(got, want, rtol=1e-4, atol=1e-6)


def test_levels_stay_at_least_the_min_side_and_the_cube_is_half_the_paraboloid():
    assert pf.level_sides(256, 7, 16, "dp") == (256, 128, 64, 32, 16, 16, 16)
    assert pf.level_sides(256, 7, 16, "cube") == (128, 64, 32, 16, 8, 8, 8)
    assert pf.level_sides(64, 3, 1024, "dp") == (64, 64, 64)


def test_more_prefilter_samples_bring_the_chain_to_its_levels_limit(equirect):
    """At a level's own roughness, the stored value converges as the prefilter's samples grow (the
    lookup adds no error there): the filtered-IS prefilter's error falls with N."""
    from validation.reference.quadrature import exact_first_sums
    env = equirect("interior")
    src = dp.build(env, 128, supersample=4)
    R = _upper_dirs(12, 3)
    want = exact_first_sums(env, R, 0.5, supersample=2)
    errs = []
    for n in (16, 256, 4096):
        chain = pf.prefilter(src, "dp", 3, "linear", n, min_side=128)
        got = _np(pf.lookup(chain, _vec(R), 0.5))
        errs.append(float(np.mean(np.abs(got @ [0.2126, 0.7152, 0.0722] / (want @ [0.2126, 0.7152, 0.0722]) - 1))))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 0.015, errs


def test_a_prefilter_beyond_one_kernel_is_split_and_gives_the_same_chain(equirect, monkeypatch):
    src = dp.build(equirect("studio"), 32, supersample=2)
    whole = pf.prefilter(src, "cube", 4, "sqrt", 16)
    monkeypatch.setattr(pf, "MAX_LANES", 16 * 1000)  # 1000 texels per kernel
    split = pf.prefilter(src, "cube", 4, "sqrt", 16)
    assert np.array_equal(np.asarray(whole.texture.rgba), np.asarray(split.texture.rgba))


def test_cube_and_dual_paraboloid_stores_agree_within_their_resampling_error(equirect):
    """The same chain (source, levels, roughness, samples) in both stores: their difference is of the size of
    their resampling errors, each estimated from the store alone (Richardson: bilinear reconstruction is second
    order, so a store's error at side N is about 4/3 of its difference from the store at 2N), and it falls about
    fourfold when the sides double (a wrong face or frame would leave an O(1) difference that does not fall)."""
    src = dp.build(equirect("courtyard"), 128, supersample=4)
    kw = dict(levels=4, lod_mapping="linear", n_samples=256, min_side=1)  # every level doubles with the store
    stores = {(st, n): pf.prefilter(src, st, resolution=n, **kw) for st in pf.STORAGES for n in (32, 64, 128)}
    d = _vec(np.random.default_rng(5).normal(size=(3000, 3)) * [1, 1, 1])
    y = np.array([0.2126, 0.7152, 0.0722])
    for r in (1 / 3, 0.5, 2 / 3, 1.0):  # levels 1-3 and between them (level 0 is the mirror: no smooth function)
        v = {k: _np(pf.lookup(c, d, r)) @ y for k, c in stores.items()}
        diffs = []
        for n in (32, 64):
            eps = {st: 4.0 / 3.0 * np.abs(v[st, n] - v[st, 2 * n]) for st in pf.STORAGES}
            diff = np.abs(v["dp", n] - v["cube", n])
            scale = np.mean(np.abs(v["dp", 128]))
            # per direction within twice the two estimates (+ the float32 and sampling floor), at 98 % of directions
            ok = diff <= 2.0 * (eps["dp"] + eps["cube"]) + 2e-3 * scale
            assert ok.mean() > 0.98, (r, n, ok.mean())
            diffs.append(np.sqrt(np.mean(diff ** 2)))
        assert diffs[1] < diffs[0] / 2.5, (r, diffs)


#: The prefiltered technique with every knob at its accurate end: 262144 filtered samples per texel, 21 levels
#: (linear: a roughness step of 0.05, so that the checked roughnesses are levels) all at the full 256 texels a
#: side, and a 128 x 4096-sample LUT.
ACCURATE_END = {"specular.method": "prefiltered", "specular.prefilter_samples": 262144, "dp.resolution": 256,
                "specular.prefilter_levels": 21, "specular.prefilter_min_size": 256, "specular.lod_mapping": "linear",
                "lut.size": 128, "lut.samples": 4096}
#: What the accurate end must reach: the mean over views of |relative luminance error| of the specular term.
SPLIT_SUM_LIMIT_TOLERANCE = 0.015


@pytest.mark.nightly
@pytest.mark.parametrize("name", ["interior", "courtyard", "city", "night", "studio", "sunrise"])
def test_at_its_accurate_end_the_technique_converges_to_the_split_sum_limit(name, equirect):
    """The specular term of the whole technique (prefilter, chain, lookup, LUT) against Karis' first sum without
    sampling error times the exact directional albedo (float64 quadratures), for a bright metal (F0 = 0.9) seen
    from 12 views (cos theta uniform in [0.1, 1]), per roughness the decor materials span, from 0.2.

    The chain is prefiltered at the texels its lookups at the 12 reflected directions read (``near``: the
    whole chain's values there, to the bit, :func:`test_a_chain_prefiltered_near_some_directions_reads_there_as_the_whole_chain`),
    so that 262144 samples take seconds. What each knob was worth, measured (mean |error|, worst map): 65536
    samples left 2.53 % at 0.2 on studio (262144: 0.95 %), the views whose
    lobe is dark with a softbox in its tail, where a filtered sample's lod is high; 16384 samples left 1.71 %
    at 0.9 on night (65536: 0.31 %, 262144: 0.22 %), the sun and lamps being undersampled; 12 levels (a step of
    1/11) left 12.9 % at 0.2 and 3.1 % at 0.35 on studio, roughness between levels being a blend of two other
    lobes. Sums of so many samples would drift low by float32 rounding were they not compensated
    (:data:`realtime_model.split_sum.COMPENSATED_SAMPLES`: studio's first sum at 0.2 and 2^22 plain samples
    came out 0.8 % low at every view)."""
    import dataclasses

    from realtime_model import pipeline as P
    from realtime_model._dr import opaque
    from realtime_model.settings import RealtimeSettings
    from validation.reference.quadrature import exact_first_sums, specular_albedo_quadrature
    env = equirect(name)
    rng = np.random.default_rng(7)
    wos = P.view_direction(np.degrees(np.arccos(rng.uniform(0.1, 1.0, 12))), rng.uniform(0.0, 360.0, 12))
    R = wos * [-1, -1, 1]
    st = RealtimeSettings().with_overrides(ACCURATE_END)
    pre = P.precompute(env, st.with_overrides({"specular.prefilter_samples": 1}))  # the chain is made below
    pre = dataclasses.replace(pre, prefiltered=P.prefilter(pre.dp, st, near=R), settings=st)
    y = np.array([0.2126, 0.7152, 0.0722])
    c = (0.9, 0.9, 0.9)
    for r in (0.2, 0.35, 0.45, 0.6, 0.75, 0.9):
        first = exact_first_sums(env, R, r, supersample=2)
        errs = []
        for wo, f in zip(wos, first):
            spec = P.shade_plane_terms(pre, P.Material("m", c, r, 1.0), opaque(wo))["specular"]
            want = f * specular_albedo_quadrature(float(wo[2]), r, np.asarray(c))
            errs.append(float(np.asarray(spec[0])[0] * y[0] + np.asarray(spec[1])[0] * y[1]
                              + np.asarray(spec[2])[0] * y[2]) / float(want @ y) - 1.0)
        assert np.mean(np.abs(errs)) < SPLIT_SUM_LIMIT_TOLERANCE, (name, r, np.round(errs, 4))


@pytest.mark.parametrize("storage", pf.STORAGES)
def test_a_chain_prefiltered_near_some_directions_reads_there_as_the_whole_chain(storage, equirect):
    """Prefiltered only at the texels near a few directions (:func:`near_texels`), the chain's lookups at those
    directions, at every roughness, are the whole chain's to the bit, and the chain computes a small part of it."""
    src = dp.build(equirect("courtyard"), 64, supersample=2)
    kw = dict(levels=6, lod_mapping="linear", n_samples=32, min_side=64)
    whole = pf.prefilter(src, storage, **kw)
    R = _upper_dirs(6, 3) * [1, 1, -1] if storage == "cube" else _upper_dirs(6, 3)
    R[0] = [0.999, 0.0, 0.0447]  # by the paraboloids' rim, where lookups read the other one's border
    R /= np.linalg.norm(R, axis=1, keepdims=True)
    part = pf.prefilter(src, storage, near=R, **kw)
    from realtime_model import cubemap
    sides = tuple(whole.texture.level_sides if storage == "dp" else whole.texture.sides)
    n_all = len((pf.dp_texel_directions(sides) if storage == "dp" else cubemap.texel_directions(sides))[0])
    assert len(pf.near_texels(storage, sides, R)) < 0.25 * n_all
    for r in np.linspace(0.0, 1.0, 11):
        a, b = _np(pf.lookup(whole, _vec(R), r)), _np(pf.lookup(part, _vec(R), r))
        assert np.array_equal(a, b), (r, np.abs(a - b).max())
