"""decorval's validation suite: Mitsuba 3 ground truth, scoring, reports and the ``decorval`` command.

Sub-packages in layers, each importing only those below it (``docs/architecture.md``; the
import-linter contracts in ``pyproject.toml`` enforce it): :mod:`.cli`, :mod:`.run`, :mod:`.cases`,
:mod:`.gt`, :mod:`.config` and :mod:`.bench`, :mod:`.report`, :mod:`.analysis`, :mod:`.records`,
:mod:`.reference`, :mod:`.io`. The shader being validated is :mod:`realtime_model`.
"""
__version__ = "0.1.0"

import os as _os

# numpy's BLAS splits a large dot product between its threads, and so sums it in an order that depends on
# the thread count: one thread, so that no value depends on the machine's cores or on which Dask worker
# computed it (read when numpy first loads; Dask's nannies set the same in their workers)
_os.environ["OPENBLAS_NUM_THREADS"] = "1"
