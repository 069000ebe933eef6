"""What a run records: ``results.json``, its schema and versions, its typed records, and the names results use.

Holds the reader of results and their version (:mod:`.results`) with the JSON Schema of the file
(``results.schema.json``), the typed records of the angle cases and env maps (:mod:`.angle`) and of
the image cases (:mod:`.image`), the vocabulary of ladder steps and sweep metrics (:mod:`.vocabulary`)
and the provenance of a run (:mod:`.provenance`). A record is written once, by :mod:`validation.run`;
everything downstream reads it.

May import: :mod:`validation.io`; never mitsuba, drjit or the layers above.
"""
