"""Files in and out: the bottom layer of :mod:`validation`.

Holds the input errors (:mod:`.errors`), EXR images and env-map checks (:mod:`.exr`), decor map
folders (:mod:`.maps`), PNG encoding (:mod:`.png`), and strict JSON, atomic writes, append-only
journals and content digests (:mod:`.files`).

May import: numpy, OpenEXR, colour-science, Pillow, pypng and :mod:`realtime_model.tone_mapping` (and its
:mod:`~realtime_model.inverse_tone_mapping`, for LDR frames); no other
part of :mod:`validation` (every other layer may import this one), never mitsuba.
"""
