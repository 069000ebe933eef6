"""The run's drjit kernel counts: launches, distinct hashes per phase and in total, and the flag restored."""
from realtime_model._dr import Float, dr
from validation.run.kernels import FIELDS, KernelCounter


def test_counts_launches_and_distinct_kernels_per_phase():
    was = dr.flag(dr.JitFlag.KernelHistory)
    with KernelCounter() as k:
        k.phase("a")
        for _ in range(3):  # the same kernel three times
            dr.eval(dr.arange(Float, 100) * dr.opaque(Float, 2.0))
        k.phase("b")
        dr.eval(dr.arange(Float, 100) * dr.opaque(Float, 3.0))  # the same kernel again
        dr.eval(dr.arange(Float, 100) + 7.25)  # a literal: another kernel
    rec = k.record()
    assert dr.flag(dr.JitFlag.KernelHistory) == was
    assert set(rec) == {"setup", "a", "b", "total"} and all(set(v) == set(FIELDS) for v in rec.values())
    assert rec["a"]["launches"] == 3 and rec["a"]["distinct"] == 1
    assert rec["b"]["launches"] == 2 and rec["b"]["distinct"] == 2
    assert rec["total"]["launches"] == 5 and rec["total"]["distinct"] == 2
