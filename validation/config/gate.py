"""``[gate]``: the rules of ``decorval compare`` for a suite (:mod:`validation.analysis.gate`).

::

    [gate]
    alpha = 0.01               # false-alarm rate of the whole suite, 0 < alpha < 1
    tolerance_pp = 0.005       # practical tolerance: percentage points of |relative error|, >= 0
    pixel_fraction = 0.0025    # an image counts when more of its pixels fail, in [0, 1)
    [gate.materials]           # per material or decor: its own tolerance_pp
    brushed_steel = 0.05

Checked here, recorded in ``results.json`` (``suite.gate``) and read from there by the gate, so a run
carries the rules it is gated by.
"""
from __future__ import annotations

from .bounds import MAX_TOLERANCE_PP
from .checks import number, shown, unknown_keys
from .specs import SuiteError


def load_gate(tab, f, names) -> dict | None:
    """The checked ``[gate]`` table as a plain dict (only the keys given), or None without one.

    ``names``: the suite's material and decor names, which ``[gate.materials]`` may use."""
    if tab is None:
        return None
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: gate: expected a table [gate]")
    unknown_keys(tab, {"alpha", "tolerance_pp", "pixel_fraction", "materials"}, f, "gate.")
    out = {}
    if "alpha" in tab:
        a = float(number(tab["alpha"], f, "gate.alpha", 0.0, 1.0, hi_open=True))
        if a <= 0:
            raise SuiteError(f"{f}: gate.alpha = {shown(a)}: must be in (0, 1)")
        out["alpha"] = a
    if "tolerance_pp" in tab:
        out["tolerance_pp"] = float(number(tab["tolerance_pp"], f, "gate.tolerance_pp", 0.0, MAX_TOLERANCE_PP))
    if "pixel_fraction" in tab:
        out["pixel_fraction"] = float(number(tab["pixel_fraction"], f, "gate.pixel_fraction", 0.0, 1.0, hi_open=True))
    if "materials" in tab:
        mats = tab["materials"]
        if not isinstance(mats, dict):
            raise SuiteError(f"{f}: gate.materials: expected a table [gate.materials] of name = tolerance_pp")
        unknown_keys(mats, set(names), f, "gate.materials.")
        out["materials"] = {k: float(number(v, f, f"gate.materials.{k}", 0.0, MAX_TOLERANCE_PP))
                            for k, v in mats.items()}
    return out
