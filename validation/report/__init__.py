"""HTML reports, built from results only: a run's ``results.json``, a sweep's ``sweep.json``, ``bench.json``.

May import: :mod:`validation.analysis`, :mod:`validation.records` and :mod:`validation.io`; never
mitsuba, nor the layers that compute (config, gt, cases, run): nothing here recomputes physics.
"""
from .legacy import build_report, build_sweep_report  # noqa: F401
