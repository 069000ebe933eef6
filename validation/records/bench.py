"""The vocabulary of ``bench.json``: its schema version, the stage names and the seed's Table 1."""

BENCH_SCHEMA = 1
STAGES = ("SH transform", "SH integrate", "SH transform + integrate, fused", "SH convolve", "dual-paraboloid",
          "mip generation", "total")
#: The seed's Table 1 (NVIDIA RTX 2070 Super), ms, at 1024x512 / 2048x1024 / 4096x2048.
SEED_TABLE_1 = {
    "SH transform": (0.85, 3.36, 13.28), "SH integrate": (0.31, 1.16, 5.53),
    "SH transform + integrate, fused": (1.16, 4.52, 18.81), "SH convolve": (0.006, 0.006, 0.006),
    "dual-paraboloid": (0.06, 0.08, 0.27), "mip generation": (0.03, 0.07, 0.19), "total": (1.25, 4.67, 19.28)}
SEED_SIZES = ("1024x512", "2048x1024", "4096x2048")
#: The seed's IBL forward pass at 4K (ms).
SEED_FORWARD_4K_MS = 2.1
