"""``decorval bench``: measurement only. The precompute stages and the forward pass of the real-time model
timed beside a numpy baseline and the streaming floor (:mod:`.measure`); its page is
:mod:`validation.report.bench`.

May import: :mod:`realtime_model`, :mod:`validation.reference` (the numpy baselines),
:mod:`validation.records` and :mod:`validation.io`; never mitsuba or the GT.
"""
