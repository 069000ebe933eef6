"""What a run records: ``results.json``, its schema and versions, and the names results use.

Holds the reader and writer of results (:mod:`.results`), the vocabulary of ladder steps and sweep
metrics (:mod:`.vocabulary`) and the provenance of a run (:mod:`.provenance`). A record is written
once, by :mod:`validation.run`; everything downstream reads it.

May import: :mod:`validation.io`; never mitsuba, drjit or the layers above.
"""
