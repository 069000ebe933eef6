"""Engine formats: decorval's precomputation in the conventions of glTF, Filament and Unity, and back.

Holds the engines' frames and the rotation of SH coefficients between them (:mod:`.frames`), the SH
coefficient conventions with each engine's own shader formula and their files (:mod:`.sh`), the
BRDF LUT and dual-paraboloid images (:mod:`.images`) and the minimal glTF file with
``EXT_lights_image_based`` (:mod:`.gltf`). ``docs/conventions.md`` states every convention; each
written file has a JSON sidecar (``<file>.json``) that states its own.

May import: numpy, pygltflib, pypng, :mod:`realtime_model` and :mod:`validation.io`; never mitsuba,
and no other layer of :mod:`validation` (the config layer imports this one to read engine data).
"""
