"""The bounds of every number a suite may give, and why each is where it is.

A suite value outside them is refused in one line when the suite is read, before anything renders:
no value reaches Mitsuba, drjit or a float conversion unchecked. The bounds come from what the code
and Mitsuba can do, not from taste:

================================  ==================  =========================================================
key                               allowed             why
================================  ==================  =========================================================
``spp``, ``images.spp``           2 .. 2^24           2^24 is where a float32 sample count stops being exact;
                                                      decorval splits a render into passes Mitsuba can hold
                                                      (:mod:`validation.gt.passes`)
``gt_pixels``                     4 .. 1024           film side of an angle case
``gt_seed``, ``decors.seed``      0 .. 2^31 - 1       hashed into 32-bit render seeds
``sweep.theta_deg``               [0, 89.9]           the GT's square footprint holds to 89.9 degrees
                                                      (``docs/conventions.md``); 90 is no view of the table
``sweep.phi_deg``,                [-360, 360]         one turn either way; beyond, float32 rotations lose
``envmaps.rotation_deg``                              digits
light ``position``, ``target``    \\|x\\| <= 1000 m     a room, not a planet: 1/r^2 of a farther light leaves
                                                      float32's normal range
light ``position`` z              >= 1 mm             above the decor, and far from the GT footprint (1 um)
light ``intensity``               [0, 1e6] W/sr       1e6 W/sr at 1 mm is 1e12 W/m^2: still finite in float32
spot ``cutoff_angle``             [0.5, 90) degrees   a narrower cone is below float32's angle resolution
                                                      near the axis (acos(1 - 6e-8) = 0.02 degrees)
spot ``beam_width``               [0, cutoff - 0.1]   the falloff ramp (cutoff - beam) must be resolvable
spot ``target``                   >= 1 mm from the    the spot's axis is their difference
                                  position
``physical.eta``, ``physical.k``  [0.01, 100], [0, 100]  measured conductors lie within [0.05, 60]
``decors.repeat_m``               [1e-4, 1000] m      one texture repeat
``decors.height_scale_m``         [0, 1] m            metres per unit of height
``images.table_size_m``           [0.01, 100] m       the display's table
``images.width``, film height     8 .. 4096 pixels    the height follows the table's aspect
``gate.tolerance_pp``             [0, 100]            percentage points of relative error
``physical.ior``                  (1, 4]              index 1 is no coating (Mitsuba refuses it)
``envmaps.lights``                at most 64, once    the shader's light loop
cases (envmaps x materials x      at most 50,000      results.json (about 5 kB a case) stays small enough for
theta x phi)                                          the reader, the report and the gate to hold in memory
``sweep`` angles                  each once           a case is keyed by them (-0 is 0)
env map texels                    [0, 1e9]            the sun is ~2e7 W/m^2/sr; Mitsuba's float32 CDF of a
                                                      16k map of 1e9 stays finite (:mod:`validation.io.exr`)
env map peak above the horizon    >= 1e-18            L^2 (the GT's second moment) must stay a normal
                                                      float32; a darker map is black. The pole row does not
                                                      count: Mitsuba samples a texel by L sin(theta), 0 there
================================  ==================  =========================================================
"""
from __future__ import annotations

MAX_SPP = 2 ** 24
MAX_SEED = 2 ** 31 - 1
#: Most worker processes of a local Dask cluster (``--workers``), and most drjit threads per worker (``--threads``).
MAX_WORKERS, MAX_THREADS = 256, 256
#: The Mitsuba variants GT is rendered with (the CPU, an NVIDIA GPU), and the variable naming the one in use
#: (``decorval run --gt-variant``; read by :mod:`validation.gt.variant` when Mitsuba loads).
GT_VARIANTS, GT_VARIANT_ENV = ("llvm_ad_rgb", "cuda_ad_rgb"), "DECORVAL_GT_VARIANT"
MAX_THETA_DEG = 89.9
MAX_TURN_DEG = 360.0
MAX_COORD_M = 1000.0
MIN_LIGHT_Z_M = 1e-3
#: Lowest eye of a [[views]] table (metres above the table): the off-axis camera looks down through the display.
MIN_EYE_Z_M = 0.01
MAX_INTENSITY = 1e6
MIN_CUTOFF_DEG = 0.5
MIN_RAMP_DEG = 0.1
MIN_SPOT_AXIS_M = 1e-3
ETA_RANGE = (0.01, 100.0)
K_RANGE = (0.0, 100.0)
REPEAT_RANGE_M = (1e-4, 1000.0)
MAX_HEIGHT_SCALE_M = 1.0
TABLE_RANGE_M = (0.01, 100.0)
MAX_TOLERANCE_PP = 100.0
MAX_LIGHTS = 64
MAX_FILM_SIDE = 4096
MAX_CASES = 50_000
MIN_PEAK_RADIANCE = 1e-18
