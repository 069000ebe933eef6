"""Running suites: the loop over cases, the journals and resuming (:mod:`.runner`), speed-accuracy sweeps
(:mod:`.sweep`), the lines a run prints (:mod:`.progress`), its drjit kernel counts (:mod:`.kernels`), and
its cases on a Dask cluster (:mod:`.cluster`, the work units :mod:`.tasks`).

May import every layer below: :mod:`validation.cases`, :mod:`validation.gt`, :mod:`validation.config`,
:mod:`validation.analysis`, :mod:`validation.records`, :mod:`validation.reference`, :mod:`validation.engine`,
:mod:`validation.io`; never :mod:`validation.report` or :mod:`validation.cli` (a report is built from the results a run wrote).
"""
