"""The approximation ladder read back: marginal errors of each step, and their summary per material and view."""
from __future__ import annotations

from collections import defaultdict

import numpy as np


def marginal(ladder: list) -> dict:
    """``{step: rel_error(step) - rel_error(previous step)}`` for every step after ``gt``."""
    out = {}
    for prev, cur in zip(ladder[:-1], ladder[1:]):
        if prev["rel_error"] is not None and cur["rel_error"] is not None:
            out[cur["step"]] = cur["rel_error"] - prev["rel_error"]
    return out


def ladder_summary(cases: list) -> dict:
    """Per (material, theta): for each ladder step, (mean signed marginal error, mean |marginal|) over env, phi."""
    acc = defaultdict(lambda: defaultdict(list))
    for c in cases:
        for step, v in (c["error"].get("marginal") or {}).items():
            acc[(c["material"], c["theta_deg"])][step].append(v)
    return {k: {st: (float(np.mean(v)), float(np.mean(np.abs(v)))) for st, v in d.items()} for k, d in acc.items()}
