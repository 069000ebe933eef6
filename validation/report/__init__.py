"""HTML reports, built from results only: a run's ``results.json``, a sweep's ``sweep.json``, ``bench.json``.

Holds the run report (:mod:`.run_report`: a header, then the sections of its registry, one module
per topic: :mod:`.accuracy`, :mod:`.ladder`, :mod:`.stages`, :mod:`.physical`, :mod:`.images`, :mod:`.sweep`,
:mod:`.noise`, :mod:`.stability`, :mod:`.envmaps`), the sweep page (:mod:`.sweep`), CSV tables of cases and
sweep points (:mod:`.tables`), the bench page
(:mod:`.bench`, :func:`~.bench.build_bench_report`) and what every page shares (:mod:`.page`:
style, document, embedded figures, number formats).

May import: :mod:`validation.analysis`, :mod:`validation.records` and :mod:`validation.io`; never
mitsuba, nor the layers that compute (config, gt, cases, run): nothing here recomputes physics.
Pictures come from the results too: the env map thumbnails stored in them, and the image cases'
PNGs the run wrote beside them.
"""
from .run_report import build_report
from .sweep import build_sweep_report

__all__ = ["build_report", "build_sweep_report"]
