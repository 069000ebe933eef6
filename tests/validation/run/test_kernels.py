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


def test_counts_kernels_that_read_unaligned_numpy_memory():
    """A numpy array at an address that is not a multiple of the vector width (32 bytes with AVX2, 64 with
    AVX-512) gives a kernel with ``align 1`` loads (a hash that depends on the allocator); ``from_numpy`` copies
    it to aligned memory, and the kernel is the same wherever the array was. The offsets are 4 bytes past a
    multiple of 8, unaligned at every width."""
    import numpy as np

    from realtime_model._dr import from_numpy

    buf = np.zeros(4096, np.uint8)
    start = -buf.ctypes.data % 64
    views = [np.frombuffer(buf[start + off:start + off + 4000], np.float32) for off in (0, 4, 12, 20)]
    with KernelCounter() as k:
        k.phase("raw")
        for v in views:
            dr.eval(dr.sin(Float(v)) + dr.opaque(Float, 1.0))
        k.phase("aligned")
        for v in views:
            dr.eval(dr.sin(from_numpy(v)) + dr.opaque(Float, 1.0))
    rec = k.record()
    assert rec["raw"]["unaligned"] == 3 and rec["raw"]["distinct"] == 2
    assert rec["aligned"]["unaligned"] == 0 and rec["aligned"]["distinct"] == 1
