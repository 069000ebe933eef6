"""The GT noise study: how the GT's standard error falls with spp, measured on the suite's own cases.

One case per material (its first) is re-rendered at :data:`GT_STUDY_FRACTIONS` of the suite's spp;
:func:`validation.analysis.noise.noise_exponent` fits sigma ~ spp^k (Monte Carlo predicts k = -1/2).
"""
from __future__ import annotations

from ..analysis.noise import noise_exponent
from ..config import Suite
from ..gt.scene import case_seed, render_cached
from .angle import gt_request

#: Fractions of the suite's spp at which the GT noise study re-renders one case per material.
GT_STUDY_FRACTIONS = (1 / 16, 1 / 4, 1.0)


def gt_noise_study(suite: Suite, gt_cache=None) -> list:
    """Per material: the spp values, the measured relative standard errors and the fitted exponent."""
    out = []
    seen = set()
    for case in suite.cases():
        if case.material.name in seen:
            continue
        seen.add(case.material.name)
        spps, rel = [], []
        for f in GT_STUDY_FRACTIONS:
            spp = max(2, int(round(suite.spp * f)))
            g, _ = render_cached(gt_cache, gt_request(suite, case, case_seed("noise-study", spp, *case.key, *suite.seed_key()[1:]), spp))
            spps.append(spp)
            rel.append(g.stderr_luminance / g.luminance if g.luminance > 0 else float("nan"))
        out.append({"material": case.material.name, "envmap": case.envmap.name, "theta_deg": case.theta_deg,
                    "phi_deg": case.phi_deg, "spp": spps, "rel_stderr": rel, "exponent": noise_exponent(spps, rel)})
    return out
