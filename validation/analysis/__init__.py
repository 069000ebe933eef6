"""Analyses of results: pure functions over records and arrays, no rendering.

Holds the scoring of a value against noisy GT (:mod:`.scoring`), image metrics (:mod:`.image_metrics`),
the ladder's marginal errors (:mod:`.ladder`), the GT noise checks (:mod:`.noise`), summaries of a
run (:mod:`.summary`), the Pareto front and tuning of a sweep (:mod:`.pareto`) and the colour scale of a
signed error that the report's cells and the error images share (:mod:`.error_scale`).

May import: :mod:`validation.records`, :mod:`validation.reference`, :mod:`validation.io` and
:mod:`realtime_model` (tone mapping); never mitsuba, nor the layers above.
"""
