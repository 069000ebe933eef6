r"""The GT's own check: exact reference against GT, per case and over a run.

Every case of a suite with the ladder or ``cross_check`` has an exact reference (float64 quadrature
of the diffuse term and of the punctual lights, MIS Monte Carlo of the specular term:
:func:`validation.cases.ladder.exact_reference`) and its z against the GT,

.. math:: z = \frac{Y_{exact} - \hat Y_{gt}}{\sqrt{\sigma_{exact}^2 + \sigma_{gt}^2}}.

Among hundreds of cases a few :math:`|z| > 3` come from noise alone (0.27 % each); those are checked
again independently (:meth:`validation.cases.angle.AngleCases.confirmation`: new GT and Monte Carlo
seeds, 4x the GT samples). A case whose second check is beyond :math:`|z| = 3` as well is
*GT-suspect* (:func:`is_suspect`): the GT or the reference is wrong there, not the shader, and its
error must not be read as the shader's. Gaussian noise alone makes one case suspect in about 140,000.
"""
from __future__ import annotations

import numpy as np

from .scoring import Z_RESOLVED

#: The lights' radiance may vary across the GT's footprint by at most this fraction of the GT's standard
#: error (luminance, max - min over the footprint); beyond it the case says so (``footprint.ok``).
FOOTPRINT_TOLERANCE = 0.1


def case_label(case: dict) -> str:
    """``material / envmap theta=.. phi=..``: how warnings and the report name an angle case."""
    return f"{case['material']} / {case['envmap']} theta={case['theta_deg']:g} phi={case['phi_deg']:g}"


def exact_check(case: dict) -> dict | None:
    """The check of a case's GT, ``{"z", "confirm_z", "pairs"}``, or None when it has no exact reference.

    Reads the case's ``exact`` record (schema version 3) or, in files of versions 1 and 2, the
    ladder's ``exact`` step, which held the same numbers.
    """
    ex = case.get("exact")
    if ex is None:
        ex = next((s for s in case.get("ladder", ()) if s["step"] == "exact" and "z" in s), None)
    if ex is None:
        return None
    confirm = ex.get("confirm")
    return {"z": ex["z"], "confirm_z": None if confirm is None else confirm["z"], "pairs": ex.get("pairs")}


def is_suspect(z: float | None, confirm_z: float | None) -> bool:
    """Whether both the first check and its independent second one find GT and exact reference apart beyond
    :data:`~validation.analysis.scoring.Z_RESOLVED`."""
    return (z is not None and abs(z) > Z_RESOLVED and confirm_z is not None and abs(confirm_z) > Z_RESOLVED)


def gt_check_summary(cases: list) -> dict:
    """Over a run's cases: how many have an exact reference, the distribution of their z (mean, standard
    deviation, max \\|z\\|), how many were beyond \\|z\\| = 3 in the first check, the GT-suspect cases and
    the cases whose lights vary across the GT's footprint by more than its tolerance (their labels)."""
    checks = [(c, exact_check(c)) for c in cases]
    zs = np.array([ch["z"] for _, ch in checks if ch is not None and ch["z"] is not None], float)
    return {
        "cases": len(zs),
        "z_mean": float(zs.mean()) if len(zs) else None,
        "z_std": float(zs.std(ddof=1)) if len(zs) > 1 else None,
        "max_abs_z": float(np.abs(zs).max()) if len(zs) else None,
        "beyond": int(np.sum(np.abs(zs) > Z_RESOLVED)),
        "z_resolved": Z_RESOLVED,
        "suspect": [case_label(c) for c, ch in checks
                    if c.get("gt_suspect", ch is not None and is_suspect(ch["z"], ch["confirm_z"]))],
        "footprint_tolerance": FOOTPRINT_TOLERANCE,
        "footprint_exceeded": [case_label(c) for c in cases if c.get("footprint") and not c["footprint"]["ok"]],
    }
