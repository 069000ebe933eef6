"""The cases of a suite, computed: GT and real-time values side by side, as results records.

Holds the angle cases (:mod:`.angle`), the image cases (:mod:`.image`), the procedural decors
(:mod:`.decor`), the named views (:mod:`.views`), the approximation ladder (:mod:`.ladder`), the
real-time harness (:mod:`.harness`) with its store of dual-paraboloid operators (:mod:`.operators`), the GT noise study (:mod:`.study`), the stability checks at
the extremes (:mod:`.stability`) a case's GT scene written as Mitsuba XML (:mod:`.mitsuba_xml`) and an engine's precomputation in
place of the model's (:mod:`.engine_data`).

May import: :mod:`validation.gt`, :mod:`validation.reference`, :mod:`validation.analysis`,
:mod:`validation.config`, :mod:`validation.records`, :mod:`validation.engine`, :mod:`validation.io` and
:mod:`realtime_model`; never :mod:`validation.run`, :mod:`validation.report` or :mod:`validation.cli`.
"""
