"""The units of work a Dask worker computes (:mod:`.cluster`): plain data in, a case's JSON record out.

A task gets the parsed suite (a frozen dataclass: it pickles), the index of its case in
``suite.cases()`` (or in the image cases), the GT cache's folder and the run's signature. Each worker
process keeps one :class:`~validation.cases.angle.AngleCases` per signature, so the precomputation of
an env map, its exact irradiance and its Monte Carlo sampler are built once per worker, not per task.
Every random number is seeded from the case itself (:func:`validation.gt.scene.case_seed`), so a record
does not depend on which worker computed it, or in what order: the results are those of a serial run.

A task also returns what it did to the GT cache (hits, misses, damaged entries) and the drjit kernels it
launched, for the client's closing line and ``results.json``'s ``kernels``.
"""
from __future__ import annotations

from ..cases.angle import AngleCases
from .kernels import KernelCounter

_STATE: dict = {}


def _angle_cases(suite, cache_root, signature: str) -> AngleCases:
    """This process's :class:`AngleCases` of the run ``signature`` (an earlier run's is dropped)."""
    if _STATE.get("signature") != signature:
        from ..gt.cache import GTCache
        from ..gt.scene import clear_worlds
        clear_worlds()
        cache = GTCache(cache_root, progress=None) if cache_root is not None else None
        _STATE.clear()
        _STATE.update(signature=signature, cases=AngleCases(suite, cache), suite_cases=suite.cases())
    return _STATE["cases"]


def _cache_counts(angle: AngleCases) -> tuple:
    c = angle.gt_cache
    return (0, 0, 0) if c is None else (c.hits, c.misses, c.damaged)


def angle_record(suite, index: int, cache_root, signature: str):
    """``(index, record, cache (hits, misses, damaged), kernels)`` of the suite's angle case ``index``."""
    angle = _angle_cases(suite, cache_root, signature)
    before = _cache_counts(angle)
    with KernelCounter() as kc:
        record = angle.record(_STATE["suite_cases"][index])
    after = _cache_counts(angle)
    return index, record, tuple(b - a for a, b in zip(before, after)), kc.export()
