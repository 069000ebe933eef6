"""Ground truth: Mitsuba 3 renders of what the real-time model computes, reduced with their standard errors.

Holds Mitsuba's variant (:mod:`.variant`), decorval's plugins -- the ``decor_ggx`` BSDF
(:mod:`.decor_ggx`) and the ``decor_rt`` integrator (:mod:`.decor_rt`), registered by an explicit
:func:`.plugins.register` that :func:`.plugins.load` calls before building any scene -- the angle
case's scene and render (:mod:`.scene`), the head-tracked sensors (:mod:`.sensors`), the image case's
scene (:mod:`.image_scene`), the physical BSDFs (:mod:`.physical`) and the GT cache with its one
cache-through (:mod:`.cache`). Every render is described by plain data (:class:`.scene.AngleRender`,
:class:`.image_scene.ImageRender`), so that it can be keyed by content and shipped to a worker.

May import: mitsuba, :mod:`validation.config`, :mod:`validation.io` and :mod:`realtime_model`; never
the layers above (cases, run, report, cli).
"""
