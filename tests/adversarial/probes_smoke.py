"""Legal baselines: the campaign's own controls (a tiny suite runs; a bad key is refused)."""
from kit import results_finite, run_probe, suite

PROBES = [
    run_probe("control-ok", "bounds", suite(), expect="ok", check=results_finite),
    run_probe("control-bad-key", "bounds", suite(top="nonsense = 1\n")),
]
