"""The units of work a Dask worker computes (:mod:`.cluster`): plain data in, cases' JSON records out.

A task gets the parsed suite (a frozen dataclass: it pickles), the indices of its cases in
``suite.cases()`` (a chunk of one map and one material, :func:`angle_chunks`) or of its image case in
:func:`validation.cases.image.suite_image_cases`, the GT cache's folder and the run's signature; an
image case writes its images into the run's folder, a path every worker sees.
Each worker process keeps one :class:`~validation.cases.angle.AngleCases` per signature, so the precomputation of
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


def image_record(angle: AngleCases, case, spec, out_dir) -> dict:
    """The record of one image case (:func:`validation.cases.image.run_image_case`) of ``angle``'s suite, its
    images written under ``out_dir``: what a serial run and a worker both compute."""
    from realtime_model.off_axis import Screen
    from ..cases.image import image_seed, run_image_case
    from ..gt.scene import clear_worlds
    clear_worlds()  # an angle case's world left loaded would be in this case's kernels (validation.gt.scene)
    suite, env = angle.suite, case.envmap
    im = suite.images
    cond = spec.physical_conductor
    phys = suite.physical and (cond is not None or float(case.decor.metallic.max()) == 0.0)
    return run_image_case(case, Screen.table(*im.table_size_m), im.width, im.spp, image_seed(suite, case),
                          angle.harness.precomputed(env), angle.display_exposure(env), suite.settings.display,
                          out_dir, angle.gt_cache, phys, cond)


def _cache_counts(angle: AngleCases) -> tuple:
    c = angle.gt_cache
    return (0, 0, 0) if c is None else (c.hits, c.misses, c.damaged)


#: The most angle cases of one task: a task renders its cases' GT world by world (:meth:`AngleCases.plan`),
#: two world loads (the model's and its physical counterpart's) per task instead of two per case, each after a
#: garbage collection that takes tens of milliseconds in a worker's heap.
CHUNK_CASES = 10


def angle_chunks(suite, indices) -> list:
    """``indices`` of the suite's angle cases as the tasks take them: consecutive cases of one map and one
    material, at most :data:`CHUNK_CASES` a task."""
    cases = suite.cases()
    chunks: list = []
    for i in indices:
        group = (cases[i].envmap.name, cases[i].material.name)
        if chunks and chunks[-1][0] == group and len(chunks[-1][1]) < CHUNK_CASES:
            chunks[-1][1].append(i)
        else:
            chunks.append((group, [i]))
    return [c for _, c in chunks]


def angle_records(suite, indices: list, cache_root, signature: str):
    """``([(index, record)], cache (hits, misses, damaged), kernels)`` of the suite's angle cases ``indices``
    (one of :func:`angle_chunks`), their GT rendered world by world as a serial run renders it."""
    angle = _angle_cases(suite, cache_root, signature)
    before = _cache_counts(angle)
    cases = [_STATE["suite_cases"][i] for i in indices]
    with KernelCounter() as kc:
        angle.plan(cases)
        records = [(i, angle.record(c)) for i, c in zip(indices, cases)]
    after = _cache_counts(angle)
    return records, tuple(b - a for a, b in zip(before, after)), kc.export()


def image_task(suite, index: int, cache_root, signature: str, out_dir: str):
    """``([(index, record)], cache (hits, misses, damaged), kernels)`` of the suite's image case ``index``."""
    from ..cases.image import suite_image_cases
    angle = _angle_cases(suite, cache_root, signature)
    if "image_cases" not in _STATE:
        _STATE["image_cases"] = suite_image_cases(suite)
    case, spec = _STATE["image_cases"][index]
    before = _cache_counts(angle)
    with KernelCounter() as kc:
        record = image_record(angle, case, spec, out_dir)
    after = _cache_counts(angle)
    return [(index, record)], tuple(b - a for a, b in zip(before, after)), kc.export()
