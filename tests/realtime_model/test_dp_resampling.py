"""Level 0 of the dual paraboloid as a precomputed resampling operator: the same values as its lookups."""
import numpy as np
import pytest

from realtime_model import dp_resampling as R
from realtime_model import dual_paraboloid as DP
from realtime_model import pipeline as P
from realtime_model.envmap import Equirect
from realtime_model.settings import RealtimeSettings


def _map(h=48, w=96, rotation=0.0, seed=2):
    rng = np.random.default_rng(seed)
    rgb = rng.lognormal(0.0, 1.5, (h, w, 3)).astype(np.float32)
    rgb[h // 3, w // 5] = 5e4  # a lamp of a few texels, as a captured room has
    return Equirect.from_array(rgb, rotation)


@pytest.mark.parametrize("res,sub,border,rotation", [(16, 1, True, 0.0), (16, 3, True, 37.0), (32, 4, False, 0.0),
                                                     (8, 2, True, 180.0)])
def test_operator_gives_the_lookups_level_0_to_float_rounding(res, sub, border, rotation):
    env = _map(rotation=rotation)
    ref, _ = DP.build_level0(env, res, sub, border)
    op = R.build_operator(env.width, env.height, res, sub, border, rotation)
    got = R.apply_operator(op, env)
    for c in range(3):
        a, b = np.asarray(ref[c], np.float64), np.asarray(got[c], np.float64)
        assert np.all(np.abs(a - b) <= 2e-6 * np.maximum(np.abs(a), 1e-30) + 1e-7 * np.abs(a).max())


def test_one_kernel_serves_every_chunk_of_the_build(monkeypatch):
    """The build goes through the texels in chunks; a chunk's first texel is an opaque input, not a literal, so
    every chunk runs the first one's kernel (a literal compiled one kernel per chunk: 64 for a 512^2 paraboloid at
    16^2 supersampling)."""
    from realtime_model._dr import dr
    env = _map()
    whole = R.build_operator(env.width, env.height, 16, 4, True, 0.0)
    monkeypatch.setattr(R, "BUILD_CHUNK_LOOKUPS", 4 * 16 * 64)  # 64 texels a chunk: 8 chunks
    dr.kernel_history_clear()
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        op = R.build_operator(env.width, env.height, 16, 4, True, 0.0)
        hist = [h for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT]
    assert len(hist) == 8 and len({h["hash"] for h in hist}) == 1
    for a, b in ((op.row_start, whole.row_start), (op.src, whole.src), (op.weight, whole.weight)):
        np.testing.assert_array_equal(a, b)


def test_rows_are_normalised_and_merge_duplicate_taps():
    env = _map()
    op = R.build_operator(env.width, env.height, 16, 4, True, 0.0)
    sums = np.add.reduceat(op.weight.astype(np.float64), op.row_start[:-1].astype(np.int64))
    np.testing.assert_allclose(sums, 1.0, rtol=0, atol=2e-6)
    assert op.rows == 2 * 16 * 16 and op.nnz < 4 * 16 * op.rows  # fewer entries than the 16 lookups' 64 taps
    for t in (0, 100, op.rows - 1):
        row = op.src[op.row_start[t]:op.row_start[t + 1]]
        assert len(np.unique(row)) == len(row)


def test_stored_operator_round_trips_and_a_wrong_or_damaged_one_is_refused():
    env = _map()
    op = R.build_operator(env.width, env.height, 8, 2, True, 0.0)
    back = R.ResamplingOperator.from_arrays(op.to_arrays(), op.key)
    assert back.key == op.key and np.array_equal(back.src, op.src) and np.array_equal(back.weight, op.weight)
    with pytest.raises(ValueError, match="not for|is for"):
        R.ResamplingOperator.from_arrays(op.to_arrays(), R.operator_key(env.width, env.height, 8, 3, True, 0.0))
    bad = dict(op.to_arrays(), src=np.full_like(op.src, env.width * env.height))
    with pytest.raises(ValueError, match="malformed"):
        R.ResamplingOperator.from_arrays(bad, op.key)


def test_operator_for_builds_once_and_uses_a_store():
    class Store:
        def __init__(self):
            self.saved, self.loads = {}, 0

        def load(self, key):
            self.loads += 1
            return self.saved.get(key)

        def save(self, op):
            self.saved[op.key] = op
    env = _map(h=40, w=80)
    store = Store()
    R._MEMORY.clear()
    op, built = R.operator_for(env.width, env.height, 8, 2, True, 0.0, store)
    assert built and op.key in store.saved
    assert R.operator_for(env.width, env.height, 8, 2, True, 0.0, store) == (op, False)  # from memory
    R._MEMORY.clear()
    again, built = R.operator_for(env.width, env.height, 8, 2, True, 0.0, store)
    assert not built and again is op and store.loads == 2


def test_pipeline_dual_paraboloid_equals_the_lookup_build_with_its_mips():
    env = _map()
    s = RealtimeSettings().with_overrides({"dp.resolution": 16, "dp.supersample": 3})
    pre = P.precompute(env, s)
    ref = DP.build(env, 16, None, 3, s.dp.border, s.dp.mip_filter)
    for a, b in zip(ref.level_arrays, pre.dp.level_arrays):
        assert np.all(np.abs(a - b) <= 2e-6 * np.abs(a) + 1e-7 * np.abs(a).max())
